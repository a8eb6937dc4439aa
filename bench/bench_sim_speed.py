"""Simulation speed: simulated seconds per wall second for `sim-60` in process.

Why this exists: a sweep of 100 fleets of 60 rovers (bench_efficiency.py, rv-sitl sweep) is
only practical if the in-process loop runs many times faster than real time. This runs the
first `--duration` simulated seconds of the paper's 60-robot scenario (warm-up and the start
of the rendezvous, when most rovers drive) and prints, side by side in one run:

- the whole in-process loop (world + 60 companions + station) at rv-sitl's tick (0.05 s)
  and at the sweep's default (0.1 s);
- the world alone (sitl.engine, every rover parked) at 0.1 s, for what the companions and
  the station add.

Run: .venv/bin/python bench/bench_sim_speed.py [--duration 20]
"""

from __future__ import annotations

import argparse
import time

from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.inprocess.run import InProcessConfig, run_scenario
from sitl.scenario import sim_60


def in_process(dt_s: float, duration_s: float) -> tuple[float, float, float]:
    """(simulated s, wall s, CPU s) of the loop, rendezvous cut off at `duration_s`."""
    cfg = InProcessConfig(dt_s=dt_s, timeout_s=duration_s)
    t0, c0 = time.perf_counter(), time.process_time()
    res = run_scenario(sim_60(), 60, cfg)
    return res.sim_s, time.perf_counter() - t0, time.process_time() - c0


def world_alone(dt_s: float, duration_s: float) -> tuple[float, float, float]:
    sim = Simulation(sim_60(), load_dialect(), 60)
    t0, c0 = time.perf_counter(), time.process_time()
    while sim.now_s < duration_s:
        sim.step(dt_s)
        for r in sim.rovers.values():
            r.to_gcs.clear()
            r.to_companion.clear()
            r.sweeps.clear()
    return sim.now_s, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=20.0, help="simulated s of the rendezvous")
    args = p.parse_args()
    load_dialect()  # imported once, outside the timings
    rows = [
        ("in process, tick 0.05 s", in_process(0.05, args.duration)),
        ("in process, tick 0.1 s", in_process(0.1, args.duration)),
        ("world alone, tick 0.1 s", world_alone(0.1, args.duration)),
    ]
    print(f"sim-60 (60 rovers), first {args.duration:g} s of the rendezvous after warm-up\n")
    # CPU time too: on a shared machine, wall time says as much about the neighbours
    print(f"{'':26}{'sim s':>7}{'wall s':>8}{'CPU s':>7}{'sim/wall':>10}{'sim/CPU':>9}")
    for name, (sim_s, wall_s, cpu_s) in rows:
        print(
            f"{name:26}{sim_s:7.1f}{wall_s:8.1f}{cpu_s:7.1f}"
            f"{sim_s / wall_s:10.2f}{sim_s / cpu_s:9.2f}"
        )
    base = rows[1][1][0] / rows[1][1][2]
    world = rows[2][1][0] / rows[2][1][2]
    print(f"\nper CPU second, the world alone runs {world / base:.1f}x as fast as the whole loop")


if __name__ == "__main__":
    main()
