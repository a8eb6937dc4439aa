"""The run's configuration as the log keeps it: metadata strings and a JSON attachment.

Why this exists: `replay --rerun` rebuilds the core the run started with (leader, profile,
fault detection) from the log alone, and a reader wants to see scenario, seed and speedup.
Takes any object with the fields of the station's `StationConfig` (duck-typed: the log does
not import the station's loop), so the CLI passes its config as it is.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Protocol

from gcs_rv.log import topics


class _Profile(Protocol):
    @property
    def name(self) -> str: ...


class StationConfigLike(Protocol):
    @property
    def root(self) -> int: ...
    @property
    def profile(self) -> _Profile: ...
    @property
    def speedup(self) -> float: ...
    @property
    def detect_faults(self) -> bool: ...


def run_metadata(
    cfg: StationConfigLike, scenario: str | None = None, seed: int | None = None, **extra: Any
) -> dict[str, str]:
    """What `open_recorder(metadata=...)` should get for a station run."""
    meta = {
        "root": str(cfg.root),
        "profile": cfg.profile.name,
        "detect_faults": str(bool(cfg.detect_faults)).lower(),
        "speedup": f"{cfg.speedup:g}",
        "scenario": scenario or "",
        "seed": "" if seed is None else str(seed),
    }
    return meta | {k: str(v) for k, v in extra.items()}


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def run_attachments(cfg: Any, **extra: Any) -> dict[str, bytes]:
    """The whole configuration (a dataclass, profile included) as `config.json`."""
    body = {"station": _plain(cfg)} | {k: _plain(v) for k, v in extra.items()}
    return {topics.CONFIG_ATTACHMENT: json.dumps(body, indent=2, default=str).encode()}
