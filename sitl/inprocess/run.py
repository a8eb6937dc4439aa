"""One scenario, in process, from start to gathered (or timeout); the result as plain values.

The loop, every `dt_s` of simulated time: the world steps; the companions take in what their
rovers produced and send what is due; the station hears it, and at its control rate steps
the core and sends its commands to the autopilots (SET_POSITION_TARGET_LOCAL_NED through
`Simulation.deliver`); connectivity is checked against ground truth at every control step.
The station starts the rendezvous as `gcs-rv run --start` does: once every rover's lists
arrive and its own graph joins them all (or after `max_warmup_s`). Time is the simulation's;
no wall clock is read here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from gcs_rv.core.controller import RendezvousConfig
from gcs_rv.core.model import DONE_STATES
from gcs_rv.core.profile import FIELD, SIM, Profile
from gcs_rv.protocol import load_dialect
from sitl.autopilot import AutopilotConfig
from sitl.engine import Simulation
from sitl.inprocess.companions import Companions
from sitl.inprocess.metrics import Connectivity, lower_bound
from sitl.inprocess.station import InProcessStation
from sitl.scenario import Scenario


@dataclass(frozen=True, slots=True)
class InProcessConfig:
    dt_s: float = 0.05  # rv-sitl's tick
    control_rate_hz: float = 5.0  # the station's
    status_rate_hz: float = 1.0  # each companion hears its target this often
    detect_faults: bool = True
    timeout_s: float | None = None  # of the rendezvous; None: the scenario's
    max_warmup_s: float = 60.0
    core: RendezvousConfig | None = None  # None: the profile's core_config
    send_position: bool = True  # False: the autopilots withhold their position streams


@dataclass(frozen=True, slots=True)
class RunResult:
    scenario: str
    seed: int
    rovers: int
    # "gathered", "partial" (the station declared it, a healthy rover never arrived), "timeout"
    outcome: str
    started_s: float  # simulated time at which the rendezvous started
    time_to_gather_s: float | None  # T
    lower_bound_s: float  # T_lb
    connectivity_checks: int
    connectivity_violations: int
    first_violation_s: float | None
    collisions: int
    max_commanded_speed_m_s: float
    path_m: dict[int, float]
    shortest_path_m: dict[int, float]
    targets: dict[int, list[int]]
    states: dict[int, list[str]]
    excluded: list[int]  # faulty or lost at the end
    sim_s: float  # simulated seconds run, warm-up included
    events: list[tuple[float, str, int | None, int | None]] = field(default_factory=list)
    core_inputs: dict[str, int] = field(default_factory=dict)  # what the core was handed
    stranded: list[int] = field(default_factory=list)  # healthy rovers that never arrived

    @property
    def ratio(self) -> float | None:
        """T / T_lb."""
        if self.time_to_gather_s is None or self.lower_bound_s <= 0:
            return None
        return self.time_to_gather_s / self.lower_bound_s

    def path_ratios(self) -> dict[int, float]:
        """Each counted rover's path over its shortest path in G (excluded rovers left out)."""
        return {
            r: self.path_m[r] / sp
            for r, sp in self.shortest_path_m.items()
            if r not in self.excluded and 0 < sp < float("inf")
        }


def profile_for(scenario: Scenario) -> Profile:
    """The station's profile for a scenario, as `rv-sitl --describe` names it."""
    return SIM if scenario.with_range else FIELD


