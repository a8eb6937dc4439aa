"""Recorder cost per message: our Recorder against a bare `mcap` Writer on the same messages.

Why this exists: the recorder sits beside the control loop; this measures what it costs over
the least one could do -- pymavlink's own JSON (`to_dict`) and `json.dumps` of each record,
written with a bare mcap Writer, one channel per topic, same chunk size and compression --
side by side in one run. The Recorder does more per message (a queue to its thread, the raw
frame beside the decoded one, schemas, per-tick tree/states/commands, Foxglove poses and
scenes for ground truth), so the ratio is the price of all of it. Also shown: what a call
costs the caller (the control loop's thread), which is all the loop ever pays.

The stream: 60 rovers for 20 s at 5 Hz control -- per rover per tick a neighbour list page,
ATTITUDE and VFR_HUD in, a velocity setpoint out, and the core's inputs; a HEARTBEAT a second;
one decision per tick and a ground-truth frame every other tick.

Run: .venv/bin/python bench/bench_log_recorder.py [--rovers N] [--seconds S] [--repeat R]
"""

from __future__ import annotations

import argparse
import io
import json
import math
import time
from typing import Any

from mcap.writer import Writer

from gcs_rv.log import open_recorder
from gcs_rv.protocol import NeighbourEntry, encode_neighbour_list, load_dialect

D = load_dialect()
Record = tuple[str, float, Any, Any]  # (method, t_s, a, b)


def stream(rovers: int, seconds: float, rate_hz: float = 5.0) -> list[Record]:
    codecs = {r: D.MAVLink(None, r, 1) for r in range(1, rovers + 1)}
    out: list[Record] = []
    for tick in range(int(seconds * rate_hz)):
        t = tick / rate_hz
        for r in range(1, rovers + 1):
            neighbours = [
                NeighbourEntry(n, 0.1 * n, -50.0 - n % 20, None, 0.9)
                for n in range(1, rovers + 1)
                if n != r and abs(n - r) <= 3
            ]
            for page in encode_neighbour_list(r, t, neighbours, list_seq=tick % 65536):
                page.pack(codecs[r])
                out.append(("mavlink", t, "in", page))
            for msg in (
                D.MAVLink_attitude_message(tick, 0.0, 0.0, 0.01 * r, 0.0, 0.0, 0.0),
                D.MAVLink_vfr_hud_message(0.0, 0.2, 90, 10, 0.0, 0.0),
            ):
                msg.pack(codecs[r])
                out.append(("mavlink", t, "in", msg))
            if tick % int(rate_hz) == 0:
                hb = D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3)
                hb.pack(codecs[r])
                out.append(("mavlink", t, "in", hb))
            nan = float("nan")
            sp = D.MAVLink_set_position_target_local_ned_message(
                0, r, 1, 8, 3559, nan, nan, nan, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            )
            out.append(("mavlink", t, "out", sp))
            report = {
                "rover_id": r,
                "t_s": t,
                "yaw_rad": 0.1,
                "neighbours": [
                    {
                        "rover_id": n.system_id,
                        "bearing_rad": n.bearing_rad,
                        "rssi_dbm": n.rssi_dbm,
                        "range_m": None,
                        "quality": 0.9,
                    }
                    for n in neighbours
                ],
            }
            out.append(("core_input", t, "report", report))
            tel = {"rover_id": r, "t_s": t, "ground_speed_m_s": 0.2, "yaw_rad": 0.1}
            out.append(("core_input", t, "telemetry", tel))
        out.append(("core_input", t, "step", {}))
        out.append(("step", t, decision(rovers, t, tick), None))
        if tick % 2 == 0:
            out.append(("truth", t, truth(rovers, t), None))
    return out


