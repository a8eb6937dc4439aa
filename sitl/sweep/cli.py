"""`rv-sitl sweep`: K seeded random fleets of N rovers, in process, on J worker processes.

    rv-sitl sweep --rovers 60 --runs 100 --jobs 2 --seed 0 --faults mobility:0.1 --out runs/s

Writes DIR/sweep.csv (one row per run) and DIR/success.png, time.png, paths.png; prints a
one-paragraph summary. Exit 0 when every run gathered (every healthy rover arrived) with the
graph connected throughout, 1 otherwise, 2 on bad flags (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from sitl.sweep.faults import KINDS, FaultMixError, parse_faults
from sitl.sweep.report import write_csv, write_plots
from sitl.sweep.runner import Done, SweepConfig, sweep


class UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="rv-sitl sweep",
        allow_abbrev=False,
        description="Run K seeded `random` fleets of N rovers in process (no sockets, no wall "
        "clock: the simulator's world, the companions' own code and the station's controller "
        "in one loop), across J worker processes; write a CSV and plots of success, time to "
        "gather T against its lower bound T_lb, and path against shortest path.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--rovers", type=int, default=60, help="fleet size N (2-250)")
    p.add_argument("--runs", type=int, default=10, help="number of fleets K")
    p.add_argument("--jobs", type=int, default=1, help="worker processes J")
    p.add_argument(
        "--seed", type=int, default=0, help="run k is seeded S + k (fleet, world, faults)"
    )
    p.add_argument(
        "--faults",
        default="none",
        help="a fault mix KIND:FRACTION,... of the rovers other than the leader (at least one "
        f"each when above 0), KIND one of {', '.join(KINDS)}: mobility wanders once driven, "
        "stuck ignores commands once driven, power_off goes silent 5-60 s after it is first "
        "driven; e.g. mobility:0.1,power_off:0.05",
    )
    p.add_argument(
        "--out", type=Path, default=Path("runs/sweep"), help="directory for the CSV and plots"
    )
    p.add_argument("--dt", type=float, default=0.1, help="simulation tick (s); rv-sitl's is 0.05")
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        help="give up a rendezvous after this many simulated s (None: the scenario's own, 1200 s)",
    )
    return p


def config_from_args(args: argparse.Namespace) -> SweepConfig:
    if not 2 <= args.rovers <= 250:
        raise UsageError("--rovers must be 2-250")
    if args.runs < 1:
        raise UsageError("--runs must be at least 1")
    if args.jobs < 1:
        raise UsageError("--jobs must be at least 1")
    if not 0 < args.dt <= 0.5:
        raise UsageError("--dt must be in (0, 0.5] s")
    if args.timeout is not None and args.timeout <= 0:
        raise UsageError("--timeout must be positive")
    try:
        faults = parse_faults(args.faults)
    except FaultMixError as exc:
        raise UsageError(str(exc)) from None
    return SweepConfig(
        rovers=args.rovers,
        runs=args.runs,
        jobs=args.jobs,
        seed=args.seed,
        faults=faults,
        dt_s=args.dt,
        timeout_s=args.timeout,
    )


def main(argv: list[str] | None = None) -> int:
    try:
        args = parser().parse_args(argv)
        cfg = config_from_args(args)
        out: Path = args.out
        out.mkdir(parents=True, exist_ok=True)
    except UsageError as exc:
        print(f"rv-sitl sweep: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"rv-sitl sweep: --out {args.out}: {exc.strerror}", file=sys.stderr)
        return 2
    console = Console(stderr=True)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[last]}"),
    )
    with Progress(*columns, console=console) as progress:
        task = progress.add_task(f"{cfg.runs} x {cfg.rovers} rovers", total=cfg.runs, last="")

        def advance(d: Done) -> None:
            r = d.row
            progress.update(task, advance=1, last=f"seed {r.seed}: {r.outcome} T={r.T_s}")

        done = sweep(cfg, advance)
    csv_path = out / "sweep.csv"
    write_csv(csv_path, done)
    title = f"{cfg.runs} random fleets of {cfg.rovers}, faults {cfg.faults}"
    plots = write_plots(out, done, title)
    rows = [d.row for d in done]
    gathered = sum(r.outcome == "gathered" for r in rows)
    partial = [r for r in rows if r.outcome == "partial"]
    left = sum(r.stranded for r in partial)
    violations = sum(r.connectivity_violations for r in rows)
    ratios = [r.T_over_T_lb for r in rows if r.T_over_T_lb is not None]
    mean_ratio = f"{sum(ratios) / len(ratios):.2f}" if ratios else "-"
    print(
        f"rv-sitl sweep: {gathered}/{len(rows)} gathered"
        + (
            f" ({len(partial)} partial: {left} healthy rover{'' if left == 1 else 's'}"
            " never arrived)"
            if partial
            else ""
        )
        + f", mean T/T_lb {mean_ratio}, "
        f"{violations} connectivity violations, "
        f"{sum(r.collisions for r in rows)} collisions; {csv_path}, "
        f"{', '.join(p.name for p in plots)}"
    )
    return 0 if gathered == len(rows) and violations == 0 else 1
