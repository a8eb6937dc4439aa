"""Generate, cache and load the pymavlink module of our dialect.

Why this exists: the Python module of `gcsrv.xml` is derived data, so it is never committed.
It depends on two inputs, our XML and the XML files of the installed pymavlink that ours
includes (`ardupilotmega.xml` and its own includes). Their fingerprint names the generated
file, so a changed XML or an upgraded pymavlink yields a new module on the next import and a
stale one can never be loaded by mistake. Generation runs pymavlink's mavgen in a private
staging folder and moves the result into place atomically, so parallel test workers that race
to generate it each see a complete file.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import importlib.util
import io
import os
import re
import shutil
import sys
import tempfile
from functools import cache
from pathlib import Path
from types import ModuleType

from gcs_rv.protocol.errors import DialectGenerationError

DIALECT_NAME = "gcsrv"
XML_PATH = Path(__file__).with_name(f"{DIALECT_NAME}.xml")
GENERATED_DIR = Path(__file__).with_name("_generated")
MODULE_NAME = f"gcs_rv.protocol._generated.{DIALECT_NAME}"

_INCLUDE_RE = re.compile(rb"<include>\s*([^<\s]+)\s*</include>")


def upstream_xml_dir() -> Path:
    """The folder of MAVLink 2 dialect XML files shipped with the installed pymavlink."""
    spec = importlib.util.find_spec("pymavlink")
    if spec is None or spec.origin is None:
        raise DialectGenerationError("pymavlink is not installed")
    return Path(spec.origin).parent / "dialects" / "v20"


def xml_inputs(xml_path: Path = XML_PATH) -> list[Path]:
    """Our XML followed by every file it includes, transitively, in a stable order."""
    upstream = upstream_xml_dir()
    seen: dict[str, Path] = {}
    todo = [xml_path]
    while todo:
        path = todo.pop(0)
        if path.name in seen:
            continue
        seen[path.name] = path
        for raw in _INCLUDE_RE.findall(path.read_bytes()):
            todo.append(upstream / raw.decode())
    return list(seen.values())


def fingerprint(xml_path: Path = XML_PATH) -> str:
    """Hash of the pymavlink version and the bytes of every XML input."""
    digest = hashlib.sha256(importlib.metadata.version("pymavlink").encode())
    for path in xml_inputs(xml_path):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:20]


def generate(out_path: Path, xml_path: Path = XML_PATH) -> None:
    """Run mavgen (MAVLink 2, Python 3, schema-validated) on `xml_path` into `out_path`."""
    from pymavlink.generator import mavgen, mavparse

    with tempfile.TemporaryDirectory(prefix="gcsrv-mavgen-") as tmp:
        stage = Path(tmp)
        for path in xml_inputs(xml_path):
            shutil.copyfile(path, stage / path.name)
        staged_out = stage / f"{DIALECT_NAME}.py"
        opts = mavgen.Opts(str(staged_out), wire_protocol=mavparse.PROTOCOL_2_0, language="Python3")
        log = io.StringIO()
        try:
            with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
                ok = mavgen.mavgen(opts, [str(stage / xml_path.name)])
        except (Exception, SystemExit) as exc:
            raise DialectGenerationError(f"mavgen failed: {exc}\n{log.getvalue()}") from exc
        if not ok or not staged_out.exists():
            raise DialectGenerationError(f"mavgen failed:\n{log.getvalue()}")
        out_path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(dir=out_path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as out:
            out.write(staged_out.read_bytes())
        os.replace(tmp_name, out_path)


def _cache_dirs() -> list[Path]:
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return [GENERATED_DIR, Path(xdg) / "gcs-rv" / "dialect"]


def generated_path() -> Path:
    """Path of the up-to-date generated module, generating it first if needed."""
    name = f"{DIALECT_NAME}_{fingerprint()}.py"
    last_error: OSError | None = None
    for folder in _cache_dirs():
        path = folder / name
        if path.exists():
            return path
        try:
            generate(path)
        except OSError as exc:  # read-only install: fall back to the user's cache
            last_error = exc
            continue
        for stale in folder.glob(f"{DIALECT_NAME}_*.py"):
            if stale != path:
                with contextlib.suppress(OSError):
                    stale.unlink()
        return path
    raise DialectGenerationError(f"no writable cache folder for the dialect: {last_error}")


@cache
def load() -> ModuleType:
    """The generated dialect module (generated once, then imported from the cache)."""
    path = generated_path()
    spec = importlib.util.spec_from_file_location(MODULE_NAME, path)
    if spec is None or spec.loader is None:
        raise DialectGenerationError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[MODULE_NAME] = module
    spec.loader.exec_module(module)
    return module
