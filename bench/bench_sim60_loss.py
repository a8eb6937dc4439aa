"""sim-60 through a lossy, slow ground-station link (issue 9), against the same run without.

Why this exists: the 60-robot simulation of Sec. 7 is too heavy for a CI test on a 2-core
machine (it cannot keep a high --speedup), so its run under 30 % packet loss and 200 ms latency
on every rover's autopilot link to the station is this script. Two `gcs-rv demo --headless`
runs, one after the other, same seed: `sim-60` as built in, and `sim-60` from a scenario file
with a `gcs_link` fault (loss, latency_s). Printed side by side: outcome, time to gather,
rovers arrived, faulty, lost, tree rebuilds, whether the true graph stayed connected, and the
ratio of the times to gather (lossy / clean).

Run: .venv/bin/python bench/bench_sim60_loss.py [--speedup 5] [--loss 0.3] [--latency 0.2]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from sitl.scenario import FaultSpec, sim_60
from tests.e2e import scenario_file
from tests.ports import sim_base


def demo(out: Path, speedup: float, *extra: str) -> tuple[dict[str, Any], float]:
    base = sim_base(60, extra=(950, 951))
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable, "-m", "gcs_rv.cli", "demo", "--headless", "--scenario", "sim-60",
        "--speedup", str(speedup), "--port", str(base + 950), "--base-port", str(base),
        "--summary-json", str(out / "summary.json"), "--log", str(out / "run.mcap"),
        "--log-dir", str(out / "children"), *extra,
    ]  # fmt: skip
    t0 = time.monotonic()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.monotonic() - t0
    path = out / "summary.json"
    return (json.loads(path.read_text()) if path.exists() else {"outcome": "no summary"}), wall


def row(name: str, s: dict[str, Any], wall_s: float) -> str:
    rovers = s.get("rovers", {}).values()
    arrived = sum(r["arrived"] for r in rovers)
    faulty = sum(r["faulty"] for r in rovers)
    lost = sum(r["lost"] for r in rovers)
    return (
        f"| {name} | {s.get('outcome')} | {s.get('time_to_gather_s')} | {arrived} | {faulty} "
        f"| {lost} | {s.get('tree_rebuilds')} | {s.get('connectivity_held')} | {wall_s:.0f} |"
    )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--speedup", type=float, default=5.0)
    p.add_argument("--loss", type=float, default=0.3)
    p.add_argument("--latency", type=float, default=0.2, help="seconds (simulated)")
    p.add_argument("--out", type=Path, default=None)
    a = p.parse_args()
    out = a.out or Path(tempfile.mkdtemp(prefix="bench-sim60-loss-"))
    out.mkdir(parents=True, exist_ok=True)
    lossy_file = scenario_file.write(
        out / "sim-60-lossy.toml",
        sim_60(),
        FaultSpec("gcs_link", rover=0, loss=a.loss, latency_s=a.latency),
    )
    clean, clean_wall = demo(out / "clean", a.speedup)
    lossy, lossy_wall = demo(out / "lossy", a.speedup, "--scenario-file", str(lossy_file))
    print(f"sim-60 at --speedup {a.speedup:g}; lossy: {a.loss:.0%} loss, {a.latency} s latency")
    print(
        "| run | outcome | time to gather (s) | arrived | faulty | lost | rebuilds "
        "| connected | wall (s) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    print(row("clean", clean, clean_wall))
    print(row("lossy", lossy, lossy_wall))
    a_s, b_s = clean.get("time_to_gather_s"), lossy.get("time_to_gather_s")
    if a_s and b_s:
        print(f"time to gather, lossy / clean: {b_s / a_s:.2f}")
    print(f"runs in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
