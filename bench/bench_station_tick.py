"""Station scale: one control tick of the ground station at N = 10 ... 1000 rovers.

Why this exists: the station must keep up at the simulation profile's 10 Hz (Sec. 7) however
big the fleet. One tick here is what `Station.tick` and the link's receive callback do between
two ticks: each rover's neighbour list (one GCSRV_NEIGHBOUR_LIST frame per rover, packed by the
rover's own codec) goes through `Link.on_data` (our codec, the vehicle registry, the conflict
check) into the station's `Inbound` and the `CoreFeed`, by the raw lane as a station whose
recorder keeps no messages takes it (the frame kept as bytes, checked per frame; the tick's
lists decoded, screened and handed to the topology at once, at the drain, which is counted in
the receive; gcs_rv/station/lane.py), or with `--no-lane` as messages, one by one (as a
recording station takes them); then the tick itself: flooded-graph expiry,
`RendezvousController.step` (topology with hysteresis, the tree rebuilt when G changed,
Algorithm 1, the control law), the station's event publication and run record, and each
SET_POSITION_TARGET_LOCAL_NED the station sends built and packed by the link
(`Link.send_velocities`): every drive, and a held rover's stop as Station's pacer lets it go
(every tick for a second, then at 2 Hz: gcs_rv/station/pacing.py). Sockets are replaced by
an in-memory transport: syscalls are not counted. The baseline is bare pymavlink
`parse_buffer` on the same frames, timed in the same tick, so the ratio is what a whole tick
costs over merely decoding it.

The fleet is a seeded random geometric graph (profile "sim": neighbours within R_m = 5 m,
ranges known, so the tree is Dijkstra's) whose square is sized for a mean degree of about 6.
The rovers creep (a random walk at `--creep` m/s) so the lists change every tick and edges
cross the thresholds now and then, as in a real run; then they hold still, so that ticks
without a rebuild are measured too, and one edge is dropped to force a rebuild. Ticks are
classed by whether the tree was rebuilt. Times are the process's CPU time (what a share of a
core is made of; on a shared machine wall time also counts the wait for a core).

MAVLink system ids are 8-bit (1-250 for vehicles; the dialect's neighbour ids are uint8), so
one link addresses at most 250 rovers. Beyond that the bench runs ceil(N/250) links, one per
250 rovers, into one core, and maps their ids to the core's (the id map is counted in ours).

`--settle K` holds the fleet still for K ticks before all that: the lists' RSSI is drawn
afresh every tick, so marginal edges come up one by one for some simulated seconds after the
start (never down), and until they have, every tick at 250 rovers and more rebuilds the tree.

`--repeat K` runs each size K times and says its % core at the best and the median run: on
this machine one run's % core has moved by a quarter from one run to the next, with the same
code and input (docs/benchmarks.md, eleventh round).

Run: .venv/bin/python bench/bench_station_tick.py [--rovers 10,60,250,1000] [--ticks T]
[--settle K] [--repeat K]
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import math
import os
import platform
import resource
import statistics
import sys
import time
from collections.abc import Hashable
from dataclasses import dataclass, field
from itertools import chain
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.model import ObstacleAdvice, ReportColumns, Telemetry
from gcs_rv.core.profile import SIM
from gcs_rv.core.record import Record
from gcs_rv.link import Link, LinkConfig, PeerCodec
from gcs_rv.protocol import NeighbourEntry, encode_neighbour_list, load_dialect
from gcs_rv.station.collector import tune_collector
from gcs_rv.station.inputs import AUTOPILOT, COMPANION, Inbound
from gcs_rv.station.pacing import SetpointPacer
from gcs_rv.station.recording import CoreFeed, NoRecorder
from gcs_rv.station.station import _from_core, sendable
from gcs_rv.station.wiring import wire_inbound

D = load_dialect()
PER_LINK = 250  # vehicle system ids 1-250
RATE_HZ = 10.0
DT_S = 1.0 / RATE_HZ
MEAN_DEGREE = 6.0
RSSI_SIGMA_DB = 0.5


class MemoryTransport:
    """The link's transport without sockets: writes are counted, never sent."""

    datagram = True

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []
        self.frames = 0
        self.bytes = 0

    def write(self, peer: Hashable, data: bytes) -> bool:
        self.frames += 1
        self.bytes += len(data)
        return True


