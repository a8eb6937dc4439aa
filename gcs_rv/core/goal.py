"""After gathering, the leader drives the group to a goal (DESIGN decision 9).

The goal is a heading and a distance. The distance is measured by integrating the leader's own
ground speed (odometry from its telemetry, not a position); the heading is held in the leader's
own yaw frame, so the body-frame bearing is corrected every tick as the leader turns. Without a
yaw the leader drives straight ahead from where it points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_rv.core.model import Goal, RoverId, VelocityCommand, wrap_rad


@dataclass(slots=True)
class GoalDrive:
    goal: Goal
    travelled_m: float = 0.0
    last_t_s: float | None = None

    def advance(self, now_s: float, ground_speed_m_s: float | None) -> None:
        if self.last_t_s is not None and ground_speed_m_s is not None:
            self.travelled_m += max(ground_speed_m_s, 0.0) * max(now_s - self.last_t_s, 0.0)
        self.last_t_s = now_s

    @property
    def reached(self) -> bool:
        return self.travelled_m >= self.goal.distance_m

    def command(self, leader: RoverId, yaw_rad: float | None) -> VelocityCommand:
        if self.reached:
            return VelocityCommand(leader, 0.0, 0.0)
        bearing = 0.0 if yaw_rad is None else wrap_rad(self.goal.heading_rad - yaw_rad)
        speed = self.goal.speed_m_s
        return VelocityCommand(leader, speed * math.cos(bearing), speed * math.sin(bearing))
