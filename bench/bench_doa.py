"""DOA error against the simulator's truth: the paper's weighted centroid beside ours.

Why this exists: the bearing every rover steers by comes from the DOA estimator, and the
paper's weighted centroid (eqs. 6-7) is pulled toward the middle of a 180 deg sweep and by
the antenna's sidelobe floor; this measures by how much, next to the parabolic peak and the
antenna-pattern match, on the same sweeps. The sweeps are the simulator's own (sitl's
engine: log-distance path loss, static shadowing per link, fast fading, the 60 deg Yagi
pattern with its 20 dB floor, the adapter's floor); the truth is the bearing from the
simulated positions. The sim rows sweep 36 pans over 360 deg in 0.5 s (sim-60 itself now
reads a bearing sensor, Sec. 7, which needs no estimator; a sweep with one stops the run).
A static rover hears 12 neighbours spread over its sweep at one distance; each row is one
distance and one shadowing sigma, over several seeds (each seed draws the links' shadowing
anew). The simulator's shadowing is a static offset per link: it moves a whole sweep up or
down, so it only matters where it pushes readings under the adapter's floor; what shapes a
sweep is the fast fading per reading, hence a second table over fading levels. Errors are
|estimated - true| in degrees, over every neighbour heard loudly enough to be estimated
(loudest step >= -86 dBm, the companion's default `doa.min_peak_dbm`), median and 95th
percentile.

Run: .venv/bin/python bench/bench_doa.py [--seeds N] [--sweeps N] [--quick]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from companion.doa import DoaConfig, Estimator, estimate, wrap_rad
from companion.sources.sim import from_sitl
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.scenario import FIELD_RADIO, SIM_RADIO, RoverSpec, Scenario, paper_1, sim_60
from sitl.sensors import ScanConfig

NEIGHBOURS = 12
MIN_PEAK_DBM = DoaConfig().min_peak_dbm  # the companion's: quieter ones get no bearing
ESTIMATORS = (
    ("paper g1=2", Estimator.CENTROID, 2.0),
    ("paper g1=10", Estimator.CENTROID, 10.0),
    ("peak", Estimator.PEAK, 2.0),
    ("pattern", Estimator.PATTERN, 2.0),
)


@dataclass(frozen=True, slots=True)
class Setup:
    name: str
    base: Scenario
    sweep_deg: int
    distances_m: tuple[float, ...]
    shadowing_db: tuple[float, ...]
    fading_at_m: float  # the distance of the second table, over fading levels
    scan: ScanConfig  # an antenna swept over pans: sim-60 itself has a bearing sensor


def setups(quick: bool) -> list[Setup]:
    field = paper_1()
    sim = sim_60()
    return [
        Setup(
            "field: 180 deg sweep, R_m 40 m, 1 dB fading",
            field,
            180,
            (10.0, 40.0) if quick else (5.0, 20.0, 40.0, 55.0),
            (0.0, 8.0) if quick else (0.0, 4.0, 8.0),
            20.0,
            ScanConfig(sweep_deg=180),
        ),
        Setup(
            "sim: 360 deg sweep, R_m 5 m, 0.5 dB fading",
            sim,
            360,
            (2.0, 5.0) if quick else (1.0, 3.0, 5.0, 6.5),
            (0.0, 8.0) if quick else (0.0, 4.0, 8.0),
            3.0,
            ScanConfig(sweep_deg=360, step_deg=10, sweep_s=0.5),
        ),
    ]


FADING_DB = (0.5, 1.0, 2.0, 4.0)


def scenario(
    setup: Setup, distance_m: float, shadowing_db: float, seed: int, fading_db: float | None = None
) -> Scenario:
    """Rover 1 at the origin facing north; 12 neighbours at distance_m over its sweep."""
    rng = np.random.default_rng(seed)
    span = 170.0 if setup.sweep_deg == 180 else 360.0
    start = -85.0 if setup.sweep_deg == 180 else -180.0
    slots = start + (np.arange(NEIGHBOURS) + rng.uniform(0, 1, NEIGHBOURS)) * span / NEIGHBOURS
    rovers = [RoverSpec(1, 0.0, 0.0, 0.0, "centre")] + [
        RoverSpec(
            2 + i,
            distance_m * math.cos(math.radians(b)),
            distance_m * math.sin(math.radians(b)),
            float(rng.uniform(-180, 180)),
        )
        for i, b in enumerate(slots)
    ]
    radio = FIELD_RADIO if setup.base.name.startswith("paper") else SIM_RADIO
    radio = replace(radio, shadowing_db=shadowing_db)
    if fading_db is not None:
        radio = replace(radio, noise_db=fading_db)
    return replace(
        setup.base,
        rovers=tuple(rovers),
        obstacles=(),
        faults=(),
        leader=1,
        radio=radio,
        with_range=False,
        scan=setup.scan,
    )


def errors_deg(
    setup: Setup,
    distance_m: float,
    shadowing_db: float,
    seeds: int,
    sweeps: int,
    fading_db: float | None = None,
) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {name: [] for name, _, _ in ESTIMATORS}
    dialect = load_dialect()
    for seed in range(seeds):
        world = scenario(setup, distance_m, shadowing_db, seed, fading_db)
        sim = Simulation(world, dialect, seed)
        centre = sim.rovers[1]
        taken = 0
        while taken < sweeps:
            sim.step(0.05)
            for rover in sim.rovers.values():
                rover.to_gcs.clear()
                rover.to_companion.clear()
                if rover is not centre:
                    rover.sweeps.clear()
            while centre.sweeps:
                sweep = from_sitl(centre.sweeps.popleft())
                if sweep.bearings_rad:  # every estimator would return the sensor's bearing
                    raise SystemExit("bench_doa: a bearing sensor's sweep, no DOA to compare")
                taken += 1
                loud = {
                    n
                    for n in sweep.heard
                    if max(s.rssi_dbm.get(n, -math.inf) for s in sweep.steps) >= MIN_PEAK_DBM
                }
                for name, kind, gamma1 in ESTIMATORS:
                    cfg = DoaConfig(estimator=kind, gamma1_db=gamma1, min_peak_dbm=MIN_PEAK_DBM)
                    for n, est in estimate(sweep, cfg).items():
                        if n in loud:
                            body = sim.rovers[n].body
                            truth = math.atan2(body.y_m, body.x_m) - centre.body.yaw_rad
                            out[name].append(abs(math.degrees(wrap_rad(est.bearing_rad - truth))))
    return out


def row(label: str, errs: dict[str, list[float]]) -> str:
    n = min(len(v) for v in errs.values())
    cells = [
        f"{np.median(v):6.1f} / {np.percentile(v, 95):5.1f}" if v else "-" for v in errs.values()
    ]
    return f"{label} {n:5d} " + " ".join(f"{c:>15}" for c in cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="independent worlds per row")
    parser.add_argument("--sweeps", type=int, default=8, help="sweeps per world")
    parser.add_argument("--quick", action="store_true", help="fewer rows (a smoke run)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    names = " ".join(f"{name:>15}" for name, _, _ in ESTIMATORS)
    for setup in setups(args.quick):
        print(f"\n{setup.name}: DOA error, deg (median / 95th percentile)")
        print(f"{'dist m':>6} {'shadow dB':>9} {'n':>5} {names}")
        for d in setup.distances_m:
            for sigma in setup.shadowing_db:
                errs = errors_deg(setup, d, sigma, args.seeds, args.sweeps)
                print(row(f"{d:6.1f} {sigma:9.1f}", errs))
        print(f"  ... and at {setup.fading_at_m:g} m, shadowing 4 dB, over the fast fading:")
        print(f"{'fading dB':>16} {'n':>5} {names}")
        for fading in FADING_DB:
            errs = errors_deg(setup, setup.fading_at_m, 4.0, args.seeds, args.sweeps, fading)
            print(row(f"{fading:16.1f}", errs))
    print(
        f"\n({time.perf_counter() - t0:.0f} s; {args.seeds} seeds x {args.sweeps} sweeps "
        f"x {NEIGHBOURS} neighbours per row)"
    )


if __name__ == "__main__":
    main()