def cpu_s() -> float:
    """This process's CPU time: what "% of one core" is made of, and, on a machine shared with
    other work, not inflated by the time spent waiting for a core (wall time is)."""
    return time.process_time()


def split(rover: int) -> tuple[int, int]:
    """The core's rover id -> (link index, system id on that link)."""
    return (rover - 1) // PER_LINK, (rover - 1) % PER_LINK + 1


@dataclass(frozen=True, slots=True)
class SentLists:
    """What one link's rovers listed in the tick's frames, by the core's ids, by system id:
    rover s's list is `ids[starts[s] : starts[s] + counts[s]]` (a count of -1: none sent).
    Arrays, so that `IdMap.add_block` maps a block in a few array operations (as Python lists
    joined per block it was ~0.5-0.8 ms of a 1000-rover tick)."""

    counts: npt.NDArray[np.int64]
    starts: npt.NDArray[np.int64]
    ids: npt.NDArray[np.int64]

    @staticmethod
    def of(lists: dict[int, list[int]]) -> SentLists:
        """From system id -> the core's ids it listed."""
        counts = np.full(PER_LINK + 1, -1, dtype=np.int64)
        starts = np.zeros(PER_LINK + 1, dtype=np.int64)
        at = 0
        for sysid, ids in lists.items():
            counts[sysid], starts[sysid] = len(ids), at
            at += len(ids)
        flat = np.fromiter(chain.from_iterable(lists.values()), np.int64, at)
        return SentLists(counts, starts, flat)


class IdMap:
    """One link's view of the core feed: its system ids -> the core's rover ids.

    A neighbour id on the wire is a system id of the same link only when one link carries the
    fleet; beyond 250 rovers the wire cannot say which link a neighbour is on, so the lists
    carry stand-in ids (distinct, not the sender's: the same bytes, and the station's
    screening passes them) and the core's ids come from the bench's own table, in order
    (`sent[link]`, what `StationTick.frames` sent; each list's length is checked against it).
    """

    def __init__(self, feed: CoreFeed, base: int, sent: list[SentLists], link: int) -> None:
        self.feed, self.base, self.sent, self.link = feed, base, sent, link

    def add_columns(self, columns: ReportColumns) -> None:
        sent = self.sent[self.link]
        rover, sysid = self.base + columns.rover_id, columns.rover_id
        count = int(sent.counts[sysid])
        if count != len(columns.rover_ids):
            raise ValueError(f"rover {rover} listed {len(columns.rover_ids)}, sent {count}")
        at = int(sent.starts[sysid])
        ids = sent.ids[at : at + count].tolist()
        self.feed.add_columns(columns._replace(rover_id=rover, rover_ids=ids))

    def add_block(self, block: ListBlock) -> None:
        sent = self.sent[self.link]
        sysids = block.rover_ids
        counts = np.diff(block.starts)
        if not np.array_equal(sent.counts[sysids], counts):
            raise ValueError("a block's lists are not what was sent")
        # entry i of list j is sent.ids[sent.starts[sysid j] + (i - block.starts[j])]
        at = np.repeat(sent.starts[sysids] - block.starts[:-1], counts) + np.arange(block.entries)
        self.feed.add_block(block._replace(rover_ids=self.base + sysids, ids=sent.ids[at]))

    def add_telemetry(self, telemetry: Telemetry) -> None:
        tel = dataclasses.replace(telemetry, rover_id=self.base + telemetry.rover_id)
        self.feed.add_telemetry(tel)

    def add_obstacle_advice(self, advice: ObstacleAdvice) -> None:
        adv = dataclasses.replace(advice, rover_id=self.base + advice.rover_id)
        self.feed.add_obstacle_advice(adv)

    def set_forwarded_edges(self, t_s: float, edges: dict[tuple[int, int], float]) -> None:
        mapped = {(self.base + a, self.base + b): w for (a, b), w in edges.items()}
        self.feed.set_forwarded_edges(t_s, mapped)


