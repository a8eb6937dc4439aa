"""rv-sitl's sensor feed: one sweep encoded by the simulator and parsed by the companion.

Why this exists: at 60 rovers gathered, rv-sitl sends 600 sweeps a second (a bearing reading
of 59 neighbours with ranges, 10 Hz per rover) and the companions parse as many; with the
standard library's `json` and a `round` per value that was a quarter of rv-sitl's CPU in a
long run. This times `sitl.ports.sweep_to_json` / `sweep_from_json` (orjson, values as they
are) against the encoding they replaced (the same schema through `json.dumps`, every value
rounded; `json.loads` and a comprehension per map), on the same sweeps, in one run.

Run: PYTHONPATH=. .venv/bin/python bench/bench_sensor_feed.py [--repeat 2000]
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import random
import time
from collections.abc import Callable
from typing import Any

from sitl.ports import sweep_from_json, sweep_to_json
from sitl.sensors import ScanStep, Sweep


def stdlib_to_json(sweep: Sweep) -> bytes:
    """The feed as rv-sitl encoded it before orjson (commit f4c56db)."""
    return json.dumps(
        {
            "type": "sweep",
            "rover": sweep.rover_id,
            "t_start_s": round(sweep.t_start_s, 6),
            "t_end_s": round(sweep.t_end_s, 6),
            "yaw_start_rad": round(sweep.yaw_start_rad, 6),
            "yaw_end_rad": round(sweep.yaw_end_rad, 6),
            "steps": [
                [
                    round(s.t_s, 6),
                    round(s.pan_rad, 6),
                    {str(k): round(v, 2) for k, v in s.rssi_dbm.items()},
                ]
                for s in sweep.steps
            ],
            "ranges_m": {str(k): round(v, 3) for k, v in sweep.ranges_m.items()},
            **(
                {"bearings_rad": {str(k): round(v, 5) for k, v in sweep.bearings_rad.items()}}
                if sweep.bearings_rad
                else {}
            ),
        },
        separators=(",", ":"),
    ).encode()


def stdlib_from_json(data: bytes) -> Sweep:
    """The companion's parse before orjson (commit f4c56db), checks included."""
    d: Any = json.loads(data)
    steps = tuple(
        ScanStep(float(t), float(pan), {int(k): float(v) for k, v in readings.items()})
        for t, pan, readings in d["steps"]
    )
    sweep = Sweep(
        rover_id=int(d["rover"]),
        t_start_s=float(d["t_start_s"]),
        t_end_s=float(d["t_end_s"]),
        yaw_start_rad=float(d["yaw_start_rad"]),
        yaw_end_rad=float(d["yaw_end_rad"]),
        steps=steps,
        ranges_m={int(k): float(v) for k, v in d.get("ranges_m", {}).items()},
        bearings_rad={int(k): float(v) for k, v in d.get("bearings_rad", {}).items()},
    )
    values = [sweep.t_start_s, sweep.t_end_s, sweep.yaw_start_rad, sweep.yaw_end_rad]
    values += [s.pan_rad for s in steps] + [v for s in steps for v in s.rssi_dbm.values()]
    values += list(sweep.bearings_rad.values())
    if not all(math.isfinite(v) for v in values) or not steps:
        raise ValueError("malformed sweep")
    return sweep


def bearing_sweep(rng: random.Random, neighbours: int) -> Sweep:
    """sim-60 gathered: one bearing reading of every other rover, with ranges."""
    ids = list(range(2, 2 + neighbours))
    rssi = {i: rng.uniform(-80.0, -40.0) for i in ids}
    t = 612.35
    return Sweep(
        1,
        t,
        t,
        0.7,
        0.7,
        (ScanStep(t, 0.0, rssi),),
        {i: rng.uniform(0.3, 5.0) for i in ids},
        {i: rng.uniform(-math.pi, math.pi) for i in ids},
    )


def antenna_sweep(rng: random.Random, neighbours: int) -> Sweep:
    """A paper scenario's 180 deg sweep: 19 pan steps, each hearing every neighbour."""
    ids = list(range(2, 2 + neighbours))
    steps = tuple(
        ScanStep(10.0 + k / 19, math.radians(-90 + 10 * k), {i: rng.uniform(-90, -50) for i in ids})
        for k in range(19)
    )
    return Sweep(1, 10.0, 11.0, 0.1, 0.12, steps, {}, {})


def cpu_us(fn: Callable[[], object], repeat: int) -> float:
    """Median CPU microseconds of one call, over 5 rounds of `repeat` calls."""
    rounds = []
    for _ in range(5):
        t0 = time.process_time()
        for _ in range(repeat):
            fn()
        rounds.append((time.process_time() - t0) / repeat * 1e6)
    return sorted(rounds)[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=2000, help="calls per timing round")
    a = p.parse_args()
    rng = random.Random(1)
    cases = [
        ("bearing reading, 59 neighbours + ranges", bearing_sweep(rng, 59), 600),
        ("bearing reading, 6 neighbours + ranges", bearing_sweep(rng, 6), 600),
        ("antenna sweep, 19 steps x 3 neighbours", antenna_sweep(rng, 3), 4),
    ]
    print("CPU us per sweep (median of 5 rounds); 'per s' = CPU ms a second at the rate given")
    print(
        f"{'sweep':42} {'bytes':>11} {'encode':>15} {'ratio':>6} {'parse':>15} {'ratio':>6}"
        f" {'rate/s':>6} {'CPU ms per s':>17}"
    )
    for name, sweep, rate in cases:
        ours, base = sweep_to_json(sweep), stdlib_to_json(sweep)
        assert sweep_from_json(ours) == sweep  # exact: orjson writes every float round-trip
        enc_o = cpu_us(functools.partial(sweep_to_json, sweep), a.repeat)
        enc_b = cpu_us(functools.partial(stdlib_to_json, sweep), a.repeat)
        dec_o = cpu_us(functools.partial(sweep_from_json, ours), a.repeat)
        dec_b = cpu_us(functools.partial(stdlib_from_json, base), a.repeat)
        print(
            f"{name:42} {len(ours):>5}/{len(base):<5} {enc_o:6.1f}/{enc_b:<8.1f}"
            f" {enc_b / enc_o:5.1f}x {dec_o:6.1f}/{dec_b:<8.1f} {dec_b / dec_o:5.1f}x"
            f" {rate:>6} {(enc_o + dec_o) * rate / 1e3:7.1f}/{(enc_b + dec_b) * rate / 1e3:<9.1f}"
        )
    print("(each pair: ours/stdlib json; bytes of one datagram)")


if __name__ == "__main__":
    main()
