"""What a raw lane for neighbour lists would cost at 1000 rovers: a design study.

Why this exists: after the third round (docs/benchmarks.md, "Station scale") the receive path is
about half of a station tick at 1000 rovers, and most of it is per-list Python: the fast codec's
message object, `decode_page_columns`, the topology's packing. The plan written there is a raw
lane: the link keeps a list's frame as bytes (header and CRC checked per frame), and the
station decodes the whole tick's lists at once with numpy. This prices that plan before it is
built, on the bench's own frames (one GCSRV_NEIGHBOUR_LIST per rover, 1000 rovers, degree ~6):

- now: `PeerCodec.feed` (fast codec, validator) + `decode_page_columns`, per frame;
- the lane's per-frame part: header checks, CRC by fastcrc, the payload kept;
- the lane's batch: the payloads joined, one structured dtype over them, the validator's checks,
  the unit conversions and the screening (self-listing, duplicates, RSSI) as array operations;
  then either the arrays alone, or each list's columns cut out as Python lists (what
  `Topology.add_columns` takes today).

The batch here is a sketch, not the product: it checks what the validator and the screening
check, but it does not name the first fault of a list, count drops by reason, assemble pages or
feed the registry. CPU time, best of 7.

Run: .venv/bin/python bench/bench_raw_lane.py [--rovers N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import fastcrc
import numpy as np
from bench_station_tick import D, Fleet, StationTick, neighbour_lists

from gcs_rv.link import PeerCodec
from gcs_rv.protocol import neighbour_list
from gcs_rv.station.collector import tune_collector

PAYLOAD = np.dtype(  # GCSRV_NEIGHBOUR_LIST's payload, in wire order (fields sorted by size)
    [
        ("time_boot_ms", "<u4"),
        ("list_seq", "<u2"),
        ("bearing", "<i2", 30),
        ("rssi", "<i2", 30),
        ("distance", "<u2", 30),
        ("rover_id", "u1"),
        ("page", "u1"),
        ("page_count", "u1"),
        ("count", "u1"),
        ("neighbour_id", "u1", 30),
        ("quality", "u1", 30),
        ("yaw", "<i2"),
    ]
)
ZEROS = bytes(PAYLOAD.itemsize)
CRC_EXTRA = bytes([D.MAVLink_gcsrv_neighbour_list_message.crc_extra])
MCRF4XX = fastcrc.crc16.mcrf4xx


def keep_frames(frames: list[bytes]) -> list[bytes]:
    """The lane's per-frame part: an unsigned MAVLink 2 list whose CRC holds -> its payload."""
    kept = []
    for f in frames:
        if f[0] != 0xFD or f[2] or (f[7] | f[8] << 8 | f[9] << 16) != neighbour_list.MSG_ID:
            continue
        n = f[1]
        if MCRF4XX(f[1 : 10 + n] + CRC_EXTRA) != f[10 + n] | f[11 + n] << 8:
            continue
        kept.append(f[10 : 10 + n])
    return kept


def decode_batch(payloads: list[bytes], hand_off: bool) -> Any:
    """The lane's batch: every list of the tick at once (see the module docstring)."""
    a = np.frombuffer(b"".join(p + ZEROS[len(p) :] for p in payloads), PAYLOAD)
    count = a["count"].astype(np.int64)
    valid = np.arange(30)[None, :] < count[:, None]
    ids, cdeg = a["neighbour_id"], a["bearing"]
    ok = (count <= 30) & (a["page"] < a["page_count"])
    ok &= (a["rover_id"] >= 1) & (a["rover_id"] <= 250)
    ok &= ~(valid & ((ids < 1) | (ids > 250))).any(1)
    ok &= ~(valid & ((cdeg < -18000) | (cdeg > 18000))).any(1)
    ok &= ~(valid & (a["quality"] > 100)).any(1)
    bearing = np.where(np.abs(cdeg) == 18000, np.pi, cdeg * (np.pi / 18000.0))
    rssi = a["rssi"] / 100.0
    distance = np.where(a["distance"] == 0xFFFF, np.nan, a["distance"] / 100.0)
    quality = a["quality"] / 100.0
    m = max(int(count.max()), 1)
    listed = np.where(valid[:, :m], ids[:, :m].astype(np.int64), 0)
    ok &= ~(valid[:, :m] & (listed == a["rover_id"][:, None])).any(1)
    distinct = np.sort(np.where(valid[:, :m], listed, -np.arange(1, m + 1)[None, :]), 1)
    ok &= ~(distinct[:, 1:] == distinct[:, :-1]).any(1)
    ok &= ~(valid & ((rssi < -130.0) | (rssi > 30.0))).any(1)
    if not hand_off:
        return ok, bearing, rssi, distance, quality
    keep = valid & ok[:, None]
    columns = [x[keep].tolist() for x in (ids, bearing, rssi, distance, quality)]
    out, start = [], 0
    for passed, end in zip(ok.tolist(), np.cumsum(np.where(ok, count, 0)).tolist(), strict=True):
        if passed:  # (an empty list passes too: it says the rover senses no one)
            out.append(tuple(c[start:end] for c in columns))
        start = end
    return out


def now_path(frames: list[bytes]) -> int:
    codec = PeerCodec(D, 1, 191, datagram=True)
    n = 0
    for f in frames:
        for msg in codec.feed(f):
            neighbour_list.decode_page_columns(msg)
            n += 1
    return n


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
    payloads = keep_frames(frames)
    assert len(payloads) == len(frames) and now_path(frames) == len(frames)
    lists = decode_batch(payloads, hand_off=True)
    codec = PeerCodec(D, 1, 191, datagram=True)
    for f, got in zip(frames, lists, strict=True):  # the sketch converts as the decoder does
        (msg,) = codec.feed(f)
        c = neighbour_list.decode_page_columns(msg)
        ranges = tuple(None if r != r else r for r in got[3])
        want = (c.system_ids, c.bearings_rad, c.rssis_dbm, c.ranges_m, c.qualities)
        assert (tuple(got[0]), *map(tuple, got[1:3]), ranges, tuple(got[4])) == want
    entries = sum(len(c[0]) for c in lists)
    print(
        f"{len(frames)} lists ({entries} entries, {len(lists)} passed); CPU us per list, "
        f"best of 7; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    now = best_us(lambda: now_path(frames), len(frames))
    per_frame = best_us(lambda: keep_frames(frames), len(frames))
    arrays = best_us(lambda: decode_batch(payloads, hand_off=False), len(frames))
    columns = best_us(lambda: decode_batch(payloads, hand_off=True), len(frames))
    print(f"  now: PeerCodec.feed + decode_page_columns          {now:6.2f}")
    print(f"  lane, per frame: header, CRC, payload kept         {per_frame:6.2f}")
    print(f"  lane, batch to arrays                              {arrays:6.2f}")
    print(f"  lane, batch to each list's columns                 {columns:6.2f}")
    print(
        f"  now / lane: {now / (per_frame + arrays):.1f}x (arrays), "
        f"{now / (per_frame + columns):.1f}x (columns)"
    )


if __name__ == "__main__":
    main()
