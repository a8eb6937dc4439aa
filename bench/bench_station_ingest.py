"""Station ingest: CPU per received neighbour-list page, decode to MCAP, at sim-60's density.

Why this exists: in the dense phase of `gcs-rv demo --scenario sim-60` (60 rovers, ~1500
edges, each companion sending a list of ~50 neighbours at 10 Hz in two pages) the station's
process is the busiest on the machine, and almost all of it is neighbour-list pages: the
link's decode, page reassembly, screening, the core's inputs (topology, controller) and the
recording of both the frame and the core input. This bench feeds a fixed set of real frames
(each rover's list encoded by `gcs_rv.protocol.encode_neighbour_list` and packed by the
rover's own codec) through the real path: a `Station` as `gcs-rv run` builds it for a demo
(vehicle clock on, profile sim), its handlers and tap on a real `Link` (`Link.on_data`, the
transport replaced by an in-memory one: no syscalls), and a real `Recorder` writing an MCAP
file to a temporary directory. The time is the process's CPU time (both threads: the event
loop's and the recorder's) from the first datagram until the recorder has written and
closed the file, divided by the pages fed. The baseline is bare pymavlink `parse_buffer` on
the same frames, timed in the same repetition, so the ratio is what a page costs the station
over merely decoding it.

`--digest` also prints a hash of everything the MCAP file holds (schemas, channels, every
message's topic, times, sequence and bytes) for a run on a frozen wall clock, so two versions
of the code can be checked to record the same bytes.

Run: .venv/bin/python bench/bench_station_ingest.py [--rovers 60] [--degree 50] [--rounds 20]
     [--repeat 5] [--digest]
"""

from __future__ import annotations

import argparse
import asyncio
import hashlib
import math
import statistics
import tempfile
import time
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import numpy as np

from gcs_rv.core.profile import SIM
from gcs_rv.link import Link, LinkConfig, PeerCodec
from gcs_rv.log import open_recorder
from gcs_rv.protocol import NeighbourEntry, encode_neighbour_list, load_dialect
from gcs_rv.station.inputs import COMPANION
from gcs_rv.station.station import Station, StationConfig

D = load_dialect()
RATE_HZ = 10.0


class MemoryTransport:
    """The link's transport without sockets: writes are counted, never sent."""

    datagram = True

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []
        self.frames = 0

    def write(self, peer: Hashable, data: bytes) -> bool:
        self.frames += 1
        return True


class FrozenWall:
    """A wall clock that moves only when told: the run's times do not depend on the CPU."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


Datagram = tuple[Hashable, bytes]


def rounds_of_frames(rovers: int, degree: int, rounds: int, seed: int) -> list[list[Datagram]]:
    """Each round: every rover's neighbour list (about `degree` others, values as a sim-60
    companion sends them) as the datagrams its companion sends, packed by its own codec."""
    rng = np.random.default_rng(seed)
    codecs = {r: PeerCodec(D, r, COMPANION, datagram=True) for r in range(1, rovers + 1)}
    lists: dict[int, list[int]] = {}
    for r in range(1, rovers + 1):
        others = [o for o in range(1, rovers + 1) if o != r]
        k = min(len(others), int(rng.integers(degree - 1, degree + 2)))
        lists[r] = sorted(int(o) for o in rng.choice(others, size=k, replace=False))
    out: list[list[Datagram]] = []
    for i in range(rounds):
        t_s = 5.0 + i / RATE_HZ
        datagrams: list[Datagram] = []
        for r in range(1, rovers + 1):
            entries = [
                NeighbourEntry(
                    o,
                    float(rng.uniform(-math.pi, math.pi)),
                    float(rng.uniform(-75.0, -40.0)),
                    float(rng.uniform(0.5, 5.0)),
                    float(rng.choice([0.8, 0.9, 1.0])),
                )
                for o in lists[r]
            ]
            yaw = float(rng.uniform(-math.pi, math.pi))
            for page in encode_neighbour_list(r, t_s, entries, list_seq=i, yaw_rad=yaw):
                datagrams.append((("companion", r), codecs[r].pack(page)))
        out.append(datagrams)
    return out


def heartbeats(rovers: int) -> list[Datagram]:
    """Each companion's HEARTBEAT, so that the registry tracks it as a real run does."""
    out: list[Datagram] = []
    for r in range(1, rovers + 1):
        codec = PeerCodec(D, r, COMPANION, datagram=True)
        codec._seq = 255  # the lists' codecs start at 0: no gap in the sequence
        beat = D.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3)  # ONBOARD_CONTROLLER, INVALID
        out.append((("companion", r), codec.pack(beat)))
    return out


