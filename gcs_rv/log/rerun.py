"""`gcs-rv replay --rerun`: feed a run's recorded inputs to a fresh core; did it decide the same?

Why this exists: the core is pure, so the same inputs must give the same decisions, tick for
tick. The recorder logs every input the core got (`/core/input`, in order, numbered) and every
decision (`/core/decision`); this replays the inputs into a new `RendezvousController` built
from the run's recorded configuration (leader, profile, fault detection) and compares each
decision -- tree, hierarchy states, targets, commands, topology -- with the recorded one. The
first difference is reported with where it lies. A gap in the numbering (records the recorder
dropped) makes a rerun meaningless and is reported as such.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from gcs_rv.core.controller import RendezvousConfig, RendezvousController
from gcs_rv.log import topics
from gcs_rv.log.convert import json_bytes
from gcs_rv.log.reader import LogReader, Msg, Progress
from gcs_rv.station.profiles import PROFILES
from gcs_rv.station.recording import decision, replay_input


@dataclass(frozen=True, slots=True)
class RerunResult:
    inputs: int
    decisions: int
    difference: str | None  # None: identical
    t_s: float | None = None  # where the first difference is

    @property
    def identical(self) -> bool:
        return self.difference is None


class RerunError(ValueError):
    """The log cannot be rerun (no configuration, no inputs)."""


def core_setup(metadata: dict[str, dict[str, str]]) -> tuple[int, RendezvousConfig]:
    """The leader and the core's configuration the run started with (recorded metadata)."""
    meta = metadata.get(topics.METADATA_NAME, {})
    try:
        root = int(meta["root"])
        profile = PROFILES[meta.get("profile", "field")]
    except (KeyError, ValueError) as exc:
        raise RerunError(f"the log does not say the run's configuration ({exc})") from exc
    detect = meta.get("detect_faults", "true").lower() in ("1", "true", "yes")
    return root, profile.core_config(detect)


def first_difference(recorded: Any, rerun: Any, path: str = "") -> str | None:
    """Where two JSON values first differ, as `path: recorded X, rerun Y`."""
    if isinstance(recorded, dict) and isinstance(rerun, dict):
        for key in sorted(set(recorded) | set(rerun), key=str):
            here = f"{path}.{key}" if path else str(key)
            if key not in rerun:
                return f"{here}: recorded {json.dumps(recorded[key])}, rerun has none"
            if key not in recorded:
                return f"{here}: rerun {json.dumps(rerun[key])}, recorded has none"
            diff = first_difference(recorded[key], rerun[key], here)
            if diff:
                return diff
        return None
    if isinstance(recorded, list) and isinstance(rerun, list):
        for i, (a, b) in enumerate(zip(recorded, rerun, strict=False)):
            diff = first_difference(a, b, f"{path}[{i}]")
            if diff:
                return diff
        if len(recorded) != len(rerun):
            return f"{path}: recorded {len(recorded)} items, rerun {len(rerun)}"
        return None
    if recorded != rerun or type(recorded) is not type(rerun):
        return f"{path}: recorded {json.dumps(recorded)}, rerun {json.dumps(rerun)}"
    return None


def _normal(obj: Any) -> Any:
    """A value as it reads back from the log (tuples become lists, NaN becomes null)."""
    return json.loads(json_bytes(obj))


def _core_records(reader: LogReader) -> Iterator[Msg]:
    return reader.messages({topics.CORE_INPUT, topics.CORE_DECISION})


def rerun_log(
    source: str | Path | IO[bytes],
    config: tuple[int, RendezvousConfig] | None = None,
    progress: Progress | None = None,
) -> RerunResult:
    """Rerun the core over a log; `config` (leader, core config) overrides the recorded one."""
    with LogReader(source, progress) as reader:
        return _rerun(reader, config)


def _rerun(reader: LogReader, config: tuple[int, RendezvousConfig] | None) -> RerunResult:
    controller: RendezvousController | None = None
    inputs = decisions = 0
    expected: dict[str, Any] | None = None  # the rerun's decision, waiting for the recorded one
    last_seq = 0
    for msg in _core_records(reader):
        if controller is None:
            root, cfg = config or core_setup(reader.state.metadata)
            controller = RendezvousController(root, cfg)
        if msg.sequence != last_seq + 1:
            missing = msg.sequence - last_seq - 1
            why = f"{missing} core records missing before t={msg.t_s:.3f} s (dropped when recorded)"
            return RerunResult(inputs, decisions, why, msg.t_s)
        last_seq = msg.sequence
        record = msg.json()
        if msg.topic == topics.CORE_INPUT:
            inputs += 1
            result = replay_input(controller, record["kind"], record["t_s"], record["payload"])
            if result is not None:
                expected = _normal(decision(result, controller.topology.graph))
            continue
        decisions += 1
        if expected is None:
            return RerunResult(inputs, decisions, "a decision without a step before it", msg.t_s)
        diff = first_difference(record, expected)
        if diff is not None:
            where = f"step {decisions} at t={msg.t_s:.3f} s: {diff}"
            return RerunResult(inputs, decisions, where, msg.t_s)
        expected = None
    if controller is None:
        raise RerunError("the log holds no core inputs (/core/input)")
    # A log cut off between a step and its decision is not a difference of the core.
    return RerunResult(inputs, decisions, None)
