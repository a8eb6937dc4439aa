"""The simulation engine: the world, the radio and every rover, stepped by an explicit dt.

No sockets and no clock: `step(dt_s)` advances the world; what each rover's autopilot, antenna
and sonar produce is queued in its outboxes for whoever carries it (the socket service, or an
in-process run). Ground truth (positions, links, collisions) is read from `truth()`; nothing
in the controller ever sees it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from gcs_rv.core.model import wrap_rad
from sitl.autopilot import GUIDED, Autopilot, AutopilotConfig
from sitl.kinematics import RoverBody
from sitl.links import Heard, LinkTable, LinkTruth
from sitl.radio import Radio, RadioConfig
from sitl.scenario import FaultSpec, Scenario
from sitl.sensors import ScanStep, Sweep, noisy_ranges, pan_order
from sitl.world import Circle, Polygon, World

CONTACT_CLEAR_M = 0.05  # how far from an obstacle a rover must get for its contact to end


@dataclass(slots=True)
class _Mobility:
    """A mobility fault: once active, the rover wanders around `home` (or stands still)."""

    spec: FaultSpec
    active: bool = False
    home: tuple[float, float] = (0.0, 0.0)
    heading_rad: float = 0.0
    next_turn_s: float = 0.0


@dataclass(slots=True)
class SimRover:
    system_id: int
    name: str
    body: RoverBody
    autopilot: Autopilot
    powered: bool = True
    collisions: int = 0
    in_contact: bool = False
    path_m: float = 0.0
    mobility: _Mobility | None = None
    external: bool = False  # driven by a real autopilot (rv-sitl --vehicles), not by us
    to_gcs: deque[Any] = field(default_factory=deque)  # MAVLink messages for the ground station
    to_companion: deque[Any] = field(default_factory=deque)  # MAVLink for its companion
    sweeps: deque[Sweep] = field(default_factory=deque)  # antenna sweeps for its companion
    _sweep_steps: list[ScanStep] = field(default_factory=list)
    _sweep_index: int = 0
    _sweep_start: tuple[float, float] = (0.0, 0.0)  # (t_s, yaw_rad)
    _next_scan_s: float = 0.0
    _next_sonar_s: float = 0.0
    _next_heartbeat_s: float = 0.0


class Simulation:
    """Every rover of a scenario in one world; `step(dt_s)` moves everything on."""

    def __init__(
        self,
        scenario: Scenario,
        dialect: ModuleType,
        seed: int = 0,
        autopilot: AutopilotConfig | None = None,
    ) -> None:
        self.scenario = scenario
        self.world = World(scenario.obstacles)
        self.now_s = 0.0
        root = np.random.SeedSequence(seed)
        radio_seed, noise_seed, fault_seed = root.spawn(3)
        rs = scenario.radio
        self.radio = Radio(
            RadioConfig(rs.path_loss, rs.shadowing_db, rs.noise_db, rs.los_loss_db),
            np.random.default_rng(radio_seed),
        )
        self._noise = np.random.default_rng(noise_seed)
        self._fault_rng = np.random.default_rng(fault_seed)
        ap_cfg = autopilot or AutopilotConfig(wp_speed_m_s=scenario.kinematics.max_speed_m_s)
        self.rovers: dict[int, SimRover] = {}
        for spec in scenario.rovers:
            body = RoverBody(spec.x_m, spec.y_m, math.radians(spec.yaw_deg))
            ap = Autopilot(spec.system_id, dialect, ap_cfg)
            self.rovers[spec.system_id] = SimRover(spec.system_id, spec.name, body, ap)
        self.cut_links: set[tuple[int, int]] = set()
        self._pending = sorted(
            (f for f in scenario.faults if f.at_s is not None), key=lambda f: float(f.at_s or 0)
        )
        for f in scenario.faults:
            if f.kind == "mobility" and f.rover in self.rovers:
                self.rovers[f.rover].mobility = _Mobility(f)
        self._after_driven = [f for f in scenario.faults if f.after_driven_s is not None]
        self.first_driven_s: dict[int, float] = {}
        self.sense_dbm = rs.far_dbm  # RSSI at R_m: the sensing threshold
        self._obstacles_json = [_obstacle_json(o) for o in scenario.obstacles]
        self._table = LinkTable(list(self.rovers), self.world, self.radio, self.sense_dbm)
        self._links_stale = True  # something moved since the links were last computed
        # rover -> its links as of the current positions, bearings relative to its body
        self._heard: dict[int, tuple[Heard, np.ndarray]] = {}
        self._pans = (pan_order(scenario.scan, 0), pan_order(scenario.scan, 1))
        # A pair further apart than the scan floor plus 4 sigma of shadowing and fading (and
        # 1 dB) is never heard: its link is not worth computing (a 60-rover field holds 1,770
        # pairs, most of them out of reach).
        self._margin_db = 4.0 * (rs.shadowing_db + rs.noise_db) + 1.0
        self._scan_step_s = scenario.scan.step_s
        self._sonar_cache: dict[int, tuple[tuple[float, ...], list[float]]] = {}
        self._powered_xy: tuple[list[SimRover], np.ndarray] | None = None  # for the sonar
        self._update_links()

    @property
    def links(self) -> dict[tuple[int, int], LinkTruth]:
        """Every pair within radio reach, as the world stands now."""
        self._fresh_links()
        return self._table.truth()

    def _moved(self) -> None:
        """Something moved (a step, an external pose, a rover powered off): links and what
        each rover hears are recomputed when next asked for."""
        self._links_stale, self._heard, self._powered_xy = True, {}, None

    def _fresh_links(self) -> None:
        """Links are computed when something asks for them after a step, not at every step:
        a bearing sensor read at 10 Hz in a 20 Hz world needs them every other step."""
        if self._links_stale:
            self._update_links()

    # -- the world's step ---------------------------------------------------------------------

    def step(self, dt_s: float) -> None:
        self.now_s = round(self.now_s + dt_s, 9)
        self._apply_timed_faults()
        for rover in self.rovers.values():
            if rover.powered and not rover.external:
                self._move(rover, dt_s)
        self._moved()
        for rover in self.rovers.values():
            if rover.powered:
                self._sense(rover)

    def deliver(self, system_id: int, msg: Any) -> list[Any]:
        """A message from the ground station (or the companion) to a rover's autopilot."""
        rover = self.rovers.get(system_id)
        if rover is None or not rover.powered:
            return []
        ap = rover.autopilot
        ap.yaw_rad, ap.position_m = rover.body.yaw_rad, rover.body.position
        return ap.handle(msg, self.now_s)

    def set_pose(
        self, system_id: int, x_m: float, y_m: float, yaw_rad: float, speed_m_s: float
    ) -> None:
        """An external vehicle's reported pose (from its GLOBAL_POSITION_INT and ATTITUDE)."""
        rover = self.rovers[system_id]
        body = rover.body
        rover.path_m += math.hypot(x_m - body.x_m, y_m - body.y_m)
        body.x_m, body.y_m, body.yaw_rad, body.speed_m_s = x_m, y_m, yaw_rad, speed_m_s
        self._moved()

    def power_off(self, system_id: int) -> None:
        rover = self.rovers[system_id]
        rover.powered = False
        rover.body.stop()
        self._moved()
        rover.to_gcs.clear()
        rover.to_companion.clear()
        rover.sweeps.clear()

    def _apply_timed_faults(self) -> None:
        for f in list(self._after_driven):
            started = self.first_driven_s.get(f.trigger or f.rover)
            if started is not None and self.now_s >= started + float(f.after_driven_s or 0.0):
                self._after_driven.remove(f)
                self._pending.insert(0, f)
        while self._pending and float(self._pending[0].at_s or 0.0) <= self.now_s:
            f = self._pending.pop(0)
            if f.kind == "power_off":
                self.power_off(f.rover)
            elif f.kind == "link_cut":
                self.cut_links.add((min(f.rover, f.other), max(f.rover, f.other)))
            elif f.kind == "mobility":
                self._start_wander(self.rovers[f.rover])

    def _start_wander(self, rover: SimRover) -> None:
        mob = rover.mobility
        if mob is not None and not mob.active:
            mob.active, mob.home, mob.next_turn_s = True, rover.body.position, self.now_s

    # -- motion -------------------------------------------------------------------------------

    def _move(self, rover: SimRover, dt_s: float) -> None:
        ap, body = rover.autopilot, rover.body
        ap.yaw_rad, ap.position_m = body.yaw_rad, body.position
        heading, speed, texts = ap.guidance(self.now_s)
        rover.to_gcs.extend(texts)
        if heading is not None and speed > 0.05:
            self.first_driven_s.setdefault(rover.system_id, self.now_s)
        mob = rover.mobility
        if mob is not None:
            driven = heading is not None and speed > 0.05 and ap.mode == GUIDED
            if mob.spec.on_driven and driven:
                self._start_wander(rover)
            if mob.active:
                heading, speed = self._wander(rover, mob)
        cfg = self.scenario.kinematics
        x, y, yaw, v, turn = body.next_pose(cfg, dt_s, heading, speed)
        if self.world.collides((x, y), cfg.radius_m):
            if not rover.in_contact:
                rover.collisions += 1
            rover.in_contact = True
            body.stop()
            body.yaw_rad = yaw
            return
        # A contact lasts until the rover is clear of the obstacle: one that keeps pushing creeps
        # into it again after every stop, and that is still the same collision.
        if rover.in_contact:
            rover.in_contact = self.world.collides((x, y), cfg.radius_m + CONTACT_CLEAR_M)
        rover.path_m += math.hypot(x - body.x_m, y - body.y_m)
        body.x_m, body.y_m, body.yaw_rad, body.speed_m_s, body.turn_rate_rad_s = x, y, yaw, v, turn

    def _wander(self, rover: SimRover, mob: _Mobility) -> tuple[float | None, float]:
        if mob.spec.ignore:
            return None, 0.0
        if self.now_s >= mob.next_turn_s:
            hx, hy = mob.home
            x, y = rover.body.position
            if math.hypot(x - hx, y - hy) > 3.0:
                mob.heading_rad = math.atan2(hy - y, hx - x)
            else:
                mob.heading_rad = float(self._fault_rng.uniform(-math.pi, math.pi))
            mob.next_turn_s = self.now_s + float(self._fault_rng.uniform(1.0, 4.0))
        return mob.heading_rad, self.scenario.max_speed_m_s

    # -- radio --------------------------------------------------------------------------------

    def _update_links(self) -> None:
        """Every pair of powered rovers within radio reach (sitl/links.py)."""
        reach = self.scenario.radio.path_loss.distance_m(self.scan_floor_dbm - self._margin_db)
        rovers = list(self.rovers.values())
        xy = np.array([r.body.position for r in rovers], dtype=float).reshape(-1, 2)
        powered = np.array([r.powered for r in rovers], dtype=bool)
        self._table.update(xy, powered, self.cut_links, reach)
        self._links_stale = False
        self._heard = {}

    def _audible(self, me: int) -> tuple[Heard, np.ndarray]:
        """Every link of `me` not cut, in link order, and the bearing of each relative to its
        body; positions do not change between two link updates, so this is computed once per
        step."""
        got = self._heard.get(me)
        if got is not None:
            return got
        self._fresh_links()
        heard = self._table.heard(me)
        yaw = self.rovers[me].body.yaw_rad
        got = (heard, heard.bearing_world_rad - yaw)
        self._heard[me] = got
        return got

    @property
    def scan_floor_dbm(self) -> float:
        return self.scenario.scan.floor_dbm

    def link(self, a: int, b: int) -> LinkTruth | None:
        return self.links.get((min(a, b), max(a, b)))

    def radio_peers(self, me: int) -> tuple[int, ...]:
        """The rovers a frame from `me` reaches (link up), as the links stood when last
        computed: at most one step old. The air relay asks this for every frame, between
        steps; forcing fresh links there would compute them at every step again."""
        return self._table.peers(me)

    def link_up(self, a: int, b: int) -> bool:
        lk = self.link(a, b)
        return lk is not None and lk.up

    # -- sensors ------------------------------------------------------------------------------

    def _sense(self, rover: SimRover) -> None:
        while rover._next_scan_s <= self.now_s:
            self._scan_step(rover, rover._next_scan_s)
            rover._next_scan_s = round(rover._next_scan_s + self._scan_step_s, 9)
        if rover._next_sonar_s <= self.now_s:
            sonar = self.scenario.sonar
            rover._next_sonar_s = round(rover._next_sonar_s + 1.0 / sonar.rate_hz, 9)
            sectors = self.sonar(rover)
            rover.to_companion.append(
                rover.autopilot.obstacle_distance(self.now_s, sectors, sonar.max_m)
            )
        if rover.external:
            return  # its own autopilot sends heartbeats and telemetry
        if rover._next_heartbeat_s <= self.now_s:
            rover._next_heartbeat_s = round(rover._next_heartbeat_s + 1.0, 9)
            hb = rover.autopilot.heartbeat()
            rover.to_gcs.append(hb)
            rover.to_companion.append(hb)
        telemetry = rover.autopilot.telemetry(self.now_s, rover.body)
        rover.to_gcs.extend(telemetry)
        rover.to_companion.extend(m for m in telemetry if m.get_type() == "ATTITUDE")

    def _bearing_reading(self, rover: SimRover, t_s: float) -> None:
        """A bearing sensor's reading: every neighbour heard, its bearing relative to the body
        (noisy), its RSSI on an omnidirectional antenna, and its range with range sensors."""
        scan = self.scenario.scan
        me = rover.system_id
        h, bearing_body_rad = self._audible(me)
        rssi = self.radio.sample_many_dbm(h.rssi_dbm, np.zeros(len(h.others)))
        heard = np.flatnonzero(rssi >= scan.floor_dbm)
        noise = self._noise.normal(0.0, math.radians(scan.bearing_noise_deg), len(heard))
        ids = [h.others[i] for i in heard.tolist()]
        readings = dict(zip(ids, rssi[heard].tolist(), strict=True))
        bearings = (bearing_body_rad[heard] + noise).tolist()
        measured = dict(zip(ids, map(wrap_rad, bearings), strict=True))
        ranges: dict[int, float] = {}
        if self.scenario.with_range:  # a range sensor: 2 cm of noise, drawn in id order
            order = sorted(range(len(ids)), key=ids.__getitem__)
            true_m = h.distance_m[heard[order]]
            ranged = np.maximum(true_m + self._noise.normal(0.0, 0.02, len(order)), 0.0)
            ranges = dict(zip([ids[i] for i in order], ranged.tolist(), strict=True))
        yaw = rover.body.yaw_rad
        step = ScanStep(t_s, 0.0, readings)
        rover.sweeps.append(Sweep(me, t_s, t_s, yaw, yaw, (step,), ranges, measured))

    def _scan_step(self, rover: SimRover, t_s: float) -> None:
        scan = self.scenario.scan
        if scan.bearing_sensor:
            self._bearing_reading(rover, t_s)
            return
        pans = self._pans[rover._sweep_index % 2]
        k = len(rover._sweep_steps)
        if k == 0:
            rover._sweep_start = (t_s, rover.body.yaw_rad)
        pan = pans[k]
        me = rover.system_id
        h, bearing_body_rad = self._audible(me)
        rssi = self.radio.sample_many_dbm(h.rssi_dbm, pan - bearing_body_rad)
        loud = np.flatnonzero(rssi >= scan.floor_dbm).tolist()
        readings = dict(zip([h.others[i] for i in loud], rssi[loud].tolist(), strict=True))
        rover._sweep_steps.append(ScanStep(t_s, pan, readings))
        if len(rover._sweep_steps) == len(pans):
            t0, yaw0 = rover._sweep_start
            heard = set().union(*(s.rssi_dbm for s in rover._sweep_steps))
            ranges = (
                {o: self._ranged(me, o) for o in sorted(heard)} if self.scenario.with_range else {}
            )
            rover.sweeps.append(
                Sweep(me, t0, t_s, yaw0, rover.body.yaw_rad, tuple(rover._sweep_steps), ranges)
            )
            rover._sweep_steps = []
            rover._sweep_index += 1

    def sonar(self, rover: SimRover) -> list[tuple[float, float]]:
        """(bearing_rad, distance_m) every 10 deg over the front 180 deg, noisy."""
        cfg = self.scenario.sonar
        here = rover.body.position
        radius = self.scenario.kinematics.radius_m
        others = [
            Circle(r.body.position, radius, blocks_los=False)
            for r in self._near(here, cfg.max_m + 1)
            if r is not rover
        ]
        bearings = cfg.bearings_rad
        key = (*here, rover.body.yaw_rad, *(c for o in others for c in o.centre))
        cached = self._sonar_cache.get(rover.system_id)
        if cached is not None and cached[0] == key:
            true = cached[1]  # nothing moved: the same rays
        else:
            yaw = rover.body.yaw_rad
            rays = self.world.rays(here, [yaw + b for b in bearings], cfg.max_m, others)
            true = [max(d - radius, 0.0) for d in rays]
            self._sonar_cache[rover.system_id] = (key, true)
        return list(zip(bearings, noisy_ranges(true, cfg, self._noise), strict=True))

    def _near(self, here: tuple[float, float], within_m: float) -> list[SimRover]:
        """The powered rovers less than `within_m` from `here`, in the scenario's order (their
        positions as one array, made once per step)."""
        if self._powered_xy is None:
            on = [r for r in self.rovers.values() if r.powered]
            self._powered_xy = (on, np.array([r.body.position for r in on]).reshape(-1, 2))
        on, xy = self._powered_xy
        d = np.hypot(xy[:, 0] - here[0], xy[:, 1] - here[1])
        return [on[i] for i in np.flatnonzero(d < within_m).tolist()]

    def _ranged(self, a: int, b: int) -> float:
        """A range sensor's reading: the true distance with 2 cm of noise."""
        return max(self.true_range_m(a, b) + float(self._noise.normal(0.0, 0.02)), 0.0)

    def true_range_m(self, a: int, b: int) -> float:
        return math.dist(self.rovers[a].body.position, self.rovers[b].body.position)

    # -- ground truth -------------------------------------------------------------------------

    def truth(self) -> dict[str, Any]:
        """Everything the world knows at this instant, as plain JSON-able values."""
        return {
            "t_s": self.now_s,
            "rovers": [
                {
                    "id": r.system_id,
                    "name": r.name,
                    "x_m": round(r.body.x_m, 4),
                    "y_m": round(r.body.y_m, 4),
                    "yaw_rad": round(r.body.yaw_rad, 4),
                    "speed_m_s": round(r.body.speed_m_s, 4),
                    "powered": r.powered,
                    "mode": r.autopilot.mode,
                    "armed": r.autopilot.armed,
                    "collisions": r.collisions,
                    "path_m": round(r.path_m, 3),
                }
                for r in self.rovers.values()
            ],
            "obstacles": self._obstacles_json,
            "links": [
                {
                    "a": lk.a,
                    "b": lk.b,
                    "distance_m": round(lk.distance_m, 3),
                    "rssi_dbm": round(lk.rssi_dbm, 2),
                    "los": lk.los,
                }
                for lk in self.links.values()
                if lk.up
            ],
        }


def _obstacle_json(o: Circle | Polygon) -> dict[str, Any]:
    if isinstance(o, Circle):
        return {"circle": [o.centre[0], o.centre[1], o.radius_m], "blocks_los": o.blocks_los}
    return {"polygon": [list(v) for v in o.vertices], "blocks_los": o.blocks_los}
