"""One sweep of the directional antenna, as every scan source delivers it (pure).

Why this exists: the simulator's feed, `iw` behind a pan servo and a replayed recording all
produce the same thing, a list of (time, pan angle, RSSI per neighbour) steps and the rover's
own yaw at the start and the end of the sweep; the DOA estimators only ever see this type.
It also owns the JSON form the companion records (`--record`) and replays, so the recorded
format does not depend on the simulator's feed format.

Angles are relative to the rover's forward axis, clockwise positive; yaw is ATTITUDE's
(clockwise from north). Nothing here is a position.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


class SweepFormatError(ValueError):
    """A recorded sweep that cannot be read back."""


@dataclass(frozen=True, slots=True)
class SweepStep:
    t_s: float
    pan_rad: float  # the antenna's direction, relative to the rover's forward axis
    rssi_dbm: Mapping[int, float]  # neighbour system id -> RSSI heard at this pan angle


@dataclass(frozen=True, slots=True)
class Sweep:
    """A whole sweep; yaw_*_rad are None when the rover's heading is not known."""

    rover_id: int
    t_start_s: float
    t_end_s: float
    steps: tuple[SweepStep, ...]
    yaw_start_rad: float | None = None
    yaw_end_rad: float | None = None
    ranges_m: Mapping[int, float] = field(default_factory=dict)  # range sensors, if any
    # A bearing sensor's readings (the paper's Sec. 7), relative to the body at the end, if
    # any: then the DOA takes these as they are and the steps carry only the RSSI.
    bearings_rad: Mapping[int, float] = field(default_factory=dict)

    @property
    def heard(self) -> frozenset[int]:
        """Every neighbour heard at least once in this sweep."""
        return frozenset(n for s in self.steps for n in s.rssi_dbm)

    @property
    def full_circle(self) -> bool:
        """True when the pans cover the whole circle (a 360 deg sweep), False for 180 deg.

        Decided from the spread of distinct pan angles plus one step, so a 360 deg sweep of
        36 steps of 10 deg (-180 .. 170) counts as full and a 180 deg one (-90 .. 90) does not.
        """
        pans = sorted({round(s.pan_rad, 6) for s in self.steps})
        if len(pans) < 3:
            return False
        step = min(b - a for a, b in itertools.pairwise(pans))
        return pans[-1] - pans[0] + step >= math.tau - 1e-3


def sane(sweep: Sweep) -> tuple[Sweep, int]:
    """The sweep without the readings no estimator can use, and how many were dropped: ids
    that are no rover's (outside 1-250), non-finite RSSI, steps at a non-finite pan or time
    (a scan source's bug or a hostile feed: one NaN makes the DOA's arrays NaN throughout)."""
    if not (math.isfinite(sweep.t_start_s) and math.isfinite(sweep.t_end_s)):
        n = sum(max(len(s.rssi_dbm), 1) for s in sweep.steps)
        return Sweep(sweep.rover_id, 0.0, 0.0, ()), n
    dropped = 0
    steps = []
    for step in sweep.steps:
        if not (math.isfinite(step.pan_rad) and math.isfinite(step.t_s)):
            dropped += max(len(step.rssi_dbm), 1)
            continue
        kept = {n: v for n, v in step.rssi_dbm.items() if 1 <= n <= 250 and math.isfinite(v)}
        dropped += len(step.rssi_dbm) - len(kept)
        steps.append(
            step if len(kept) == len(step.rssi_dbm) else SweepStep(step.t_s, step.pan_rad, kept)
        )
    yaws = [
        y if y is None or math.isfinite(y) else None
        for y in (sweep.yaw_start_rad, sweep.yaw_end_rad)
    ]
    bearings = {n: b for n, b in sweep.bearings_rad.items() if 1 <= n <= 250 and math.isfinite(b)}
    dropped += len(sweep.bearings_rad) - len(bearings)
    if not dropped and yaws == [sweep.yaw_start_rad, sweep.yaw_end_rad]:
        return sweep, 0
    return Sweep(
        sweep.rover_id,
        sweep.t_start_s,
        sweep.t_end_s,
        tuple(steps),
        yaws[0],
        yaws[1],
        sweep.ranges_m,
        bearings,
    ), dropped


