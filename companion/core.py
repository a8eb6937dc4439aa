"""One rover's companion without its links: sweeps, yaw and sonar in, lists and advice out (pure).

Why this exists: the service (service.py) and the simulator's in-process mode
(sitl/inprocess) run the same companion; this is the part of it that decides -- DOA of each
sweep (doa.py), who is a neighbour (neighbours.py), the obstacle state toward the current
target (obstacles.py, at most `max_rate_hz` of the sensor's own time) -- with time an
argument and no socket, task or clock. The service carries what it returns over MAVLink.
"""

from __future__ import annotations

import math
from typing import Any

from companion import doa
from companion.doa import DoaConfig
from companion.neighbours import DetectionConfig, NeighbourTracker
from companion.obstacles import (
    DistanceSensors,
    ObstacleConfig,
    RateLimiter,
    Sectors,
    TargetBearing,
    obstacle_state,
    sectors_from_obstacle_distance,
)
from companion.sweep import Sweep
from gcs_rv.protocol import ObstacleState


class CompanionCore:
    def __init__(
        self,
        rover_id: int,
        doa_config: DoaConfig,
        detection: DetectionConfig,
        obstacles: ObstacleConfig,
    ) -> None:
        self.rover_id = rover_id
        self.doa = doa_config
        self.obstacles = obstacles
        self.tracker = NeighbourTracker(rover_id, detection)
        self.yaw_rad: float | None = None  # the autopilot's ATTITUDE
        self.target_id: int | None = None  # from the station's rendezvous status
        self.obstacle: ObstacleState | None = None  # the latest obstacle state
        self.sweeps = 0
        self._sensors = DistanceSensors(obstacles.sensor_timeout_s)
        self._gate = RateLimiter(obstacles.max_rate_hz)

    def on_sweep(self, sweep: Sweep, now_s: float) -> None:
        """One antenna sweep: a DOA per neighbour heard, into the tracker."""
        self.sweeps += 1
        estimates = doa.estimate(sweep, self.doa)
        yaw = sweep.yaw_end_rad if sweep.yaw_end_rad is not None else self.yaw_rad
        self.tracker.update(estimates, now_s, yaw, sweep.ranges_m)

    def on_yaw(self, yaw_rad: float) -> None:
        if math.isfinite(yaw_rad):
            self.yaw_rad = float(yaw_rad)

    def on_obstacle_distance(self, msg: Any, now_s: float) -> ObstacleState | None:
        """OBSTACLE_DISTANCE (a sonar ring): the obstacle state, unless rate-limited."""
        sectors = sectors_from_obstacle_distance(msg, self.yaw_rad)
        if not sectors:
            return None
        return self.obstacle_state(sectors, msg.max_distance / 100.0, msg.time_usec / 1e6, now_s)

    def on_distance_sensor(self, msg: Any, now_s: float) -> ObstacleState | None:
        """DISTANCE_SENSOR (one sensor per message): the state over the fresh readings."""
        self._sensors.add(msg, now_s)
        sectors = self._sensors.sectors(now_s)
        if not sectors:
            return None
        return self.obstacle_state(sectors, msg.max_distance / 100.0, msg.time_boot_ms / 1e3, now_s)

    def obstacle_state(
        self, sectors: Sectors, max_m: float, sensor_t_s: float, now_s: float
    ) -> ObstacleState | None:
        """Eqs. (8)-(10) toward the target; None when the sensor's own time says it is too
        soon (so a burst of readings delayed on the way still counts at its rate)."""
        if not self._gate.ready(sensor_t_s if sensor_t_s > 0 else now_s):
            return None
        self.obstacle = obstacle_state(
            self.rover_id, now_s, sectors, self.obstacles, self.target(), self.yaw_rad, max_m
        )
        return self.obstacle

    def target(self) -> TargetBearing | None:
        """The current target's bearing as this companion senses it (its own DOA)."""
        if self.target_id is None:
            return None
        view = self.tracker.view(self.target_id)
        if view is None:
            return None
        return TargetBearing(view.bearing_rad, self.tracker.yaw_rad, view.range_m)
