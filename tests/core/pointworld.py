"""A pure stepping world of point robots that drives the rendezvous core.

The world knows positions (it is the ground truth); the controller never sees them: it gets
neighbour reports (bearing in each rover's body frame, RSSI from a log-distance model, and the
range when the scenario has range sensors) and each rover's own telemetry, and returns
body-frame velocities that the world applies. Walls block line of sight (and so sensing).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from gcs_rv.core.controller import RendezvousConfig, RendezvousController, StepResult
from gcs_rv.core.model import Neighbour, NeighbourReport, RoverId, RoverState, Telemetry
from sitl.radio import PathLoss
from sitl.world import segments_cross

Vec = tuple[float, float]
Wall = tuple[Vec, Vec]


def rssi_array_dbm(radio: PathLoss, d_m: np.ndarray) -> np.ndarray:
    """The simulator's path loss (sitl.radio), over an array of distances."""
    rssi: np.ndarray = radio.ref_dbm - 10.0 * radio.exponent * np.log10(np.maximum(d_m, 0.01))
    return rssi


def blocked(p: Vec, q: Vec, walls: list[Wall]) -> bool:
    return any(segments_cross(p, q, a, b) for a, b in walls)


# A mobility fault: (rover, t_s, commanded body velocity, rng) -> world velocity (north, east),
# or None for "obeys the command".
Misbehaviour = Callable[[RoverId, float, tuple[float, float], np.random.Generator], Vec | None]


@dataclass
class PointWorld:
    positions: dict[RoverId, Vec]
    yaw_rad: dict[RoverId, float]
    sensing_range_m: float
    radio: PathLoss
    with_range: bool
    walls: list[Wall] = field(default_factory=list)
    bearing_noise_rad: float = 0.0
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    silent: set[RoverId] = field(default_factory=set)
    # (a, b): a's lists leave b out though a senses it (a marginal link read low), G's truth
    # unchanged
    deaf: set[tuple[RoverId, RoverId]] = field(default_factory=set)
    misbehave: dict[RoverId, Misbehaviour] = field(default_factory=dict)

    def distance(self, a: RoverId, b: RoverId) -> float:
        (ax, ay), (bx, by) = self.positions[a], self.positions[b]
        return math.hypot(bx - ax, by - ay)

    def senses(self, a: RoverId, b: RoverId) -> bool:
        return self.distance(a, b) <= self.sensing_range_m and not blocked(
            self.positions[a], self.positions[b], self.walls
        )

    def _sensing(self) -> tuple[list[RoverId], np.ndarray, np.ndarray]:
        """Live rovers, their pairwise distances and who senses whom (range and LOS)."""
        live = sorted(r for r in self.positions if r not in self.silent)
        xy = np.array([self.positions[r] for r in live], dtype=float).reshape(-1, 2)
        dist = np.hypot(*(xy[None, :, :] - xy[:, None, :]).transpose(2, 0, 1))
        sense = dist <= self.sensing_range_m
        np.fill_diagonal(sense, False)
        if self.walls:
            for i, j in zip(*np.nonzero(np.triu(sense)), strict=True):
                if blocked(self.positions[live[i]], self.positions[live[j]], self.walls):
                    sense[i, j] = sense[j, i] = False
        return live, dist, sense

    def reports(self, t_s: float) -> list[NeighbourReport]:
        live, dist, sense = self._sensing()
        xy = np.array([self.positions[r] for r in live], dtype=float).reshape(-1, 2)
        yaw = np.array([self.yaw_rad[r] for r in live])
        delta = xy[None, :, :] - xy[:, None, :]
        bearing = np.arctan2(delta[:, :, 1], delta[:, :, 0]) - yaw[:, None]
        if self.bearing_noise_rad:
            bearing += self.rng.normal(0.0, self.bearing_noise_rad, bearing.shape)
        bearing = np.remainder(bearing + math.pi, math.tau) - math.pi
        rssi = rssi_array_dbm(self.radio, dist)
        out = []
        for i, a in enumerate(live):
            neighbours = tuple(
                Neighbour(
                    rover_id=live[j],
                    bearing_rad=float(bearing[i, j]),
                    rssi_dbm=float(rssi[i, j]),
                    range_m=float(dist[i, j]) if self.with_range else None,
                )
                for j in np.nonzero(sense[i])[0]
                if (a, live[j]) not in self.deaf
            )
            out.append(NeighbourReport(a, t_s, neighbours, yaw_rad=self.yaw_rad[a]))
        return out

    def apply(self, result: StepResult, dt_s: float) -> dict[RoverId, float]:
        """Move every rover for dt_s; returns each live rover's ground speed."""
        body = {c.rover_id: (c.vx_m_s, c.vy_m_s) for c in result.commands}
        speeds: dict[RoverId, float] = {}
        for rover, (x, y) in self.positions.items():
            if rover in self.silent:
                continue
            vx, vy = body.get(rover, (0.0, 0.0))
            psi = self.yaw_rad[rover]
            world: Vec = (
                vx * math.cos(psi) - vy * math.sin(psi),
                vx * math.sin(psi) + vy * math.cos(psi),
            )
            fault = self.misbehave.get(rover)
            if fault is not None:
                world = fault(rover, result.t_s, (vx, vy), self.rng) or world
            self.positions[rover] = (x + world[0] * dt_s, y + world[1] * dt_s)
            speeds[rover] = math.hypot(*world)
        return speeds

    def true_graph(self, exclude: set[RoverId] | None = None) -> nx.Graph[RoverId]:
        """Who senses whom in truth (distance <= R_m and line of sight), without `exclude`."""
        live, _, sense = self._sensing()
        skip = exclude or set()
        g: nx.Graph[RoverId] = nx.Graph()
        g.add_nodes_from(r for r in live if r not in skip)
        for i, j in zip(*np.nonzero(np.triu(sense)), strict=True):
            if live[i] not in skip and live[j] not in skip:
                g.add_edge(live[i], live[j])
        return g