def _wrap(angle_rad: float) -> float:
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


def body_pans_rad(sweep: Sweep) -> list[float]:
    """The pan of every step as seen from the rover's body at the *end* of the sweep.

    A rover that turns during the sweep points its antenna at pan_k relative to where its
    body faced at t_k; the world direction is yaw(t_k) + pan_k. Relative to the body at the
    end that is pan_k + yaw(t_k) - yaw_end, with yaw interpolated linearly in time between
    yaw_start and yaw_end (the short way round). Without both yaws the pans are returned as
    they are. The result is not wrapped, so a 180 deg sweep stays one continuous interval.
    """
    pans = [s.pan_rad for s in sweep.steps]
    if sweep.yaw_start_rad is None or sweep.yaw_end_rad is None:
        return pans
    turn = _wrap(sweep.yaw_end_rad - sweep.yaw_start_rad)
    duration = sweep.t_end_s - sweep.t_start_s
    out = []
    for step, pan in zip(sweep.steps, pans, strict=True):
        frac = 1.0 if duration <= 0 else min(max((step.t_s - sweep.t_start_s) / duration, 0), 1)
        out.append(pan + turn * frac - turn)
    return out


def to_json_dict(sweep: Sweep) -> dict[str, Any]:
    """The recorded form (see `--record`): plain JSON values, ids as strings."""
    return {
        "rover_id": sweep.rover_id,
        "t_start_s": sweep.t_start_s,
        "t_end_s": sweep.t_end_s,
        "yaw_start_rad": sweep.yaw_start_rad,
        "yaw_end_rad": sweep.yaw_end_rad,
        "steps": [
            {
                "t_s": s.t_s,
                "pan_rad": s.pan_rad,
                "rssi_dbm": {str(k): v for k, v in s.rssi_dbm.items()},
            }
            for s in sweep.steps
        ],
        "ranges_m": {str(k): v for k, v in sweep.ranges_m.items()},
        **(
            {"bearings_rad": {str(k): v for k, v in sweep.bearings_rad.items()}}
            if sweep.bearings_rad
            else {}
        ),
    }


def _finite(value: Any, name: str) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise SweepFormatError(f"{name} is not finite")
    return number


def _optional(value: Any, name: str) -> float | None:
    return None if value is None else _finite(value, name)


def from_json_dict(data: Mapping[str, Any]) -> Sweep:
    """Read back `to_json_dict`; raises SweepFormatError on anything malformed."""
    try:
        steps = tuple(
            SweepStep(
                _finite(s["t_s"], "t_s"),
                _finite(s["pan_rad"], "pan_rad"),
                {int(k): _finite(v, "rssi_dbm") for k, v in s["rssi_dbm"].items()},
            )
            for s in data["steps"]
        )
        sweep = Sweep(
            rover_id=int(data["rover_id"]),
            t_start_s=_finite(data["t_start_s"], "t_start_s"),
            t_end_s=_finite(data["t_end_s"], "t_end_s"),
            steps=steps,
            yaw_start_rad=_optional(data.get("yaw_start_rad"), "yaw_start_rad"),
            yaw_end_rad=_optional(data.get("yaw_end_rad"), "yaw_end_rad"),
            ranges_m={int(k): _finite(v, "ranges_m") for k, v in data.get("ranges_m", {}).items()},
            bearings_rad={
                int(k): _finite(v, "bearings_rad") for k, v in data.get("bearings_rad", {}).items()
            },
        )
    except SweepFormatError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise SweepFormatError(f"malformed sweep: {exc!r}") from None
    if not steps:
        raise SweepFormatError("malformed sweep: no steps")
    return sweep
