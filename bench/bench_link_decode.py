"""Decode throughput: our link layer against bare pymavlink on the same recorded stream.

Why this exists: the link layer frames and resynchronises the stream itself, checks dialect
fields and feeds the vehicle registry; this measures what that costs over pymavlink's own
`parse_buffer`, side by side in one run (goal: at most 1.5x). The stream is 100,000 mixed
frames from 10 rovers (their telemetry and our dialect messages), recorded once in memory
and fed to both in the same chunks: one frame per datagram (UDP) and 4 KiB reads (TCP).
"ours" is the codec and the vehicle registry; "Link.on_data" is everything a received chunk
goes through in a program (codec, source check, routes, registry, dispatch), without sockets.

Times are this process's CPU time, best of R, and the repetitions of bare and ours alternate:
on the shared 2-core machine wall time, taken for one side after the other, swung the stream
ratio from 0.97x to 1.89x between two runs of the same code (a burst of other work landing on
one side only).

Run: .venv/bin/python bench/bench_link_decode.py [--frames N] [--repeat R]
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import time
from collections.abc import Callable, Hashable
from typing import Any

from gcs_rv import protocol as p
from gcs_rv.link import Link, LinkConfig, PeerCodec, VehicleRegistry

ROVERS = 10


def telemetry(d: Any, rover: int, i: int) -> Any:
    """The i-th message of a rover's stream, cycling through what the station receives."""
    kind = i % 8
    if kind == 0:
        return d.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3)
    if kind == 1:
        return d.MAVLink_attitude_message(i, 0.01, -0.02, 1.5, 0.0, 0.0, 0.1)
    if kind == 2:
        return d.MAVLink_vfr_hud_message(0.0, 0.4, 90, 10, 0.0, 0.0)
    if kind == 3:
        return d.MAVLink_sys_status_message(0, 0, 0, 500, 12400, -1, 80, 0, 0, 0, 0, 0, 0)
    if kind == 4:
        return d.MAVLink_global_position_int_message(
            i, 473977420, 85455940, 488000, 0, 10, 20, 0, 9000
        )
    if kind == 5:
        entries = [
            p.NeighbourEntry(
                1 + (rover + k) % 10,
                math.radians(20.0 * k),
                -50.0 - k,
                None if k % 2 else 3.0 + k,
                0.8,
            )
            for k in range(5)
        ]
        return p.encode_neighbour_list(rover, i / 10.0, entries, list_seq=i)[0]
    if kind == 6:
        return p.encode_obstacle_state(p.ObstacleState(rover, i / 10.0, True, 0.3, 2.5, -0.4))
    return p.encode_rendezvous_status(
        p.RendezvousStatus(rover, i / 10.0, p.RendezvousState.TRACKING, 1, 1, 1, 1)
    )


def record(n_frames: int) -> list[bytes]:
    """n_frames frames, round-robin over the rovers, each rover with its own sequence."""
    d = p.load_dialect()
    packers = [PeerCodec(d, r, 1, datagram=True) for r in range(1, ROVERS + 1)]
    return [
        packers[i % ROVERS].pack(telemetry(d, 1 + i % ROVERS, i // ROVERS)) for i in range(n_frames)
    ]


def chunked(frames: list[bytes], size: int) -> list[bytes]:
    stream = b"".join(frames)
    return [stream[i : i + size] for i in range(0, len(stream), size)]


def bare(chunks: list[bytes]) -> int:
    mav = p.load_dialect().MAVLink(None)
    n = 0
    for chunk in chunks:
        msgs = mav.parse_buffer(chunk)
        if msgs:
            n += len(msgs)
    return n


def ours(chunks: list[bytes], datagram: bool) -> int:
    codec = PeerCodec(p.load_dialect(), 255, 190, datagram=datagram)
    registry = VehicleRegistry()
    observe = registry.observe
    n = 0
    for chunk in chunks:
        now_s = time.monotonic()
        for msg in codec.feed(chunk):
            observe(msg, now_s)
            n += 1
    assert not codec.counters.rejected
    return n


class MemoryTransport:
    """The link's transport without sockets (nothing is sent in this bench)."""

    def __init__(self, datagram: bool) -> None:
        self.datagram = datagram
        self.fixed_peers: list[Hashable] = []

    def write(self, peer: Hashable, data: bytes) -> bool:
        return True


def via_link(chunks: list[bytes], datagram: bool) -> int:
    link = Link(LinkConfig("udpin:0.0.0.0:14550"), time.monotonic, time.time)
    link._transport = MemoryTransport(datagram)  # type: ignore[assignment]  # no socket here
    on_data, peer = link.on_data, ("127.0.0.1", 14551)
    for chunk in chunks:
        on_data(peer, chunk)
    (counters,) = link.peer_counters().values()
    assert not counters.rejected
    return counters.frames_ok


def best_of(repeat: int, runs: list[Callable[[], int]]) -> list[tuple[float, int]]:
    """(best CPU time, messages) of each run, the runs alternating repetition by repetition."""
    times: list[list[float]] = [[] for _ in runs]
    counts = [0] * len(runs)
    for _ in range(repeat):
        for k, run in enumerate(runs):
            t0 = time.process_time()
            counts[k] = run()
            times[k].append(time.process_time() - t0)
    return [(min(t), n) for t, n in zip(times, counts, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    frames = record(args.frames)
    print(f"{len(frames)} frames, {sum(map(len, frames))} bytes, {ROVERS} rovers")
    for label, chunks, datagram in (
        ("datagrams (1 frame each)", frames, True),
        ("stream (4 KiB reads)", chunked(frames, 4096), False),
    ):
        (t_bare, n_bare), (t_ours, n_ours), (t_link, n_link) = best_of(
            args.repeat,
            [
                functools.partial(bare, chunks),
                functools.partial(ours, chunks, datagram),
                functools.partial(via_link, chunks, datagram),
            ],
        )
        assert n_bare == n_ours == n_link == len(frames), (n_bare, n_ours, n_link)
        print(
            f"{label:26s} pymavlink parse_buffer {len(frames) / t_bare:7.0f} msg/s   "
            f"ours (codec + registry) {len(frames) / t_ours:7.0f} msg/s   "
            f"ratio ours/bare = {t_ours / t_bare:.2f}x   "
            f"Link.on_data {len(frames) / t_link:7.0f} msg/s ({t_link / t_bare:.2f}x)"
        )
    print(f"CPU time, best of {args.repeat}; load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
