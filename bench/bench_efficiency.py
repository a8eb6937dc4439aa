"""Rendezvous efficiency: the paper's Algorithm 1 beside our early-departure variant.

Why this exists: Sec. 7 measures a rendezvous by its time and its paths; the yardstick here
is the lower bound of each fleet (no rover can gather faster than along its shortest path to
the leader in the initial graph G, weighted by distance, at S_m: T_lb) and each rover's
shortest path. Both algorithms run on the same seeded `random` fleets, in process (the
simulator's world, the companions' own code, the station's controller from the `sim`
profile; sitl/inprocess), so every difference is the algorithm's:

- "Algorithm 1": the paper as written (a parent holds still until every child has met it);
- "early departure": RendezvousConfig.early_departure (controller.py, hierarchy.py): a
  parent whose children are all on their way and within 0.8 R_m sets off toward its own
  target at a pace bounded by S_m / 2 and 0.5 x its slowest child's ground speed, and the
  children add that pace to theirs; it stops again while a child is within 0.25 R_m, so the
  last of each approach is onto a rover at rest.

Printed side by side: success rate, T / T_lb (mean, median, worst), path / shortest path
(mean of the runs' means, worst rover), connectivity violations (checks at which the true
graph of counted rovers was disconnected: must be 0 for both), collisions, and per seed the
variant's T over Algorithm 1's.

Run: .venv/bin/python bench/bench_efficiency.py [--runs 100] [--rovers 60] [--jobs 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from gcs_rv.core.controller import RendezvousConfig
from gcs_rv.core.profile import SIM
from sitl.sweep.runner import Done, SweepConfig, run_one


def variants() -> list[tuple[str, RendezvousConfig]]:
    paper = SIM.core_config()
    early = dataclasses.replace(paper, early_departure=SIM.early_departure(0.8, 0.5, 0.25))
    return [("Algorithm 1", paper), ("early departure", early)]


def _fmt(values: list[float], how: str) -> str:
    if not values:
        return "-"
    if how == "mean":
        return f"{statistics.fmean(values):.3f}"
    if how == "median":
        return f"{statistics.median(values):.3f}"
    return f"{max(values):.3f}"


def _partial(done: list[Done]) -> str:
    """Runs the station called gathered without every healthy rover, and those rovers."""
    partial = [x.row for x in done if x.row.outcome == "partial"]
    return f"{len(partial)} ({sum(r.stranded for r in partial)})"


def table(results: dict[str, list[Done]]) -> list[str]:
    names = list(results)
    rows: list[tuple[str, list[str]]] = []

    def add(label: str, fn: object) -> None:
        rows.append((label, [fn(results[n]) for n in names]))  # type: ignore[operator]

    add("success", lambda d: f"{sum(x.row.outcome == 'gathered' for x in d)}/{len(d)}")
    add("partial (stranded)", _partial)
    for how in ("mean", "median", "max"):
        add(f"T / T_lb {how}", lambda d, h=how: _fmt(_ratios(d), h))
    add("T mean (s)", lambda d: _fmt([x.row.T_s for x in d if x.row.T_s is not None], "mean"))
    add("T_lb mean (s)", lambda d: _fmt([x.row.T_lb_s for x in d], "mean"))
    add("path / shortest, mean", lambda d: _fmt(_means(d), "mean"))
    add("path / shortest, worst", lambda d: _fmt(_worst(d), "max"))
    add("connectivity violations", lambda d: str(sum(x.row.connectivity_violations for x in d)))
    add("collisions", lambda d: str(sum(x.row.collisions for x in d)))
    add("max commanded speed", lambda d: _fmt([x.row.max_speed_m_s for x in d], "max"))
    add("wall s per run", lambda d: _fmt([x.row.wall_s for x in d], "mean"))
    width = max(len(label) for label, _ in rows)
    out = [f"{'':{width}}  " + "  ".join(f"{n:>16}" for n in names)]
    out += [f"{label:{width}}  " + "  ".join(f"{v:>16}" for v in vals) for label, vals in rows]
    return out


def _ratios(done: list[Done]) -> list[float]:
    return [x.row.T_over_T_lb for x in done if x.row.T_over_T_lb is not None]


def _means(done: list[Done]) -> list[float]:
    return [x.row.path_ratio_mean for x in done if x.row.path_ratio_mean is not None]


def _worst(done: list[Done]) -> list[float]:
    return [x.row.path_ratio_max for x in done if x.row.path_ratio_max is not None]


def paired(results: dict[str, list[Done]]) -> str:
    """Per seed, the variant's T over Algorithm 1's (both gathered)."""
    base, early = (results[n] for n in results)
    t_base = {d.row.seed: d.row.T_s for d in base}
    ratios = [
        d.row.T_s / t
        for d in early
        if d.row.T_s is not None and (t := t_base.get(d.row.seed)) is not None and t > 0
    ]
    if not ratios:
        return "variant T / Algorithm 1 T per seed: -"
    faster = sum(r < 1.0 for r in ratios)
    return (
        f"early departure T / Algorithm 1 T, per seed: mean {statistics.fmean(ratios):.3f}, "
        f"median {statistics.median(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f}; "
        f"faster on {faster}/{len(ratios)} seeds"
    )


def run_all(args: argparse.Namespace) -> dict[str, list[Done]]:
    """Every (variant, seed) on one pool, interleaved, so that both fill up together."""
    configs = {
        name: SweepConfig(
            rovers=args.rovers, runs=args.runs, jobs=1, seed=args.seed, dt_s=args.dt, core=core
        )
        for name, core in variants()
        if args.only is None or name == args.only
    }
    results: dict[str, list[Done]] = {name: [] for name in configs}
    seeds = range(args.seed, args.seed + args.runs)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {
            pool.submit(run_one, args.rovers, seed, cfg): name
            for seed in seeds
            for name, cfg in configs.items()
        }
        for fut in as_completed(futures):
            name, d = futures[fut], fut.result()
            results[name].append(d)
            r = d.row
            print(
                f"  {name}: seed {r.seed} {r.outcome} T={r.T_s} T_lb={r.T_lb_s} "
                f"violations={r.connectivity_violations} ({r.wall_s:.0f} s)",
                flush=True,
            )
    return {name: sorted(done, key=lambda d: d.row.seed) for name, done in results.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--rovers", type=int, default=60)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dt", type=float, default=0.1)
    p.add_argument(
        "--only",
        choices=[name for name, _ in variants()],
        help="run this variant alone (its column only, no per-seed comparison)",
    )
    args = p.parse_args()
    t0 = time.perf_counter()
    results = run_all(args)
    print(
        f"\n{args.runs} seeded random fleets of {args.rovers} rovers (seeds {args.seed}-"
        f"{args.seed + args.runs - 1}), sim profile, tick {args.dt} s, "
        f"{time.perf_counter() - t0:.0f} s wall on {args.jobs} workers\n"
    )
    print("\n".join(table(results)))
    if len(results) == 2:
        print("\n" + paired(results))


if __name__ == "__main__":
    main()
