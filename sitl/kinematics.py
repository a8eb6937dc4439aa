"""A skid-steer rover's motion, as GUIDED heading-and-speed drives it.

Input: a desired heading (yaw, rad, clockwise from north) and speed (m/s), or none (stop). The
heading is tracked by a proportional turn-rate command limited to `max_turn_rate_rad_s`; the
speed moves toward its target at most `max_accel_m_s2`; when the heading error exceeds
`pivot_angle_rad` a skid-steer rover pivots on the spot first (ArduPilot's WP_PIVOT_ANGLE).
Departures from ArduPilot: no speed overshoot (ArduPilot's throttle PID overshoots a step by
about 28 % and settles in about 4 s, DESIGN sec. 7); no lateral slip; no reversing (a negative
speed, which ArduPilot drives backwards when yaw or yaw rate is also given, holds the rover at 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_rv.core.model import wrap_rad


@dataclass(frozen=True, slots=True)
class KinematicsConfig:
    max_speed_m_s: float = 2.0
    max_accel_m_s2: float = 1.0
    max_turn_rate_rad_s: float = math.radians(90.0)
    heading_gain_per_s: float = 2.0
    pivot_angle_rad: float = math.radians(60.0)
    radius_m: float = 0.3


@dataclass(slots=True)
class RoverBody:
    x_m: float
    y_m: float
    yaw_rad: float
    speed_m_s: float = 0.0
    turn_rate_rad_s: float = 0.0

    @property
    def position(self) -> tuple[float, float]:
        return (self.x_m, self.y_m)

    def next_pose(
        self,
        cfg: KinematicsConfig,
        dt_s: float,
        heading_rad: float | None,
        speed_m_s: float,
    ) -> tuple[float, float, float, float, float]:
        """(x, y, yaw, speed, turn rate) after dt_s; the caller decides whether to accept it."""
        if heading_rad is None:
            target_speed, turn = 0.0, 0.0
        else:
            error = wrap_rad(heading_rad - self.yaw_rad)
            turn = max(
                -cfg.max_turn_rate_rad_s,
                min(cfg.max_turn_rate_rad_s, cfg.heading_gain_per_s * error),
            )
            pivoting = abs(error) > cfg.pivot_angle_rad
            target_speed = 0.0 if pivoting else min(max(speed_m_s, 0.0), cfg.max_speed_m_s)
        step = cfg.max_accel_m_s2 * dt_s
        speed = self.speed_m_s + max(-step, min(step, target_speed - self.speed_m_s))
        yaw = wrap_rad(self.yaw_rad + turn * dt_s)
        mean_yaw = self.yaw_rad + 0.5 * turn * dt_s
        x = self.x_m + speed * math.cos(mean_yaw) * dt_s
        y = self.y_m + speed * math.sin(mean_yaw) * dt_s
        return x, y, yaw, speed, turn

    def stop(self) -> None:
        self.speed_m_s = 0.0
        self.turn_rate_rad_s = 0.0
