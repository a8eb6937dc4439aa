"""Every rover's companion, in process: the engine's outboxes in, the station's inputs out.

Each rover gets the companion's own pure core (companion.core) with the settings of the
scenario's profile (companion.config's `field` or `sim`, as `gcs-rv demo` gives its
companions). What the simulated rover hands its companion -- antenna sweeps, ATTITUDE,
OBSTACLE_DISTANCE -- goes in as the service would pass it; neighbour lists (at the profile's
rate) and obstacle states come out through the dialect's own encoders and decoders, so the
station sees wire values (centidegrees, centi-dBm, centimetres).

Left out: Algorithm 2's flooding among companions (the station builds G from the lists it is
sent directly, as it does over sockets when every companion reaches it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from companion import config as cfgmod
from companion.core import CompanionCore
from companion.sources.sim import from_sitl
from gcs_rv.core.model import Neighbour, NeighbourReport, ObstacleAdvice
from gcs_rv.protocol import (
    NeighbourListAssembler,
    decode_obstacle_state,
    encode_neighbour_list,
    encode_obstacle_state,
)
from sitl.engine import Simulation


@dataclass(slots=True)
class _Companion:
    core: CompanionCore
    next_list_s: float = 0.0
    list_seq: int = 0
    last_sweep_s: float | None = None
    # the latest list as the station decoded it, and what it was made of: a list made again
    # of the same sweep and the same neighbours up says the same, so it is not re-encoded
    last_list: tuple[tuple[float, tuple[int, ...]], NeighbourReport] | None = None


@dataclass(slots=True)
class Outbox:
    """What the companions said during one pump, for the station."""

    reports: list[NeighbourReport] = field(default_factory=list)
    advice: list[ObstacleAdvice] = field(default_factory=list)


class Companions:
    def __init__(self, sim: Simulation, profile: str) -> None:
        settings = cfgmod.check(cfgmod.combine({}, {"profile": profile}))
        self.settings = settings
        self._lists = NeighbourListAssembler()
        self._by_id = {
            rover: _Companion(
                CompanionCore(
                    rover,
                    cfgmod.doa_config(settings),
                    cfgmod.detection_config(settings),
                    cfgmod.obstacle_config(settings),
                )
            )
            for rover in sim.rovers
        }

    def core(self, rover: int) -> CompanionCore:
        return self._by_id[rover].core

    def set_target(self, rover: int, target_id: int | None) -> None:
        """The station's GCSRV_RENDEZVOUS_STATUS for this rover: its current target."""
        if rover in self._by_id:
            self._by_id[rover].core.target_id = target_id

    def pump(self, sim: Simulation, now_s: float) -> Outbox:
        """Take in each rover's sweeps and autopilot messages; send what is due."""
        out = Outbox()
        period = 1.0 / self.settings.neighbour_rate_hz
        stale = self.settings.detection.stale_s
        for rover_id, comp in self._by_id.items():
            rover = sim.rovers[rover_id]
            core = comp.core
            for msg in rover.to_companion:
                kind = msg.get_type()
                if kind == "ATTITUDE":
                    core.on_yaw(msg.yaw)
                elif kind == "OBSTACLE_DISTANCE":
                    state = core.on_obstacle_distance(msg, now_s)
                    if state is not None:
                        s = decode_obstacle_state(encode_obstacle_state(state))
                        out.advice.append(
                            ObstacleAdvice(rover_id, now_s, s.safe, s.safe_bearing_rad)
                        )
            rover.to_companion.clear()
            for sweep in rover.sweeps:
                core.on_sweep(from_sitl(sweep), now_s)
                comp.last_sweep_s = now_s
            rover.sweeps.clear()
            if now_s + 1e-9 < comp.next_list_s:
                continue
            comp.next_list_s = now_s + period
            core.tracker.expire(now_s)
            # a companion whose antenna fell silent (or is off) sends no lists at all
            if comp.last_sweep_s is None or now_s - comp.last_sweep_s > stale:
                continue
            report = self._report(comp, now_s)
            if report is not None:
                out.reports.append(report)
        return out

    def _report(self, comp: _Companion, now_s: float) -> NeighbourReport | None:
        core = comp.core
        made_of = (core.tracker.t_s, core.tracker.up_ids())
        if comp.last_list is not None and comp.last_list[0] == made_of:
            comp.list_seq += 1
            return dataclasses.replace(comp.last_list[1], t_s=now_s)
        pages = encode_neighbour_list(
            core.rover_id,
            core.tracker.t_s,
            core.tracker.entries(),
            list_seq=comp.list_seq,
            yaw_rad=core.tracker.yaw_rad,
        )
        comp.list_seq += 1
        done = None
        for page in pages:
            done = self._lists.add(page, now_s)
        if done is None:
            return None
        neighbours = tuple(
            Neighbour(e.system_id, e.bearing_rad, e.rssi_dbm, e.range_m, e.quality)
            for e in done.neighbours
        )
        report = NeighbourReport(done.rover_id, now_s, neighbours, done.yaw_rad)
        comp.last_list = (made_of, report)
        return report
