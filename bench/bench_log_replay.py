"""Replay speed of a 60-rover, 10-minute run, as multiples of real time.

Why this exists: the replay must keep up at x100 and seek at once on the paper's largest run.
A run is synthesised through the real Recorder into a temporary file (60 rovers converging on
rover 1 at 0.5 m/s: ground truth at 10 Hz, decisions at 5 Hz, each rover's neighbour report
at 2 Hz, velocity setpoints and VFR_HUD at 5 Hz, topology and events now and then), then:
  - load: reading the file into the replay's timeline (what `gcs-rv replay` does first);
  - play: a snapshot and every view of the TUI (vehicle rows, tree, topology drawing, events)
    for each 0.1 s of log time (x1 at 10 frames a second; at x100 a frame is 10 s of log
    apart, and any speed keeps up at 10 frames a second while a frame takes under 100 ms);
  - seek: snapshots at random times.
Each is printed as seconds and as multiples of the run's 600 s.

Run: .venv/bin/python bench/bench_log_replay.py [--rovers N] [--minutes M]
"""

from __future__ import annotations

import argparse
import math
import random
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from gcs_rv.log import open_recorder
from gcs_rv.log.timeline import load
from gcs_rv.log.views import event_text, topology_text, tree_text, vehicle_rows
from gcs_rv.protocol import load_dialect

D = load_dialect()


def positions(rovers: int, t: float) -> dict[int, tuple[float, float]]:
    out = {}
    for r in range(1, rovers + 1):
        a, d0 = 2.4 * r, 0.0 if r == 1 else 5.0 + 0.7 * r
        d = max(d0 - 0.5 * t, 0.3 if r > 1 else 0.0)
        out[r] = (d * math.cos(a), d * math.sin(a))
    return out


def close_pairs(pos: dict[int, tuple[float, float]], range_m: float) -> list[tuple[int, int]]:
    ids = sorted(pos)
    xy = np.array([pos[r] for r in ids])
    d = np.hypot(*(xy[None, :, :] - xy[:, None, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(d < range_m, k=1))
    return [(ids[a], ids[b]) for a, b in zip(i.tolist(), j.tolist(), strict=True)]


def synthesise(path: Path, rovers: int, seconds: float) -> int:
    hud = D.MAVLink_vfr_hud_message(0.0, 0.5, 90, 10, 0.0, 0.0)
    hud.pack(D.MAVLink(None, 2, 1))
    nan = float("nan")
    with open_recorder(path, metadata={"root": "1"}, attachments={}, queue_size=10**6) as rec:
        for tick in range(int(seconds * 10)):
            t = tick / 10
            pos = positions(rovers, t)
            edges = close_pairs(pos, 5.0)
            parent = {r: 1 if math.dist(pos[r], pos[1]) < 5 else max(r - 7, 1) for r in pos}
            rec.truth(t, truth(t, pos, edges))
            if tick % 5 == 0:
                for r in pos:
                    rec.core_input(t, "report", report(r, t, pos, edges))
            if tick % 2 == 0:
                rec.core_input(t, "step", {})
                rec.step(t, decision(t, pos, parent, edges, tick % 100 == 0))
                for r in range(2, rovers + 1):
                    rec.mavlink(t, "in", hud)
                    sp = D.MAVLink_set_position_target_local_ned_message(
                        0, r, 1, 8, 3559, nan, nan, nan, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                    )
                    rec.mavlink(t, "out", sp)
            if tick % 37 == 0:
                rec.event(
                    t,
                    {
                        "t_s": t,
                        "kind": "retargeted",
                        "rover_id": 1 + tick % rovers,
                        "other_id": 1,
                        "detail": "synthetic",
                        "warning": False,
                    },
                )
    return rec.health().written


def truth(t: float, pos: dict[int, tuple[float, float]], edges: list[tuple[int, int]]) -> Any:
    return {
        "t_s": t,
        "rovers": [
            {
                "id": r,
                "name": f"R{r}",
                "x_m": x,
                "y_m": y,
                "yaw_rad": 0.0,
                "speed_m_s": 0.5,
                "powered": True,
                "mode": "GUIDED",
                "armed": True,
                "collisions": 0,
                "path_m": t,
            }
            for r, (x, y) in pos.items()
        ],
        "obstacles": [{"circle": [10.0, 10.0, 2.0], "blocks_los": True}],
        "links": [
            {"a": a, "b": b, "distance_m": 1.0, "rssi_dbm": -60.0, "los": True} for a, b in edges
        ],
    }


def report(r: int, t: float, pos: dict[int, tuple[float, float]], edges: list[Any]) -> Any:
    near = [b for a, b in edges if a == r] + [a for a, b in edges if b == r]
    return {
        "rover_id": r,
        "t_s": t,
        "yaw_rad": 0.0,
        "neighbours": [
            {"rover_id": n, "bearing_rad": 0.1, "rssi_dbm": -60.0, "range_m": None, "quality": 1.0}
            for n in near
        ],
    }


def decision(
    t: float, pos: dict[int, Any], parent: dict[int, int], edges: list[Any], rebuilt: bool
) -> Any:
    others = [r for r in pos if r != 1]
    return {
        "t_s": t,
        "root": 1,
        "parent": {str(r): parent[r] for r in others},
        "unreachable": [],
        "states": {"1": "root"} | {str(r): "moving" for r in others},
        "targets": {"1": None} | {str(r): parent[r] for r in others},
        "commands": {str(r): [0.5, 0.0, False] for r in others},
        "gathered": False,
        "rebuilt": rebuilt,
        "topology": {"nodes": sorted(pos), "edges": [[a, b, 1.0] for a, b in edges]}
        if rebuilt
        else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rovers", type=int, default=60)
    ap.add_argument("--minutes", type=float, default=10.0)
    args = ap.parse_args()
    run_s = args.minutes * 60
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        t0 = time.perf_counter()
        written = synthesise(path, args.rovers, run_s)
        t_synth = time.perf_counter() - t0
        size = path.stat().st_size
        print(
            f"synthesised {written} records, {size / 1e6:.1f} MB in {t_synth:.1f} s "
            f"({args.rovers} rovers, {run_s:.0f} s)"
        )
        t0 = time.perf_counter()
        timeline = load(path)
        t_load = time.perf_counter() - t0
    frames = int(run_s * 10)
    t0 = time.perf_counter()
    for k in range(frames):
        snap = timeline.at(timeline.start_ns + k * 100_000_000)
        vehicle_rows(snap)
        tree_text(snap)
        topology_text(snap, 60, 20)
        event_text(snap)
    t_play = time.perf_counter() - t0
    rng = random.Random(1)
    t0 = time.perf_counter()
    for _ in range(200):
        timeline.at(rng.randrange(timeline.start_ns, timeline.end_ns))
    t_seek = (time.perf_counter() - t0) / 200
    print(f"load   {t_load:7.2f} s   {run_s / t_load:8.0f}x real time")
    print(
        f"play   {t_play:7.2f} s   {run_s / t_play:8.0f}x real time "
        f"({frames} frames, {t_play / frames * 1e3:.2f} ms a frame; x100 at 10 fps needs 100 ms)"
    )
    print(f"seek   {t_seek * 1e3:7.2f} ms a random seek")


if __name__ == "__main__":
    main()
