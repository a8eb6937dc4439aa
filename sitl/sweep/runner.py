"""The runs of a sweep: run k is a `random` fleet of N rovers seeded S + k, in process.

`run_one` is what a worker process runs (a top-level function of plain arguments, so it
pickles); `sweep` farms the runs out to `jobs` processes (concurrent.futures) and hands each
finished row to `on_done` as it comes, for the progress bar. The wall time of each run is
measured here, at the edge: the run itself reads no clock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from gcs_rv.core.controller import RendezvousConfig
from sitl.inprocess.run import InProcessConfig, RunResult, run_scenario
from sitl.scenario import random_fleet
from sitl.sweep.faults import FaultMix, with_faults


@dataclass(frozen=True, slots=True)
class SweepConfig:
    rovers: int
    runs: int
    jobs: int = 1
    seed: int = 0
    faults: FaultMix = field(default_factory=FaultMix)
    dt_s: float = 0.1
    timeout_s: float | None = None  # of each rendezvous; None: the scenario's (1200 s)
    core: RendezvousConfig | None = None  # None: the station profile's


@dataclass(frozen=True, slots=True)
class Row:
    """One run, as one line of the CSV."""

    seed: int
    rovers: int
    faults: str  # the rovers given each fault, e.g. "mobility:4 power_off:9"
    outcome: str
    T_s: float | None  # the paper's T, and its lower bound T_lb
    T_lb_s: float
    T_over_T_lb: float | None
    path_ratio_mean: float | None
    path_ratio_max: float | None
    connectivity_violations: int
    collisions: int
    max_speed_m_s: float
    excluded: int
    stranded: int  # healthy rovers that never arrived (outcome "partial")
    sim_s: float
    wall_s: float


@dataclass(frozen=True, slots=True)
class Done:
    row: Row
    paths: tuple[tuple[float, float], ...]  # (shortest path in G, path driven) per rover


def run_one(rovers: int, seed: int, cfg: SweepConfig) -> Done:
    scenario = random_fleet(rovers, seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    scenario = with_faults(scenario, cfg.faults, rng)
    run_cfg = InProcessConfig(dt_s=cfg.dt_s, timeout_s=cfg.timeout_s, core=cfg.core)
    t0 = time.perf_counter()
    res = run_scenario(scenario, seed, run_cfg)
    wall = time.perf_counter() - t0
    faulted = " ".join(f"{f.kind}:{f.rover}" for f in scenario.faults)
    return Done(row(res, faulted, wall), paths(res))


def row(res: RunResult, faults: str, wall_s: float) -> Row:
    ratios = list(res.path_ratios().values())
    return Row(
        seed=res.seed,
        rovers=res.rovers,
        faults=faults,
        outcome=res.outcome,
        T_s=res.time_to_gather_s,
        T_lb_s=round(res.lower_bound_s, 3),
        T_over_T_lb=None if res.ratio is None else round(res.ratio, 4),
        path_ratio_mean=round(sum(ratios) / len(ratios), 4) if ratios else None,
        path_ratio_max=round(max(ratios), 4) if ratios else None,
        connectivity_violations=res.connectivity_violations,
        collisions=res.collisions,
        max_speed_m_s=round(res.max_commanded_speed_m_s, 4),
        excluded=len(res.excluded),
        stranded=len(res.stranded),
        sim_s=round(res.sim_s, 2),
        wall_s=round(wall_s, 2),
    )


def paths(res: RunResult) -> tuple[tuple[float, float], ...]:
    return tuple(
        (sp, res.path_m[r])
        for r, sp in sorted(res.shortest_path_m.items())
        if r not in res.excluded and math.isfinite(sp)
    )


def sweep(cfg: SweepConfig, on_done: Callable[[Done], None] | None = None) -> list[Done]:
    """Every run of the sweep, in seed order."""
    done = list(_each(cfg, on_done or (lambda d: None)))
    return sorted(done, key=lambda d: d.row.seed)


def _each(cfg: SweepConfig, on_done: Callable[[Done], None]) -> Iterator[Done]:
    seeds = [cfg.seed + k for k in range(cfg.runs)]
    if cfg.jobs <= 1:
        for seed in seeds:
            d = run_one(cfg.rovers, seed, cfg)
            on_done(d)
            yield d
        return
    with ProcessPoolExecutor(max_workers=cfg.jobs) as pool:
        futures = [pool.submit(run_one, cfg.rovers, seed, cfg) for seed in seeds]
        for fut in as_completed(futures):
            d = fut.result()
            on_done(d)
            yield d