async def _feed(station: Station, link: Link, rounds: list[list[Datagram]], wall: Any) -> None:
    async with station:  # the handlers and the tap, as `gcs-rv run`; no await: no tick runs
        for i, datagrams in enumerate(rounds):
            if wall is not None:
                wall.t = 1000.0 + i / RATE_HZ
            for peer, data in datagrams:
                link.on_data(peer, data)


def ours(
    rovers: int, beats: list[Datagram], rounds: list[list[Datagram]], path: Path, frozen: bool
) -> tuple[float, float, int]:
    """(process CPU s, event-loop thread CPU s, records written) for one fresh station."""
    wall = FrozenWall() if frozen else None
    link = Link(LinkConfig("udpin:0.0.0.0:14550", max_peers=1024), time.monotonic, time.time)
    link._transport = MemoryTransport()  # type: ignore[assignment]  # no socket in a bench
    cfg = StationConfig(root=1, profile=SIM, speedup=1.0, vehicle_clock=True)
    rec = open_recorder(path, metadata={"bench": "station_ingest"}, attachments={})
    station = Station(link, cfg, recorder=rec)
    if wall is not None:
        assert station.vehicle_clock is not None
        station.vehicle_clock.wall = wall
    for peer, data in beats:
        link.on_data(peer, data)
    t0, m0 = time.process_time(), time.thread_time()
    asyncio.run(_feed(station, link, rounds, wall))
    m1 = time.thread_time()
    rec.close()
    t1 = time.process_time()
    health = rec.health()
    assert health.ok, health.text()
    assert station.inbound.dropped == 0, station.inbound.drops
    lists = sum(i.lists for i in station.inbound.rovers.values())
    assert lists == rovers * len(rounds), (lists, rovers, len(rounds))
    return t1 - t0, m1 - m0, health.written


def bare(rounds: list[list[Datagram]]) -> float:
    mav = D.MAVLink(None)
    t0 = time.process_time()
    n = 0
    for datagrams in rounds:
        for _, data in datagrams:
            n += len(mav.parse_buffer(data) or ())
    t1 = time.process_time()
    assert n == sum(len(d) for d in rounds)
    return t1 - t0


def digest(path: Path) -> str:
    """A hash of the file's schemas, channels and messages (not its metadata: it holds the
    start time and versions)."""
    from mcap.reader import make_reader

    h = hashlib.sha256()
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema is not None:
                h.update(f"{schema.name}|{schema.encoding}|".encode() + schema.data)
            h.update(f"{channel.topic}|{channel.message_encoding}|{channel.metadata}|".encode())
            h.update(f"{message.log_time}|{message.publish_time}|{message.sequence}|".encode())
            h.update(message.data)
    return h.hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rovers", type=int, default=60)
    parser.add_argument("--degree", type=int, default=50, help="neighbours per list (mean)")
    parser.add_argument("--rounds", type=int, default=20, help="lists per rover")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--digest", action="store_true", help="hash a frozen-clock recording")
    args = parser.parse_args()
    beats = heartbeats(args.rovers)
    rounds = rounds_of_frames(args.rovers, args.degree, args.rounds, args.seed)
    pages = sum(len(d) for d in rounds)
    print(
        f"{args.rovers} rovers, {pages / (args.rovers * args.rounds):.1f} pages a list, "
        f"{pages} pages a repetition, {args.repeat} repetitions"
    )
    with tempfile.TemporaryDirectory() as tmp:
        if args.digest:
            path = Path(tmp) / "digest.mcap"
            ours(args.rovers, beats, rounds, path, frozen=True)
            print(f"digest of the recording (frozen wall clock): {digest(path)}")
        ours(args.rovers, beats, rounds, Path(tmp) / "warm.mcap", frozen=False)  # warm up
        rows = []
        for k in range(args.repeat):
            total_s, loop_s, written = ours(
                args.rovers, beats, rounds, Path(tmp) / f"run{k}.mcap", frozen=False
            )
            rows.append((total_s, loop_s, bare(rounds)))
    us = 1e6 / pages
    total = statistics.median(r[0] for r in rows) * us
    loop = statistics.median(r[1] for r in rows) * us
    base = statistics.median(r[2] for r in rows) * us
    ratios = [r[0] / r[2] for r in rows]
    print(f"records written a repetition: {written} ({written / pages:.2f} a page)")
    print(f"ours, whole process:    {total:7.1f} us/page")
    print(f"  event-loop thread:    {loop:7.1f} us/page")
    print(f"  recorder thread:      {total - loop:7.1f} us/page")
    print(f"bare pymavlink decode:  {base:7.1f} us/page")
    print(
        f"ratio ours/bare: {statistics.median(ratios):.1f}x "
        f"(repetitions: {', '.join(f'{r:.1f}' for r in ratios)})"
    )


if __name__ == "__main__":
    main()