def run_scenario(
    scenario: Scenario, seed: int = 0, config: InProcessConfig | None = None
) -> RunResult:
    cfg = config or InProcessConfig()
    profile = profile_for(scenario)
    autopilot = AutopilotConfig(
        wp_speed_m_s=scenario.kinematics.max_speed_m_s, send_position=cfg.send_position
    )
    sim = Simulation(scenario, load_dialect(), seed, autopilot)
    companions = Companions(sim, profile.name)
    core = cfg.core or profile.core_config(cfg.detect_faults)
    station = InProcessStation(scenario.leader, core, lambda rover, msg: sim.deliver(rover, msg))
    loop = _Loop(sim, companions, station, cfg)
    loop.warm_up()
    started_s = sim.now_s
    bound = lower_bound(sim, scenario.leader, profile.max_speed_m_s)
    station.engage(sorted(sim.rovers))
    timeout = cfg.timeout_s if cfg.timeout_s is not None else scenario.timeout_s
    gathered_s = loop.rendezvous(started_s + timeout)
    station.finish()
    left = stranded(scenario, station.record.states)
    outcome = "timeout" if gathered_s is None else "partial" if left else "gathered"
    return RunResult(
        scenario=scenario.name,
        seed=seed,
        rovers=len(sim.rovers),
        outcome=outcome,
        started_s=started_s,
        time_to_gather_s=None if gathered_s is None else round(gathered_s - started_s, 3),
        lower_bound_s=bound.time_s,
        connectivity_checks=loop.connectivity.checks,
        connectivity_violations=loop.connectivity.violations,
        first_violation_s=loop.connectivity.first_violation_s,
        collisions=sum(r.collisions for r in sim.rovers.values()),
        max_commanded_speed_m_s=station.record.max_speed_m_s,
        path_m={r: rv.path_m for r, rv in sim.rovers.items()},
        shortest_path_m=bound.shortest_path_m,
        targets=station.record.targets,
        states=station.record.states,
        excluded=sorted(station.excluded()),
        sim_s=sim.now_s,
        events=[(e.t_s, e.kind.value, e.rover_id, e.other_id) for e in loop.events],
        core_inputs=dict(station.inputs),
        stranded=left,
    )


DISABLING = frozenset({"mobility", "power_off"})  # faults that take a rover out for good


def stranded(scenario: Scenario, states: dict[int, list[str]]) -> list[int]:
    """Rovers the scenario left healthy that did not end with the leader: the station may
    declare the rest gathered without them (one cut off from G, held for `hold_s` and then
    no longer counted; one wrongly called faulty), but the rendezvous did not gather them."""
    disabled = {f.rover for f in scenario.faults if f.kind in DISABLING}
    return sorted(
        r.system_id
        for r in scenario.rovers
        if r.system_id != scenario.leader
        and r.system_id not in disabled
        and (states.get(r.system_id) or ["idle"])[-1] not in DONE_STATES
    )


def faulty(sim: Simulation) -> set[int]:
    """Rovers whose mobility fault is active, in truth (wandering or ignoring commands): they
    do not count for connectivity, whether or not the station has found them out yet."""
    return {r for r, rv in sim.rovers.items() if rv.mobility is not None and rv.mobility.active}


class _Loop:
    def __init__(
        self,
        sim: Simulation,
        companions: Companions,
        station: InProcessStation,
        cfg: InProcessConfig,
    ) -> None:
        self.sim, self.companions, self.station, self.cfg = sim, companions, station, cfg
        self.connectivity = Connectivity()
        self.events: list[Any] = []
        self._next_control_s = 0.0
        self._next_status_s = 0.0

    def _advance(self) -> bool:
        """One dt of the world and the companions; True when the station's tick is due."""
        sim = self.sim
        sim.step(self.cfg.dt_s)
        now = sim.now_s
        self.station.hear_companions(self.companions.pump(sim, now))
        for rover_id, rover in sim.rovers.items():
            self.station.hear_autopilot(rover_id, rover.to_gcs, now)
            rover.to_gcs.clear()
        if now + 1e-9 < self._next_control_s:
            return False
        self._next_control_s = now + 1.0 / self.cfg.control_rate_hz
        return True

    def warm_up(self) -> None:
        """Until the station's own graph holds every rover, connected, or max_warmup_s."""
        ctl = self.station.controller
        while self.sim.now_s < self.cfg.max_warmup_s:
            if not self._advance():
                continue
            self.station.tick(self.sim.now_s)
            g = ctl.topology.graph
            if set(self.sim.rovers) <= set(g.nodes) and nx.is_connected(g):
                return

    def rendezvous(self, until_s: float) -> float | None:
        while self.sim.now_s < until_s:
            if not self._advance():
                continue
            now = self.sim.now_s
            result = self.station.tick(now)
            self.events.extend(result.events)
            if now + 1e-9 >= self._next_status_s:
                self._next_status_s = now + 1.0 / self.cfg.status_rate_hz
                for rover, target in self.station.targets().items():
                    self.companions.set_target(rover, target)
            self.connectivity.check(self.sim, self.station.excluded() | faulty(self.sim))
            if result.gathered:
                return now
        return None
