"""The paper's experiments through the real programs, with the figures for docs/reproduction.md.

Why this exists: the reproduction table must come from runs anyone can repeat. Each scenario
runs as a user would run it -- `gcs-rv demo --headless` (rv-sitl, the companions and the
station as separate processes on loopback) with a recording -- and then `gcs-rv report` on the
recording; this prints, per run, the outcome and the figures of the report's summary beside
the wall time, and a row per rover (targets, states, path from ground truth), as Markdown.

Run: .venv/bin/python bench/reproduce.py [--out DIR] [--speedup X] [paper-1 paper-2 ...]
     (a scenario `sim-60@30` is sim-60 with leader 30, the paper's second trial)
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

DEFAULT = ("paper-1", "paper-2", "paper-3")


def run(name: str, out: Path, speedup: float, port: int) -> tuple[dict[str, Any], float, int]:
    scenario, _, leader = name.partition("@")
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable,
        "-m",
        "gcs_rv.cli",
        "demo",
        "--scenario",
        scenario,
        "--headless",
        "--speedup",
        str(speedup),
        "--port",
        str(port),
        "--base-port",
        str(port - 950),
        "--summary-json",
        str(out / "summary.json"),
        "--log",
        str(out / "run.mcap"),
        "--log-dir",
        str(out / "children"),
    ]
    if leader:
        cmd += ["--leader", leader]
    t0 = time.monotonic()
    with (out / "output.txt").open("w") as log:
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False).returncode
    wall_s = time.monotonic() - t0
    report = [sys.executable, "-m", "gcs_rv.cli", "report", "--out", str(out / "report")]
    subprocess.run([*report, str(out / "run.mcap")], capture_output=True, check=False)
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    return summary, wall_s, rc


def rows(name: str, s: dict[str, Any], wall_s: float, rc: int) -> list[str]:
    lines = [
        f"### {name}",
        "",
        "| outcome | exit | T (s, simulated) | tree rebuilds | connectivity held | "
        "collisions | max commanded (m/s) | wall (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        f"| {s.get('outcome')} | {rc} | {s.get('time_to_gather_s')} | {s.get('tree_rebuilds')} "
        f"| {s.get('connectivity_held')} | {s.get('collisions')} "
        f"| {s.get('max_commanded_speed_m_s')} | {wall_s:.0f} |",
        "",
    ]
    rovers = s.get("rovers", {})
    if len(rovers) <= 8:
        lines += [
            "| rover | arrived | faulty | lost | targets | states | path (m) |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for sid, r in rovers.items():
            names = {k: v.get("name", k) for k, v in rovers.items()}
            targets = " → ".join(f"{names.get(str(t), t)}" for t in r["targets"]) or "-"
            lines.append(
                f"| {r['name']} (#{sid}) | {r['arrived']} | {r['faulty']} | {r['lost']} "
                f"| {targets} | {' → '.join(r['states'])} | {r['path_m']} |"
            )
    else:
        arrived = sum(1 for r in rovers.values() if r["arrived"])
        paths = [r["path_m"] for r in rovers.values() if r["path_m"] is not None]
        mean_path = sum(paths) / len(paths) if paths else float("nan")
        lines.append(
            f"{arrived}/{len(rovers)} rovers arrived; mean path {mean_path:.1f} m, "
            f"longest {max(paths, default=0.0):.1f} m."
        )
    return [*lines, ""]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenarios", nargs="*", default=list(DEFAULT))
    p.add_argument("--out", type=Path, default=Path("runs/reproduction"))
    p.add_argument("--speedup", type=float, default=20.0)
    p.add_argument("--port", type=int, default=27950)
    args = p.parse_args()
    out: list[str] = []
    for k, name in enumerate(args.scenarios):
        summary, wall_s, rc = run(name, args.out / name, args.speedup, args.port + 1000 * k)
        out += rows(name, summary, wall_s, rc)
        print("\n".join(rows(name, summary, wall_s, rc)), flush=True)
    (args.out / "reproduction.md").write_text("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