@dataclass(slots=True)
class Fleet:
    """Seeded rover positions (m) in a square, creeping by a random walk."""

    positions_m: np.ndarray[Any, np.dtype[np.float64]]
    side_m: float
    rng: np.random.Generator
    heading_rad: np.ndarray[Any, np.dtype[np.float64]] = field(default_factory=lambda: np.zeros(0))

    @staticmethod
    def random(n: int, seed: int) -> Fleet:
        rng = np.random.default_rng(seed)
        unit = rng.uniform(0.0, 1.0, (n, 2))
        up_m = SIM.sensing_range_m - SIM.encounter_m
        lo, hi = 1.0, 1000.0  # the side whose layout has the mean degree wanted
        for _ in range(40):
            mid = math.sqrt(lo * hi)
            degree = 2.0 * len(pairs_within(unit * mid, up_m)[0]) / n
            lo, hi = (mid, hi) if degree > MEAN_DEGREE else (lo, mid)
        side = math.sqrt(lo * hi)
        return Fleet(unit * side, side, rng, rng.uniform(-math.pi, math.pi, n))

    def creep(self, speed_m_s: float) -> None:
        if speed_m_s <= 0.0:
            return
        n = len(self.positions_m)
        self.heading_rad += self.rng.normal(0.0, 0.3, n)
        step = speed_m_s * DT_S
        self.positions_m[:, 0] += step * np.cos(self.heading_rad)
        self.positions_m[:, 1] += step * np.sin(self.heading_rad)
        np.clip(self.positions_m, 0.0, self.side_m, out=self.positions_m)


def pairs_within(
    pos: np.ndarray[Any, np.dtype[np.float64]], range_m: float
) -> tuple[np.ndarray[Any, np.dtype[np.intp]], np.ndarray[Any, np.dtype[np.intp]]]:
    """Each pair of rovers (i < j, in no order) within `range_m` of each other, by a k-d tree:
    O(E) memory, where a matrix of all distances was O(N^2) (docs/benchmarks.md, eleventh
    round)."""
    pairs = cKDTree(pos).query_pairs(range_m, output_type="ndarray")
    return pairs[:, 0].astype(np.intp), pairs[:, 1].astype(np.intp)


def neighbour_lists(
    fleet: Fleet, rng: np.random.Generator, drop: tuple[int, int] | None
) -> dict[int, list[NeighbourEntry]]:
    """What each rover's companion lists (every rover within R_m, by id), by the core's ids.

    Only the pairs within R_m are made (`pairs_within`): the matrices of every pair's
    distance, bearing and noise this was first made of came to some 50 MB a tick at 1000
    rovers, written between two ticks, and so took the station's own data out of the caches
    before each tick it timed (docs/benchmarks.md, eleventh round)."""
    pos = fleet.positions_m
    i, j = pairs_within(pos, SIM.sensing_range_m)
    a, b = np.concatenate([i, j]), np.concatenate([j, i])  # each pair both ways
    order = np.lexsort((b, a))  # by rover, then by neighbour (the order the lists name them)
    a, b = a[order], b[order]
    diff = pos[b] - pos[a]
    dist = np.hypot(diff[:, 0], diff[:, 1])
    bearing = np.arctan2(diff[:, 1], diff[:, 0])  # yaw 0: x forward, y right
    noise = rng.normal(0.0, RSSI_SIGMA_DB, len(a))
    lists: dict[int, list[NeighbourEntry]] = {r: [] for r in range(1, len(pos) + 1)}
    rows = zip(a.tolist(), b.tolist(), dist.tolist(), bearing.tolist(), noise.tolist(), strict=True)
    for s, t, d, theta, db in rows:
        if drop is not None and (s, t) == drop:
            continue
        rssi = max(SIM.rssi_at(d) + db, -120.0)
        lists[s + 1].append(NeighbourEntry(t + 1, theta, rssi, d, 1.0))
    return lists


