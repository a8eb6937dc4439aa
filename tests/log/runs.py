"""A real recording without the full stack: the paper's field scenarios through CoreFeed.

The point world of tests/core (positions, sensing, walls) drives a `RendezvousController` built
from the station's field profile, through the station's `CoreFeed` and a real `Recorder`, so
`/core/input` and `/core/decision` are exactly what a station run records. Around it, what
the link would tap: each rover's neighbour list (our dialect, paged), VFR_HUD and HEARTBEAT
in, a SET_POSITION_TARGET_LOCAL_NED out per command; the core's events; and a ground-truth
frame per step in the simulator's format. `Recorded.counts` says what went to each topic.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.model import Telemetry
from gcs_rv.log import topics
from gcs_rv.log.recorder import Recorder
from gcs_rv.protocol import NeighbourEntry, encode_neighbour_list, load_dialect
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.recording import CoreFeed
from tests.core.pointworld import PointWorld
from tests.core.test_paper_scenarios import R0, R1, START, WALLS, field_world, wander_when_driven

D = load_dialect()


@dataclass
class Recorded:
    counts: Counter[str] = field(default_factory=Counter)
    steps: int = 0
    gathered_at_s: float | None = None
    end_s: float = 0.0


def metadata(scenario: str, seed: int = 0) -> dict[str, str]:
    return {
        "scenario": scenario,
        "seed": str(seed),
        "root": str(R0),
        "profile": "field",
        "detect_faults": "true",
        "speedup": "1.0",
    }


def _wall_polygons() -> list[dict[str, Any]]:
    out = []
    for (ax, ay), (bx, by) in WALLS:
        nx, ny = -(by - ay), bx - ax
        k = 0.1 / math.hypot(nx, ny)
        nx, ny = nx * k, ny * k
        poly = [[ax - nx, ay - ny], [bx - nx, by - ny], [bx + nx, by + ny], [ax + nx, ay + ny]]
        out.append({"polygon": poly, "blocks_los": True})
    return out


def truth_frame(world: PointWorld, t_s: float, speeds: dict[int, float]) -> dict[str, Any]:
    g = world.true_graph()
    return {
        "t_s": t_s,
        "rovers": [
            {
                "id": r,
                "name": f"R{r - 1}",
                "x_m": x,
                "y_m": y,
                "yaw_rad": world.yaw_rad[r],
                "speed_m_s": speeds.get(r, 0.0),
                "powered": r not in world.silent,
                "mode": "GUIDED",
                "armed": True,
                "collisions": 0,
                "path_m": 0.0,
            }
            for r, (x, y) in sorted(world.positions.items())
        ],
        "obstacles": _wall_polygons(),
        "links": [
            {"a": a, "b": b, "distance_m": world.distance(a, b), "rssi_dbm": -60.0, "los": True}
            for a, b in sorted(g.edges)
        ],
    }


class _Taps:
    """What the link would tap, packed by per-sender codecs as real frames are."""

    def __init__(self, recorder: Recorder, out: Recorded) -> None:
        self.recorder, self.out = recorder, out
        self.codecs: dict[tuple[int, int], Any] = {}
        self.list_seq: Counter[int] = Counter()

    def _in(self, t_s: float, msg: Any, system: int, component: int) -> None:
        codec = self.codecs.setdefault((system, component), D.MAVLink(None, system, component))
        msg.pack(codec)
        self.recorder.mavlink(t_s, "in", msg)
        self.out.counts[topics.mavlink_topic("in", msg.get_type())] += 1
        self.out.counts[topics.RAW_IN] += 1

    def out_msg(self, t_s: float, msg: Any) -> None:
        self.recorder.mavlink(t_s, "out", msg)  # tapped before packing, as the link does
        self.out.counts[topics.mavlink_topic("out", msg.get_type())] += 1
        self.out.counts[topics.RAW_OUT] += 1

    def neighbour_list(self, t_s: float, rover: int, report: Any) -> None:
        entries = [
            NeighbourEntry(n.rover_id, n.bearing_rad, n.rssi_dbm, n.range_m, n.quality)
            for n in report.neighbours
        ]
        self.list_seq[rover] += 1
        seq = self.list_seq[rover] % 65536
        for page in encode_neighbour_list(
            rover, t_s, entries, list_seq=seq, yaw_rad=report.yaw_rad
        ):
            self._in(t_s, page, rover, 191)

    def autopilot(self, t_s: float, rover: int, speed: float, heartbeat: bool) -> None:
        self._in(t_s, D.MAVLink_vfr_hud_message(0.0, speed, 0, 0, 0.0, 0.0), rover, 1)
        if heartbeat:
            self._in(t_s, D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3), rover, 1)


def _setpoint(rover: int, vx: float, vy: float) -> Any:
    nan = float("nan")
    return D.MAVLink_set_position_target_local_ned_message(
        0, rover, 1, 8, 3559, nan, nan, nan, vx, vy, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    )


def world_for(scenario: str, seed: int) -> tuple[PointWorld, dict[float, Any]]:
    world = field_world(seed)
    hooks: dict[float, Any] = {}
    if scenario == "paper-2":
        world.misbehave[R1] = wander_when_driven(START[R1], world)
    elif scenario == "paper-3":
        hooks[20.0] = lambda w: w.silent.add(R1)
    return world, hooks


def record_run(
    recorder: Recorder,
    scenario: str = "paper-3",
    seed: int = 0,
    dt_s: float = 0.5,
    max_t_s: float = 1500.0,
) -> Recorded:
    """Run a paper scenario until gathered, recording as a station would."""
    world, hooks = world_for(scenario, seed)
    pending = sorted(hooks.items())
    out = Recorded()
    taps = _Taps(recorder, out)
    feed = CoreFeed(RendezvousController(R0, FIELD.core_config(True)), recorder)
    feed.start(0.0)
    out.counts[topics.CORE_INPUT] += 1
    speeds: dict[int, float] = {}
    t = 0.0
    while t <= max_t_s:
        while pending and pending[0][0] <= t:
            pending.pop(0)[1](world)
        _sense(world, feed, taps, out, t, speeds)
        result = feed.step(t)
        out.counts[topics.CORE_INPUT] += 1
        out.counts[topics.CORE_DECISION] += 1
        out.steps += 1
        for e in result.events:
            event = {
                "t_s": e.t_s,
                "kind": e.kind.value,
                "rover_id": e.rover_id,
                "other_id": e.other_id,
                "detail": e.detail,
                "warning": e.kind.value in ("fault", "rover_lost"),
            }
            recorder.event(t, event)
            out.counts[topics.EVENT] += 1
            out.counts[topics.EVENTS] += 1
        for c in result.commands:
            taps.out_msg(t, _setpoint(c.rover_id, c.vx_m_s, c.vy_m_s))
        recorder.truth(t, truth_frame(world, t, speeds))
        out.counts[topics.TRUTH_FRAME] += 1
        out.counts[topics.TRUTH_POSES] += 1
        out.end_s = t
        if result.gathered:
            out.gathered_at_s = t
            break
        speeds = world.apply(result, dt_s)
        t = round(t + dt_s, 9)
    return out


def _sense(
    world: PointWorld,
    feed: CoreFeed,
    taps: _Taps,
    out: Recorded,
    t: float,
    speeds: dict[int, float],
) -> None:
    for report in world.reports(t):
        feed.add_report(report)
        out.counts[topics.CORE_INPUT] += 1
        taps.neighbour_list(t, report.rover_id, report)
    for rover, speed in speeds.items():
        feed.add_telemetry(Telemetry(rover, t, speed, world.yaw_rad[rover]))
        out.counts[topics.CORE_INPUT] += 1
        taps.autopilot(t, rover, speed, heartbeat=float(t).is_integer())