def decision(rovers: int, t: float, tick: int) -> dict[str, Any]:
    ids = [str(r) for r in range(2, rovers + 1)]
    return {
        "t_s": t,
        "root": 1,
        "parent": {k: max(int(k) - 1, 1) for k in ids},
        "unreachable": [],
        "states": {"1": "root"} | {k: "moving" for k in ids},
        "targets": {"1": None} | {k: max(int(k) - 1, 1) for k in ids},
        "commands": {k: [0.2, 0.01, False] for k in ids},
        "gathered": False,
        "rebuilt": tick % 50 == 0,
        "topology": None,
    }


def truth(rovers: int, t: float) -> dict[str, Any]:
    return {
        "t_s": t,
        "rovers": [
            {
                "id": r,
                "name": f"R{r}",
                "x_m": 10 * math.cos(r) + 0.01 * t,
                "y_m": 10 * math.sin(r),
                "yaw_rad": 0.1,
                "speed_m_s": 0.2,
                "powered": True,
                "mode": "GUIDED",
                "armed": True,
                "collisions": 0,
                "path_m": 0.2 * t,
            }
            for r in range(1, rovers + 1)
        ],
        "obstacles": [{"circle": [5.0, 5.0, 1.0], "blocks_los": True}],
        "links": [
            {"a": r, "b": r + 1, "distance_m": 3.0, "rssi_dbm": -60.0, "los": True}
            for r in range(1, rovers)
        ],
    }


def bare(records: list[Record]) -> float:
    """The least: one channel per topic, pymavlink's to_dict, json.dumps, add_message."""
    t0 = time.perf_counter()
    w = Writer(io.BytesIO())
    w.start()
    sid = w.register_schema("any", "jsonschema", b"{}")
    channels: dict[str, int] = {}
    for method, t_s, a, b in records:
        if method == "mavlink":
            topic, obj = f"/mavlink/{a}/{b.get_type()}", b.to_dict()
        elif method == "core_input":
            topic, obj = "/core/input", {"kind": a, "t_s": t_s, "payload": b}
        else:
            topic, obj = f"/{method}", a
        cid = channels.get(topic)
        if cid is None:
            cid = channels[topic] = w.register_channel(topic, "json", sid)
        t_ns = round(t_s * 1e9)
        w.add_message(cid, t_ns, json.dumps(obj).encode(), t_ns)
    w.finish()  # type: ignore[no-untyped-call]
    return time.perf_counter() - t0


def ours(records: list[Record]) -> tuple[float, float, int]:
    """(total seconds until closed, seconds spent in the caller's calls, records dropped)."""
    t0 = time.perf_counter()
    rec = open_recorder(io.BytesIO(), metadata={}, attachments={}, queue_size=len(records) + 10)
    calls = 0.0
    for method, t_s, a, b in records:
        c0 = time.perf_counter()
        if method == "mavlink":
            rec.mavlink(t_s, a, b)
        elif method == "core_input":
            rec.core_input(t_s, a, b)
        elif method == "step":
            rec.step(t_s, a)
        else:
            rec.truth(t_s, a)
        calls += time.perf_counter() - c0
    rec.close()
    return time.perf_counter() - t0, calls, rec.health().dropped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rovers", type=int, default=60)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    records = stream(args.rovers, args.seconds)
    n = len(records)
    print(f"{n} records ({args.rovers} rovers, {args.seconds:g} s at 5 Hz), best of {args.repeat}")
    t_bare = min(bare(records) for _ in range(args.repeat))
    results = [ours(records) for _ in range(args.repeat)]
    t_ours, t_calls, dropped = min(results)
    print(f"bare mcap Writer      {t_bare / n * 1e6:7.2f} us/record  ({n / t_bare:9.0f} /s)")
    print(f"Recorder, end to end  {t_ours / n * 1e6:7.2f} us/record  ({n / t_ours:9.0f} /s)")
    print(f"Recorder, caller side {t_calls / n * 1e6:7.2f} us/record  (what the loop pays)")
    print(
        f"ratio end to end / bare: {t_ours / t_bare:.2f}x   caller / bare: {t_calls / t_bare:.2f}x"
    )
    print(f"dropped: {dropped}")


if __name__ == "__main__":
    main()
