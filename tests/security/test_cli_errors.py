"""Bad input to every program, run as the user runs it (a subprocess): one line on stderr
naming the problem, exit code 2, no traceback. `--help` stays whole."""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.ports import sim_base

PROGRAMS = {"gcs-rv": "gcs_rv.cli", "rv-sitl": "sitl.cli", "rv-companion": "companion.cli"}


def _run(program: str, *argv: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", PROGRAMS[program], *argv]
    return subprocess.run(
        cmd, capture_output=True, text=True, timeout=60, check=False, stdin=subprocess.DEVNULL
    )


def _one_line_error(out: subprocess.CompletedProcess[str], program: str, needle: str) -> None:
    err = out.stderr.strip()
    assert out.returncode == 2, (out.returncode, err[-2000:], out.stdout[-500:])
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"{program}"), err
    assert needle in err, err


def _mcap(path: Path, keep_bytes: int) -> Path:
    """An MCAP file cut short: the magic and the start of its header record."""
    header = b"\x01" + (20).to_bytes(8, "little") + (6).to_bytes(4, "little") + b"gcs-rv"
    path.write_bytes((b"\x89MCAP0\r\n" + header)[:keep_bytes])
    return path


# (program, argv from a tmp dir, a piece of the error line)
Case = tuple[str, Callable[[Path], list[str]], str]
CASES: dict[str, Case] = {
    "gcs-rv wrong type": ("gcs-rv", lambda t: ["run", "--root", "abc"], "--root"),
    "gcs-rv unknown flag": ("gcs-rv", lambda t: ["run", "--bogus"], "--bogus"),
    "gcs-rv unknown command": ("gcs-rv", lambda t: ["fly"], "fly"),
    "gcs-rv bad endpoint": ("gcs-rv", lambda t: ["run", "--connect", "pigeon:1"], "pigeon"),
    "gcs-rv missing key": (
        "gcs-rv",
        lambda t: ["run", "--signing-key", str(t / "no.key")],
        "no.key",
    ),
    "gcs-rv demo missing key": (
        "gcs-rv",
        lambda t: ["demo", "--signing-key", str(t / "no.key")],
        "no.key",
    ),
    "gcs-rv unwritable log": (
        "gcs-rv",
        lambda t: [
            "run",
            "--connect",
            "udpin:127.0.0.1:0",
            "--headless",
            "--log",
            str(_file(t) / "run.mcap"),
        ],
        "cannot record",
    ),
    "gcs-rv demo bad port": ("gcs-rv", lambda t: ["demo", "--port", "80"], "--port"),
    "log check missing": ("gcs-rv", lambda t: ["log", "check", str(t / "no.mcap")], "no.mcap"),
    "log check directory": ("gcs-rv", lambda t: ["log", "check", str(t)], "directory"),
    "log check truncated": (
        "gcs-rv",
        lambda t: ["log", "check", str(_mcap(t / "cut.mcap", 20))],
        "cut.mcap",
    ),
    "log check not mcap": ("gcs-rv", lambda t: ["log", "check", str(_file(t))], "not an MCAP"),
    "report missing": (
        "gcs-rv",
        lambda t: ["report", str(t / "no.mcap"), "--out", str(t)],
        "no.mcap",
    ),
    "report truncated": (
        "gcs-rv",
        lambda t: ["report", str(_mcap(t / "cut.mcap", 20)), "--out", str(t / "r")],
        "cut.mcap",
    ),
    "report no --out": ("gcs-rv", lambda t: ["report", str(t / "x.mcap")], "--out"),
    "replay missing": ("gcs-rv", lambda t: ["replay", str(t / "no.mcap")], "no.mcap"),
    "replay truncated": (
        "gcs-rv",
        lambda t: ["replay", str(_mcap(t / "cut.mcap", 20))],
        "cut.mcap",
    ),
    "rerun truncated": (
        "gcs-rv",
        lambda t: ["replay", "--rerun", str(_mcap(t / "cut.mcap", 20))],
        "cut.mcap",
    ),
    "replay bad speed": ("gcs-rv", lambda t: ["replay", "x.mcap", "--speed", "fast"], "speed"),
    "rv-sitl wrong type": ("rv-sitl", lambda t: ["--speedup", "x"], "--speedup"),
    "rv-sitl unknown flag": ("rv-sitl", lambda t: ["--bogus"], "--bogus"),
    "rv-sitl missing scenario": (
        "rv-sitl",
        lambda t: ["--scenario-file", str(t / "no.toml")],
        "no.toml",
    ),
    "rv-sitl scenario dir": ("rv-sitl", lambda t: ["--scenario-file", str(t)], "directory"),
    "rv-sitl bad toml": (
        "rv-sitl",
        lambda t: ["--scenario-file", str(_toml(t, "name = \n"))],
        "TOML",
    ),
    "rv-sitl unknown key": (
        "rv-sitl",
        lambda t: [
            "--scenario-file",
            str(_toml(t, 'name = "x"\n[[rovers]]\nsystem_id = 1\nbogus = 1\n')),
        ],
        "rovers[0].bogus",
    ),
    "rv-sitl wrong type in file": (
        "rv-sitl",
        lambda t: [
            "--scenario-file",
            str(_toml(t, 'name = "x"\n[[rovers]]\nsystem_id = "one"\nx_m = 0.0\ny_m = 0.0\n')),
        ],
        "system_id",
    ),
    "rv-sitl unknown scenario": ("rv-sitl", lambda t: ["--scenario", "paper-9"], "paper-9"),
    "rv-sitl missing key": ("rv-sitl", lambda t: ["--signing-key", str(t / "no.key")], "no.key"),
    "rv-companion wrong type": ("rv-companion", lambda t: ["--rover-id", "x"], "--rover-id"),
    "rv-companion unknown flag": ("rv-companion", lambda t: ["--bogus"], "--bogus"),
    "rv-companion missing config": (
        "rv-companion",
        lambda t: ["--config", str(t / "no.toml")],
        "no.toml",
    ),
    "rv-companion bad toml": (
        "rv-companion",
        lambda t: ["--config", str(_toml(t, "rover_id = \n"))],
        "TOML",
    ),
    "rv-companion unknown key": (
        "rv-companion",
        lambda t: ["--config", str(_toml(t, "bogus_key = 1\n"))],
        "bogus_key",
    ),
    "rv-companion wrong type in file": (
        "rv-companion",
        lambda t: ["--config", str(_toml(t, 'rover_id = "two"\n'))],
        "rover_id",
    ),
    "rv-companion missing key": (
        "rv-companion",
        lambda t: ["--sim", "--signing-key", str(t / "no.key")],
        "no.key",
    ),
}