@dataclass
class Trace:
    """What happened, step by step, for the assertions."""

    results: list[StepResult] = field(default_factory=list)
    targets: dict[RoverId, list[RoverId]] = field(default_factory=dict)
    states: dict[RoverId, list[RoverState]] = field(default_factory=dict)
    state_times: dict[RoverId, list[tuple[float, RoverState]]] = field(default_factory=dict)
    max_speed_m_s: float = 0.0
    disconnected_at_s: list[float] = field(default_factory=list)
    distance_increases: list[str] = field(default_factory=list)
    following_steps: int = 0  # steps some rover spent following a rover that drives on
    escorts_lost: list[str] = field(default_factory=list)  # a follower out of its escort's range
    gathered_at_s: float | None = None

    def record(self, result: StepResult) -> None:
        self.results.append(result)
        for v in result.views:
            if v.target_id is not None:
                seq = self.targets.setdefault(v.rover_id, [])
                if not seq or seq[-1] != v.target_id:
                    seq.append(v.target_id)
            seq_s = self.states.setdefault(v.rover_id, [])
            if not seq_s or seq_s[-1] != v.state:
                seq_s.append(v.state)
                self.state_times.setdefault(v.rover_id, []).append((result.t_s, v.state))
        for c in result.commands:
            self.max_speed_m_s = max(self.max_speed_m_s, c.speed_m_s)
        if result.gathered and self.gathered_at_s is None:
            self.gathered_at_s = result.t_s

    def final_state(self, rover: RoverId) -> RoverState:
        return self.states[rover][-1]


def run(
    world: PointWorld,
    controller: RendezvousController,
    dt_s: float,
    max_t_s: float,
    hooks: dict[float, Callable[[PointWorld], None]] | None = None,
    stop_when_gathered: bool = True,
) -> Trace:
    """Step world and controller together until gathered (or max_t_s)."""
    trace = Trace()
    pending = sorted((hooks or {}).items())
    controller.start()
    last_dist: dict[RoverId, tuple[RoverId, float]] = {}
    t = 0.0
    speeds: dict[RoverId, float] = {}
    while t <= max_t_s:
        while pending and pending[0][0] <= t:
            pending.pop(0)[1](world)
        for report in world.reports(t):
            controller.add_report(report)
        for rover, speed in speeds.items():
            controller.add_telemetry(Telemetry(rover, t, speed, world.yaw_rad[rover]))
        result = controller.step(t)
        trace.record(result)
        if result.gathered and stop_when_gathered:
            break
        speeds = world.apply(result, dt_s)
        t = round(t + dt_s, 9)
        _check_invariants(world, controller, result, trace, last_dist, t)
    return trace


