"""The station's receive at 1000 rovers, with its caches warm, emptied, and shared (issue 8).

Why this exists: bench_station_tick.py's % core at 1000 rovers moved by a quarter from one run
to the next with the same code and input, and the bare pymavlink decode timed beside it moved
less (docs/benchmarks.md, eleventh and twelfth rounds). This times one part of the tick, the
link's receive of one tick's neighbour lists (`Link.on_data` of the tick bench's 1000 frames,
into the raw lane), in three conditions, side by side in one run:

- warm: the same frames again and again, nothing else in between;
- emptied: `--flush-mb` MB written before each pass (more than the 32 MB L3 of the machine
  this was written on), so each rover's state is read from memory, as after a tick's other
  work;
- shared: a second process rewrites `--flush-mb` MB over and over on another core for as long
  as the shared passes take (bounded: it stops when told, or after `--neighbour-s`).

Beside it, "checks only": the frame's own CRC and the page rule (`check_payload`), C code over
the frame's bytes, which reads no rover's state. If the receive moves with its caches and the
checks do not, what moves is the reading of per-rover state (the peer, its codec, its source
record, its registry track, the station's keeper). CPU time of this process, best and median
of `--passes` passes.

Run: .venv/bin/python bench/bench_receive_caches.py [--passes K] [--flush-mb MB]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import time
from collections.abc import Callable
from multiprocessing.synchronize import Event as EventType

import numpy as np
from bench_station_tick import D, Fleet, StationTick, neighbour_lists

from gcs_rv.protocol import neighbour_list
from gcs_rv.protocol.neighbour_raw import check_payload

ROVERS = 1000


def rewrite(mb: int, stop: EventType, limit_s: float) -> None:
    """The neighbour: rewrite `mb` MB until `stop` is set or `limit_s` has passed."""
    block = np.zeros((mb << 20) // 8)
    end = time.monotonic() + limit_s
    while not stop.is_set() and time.monotonic() < end:
        block += 1.0


def timed(work: Callable[[], None], passes: int, before: Callable[[], None]) -> list[float]:
    """CPU ms of each of `passes` calls of `work`, `before` run (untimed) ahead of each."""
    out = []
    for _ in range(passes):
        before()
        t0 = time.process_time()
        work()
        out.append(1000.0 * (time.process_time() - t0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=15, help="passes per condition (default 15)")
    ap.add_argument("--flush-mb", type=int, default=64, help="MB written to empty the caches")
    ap.add_argument("--neighbour-s", type=float, default=120.0, help="the neighbour's limit")
    args = ap.parse_args()
    if args.passes < 1 or args.flush_mb < 1 or args.neighbour_s <= 0:
        ap.error("--passes, --flush-mb and --neighbour-s must be positive")

    station = StationTick(ROVERS, True)
    fleet = Fleet.random(ROVERS, 1)
    datagrams = station.frames(neighbour_lists(fleet, np.random.default_rng(2), None), seq=1)
    links, inbounds = station.links, station.inbounds
    crc = station.companions[1]._crc
    extra = bytes([D.mavlink_map[neighbour_list.MSG_ID].crc_extra])
    junk = np.zeros((args.flush_mb << 20) // 8)

    def receive() -> None:
        for k, peer, data in datagrams:
            links[k].on_data(peer, data)

    def checks() -> None:
        for _, _, data in datagrams:
            body = len(data) - 2
            crc(data[1:body] + extra, 0xFFFF)
            check_payload(data[10:body])

    def settle(flush: bool) -> Callable[[], None]:
        """What runs, untimed, before each pass: the last pass's pages let go (kept for a
        drain that does not come here), then, if `flush`, the caches emptied."""

        def before() -> None:
            for inbound in inbounds:
                inbound._kept.clear()
            if flush:
                junk[:] += 1.0

        return before

    def measure(label: str, flush: bool) -> tuple[str, list[float], list[float]]:
        before = settle(flush)
        return label, timed(receive, args.passes, before), timed(checks, 5, before)

    receive()  # the first pass sets up what every later one finds
    rows = [measure("alone, warm", False), measure("alone, emptied", True)]
    stop = mp.Event()
    neighbour = mp.Process(target=rewrite, args=(args.flush_mb, stop, args.neighbour_s))
    neighbour.start()
    try:
        time.sleep(1.0)  # under way
        rows += [measure("shared, warm", False), measure("shared, emptied", True)]
    finally:
        stop.set()
        neighbour.join()

    print(
        f"one tick's receive: Link.on_data of {len(datagrams)} neighbour-list frames "
        f"(mean {sum(len(d) for _, _, d in datagrams) / len(datagrams):.0f} bytes), CPU ms; "
        f"emptied: {args.flush_mb} MB written before each pass; shared: another process "
        f"rewriting {args.flush_mb} MB meanwhile; {os.cpu_count()} cores"
    )
    print(f"{'condition':18} {'receive best':>12} {'median':>7} {'x warm':>7} {'checks':>7}")
    warm = min(rows[0][1])
    for label, ours, only in rows:
        best = min(ours)
        print(
            f"{label:18} {best:12.2f} {statistics.median(ours):7.2f} {best / warm:6.2f}x "
            f"{min(only):7.2f}"
        )


if __name__ == "__main__":
    main()