class StationTick:
    """The station's receive path and tick over `links` links, as Station runs them."""

    def __init__(self, n: int, lane: bool = True) -> None:
        self.n = n
        self.controller_feed = self._feed()
        nets = (n + PER_LINK - 1) // PER_LINK
        self.transports = [MemoryTransport() for _ in range(nets)]
        self.links: list[Link] = []
        self.inbounds: list[Inbound] = []
        self.sent: list[SentLists] = [SentLists.of({}) for _ in self.transports]
        self.now_s = 0.0
        for k, transport in enumerate(self.transports):
            link = Link(LinkConfig("udpin:0.0.0.0:14550", max_peers=1024), self.clock, time.time)
            link._transport = transport  # type: ignore[assignment]  # no socket in a bench
            feed: Any = (
                self.controller_feed
                if nets == 1
                else IdMap(self.controller_feed, k * PER_LINK, self.sent, k)
            )
            inbound = Inbound(feed, trusted=link.sources.unconflicted)  # as Station's
            wire_inbound(link, inbound, self.clock, raw=lane)  # as Station.__aenter__
            self.links.append(link)
            self.inbounds.append(inbound)
        self.record = Record()
        self.engaged, self.held = set(self.rovers), set[int]()  # every rover, as after start
        self.engaged_ids = set(range(1, min(n, PER_LINK) + 1))  # the same, by system id
        self.where = [(0, 0), *(split(r) for r in self.rovers)]  # core id -> link, system id
        self.commanded: dict[int, Any] = {}
        self.pacer = SetpointPacer(DT_S)  # as Station's, at the bench's 10 Hz
        self.recorder = NoRecorder()
        self.stages_s = (0.0, 0.0, 0.0, 0.0)
        # each rover's autopilot and companion, each its own peer, with its own codec
        self.companions = {
            r: PeerCodec(D, split(r)[1], COMPANION, datagram=True) for r in self.rovers
        }
        autopilots = {r: PeerCodec(D, split(r)[1], AUTOPILOT, datagram=True) for r in self.rovers}
        for r, codec in autopilots.items():
            beat = D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3)  # GROUND_ROVER, GUIDED
            self.links[split(r)[0]].on_data(("autopilot", r), codec.pack(beat))

    @staticmethod
    def _feed() -> CoreFeed:
        from gcs_rv.core.controller import RendezvousController

        return CoreFeed(RendezvousController(1, SIM.core_config()), NoRecorder())

    @property
    def rovers(self) -> range:
        return range(1, self.n + 1)

    def clock(self) -> float:
        return self.now_s

    def frames(
        self, lists: dict[int, list[NeighbourEntry]], seq: int
    ) -> list[tuple[int, Any, bytes]]:
        """Each rover's list as the datagrams its companion sends: (link, peer, bytes)."""
        out = []
        sent: list[dict[int, list[int]]] = [{} for _ in self.links]
        for r, entries in lists.items():
            k, sysid = split(r)
            sent[k][sysid] = [e.system_id for e in entries]
            if len(self.links) == 1:
                wire = entries
            else:  # the core's ids come from `sent`; on the wire, distinct ids not its own
                ids = [i for i in range(1, len(entries) + 2) if i != sysid][: len(entries)]
                wire = [
                    dataclasses.replace(e, system_id=i) for e, i in zip(entries, ids, strict=True)
                ]
            for page in encode_neighbour_list(sysid, self.now_s, wire, list_seq=seq, yaw_rad=0.0):
                out.append((k, ("companion", r), self.companions[r].pack(page)))
        self.sent[:] = [SentLists.of(lists) for lists in sent]
        return out

    def tick(self, datagrams: list[tuple[int, Any, bytes]]) -> Any:
        """One tick; `stages_s` says where its time went (receive, step, station, send)."""
        t0 = cpu_s()
        links = self.links
        for k, peer, data in datagrams:
            links[k].on_data(peer, data)
        for inbound in self.inbounds:  # the raw lane's lists: taken by the tick's `expire`
            inbound.drain()  # below, here so that they count as the receive they are
        now = self.now_s
        t1 = cpu_s()
        for inbound in self.inbounds:  # Station.tick from here on (the lane drained first)
            inbound.expire(now)
        result = self.controller_feed.step(now)
        t2 = cpu_s()
        records = self.recorder.records
        for event in result.events:  # as Station._publish
            published = _from_core(event)
            if records:
                self.recorder.event(published.t_s, dataclasses.asdict(published))
        self.record.note(result)
        for inbound in self.inbounds:  # Station._engage_late: every rover engaged already
            late = [s for s in inbound.rovers if s not in self.engaged_ids]
            assert not late, late
        t3 = cpu_s()
        # as Station._send, by the core's ids: the autopilots heard (Station.autopilot_ids),
        # and none held (none here) or claimed by two sources, over the bench's links
        heard: set[int] = set()
        barred = set(self.held)
        for k, link in enumerate(links):
            base = k * PER_LINK
            keys = link.registry.keys()
            heard.update(base + s for s, c in keys if c == AUTOPILOT and 1 <= s <= 250)
            barred.update(base + s for s in link.sources.conflicted_systems())
        sending = self.pacer.due(sendable(result.commands, self.engaged, heard, barred), now)
        setpoints: list[list[tuple[int, float, float]]] = [[] for _ in links]
        where = self.where
        for cmd in sending:
            k, sysid = where[cmd.rover_id]
            setpoints[k].append((sysid, cmd.vx_m_s, cmd.vy_m_s))
        for link, batch in zip(links, setpoints, strict=True):
            if batch:
                link.send_velocities(batch)
        self.commanded.update({c.rover_id: c for c in sending})
        self.record.note_sent(sending)
        t4 = cpu_s()
        self.stages_s = (t1 - t0, t2 - t1, t3 - t2, t4 - t3)
        return result