def _file(tmp: Path) -> Path:
    path = tmp / "plain.txt"
    path.write_text("not a directory, not an MCAP file\n")
    return path


def _toml(tmp: Path, text: str) -> Path:
    path = tmp / "bad.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_is_one_line_and_exit_2(name: str, tmp_path: Path) -> None:
    program, argv, needle = CASES[name]
    _one_line_error(_run(program, *argv(tmp_path)), program, needle)


@pytest.mark.parametrize("case", ["gcs-rv run", "gcs-rv demo", "rv-sitl", "rv-companion"])
def test_a_port_in_use_is_one_line_and_exit_2(case: str, tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        argv = {
            "gcs-rv run": ["run", "--connect", f"udpin:127.0.0.1:{port}", "--headless", "--no-log"],
            "gcs-rv demo": [
                "demo",
                "--headless",
                "--port",
                str(port),
                "--base-port",
                str(sim_base()),
                "--log-dir",
                str(tmp_path),
                "--no-log",
            ],
            "rv-sitl": ["--base-port", str(port - 1), "--duration", "1"],  # rover 1's port
            "rv-companion": ["--sim", "--gcs", f"udpin:127.0.0.1:{port}"],
        }[case]
        program = case.split()[0]
        _one_line_error(_run(program, *argv), program, str(port))


@pytest.mark.parametrize("program", sorted(PROGRAMS))
def test_help_is_whole(program: str) -> None:
    out = _run(program, "--help")
    assert out.returncode == 0
    assert out.stdout.startswith("usage:") and len(out.stdout.splitlines()) > 10
