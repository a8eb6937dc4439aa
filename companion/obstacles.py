"""The obstacle state of eqs. (8)-(10) from the autopilot's proximity messages (pure).

Why this exists: the station switches a rover's heading to the safe direction (eq. 10) when
its way toward its target is blocked, but only the rover senses obstacles. This module turns
OBSTACLE_DISTANCE (a sonar ring or lidar, sectors in one message) or DISTANCE_SENSOR (one
sensor per message, by orientation) into (bearing, distance) sectors in the body frame, and
asks the core's `safe_direction` (eqs. 8-10, not written again here) whether the bearing of
the rover's current target is free and, if not, where to drive instead.

The target is what the station last said in this rover's GCSRV_RENDEZVOUS_STATUS; its bearing
is this companion's own DOA of that neighbour, corrected for the rover's turn since the sweep
(with ATTITUDE's yaw). With no target, or a target not sensed, straight ahead is checked.

Messages are read by attribute (duck typing): no pymavlink import, so this stays testable
with plain objects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from companion.doa import wrap_rad
from gcs_rv.core.control import ControlConfig, correct_bearing, safe_direction
from gcs_rv.protocol import ObstacleState

UINT16_MAX = 0xFFFF
MAV_FRAME_GLOBAL = 0
MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_FRD = 12
# MAV_SENSOR_ORIENTATION: 0..7 are yaw 0, 45, ..., 315 deg in the horizontal plane.
_HORIZONTAL_ORIENTATIONS = 8

Sectors = tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class ObstacleConfig:
    control: ControlConfig = field(default_factory=ControlConfig)  # gamma2, safe distance, cone
    max_rate_hz: float = 10.0  # at most this many obstacle states per second
    sensor_timeout_s: float = 0.5  # DISTANCE_SENSOR readings older than this are dropped

    def __post_init__(self) -> None:
        if self.max_rate_hz <= 0 or self.sensor_timeout_s <= 0:
            raise ValueError("max_rate_hz and sensor_timeout_s must be positive")


def sectors_from_obstacle_distance(msg: Any, yaw_rad: float | None = None) -> Sectors:
    """OBSTACLE_DISTANCE as (bearing_rad, distance_m), body frame, clockwise.

    UINT16_MAX is an unused slot; a reading above max_distance means nothing there (taken as
    max_distance: free up to the sensor's reach); one below min_distance is invalid. A frame
    of MAV_FRAME_LOCAL_NED is north-aligned and needs the yaw to rotate into the body frame.
    """
    increment_deg = float(getattr(msg, "increment_f", 0.0) or 0.0) or float(msg.increment)
    if increment_deg <= 0:
        return ()
    offset_deg = float(getattr(msg, "angle_offset", 0.0) or 0.0)
    frame = int(getattr(msg, "frame", MAV_FRAME_BODY_FRD))
    rotate = 0.0
    if frame == MAV_FRAME_LOCAL_NED:
        if yaw_rad is None:
            return ()
        rotate = -yaw_rad
    elif frame not in (MAV_FRAME_BODY_FRD, MAV_FRAME_GLOBAL):
        return ()
    min_cm, max_cm = int(msg.min_distance), int(msg.max_distance)
    out = []
    for i, cm in enumerate(msg.distances):
        if cm == UINT16_MAX or cm < min_cm:
            continue
        bearing = wrap_rad(math.radians(offset_deg + i * increment_deg) + rotate)
        out.append((bearing, min(cm, max_cm) / 100.0))
    return tuple(out)


class DistanceSensors:
    """The latest DISTANCE_SENSOR reading per horizontal orientation, as sectors."""

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._latest: dict[int, tuple[float, float, float]] = {}  # orientation -> (b, d, t)

    def add(self, msg: Any, now_s: float) -> None:
        orientation = int(msg.orientation)
        if not 0 <= orientation < _HORIZONTAL_ORIENTATIONS:
            return  # up, down, pitched or custom: not in the plane the rover drives in
        cm, min_cm, max_cm = int(msg.current_distance), int(msg.min_distance), int(msg.max_distance)
        if cm < min_cm or max_cm <= 0:
            return
        bearing = wrap_rad(math.radians(45.0 * orientation))
        self._latest[orientation] = (bearing, min(cm, max_cm) / 100.0, now_s)

    def sectors(self, now_s: float) -> Sectors:
        fresh = [(b, d) for b, d, t in self._latest.values() if now_s - t <= self.timeout_s]
        return tuple(sorted(fresh))


@dataclass(frozen=True, slots=True)
class TargetBearing:
    """The bearing of the rover's target as this companion senses it."""

    bearing_rad: float
    yaw_at_scan_rad: float | None
    range_m: float | None


def obstacle_state(
    rover_id: int,
    now_s: float,
    sectors: Sequence[tuple[float, float]],
    cfg: ObstacleConfig,
    target: TargetBearing | None,
    yaw_now_rad: float | None,
    max_range_m: float | None = None,
) -> ObstacleState:
    """Eqs. (8)-(10) toward the target (or straight ahead) from the sonar's sectors."""
    if target is None:
        bearing, target_range = 0.0, None
    else:
        bearing = correct_bearing(target.bearing_rad, target.yaw_at_scan_rad, yaw_now_rad)
        target_range = target.range_m
    direction = safe_direction(sectors, bearing, cfg.control, target_range)
    sensed = [(b, d) for b, d in sectors if max_range_m is None or d < max_range_m]
    nearest = min(sensed, key=lambda s: s[1]) if sensed else None
    return ObstacleState(
        rover_id=rover_id,
        t_s=now_s,
        safe=direction.safe,
        safe_bearing_rad=wrap_rad(direction.bearing_rad),
        nearest_m=None if nearest is None else nearest[1],
        nearest_bearing_rad=None if nearest is None else nearest[0],
    )


class RateLimiter:
    """Lets an event through at most about `rate_hz` times per second of `now_s`.

    After one passes, the next may pass 0.9 periods later: a source at exactly the limit
    with some jitter on its arrivals still passes every time.
    """

    def __init__(self, rate_hz: float) -> None:
        self.period_s = 1.0 / rate_hz
        self._next_s = -math.inf

    def ready(self, now_s: float) -> bool:
        if now_s + 1e-9 < self._next_s and now_s > self._next_s - 2 * self.period_s:
            return False  # (a clock that went back by more, a rebooted sensor, restarts it)
        self._next_s = now_s + 0.9 * self.period_s
        return True