def bare(datagrams: list[tuple[int, Any, bytes]], mav: Any) -> int:
    n = 0
    for _, _, data in datagrams:
        msgs = mav.parse_buffer(data)
        if msgs:
            n += len(msgs)
    return n


@dataclass(slots=True)
class Timing:
    ours_s: float
    bare_s: float
    rebuilt: bool
    phase: str
    edges: int
    stages_s: tuple[float, float, float, float]  # receive, step, station, send
    setpoints: int  # frames the tick sent (the held rovers' stops paced)


def run(
    n: int,
    ticks: int,
    creep_m_s: float,
    seed: int,
    station_gc: bool = True,
    settle: int = 0,
    lane: bool = True,
) -> tuple[list[Timing], int]:
    fleet = Fleet.random(n, seed)
    rng = np.random.default_rng(seed + 1)
    # what an earlier run (another size, a --repeat) froze, back under the collector: the
    # station it built is garbage now, and frozen it would never be freed
    gc.unfreeze()
    station = StationTick(n, lane)
    if station_gc:  # as `gcs-rv run` does once the station is up
        tune_collector()
    mav = D.MAVLink(None)
    graph = station.controller_feed.controller.topology.graph
    out: list[Timing] = []
    warm = 5 + settle
    plan = [("warm", 0.0)] * warm + [("creep", creep_m_s)] * ticks + [("still", 0.0)] * ticks
    drop_at = warm + ticks + ticks // 2  # one edge left out of one list: a forced rebuild
    for i, (phase, speed) in enumerate(plan):
        if i == warm:
            station.controller_feed.start(station.now_s)
        fleet.creep(speed)
        drop = None
        if i == drop_at:
            g_edges = sorted(graph.edges)
            if g_edges:
                a, b = g_edges[len(g_edges) // 2]
                drop = (a - 1, b - 1)
        datagrams = station.frames(neighbour_lists(fleet, rng, drop), seq=i)
        written = sum(t.frames for t in station.transports)
        t0 = cpu_s()
        result = station.tick(datagrams)
        t1 = cpu_s()
        got = bare(datagrams, mav)
        t2 = cpu_s()
        assert got == len(datagrams)
        if phase != "warm":
            out.append(
                Timing(
                    t1 - t0,
                    t2 - t1,
                    result.rebuilt,
                    phase,
                    graph.number_of_edges(),
                    station.stages_s,
                    sum(t.frames for t in station.transports) - written,
                )
            )
        station.now_s += DT_S
    sent = sum(t.frames for t in station.transports)
    # every rover's command of every tick went out, or was a held rover's stop paced
    assert sent + station.pacer.paced >= n * (len(plan) - warm), (sent, station.pacer.paced, n)
    return out, station.controller_feed.controller.tree_rebuilds


class Summary(NamedTuple):
    """One run's figures, as the table gives them (ms, medians unless named)."""

    edges: float
    rebuilt: int  # creeping ticks that rebuilt the tree
    creeping: int
    ours: float  # a creeping tick
    late: float  # of the last third of the creeping ticks
    still: float
    rebuild: float
    mean: float  # of every timed tick
    bare: float

    @property
    def share(self) -> float:
        """% of one core at RATE_HZ: the mean tick's."""
        return self.mean * RATE_HZ / 10.0

    def row(self, n: int) -> str:
        return (
            f"{n:5d} {self.edges:5.0f} {self.rebuilt:3d}/{self.creeping:<4d}  "
            f"{self.ours:10.2f} {self.late:6.2f} {self.still:10.2f} {self.rebuild:12.2f} "
            f"{self.mean:6.2f} {self.bare:7.2f} {self.ours / self.bare:5.1f}x "
            f"{self.share:6.1f}%"
        )


def summary(timings: list[Timing]) -> Summary:
    creep = [t for t in timings if t.phase == "creep"]
    return Summary(
        edges=statistics.mean(t.edges for t in creep),
        rebuilt=sum(t.rebuilt for t in creep),
        creeping=len(creep),
        ours=median_ms([t.ours_s for t in creep]),
        late=median_ms([t.ours_s for t in creep[len(creep) - len(creep) // 3 :]]),
        still=median_ms([t.ours_s for t in timings if t.phase == "still" and not t.rebuilt]),
        rebuild=median_ms([t.ours_s for t in timings if t.rebuilt]),
        mean=1000.0 * statistics.mean(t.ours_s for t in timings),
        bare=median_ms([t.bare_s for t in creep]),
    )


def median_ms(values: list[float]) -> float:
    return 1000.0 * statistics.median(values) if values else math.nan


def windows(n: int, timings: list[Timing], k: int) -> list[str]:
    """One line a window of `k` ticks: its first tick, phase, and median ours / bare."""
    if k <= 0:
        return []
    out = []
    for i in range(0, len(timings), k):
        w = timings[i : i + k]
        ours, bare_ms = median_ms([t.ours_s for t in w]), median_ms([t.bare_s for t in w])
        out.append(
            f"{n:5d}  ticks {i:4d}-{i + len(w) - 1:<4d} {w[0].phase:5s} {ours:7.2f} / {bare_ms:.2f}"
        )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rovers", default="10,60,250,1000")
    parser.add_argument(
        "--ticks",
        type=int,
        default=100,
        help="ticks per phase (creep, still): the plan's waits and holds build up over the "
        "first seconds of a run, and their cost with them (docs/benchmarks.md)",
    )
    parser.add_argument("--creep", type=float, default=0.05, help="creep speed, m/s")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--settle",
        type=int,
        default=300,
        help="ticks held still before the 5 warm-up ticks: the lists' fresh RSSI draws bring "
        "marginal edges up one by one for some seconds (docs/benchmarks.md), so that without "
        "settling every tick at 250+ rovers rebuilds the tree",
    )
    parser.add_argument(
        "--default-gc",
        action="store_true",
        help="leave the garbage collector as CPython sets it, not as the station tunes it",
    )
    parser.add_argument(
        "--no-lane",
        action="store_true",
        help="lists as messages, one by one (as a recording station takes them), not by the "
        "raw lane",
    )
    parser.add_argument(
        "--windows",
        type=int,
        default=0,
        metavar="K",
        help="also print, for each size, the median tick of every K measured ticks in turn "
        "(how the cost moves over the run)",
    )
    parser.add_argument(
        "--repeat",
        type=int,
        default=1,
        metavar="K",
        help="run each size K times, one row a run, and say each size's %% core at its best "
        "and median run: on a machine shared with other work the same run's %% core has "
        "moved by a quarter between runs (docs/benchmarks.md, eleventh round)",
    )
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    sizes = [int(s) for s in args.rovers.split(",")]
    print(
        f"one station tick; profile sim (R_m {SIM.sensing_range_m} m, ranges), mean degree "
        f"~{MEAN_DEGREE:.0f}, creep {args.creep} m/s, {args.settle} ticks settling, then "
        f"{args.ticks} creeping + {args.ticks} still; CPU ms per tick (median; late: of the "
        f"last third of the creeping ticks; mean: of all {2 * args.ticks}); % core = the "
        f"mean's share of one core at {RATE_HZ:.0f} Hz; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; "
        f"garbage collector {'default' if args.default_gc else 'tuned (tune_collector)'}; "
        f"lists {'as messages' if args.no_lane else 'by the raw lane'}; "
        f"Python {platform.python_version()} at {os.path.realpath(sys.executable)} (how it "
        "was built moves every figure: docs/benchmarks.md, tenth round)"
    )
    header = (
        f"{'N':>5} {'E':>5} {'rebuilt':>8}  {'ours creep':>10} {'late':>6} {'ours still':>10} "
        f"{'ours rebuild':>12} {'mean':>6} {'bare':>7} {'ratio':>6} {'% core':>7}"
    )
    print(header)
    rows = []
    split_rows = []
    window_rows: list[str] = []
    spreads: list[str] = []
    lane, station_gc = not args.no_lane, not args.default_gc
    for n in sizes:
        runs = [
            run(n, args.ticks, args.creep, args.seed, station_gc, args.settle, lane)[0]
            for _ in range(args.repeat)
        ]
        sums = [summary(timings) for timings in runs]
        for got in sums:
            print(got.row(n))
        shares = [got.share for got in sums]
        if args.repeat > 1:
            each = ", ".join(f"{x:.1f}" for x in shares)
            spreads.append(
                f"{n:5d}  best {min(shares):5.1f}%  median {statistics.median(shares):5.1f}%  "
                f"worst {max(shares):5.1f}%  (in turn: {each})"
            )
        # the run of the median share stands for the size below (the stages, the growth)
        k = sorted(range(len(runs)), key=shares.__getitem__)[(len(runs) - 1) // 2]
        timings, got = runs[k], sums[k]
        window_rows += windows(n, timings, args.windows)
        creep = [t for t in timings if t.phase == "creep"]
        rows.append((n, got.edges, got.ours, got.rebuild))
        stages = [
            1000.0 * n_ms / n
            for n_ms in (median_ms([t.stages_s[i] for t in creep]) for i in range(4))
        ]
        sent = statistics.mean(t.setpoints for t in creep)
        split_rows.append(
            f"{n:5d} " + " ".join(f"{us:9.1f}" for us in stages) + f" {1000.0 * got.ours / n:9.1f}"
            f" {sent:9.0f}"
        )
    if spreads:
        print(
            f"% core over {args.repeat} runs of each size (the rows above; the stages and the "
            "growth below are the median run's). The best run is what the machine gives the "
            "tick when nothing else takes it (timeit's rule: noise only adds)"
        )
        print("\n".join(spreads))
    print(
        "where a creeping tick goes, us per rover (medians), and the setpoints it sent (mean: "
        "every drive, a held rover's stop at 2 Hz once its first second is past)"
    )
    print(
        f"{'N':>5} {'receive':>9} {'step':>9} {'station':>9} {'send':>9} {'tick':>9} "
        f"{'setpoints':>9}"
    )
    print("\n".join(split_rows))
    if len(rows) >= 2:
        x = np.log([e * math.log(n) for n, e, _, _ in rows])
        for label, col in (("creep tick", 2), ("rebuild tick", 3)):
            y = np.log([r[col] for r in rows])
            slope = float(np.polyfit(x, y, 1)[0])
            local = " ".join(
                f"{rows[i][0]}->{rows[i + 1][0]}: {(y[i + 1] - y[i]) / (x[i + 1] - x[i]):.2f}"
                for i in range(len(rows) - 1)
            )
            print(
                f"growth exponent of the {label} against E*log V: {slope:.2f} "
                f"(1.0 = O(E log V)); between sizes {local}"
            )
    if window_rows:
        print(f"median tick of every {args.windows} measured ticks, ms (ours / bare):")
        print("\n".join(window_rows))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak RSS of the process: {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
