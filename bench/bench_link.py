"""The link's per-frame cost: pymavlink's decode and pack against the fast codec, side by side.

Why this exists: at 1000 rovers the station's tick decodes one GCSRV_NEIGHBOUR_LIST frame
(264 bytes) and packs one SET_POSITION_TARGET_LOCAL_NED per rover (bench_station_tick.py),
and pymavlink's generic `decode` and `pack` were most of the link's share of it. This
measures, on the same frames in one run, per frame: pymavlink's `MAVLink.decode` against
`gcs_rv.protocol.fastcodec.FastDecoder`, and `PeerCodec.feed` with either decoder (framing,
validators and counters included); per command: building the pymavlink message and packing
it (`PeerCodec.pack(outbound.velocity_setpoint(...))`) against `PeerCodec.pack_payload` of
`outbound.velocity_payload(...)`, and `Link.send_velocity` on either path (an in-memory
transport, no socket). A second set of frames is the mixed telemetry of
bench_link_decode.py (heartbeat, attitude, VFR_HUD, SYS_STATUS, position, our dialect).

Times are this process's CPU time (time.process_time), best of R, the two sides of every
row alternating repetition by repetition; the ratio is pymavlink's time over ours. The
garbage collector runs as in the station (`tune_collector`, after the frames are built):
with CPython's default threshold the young collections set off by the message objects
added 1-1.5 us a command to either side of the pack rows in a first version of this bench.

Run: .venv/bin/python bench/bench_link.py [--frames N] [--repeat R]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable, Hashable
from typing import Any

from gcs_rv import protocol as p
from gcs_rv.link import Link, LinkConfig, PeerCodec, outbound
from gcs_rv.protocol.fastcodec import FastDecoder
from gcs_rv.station.collector import tune_collector

D = p.load_dialect()


def neighbour_lists(n: int) -> list[bytes]:
    """n one-page neighbour lists of 6 neighbours, one per rover as the tick bench has them,
    each packed by its rover's own codec."""
    frames = []
    for i in range(n):
        rover = 1 + i % 250
        entries = [
            p.NeighbourEntry(
                1 + (rover + k) % 250, math.radians(25.0 * k - 60), -48.0 - 3 * k, 1.0 + k, 0.9
            )
            for k in range(6)
        ]
        msg = p.encode_neighbour_list(rover, i / 10.0, entries, list_seq=i, yaw_rad=0.3)[0]
        frames.append(PeerCodec(D, rover, 191, datagram=True).pack(msg))
    return frames