def _check_invariants(
    world: PointWorld,
    controller: RendezvousController,
    result: StepResult,
    trace: Trace,
    last_dist: dict[RoverId, tuple[RoverId, float]],
    t_s: float,
) -> None:
    excluded = set(controller.faulty)
    g = world.true_graph(exclude=excluded)
    if g.number_of_nodes() and not nx.is_connected(g):
        trace.disconnected_at_s.append(t_s)
    for v in result.views:
        if v.target_id is None or v.target_id in world.silent or v.rover_id in excluded:
            last_dist.pop(v.rover_id, None)
            continue
        d = world.distance(v.rover_id, v.target_id)
        if v.state is RoverState.FOLLOWING:
            # Not the paper's case: the target drives on without waiting. What must hold
            # instead is that the follower keeps sensing it.
            trace.following_steps += 1
            if not world.senses(v.rover_id, v.target_id):
                trace.escorts_lost.append(f"t={t_s:.1f} rover {v.rover_id} lost {v.target_id}")
            last_dist.pop(v.rover_id, None)
            continue
        prev = last_dist.get(v.rover_id)
        if prev is not None and prev[0] == v.target_id and d > prev[1] + 1e-9:
            trace.distance_increases.append(
                f"t={t_s:.1f} rover {v.rover_id} -> {v.target_id}: {prev[1]:.4f} -> {d:.4f} m"
                f" ({v.state})"
            )
        last_dist[v.rover_id] = (v.target_id, d)


def field_config(**overrides: object) -> RendezvousConfig:
    """The field experiment's numbers (Sec. 5): R_m 40 m at -80 dBm, epsilon 2 m at -22 dBm."""
    from gcs_rv.core.control import ControlConfig
    from gcs_rv.core.encounter import EncounterConfig
    from gcs_rv.core.faults import FaultConfig
    from gcs_rv.core.topology import TopologyConfig

    radio = FIELD_RADIO
    return RendezvousConfig(
        topology=TopologyConfig(
            sense_up_dbm=radio.rssi_dbm(38.0),
            sense_down_dbm=radio.rssi_dbm(40.0),
            debounce_s=1.0,
            stale_s=2.0,
            lost_s=3.0,
        ),
        control=ControlConfig(max_speed_m_s=0.2, min_speed_m_s=0.05),
        encounter=EncounterConfig(encounter_rssi_dbm=-22.0, release_db=4.0),
        faults=FaultConfig(progress_window_s=30.0, min_rssi_gain_db=1.5),
        **overrides,  # type: ignore[arg-type]
    )


FIELD_RADIO = PathLoss.calibrated(near_m=2.0, near_dbm=-22.0, far_m=40.0, far_dbm=-80.0)
SIM_RADIO = PathLoss.calibrated(near_m=0.1, near_dbm=-22.0, far_m=5.0, far_dbm=-80.0)


def sim_config() -> RendezvousConfig:
    """The 60-robot simulation's numbers (Sec. 7): R_m 5 m, epsilon 0.1 m, S_m 0.5 m/s."""
    from gcs_rv.core.control import ControlConfig
    from gcs_rv.core.encounter import EncounterConfig
    from gcs_rv.core.topology import TopologyConfig

    radio = SIM_RADIO
    return RendezvousConfig(
        topology=TopologyConfig(
            sense_up_dbm=radio.rssi_dbm(4.9),
            sense_down_dbm=radio.rssi_dbm(5.0),
            debounce_s=0.2,
            stale_s=0.5,
            lost_s=1.0,
        ),
        control=ControlConfig(max_speed_m_s=0.5, min_speed_m_s=0.01, k_range_per_s=0.5),
        encounter=EncounterConfig(encounter_range_m=0.1, release_range_m=0.15),
        detect_faults=False,
    )
