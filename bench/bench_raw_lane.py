"""The raw lane for neighbour lists at 1000 rovers, priced part by part (issue 8).

Why this exists: it began as a design study (docs/benchmarks.md, "Station scale", third
round) that priced a sketch of the lane before it was built. The lane is built now
(gcs_rv/link/codec.py `feed(raw=...)`, gcs_rv/protocol/neighbour_raw.py, gcs_rv/station/
lane.py, `Topology.add_block`), and this times its real parts on the tick bench's frames
(one GCSRV_NEIGHBOUR_LIST per rover, 1000 rovers, degree ~6), against the per-message way:

- messages: `PeerCodec.feed` (fast codec, validator) + `decode_page_columns`, per frame;
- the lane's per-frame part in the codec: framing, CRC by fastcrc, the validator's checks on
  the payload (`check_payload`), the payload kept;
- the lane's batch: `decode_payloads` (the joined payloads under one structured dtype, the
  conversions as arrays) and the screening (`lane.first_faults`).

What the link and the station still do per frame besides (conflicts, routes, the registry,
the source and trust checks, the assembler's bookkeeping, the handover to the core) is in
bench_station_tick.py's "receive" figure, not here. CPU time, best of 7.

Run: .venv/bin/python bench/bench_raw_lane.py [--rovers N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from bench_station_tick import D, Fleet, StationTick, neighbour_lists

from gcs_rv.link import PeerCodec
from gcs_rv.protocol import neighbour_list
from gcs_rv.protocol.neighbour_raw import check_payload, decode_payloads, page_columns
from gcs_rv.station.collector import tune_collector
from gcs_rv.station.lane import first_faults

LANE = {
    neighbour_list.MSG_ID: (
        bytes([D.MAVLink_gcsrv_neighbour_list_message.crc_extra]),
        check_payload,
    )
}


def messages(frames: list[bytes]) -> int:
    codec = PeerCodec(D, 1, 191, datagram=True)
    n = 0
    for f in frames:
        for msg in codec.feed(f):
            neighbour_list.decode_page_columns(msg)
            n += 1
    return n


def lane_frames(frames: list[bytes]) -> list[Any]:
    codec = PeerCodec(D, 1, 191, datagram=True)
    kept = []
    for f in frames:
        kept += codec.feed(f, LANE)
    return [payload for *_, payload in kept]


def lane_batch(payloads: list[Any]) -> Any:
    pages = decode_payloads(payloads)
    return first_faults(pages, np.arange(len(payloads)))


def best_us(fn: Callable[[], Any], per: int, rounds: int = 7) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return 1e6 * min(times) / per


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rovers", type=int, default=1000)
    args = parser.parse_args()
    n = args.rovers
    tune_collector()
    fleet = Fleet.random(n, 1)
    station = StationTick(n)
    frames = [
        d for _, _, d in station.frames(neighbour_lists(fleet, np.random.default_rng(2), None), 1)
    ]
    payloads = lane_frames(frames)
    assert len(payloads) == len(frames) and messages(frames) == len(frames)
    pages = decode_payloads(payloads)
    codec = PeerCodec(D, 1, 191, datagram=True)
    for i, f in enumerate(frames):  # the lane decodes as the decoder does
        (msg,) = codec.feed(f)
        assert page_columns(pages, i) == neighbour_list.decode_page_columns(msg)
    assert lane_batch(payloads) == [None] * len(frames)
    print(
        f"{len(frames)} lists ({int(pages.counts.sum())} entries); CPU us per list, best of 7; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    now = best_us(lambda: messages(frames), len(frames))
    per_frame = best_us(lambda: lane_frames(frames), len(frames))
    batch = best_us(lambda: lane_batch(payloads), len(frames))
    print(f"  messages: PeerCodec.feed + decode_page_columns     {now:6.2f}")
    print(f"  lane, per frame: PeerCodec.feed(raw=...)            {per_frame:6.2f}")
    print(f"  lane, batch: decode_payloads + first_faults         {batch:6.2f}")
    print(f"  messages / lane: {now / (per_frame + batch):.1f}x")


if __name__ == "__main__":
    main()