def telemetry(n: int) -> list[bytes]:
    """n frames of what an ArduPilot rover streams (plus our obstacle state), 10 rovers."""
    codecs = [PeerCodec(D, r, 1, datagram=True) for r in range(1, 11)]
    kinds: list[Callable[[int, int], Any]] = [
        lambda r, i: D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3),
        lambda r, i: D.MAVLink_attitude_message(i, 0.01, -0.02, 1.5, 0.0, 0.0, 0.1),
        lambda r, i: D.MAVLink_vfr_hud_message(0.0, 0.4, 90, 10, 0.0, 0.0),
        lambda r, i: D.MAVLink_sys_status_message(0, 0, 0, 500, 12400, -1, 80, 0, 0, 0, 0, 0, 0),
        lambda r, i: D.MAVLink_global_position_int_message(
            i, 473977420, 85455940, 488000, 0, 10, 20, 0, 9000
        ),
        lambda r, i: p.encode_obstacle_state(p.ObstacleState(r, i / 10.0, True, 0.3, 2.5, -0.4)),
        lambda r, i: D.MAVLink_statustext_message(6, b"target not received last 3secs"),
    ]
    return [codecs[i % 10].pack(kinds[(i // 10) % len(kinds)](1 + i % 10, i)) for i in range(n)]


def best_of(repeat: int, runs: list[Callable[[], object]]) -> list[float]:
    times: list[list[float]] = [[] for _ in runs]
    for _ in range(repeat):
        for k, run in enumerate(runs):
            t0 = time.process_time()
            run()
            times[k].append(time.process_time() - t0)
    return [min(t) for t in times]


def decode_all(decode: Callable[[bytearray], Any], frames: list[bytearray]) -> Callable[[], None]:
    def run() -> None:
        for frame in frames:
            decode(frame)

    return run


def feed_all(fast: bool, frames: list[bytes]) -> Callable[[], None]:
    def run() -> None:
        codec = PeerCodec(D, 255, 190, datagram=True, fast_decode=fast)
        feed = codec.feed
        for frame in frames:
            feed(frame)
        assert codec.counters.frames_ok == len(frames) and not codec.counters.rejected

    return run


COMMANDS = [
    (1 + i % 250, 0.5 * math.cos(i), 0.5 * math.sin(i), 1000 + 100 * i) for i in range(1000)
]


def pack_pymavlink() -> None:
    codec, setpoint = PeerCodec(D, 255, 190, datagram=True), outbound.velocity_setpoint
    for system_id, vx, vy, t_ms in COMMANDS:
        codec.pack(setpoint(system_id, vx, vy, time_boot_ms=t_ms))


def pack_fast() -> None:
    codec, payload = PeerCodec(D, 255, 190, datagram=True), outbound.velocity_payload
    packer = outbound.velocity_packer()
    for system_id, vx, vy, t_ms in COMMANDS:
        codec.pack_payload(packer, payload(system_id, vx, vy, time_boot_ms=t_ms))


class MemoryTransport:
    datagram = True

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []

    def write(self, peer: Hashable, data: bytes) -> bool:
        return True


def send_all(fast: bool) -> Callable[[], None]:
    t_s = [0.0]
    link = Link(LinkConfig("udpin:0.0.0.0:14550", max_peers=256), lambda: t_s[0], time.time)
    link._transport = MemoryTransport()  # type: ignore[assignment]  # no socket here
    for rover in range(1, 251):  # every rover behind its own address, as in the tick bench
        link.on_data(
            ("10.0.0.1", 20000 + rover),
            PeerCodec(D, rover, 1, datagram=True).pack(
                D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3)
            ),
        )
    if not fast:
        link._velocity_packer = None

    def run() -> None:
        send = link.send_velocity
        for system_id, vx, vy, t_ms in COMMANDS:
            t_s[0] = t_ms / 1000
            assert send(system_id, vx, vy) == 1

    return run


def repeated(run: Callable[[], None], times: int) -> Callable[[], None]:
    def again() -> None:
        for _ in range(times):
            run()

    return again


def row(label: str, unit: str, n: int, slow_s: float, fast_s: float) -> None:
    print(
        f"{label:44s} pymavlink {slow_s / n * 1e6:6.2f} us   fast {fast_s / n * 1e6:6.2f} us"
        f"   ratio {slow_s / fast_s:5.2f}x  (per {unit})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20_000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    sets = (
        ("GCSRV_NEIGHBOUR_LIST", neighbour_lists(args.frames)),
        ("mixed telemetry", telemetry(args.frames)),
    )
    tune_collector()
    for name, frames in sets:
        sizes = sorted({len(f) for f in frames})
        print(f"{name}: {len(frames)} frames, {sizes[0]}-{sizes[-1]} bytes")
        buffers = [bytearray(f) for f in frames]
        slow_decode = D.MAVLink(None).decode
        fast_decode = FastDecoder(D, slow_decode)
        for frame in buffers[:500]:  # the very same objects, before anything is timed
            a, b = slow_decode(frame), fast_decode(frame)
            assert vars(a._header) == vars(b._header) and a.to_dict() == b.to_dict()
        t_slow, t_fast = best_of(
            args.repeat, [decode_all(slow_decode, buffers), decode_all(fast_decode, buffers)]
        )
        row("  MAVLink.decode vs FastDecoder", "frame", len(frames), t_slow, t_fast)
        t_slow, t_fast = best_of(args.repeat, [feed_all(False, frames), feed_all(True, frames)])
        row("  PeerCodec.feed (one frame a datagram)", "frame", len(frames), t_slow, t_fast)
    n = len(COMMANDS)
    print(f"SET_POSITION_TARGET_LOCAL_NED: {n} commands to 250 rovers")
    reps = max(1, args.frames // n)
    slow_send, fast_send = send_all(False), send_all(True)
    for label, slow, fast in (
        ("  message + PeerCodec.pack vs pack_payload", pack_pymavlink, pack_fast),
        ("  Link.send_velocity", slow_send, fast_send),
    ):
        t_slow, t_fast = best_of(args.repeat, [repeated(slow, reps), repeated(fast, reps)])
        row(label, "command", n * reps, t_slow, t_fast)
    print(
        f"CPU time, best of {args.repeat}; load average {os.getloadavg()[0]:.1f} on 2 cores;"
        " garbage collector tuned (tune_collector)"
    )


if __name__ == "__main__":
    main()
