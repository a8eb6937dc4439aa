"""The bearing-aided velocity law (eq. 1) with the obstacle switch (eqs. 8-10).

eq. (1): a body-frame velocity of magnitude v toward the measured bearing alpha of the target:
(v cos alpha, v sin alpha), x forward, y right, alpha clockwise (the paper writes
counter-clockwise; the sign is converted here, once). The speed is proportional to the range
when a range is known, else a linear map of the RSSI (far -> faster, the paper's
v = w1 - w2 * RSSI), clamped to [v_min, S_m]: never above S_m.

eqs. (8)-(10): from per-sector sonar distances d_k, eq. (8)'s weight 10^(-d_k/gamma2) grows as
an obstacle gets *nearer*; taken literally, eq. (9)'s centroid would point at the obstacles.
We use its complement, 1 - 10^(-d_k/gamma2), as the weight of a *free* direction, and take the
weighted centroid over the run of free sectors (d_k >= safe_distance) nearest the target's
bearing: a plain centroid over all sectors is blind to an obstacle dead ahead (the free space
left and right balances out to straight ahead). The switch of eq. (10) uses the target's
bearing while every sector within `safe_cone_rad` of it is clear, else that free direction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from gcs_rv.core.model import RoverId, VelocityCommand, wrap_rad


@dataclass(frozen=True, slots=True)
class ControlConfig:
    max_speed_m_s: float = 0.2  # S_m
    min_speed_m_s: float = 0.05  # v_min, while the target is not yet met
    k_range_per_s: float = 0.05  # speed = k * range, when a range is known
    rssi_far_dbm: float = -80.0  # at or below: S_m
    rssi_near_dbm: float = -22.0  # at or above: v_min
    gamma2_m: float = 1.0  # eq. (8)
    safe_distance_m: float = 1.0  # eq. (10): an obstacle nearer than this is unsafe
    safe_cone_rad: float = math.radians(30.0)  # half-width of the cone checked around the target

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_speed_m_s <= self.max_speed_m_s:
            raise ValueError("need 0 <= min_speed_m_s <= max_speed_m_s")
        if self.rssi_near_dbm <= self.rssi_far_dbm:
            raise ValueError("rssi_near_dbm must be above rssi_far_dbm")
        if self.gamma2_m <= 0 or self.k_range_per_s <= 0:
            raise ValueError("gamma2_m and k_range_per_s must be positive")


def speed_toward(range_m: float | None, rssi_dbm: float, cfg: ControlConfig) -> float:
    """The speed toward a target: from range when known, else from RSSI; in [v_min, S_m]."""
    if range_m is not None:
        raw = cfg.k_range_per_s * range_m
    else:
        frac = (cfg.rssi_near_dbm - rssi_dbm) / (cfg.rssi_near_dbm - cfg.rssi_far_dbm)
        raw = cfg.min_speed_m_s + frac * (cfg.max_speed_m_s - cfg.min_speed_m_s)
    if not math.isfinite(raw):
        return cfg.min_speed_m_s
    return min(max(raw, cfg.min_speed_m_s), cfg.max_speed_m_s)


def correct_bearing(
    bearing_rad: float, yaw_at_scan_rad: float | None, yaw_now_rad: float | None
) -> float:
    """A bearing measured at scan time, as it stands after the rover's own turn since.

    Yaw is clockwise (NED), bearings clockwise: turning right by d moves a target left by d.
    Without both yaws the bearing is used as measured.
    """
    if yaw_at_scan_rad is None or yaw_now_rad is None:
        return wrap_rad(bearing_rad)
    return wrap_rad(bearing_rad - (yaw_now_rad - yaw_at_scan_rad))


@dataclass(frozen=True, slots=True)
class SafeDirection:
    bearing_rad: float
    safe: bool  # eq. (10): True when the target's own bearing is clear
    nearest_m: float


def _free_runs(
    sectors: Sequence[tuple[float, float]], safe_distance_m: float
) -> list[list[tuple[float, float]]]:
    runs: list[list[tuple[float, float]]] = []
    current: list[tuple[float, float]] = []
    for bearing, distance in sorted(sectors):
        if distance >= safe_distance_m:
            current.append((bearing, distance))
        elif current:
            runs.append(current)
            current = []
    if current:
        runs.append(current)
    return runs


def safe_direction(
    sectors: Sequence[tuple[float, float]],
    target_bearing_rad: float,
    cfg: ControlConfig,
    target_range_m: float | None = None,
) -> SafeDirection:
    """Eqs. (8)-(10) over the sonar's sectors (bearing_rad, distance_m)."""
    clean = [(b, d) for b, d in sectors if math.isfinite(b) and math.isfinite(d) and d >= 0]
    if not clean:
        return SafeDirection(target_bearing_rad, True, math.inf)
    nearest = min(d for _, d in clean)
    cone = [d for b, d in clean if abs(wrap_rad(b - target_bearing_rad)) <= cfg.safe_cone_rad]
    blocking = [d for d in cone if d < cfg.safe_distance_m]
    # What the sonar sees in the target's direction may be the target itself.
    if not blocking or (target_range_m is not None and min(blocking) >= target_range_m - 0.2):
        return SafeDirection(target_bearing_rad, True, nearest)
    runs = _free_runs(clean, cfg.safe_distance_m)
    if not runs:
        widest = max(clean, key=lambda s: s[1])
        return SafeDirection(widest[0], False, nearest)
    centroids = []
    for run in runs:
        weights = [1.0 - 10.0 ** (-d / cfg.gamma2_m) for _, d in run]
        total = sum(weights)
        centroid = sum(w * b for w, (b, _) in zip(weights, run, strict=True)) / total
        centroids.append(centroid)
    best = min(centroids, key=lambda c: (abs(wrap_rad(c - target_bearing_rad)), c))
    return SafeDirection(best, False, nearest)


def velocity(
    rover_id: RoverId,
    target_bearing_rad: float,
    speed_m_s: float,
    cfg: ControlConfig,
    sectors: Sequence[tuple[float, float]] = (),
    target_range_m: float | None = None,
) -> VelocityCommand:
    """Eq. (1) with the switch of eq. (10); the speed is capped at S_m whatever is asked."""
    speed = min(max(speed_m_s, 0.0), cfg.max_speed_m_s)
    if not sectors:  # nothing sensed in the way: eq. (1) as it is (safe_direction's first case)
        return VelocityCommand(
            rover_id, speed * math.cos(target_bearing_rad), speed * math.sin(target_bearing_rad)
        )
    direction = safe_direction(sectors, target_bearing_rad, cfg, target_range_m)
    alpha = direction.bearing_rad
    # positional: a frozen dataclass built by keyword costs twice as much (1000 rovers a tick)
    return VelocityCommand(
        rover_id, speed * math.cos(alpha), speed * math.sin(alpha), not direction.safe
    )


def stop(rover_id: RoverId) -> VelocityCommand:
    return VelocityCommand(rover_id, 0.0, 0.0)
