"""The topology alone at station scale: neighbour lists in, G out, at N = 1000 rovers.

Why this exists: the station's control tick at 1000 rovers must fit 20 ms, and the topology
(`Topology.add_report` for every rover's list, then `Topology.update`) was about 15 ms of it.
This times, on one seeded input, three implementations side by side:

- "reference": tests/core/topology_reference.py, the plain reading of the machine;
- "before": gcs_rv/core/topology.py as it was at commit af30fef (the Python loops made fast),
  taken from git when git has it (else the column is left out);
- "arrays": gcs_rv/core/topology.py now (links in numpy arrays, lists applied in bulk), fed
  `NeighbourReport`s as the station does, and "columns": the same fed `add_columns` (the row
  "add_*" is add_report, or add_columns for "columns").

The fleet is bench_station_tick.py's (a seeded random geometric graph of mean degree about 6,
the simulation profile's R_m and RSSI law, ranges known), creeping at `--creep` m/s so that the
lists change every tick, then holding still. Every implementation gets the same lists, made
before anything is timed, and each update's change is checked to agree with the reference's.
Times are this process's CPU time (`time.process_time`), the median over the ticks; the
implementations take turns within each tick, so that a load on the machine falls on all of
them alike (`--sequential`: one after the other, so that none runs with the others' data in
its caches and its collections), and the collector is tuned as the station tunes it
(gcs_rv/station/collector.py).

Run: .venv/bin/python bench/bench_topology.py [--rovers 1000] [--ticks 20] [--seed 1]
[--no-ranges] [--sequential]
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from bench_station_tick import DT_S, Fleet, neighbour_lists

from gcs_rv.core.model import Neighbour, NeighbourReport, ReportColumns
from gcs_rv.core.profile import SIM
from gcs_rv.core.topology import Topology
from gcs_rv.station.collector import tune_collector

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "af30fef"


def load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def before_module(tmp: Path) -> ModuleType | None:
    try:
        text = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{BEFORE}:gcs_rv/core/topology.py"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = tmp / "topology_before.py"
    path.write_text(text)
    return load("topology_before", path)


def lists_per_tick(
    n: int, ticks: int, creep_m_s: float, seed: int, ranges: bool = True
) -> list[list[NeighbourReport]]:
    fleet = Fleet.random(n, seed)
    rng = np.random.default_rng(seed + 1)
    plan = [0.0] * 5 + [creep_m_s] * ticks + [0.0] * ticks  # 5 ticks of warm-up, not timed
    out = []
    for i, speed in enumerate(plan):
        fleet.creep(speed)
        t_s = i * DT_S
        out.append(
            [
                NeighbourReport(
                    a,
                    t_s,
                    tuple(
                        Neighbour(
                            e.system_id,
                            e.bearing_rad,
                            e.rssi_dbm,
                            e.range_m if ranges else None,
                            e.quality,
                        )
                        for e in entries
                    ),
                )
                for a, entries in neighbour_lists(fleet, rng, None).items()
            ]
        )
    return out


def columns_of(reports: list[NeighbourReport]) -> list[ReportColumns]:
    """The lists as the station hands them over, without Neighbours."""
    return [ReportColumns.of(r) for r in reports]


def one_tick(
    topo: Any, reports: list[Any], columns: bool, now_s: float
) -> tuple[float, float, Any]:
    """(add_report us per list, update ms, the change)."""
    t0 = time.process_time()
    if columns:
        for c in reports:
            topo.add_columns(c)
    else:
        for r in reports:
            topo.add_report(r)
    t1 = time.process_time()
    change = topo.update(now_s)
    t2 = time.process_time()
    return (t1 - t0) / len(reports) * 1e6, (t2 - t1) * 1e3, change


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rovers", type=int, default=1000)
    p.add_argument("--ticks", type=int, default=20, help="creeping ticks, then as many still")
    p.add_argument("--creep", type=float, default=0.2, help="m/s")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-ranges", action="store_true", help="rovers without range sensors")
    p.add_argument("--sequential", action="store_true", help="one implementation after the other")
    args = p.parse_args()
    ticks = lists_per_tick(args.rovers, args.ticks, args.creep, args.seed, not args.no_ranges)
    links = sum(len(r.neighbours) for r in ticks[-1])
    cfg = SIM.core_config().topology
    with tempfile.TemporaryDirectory() as tmp:
        ref = load("topology_reference", ROOT / "tests" / "core" / "topology_reference.py")
        before = before_module(Path(tmp))
        variants: list[tuple[str, Any, bool]] = [
            ("reference", ref.Topology(ref.TopologyConfig(**_fields(cfg))), False)
        ]
        if before is not None:
            variants.append(
                ("before", before.Topology(before.TopologyConfig(**_fields(cfg))), False)
            )
        variants += [("arrays", Topology(cfg), False), ("columns", Topology(cfg), True)]
        results: dict[str, tuple[list[tuple[float, float]], list[Any]]] = {
            name: ([], []) for name, _, _ in variants
        }
        tune_collector()  # as the station does once it is up
        cols = [columns_of(reports) for reports in ticks]  # the station's to make: not timed
        # interleaved (each tick, every implementation in turn: the same load on each), or
        # one after the other (none's data in the others' caches and collections)
        order = (
            [(i, v) for v in variants for i in range(len(ticks))]
            if args.sequential
            else [(i, v) for i in range(len(ticks)) for v in variants]
        )
        for i, (name, topo, columns) in order:
            lists = cols[i] if columns else ticks[i]
            us, ms, change = one_tick(topo, lists, columns, i * DT_S)
            results[name][1].append(change)
            if i >= 5:
                results[name][0].append((us, ms))
    _, expected = results["reference"]
    for name, (_, changes) in results.items():
        same = [
            (c.edges_up, c.edges_down, c.joined, c.lost)
            == (e.edges_up, e.edges_down, e.joined, e.lost)
            for c, e in zip(changes, expected, strict=True)
        ]
        assert all(same), f"{name} disagrees with the reference at tick {same.index(False)}"
    edges = variants[-1][1].graph.number_of_edges()
    print(
        f"{args.rovers} rovers, {links} directed links, {edges} edges in G, "
        f"{2 * args.ticks} ticks timed ({args.ticks} creeping at {args.creep} m/s, "
        f"{args.ticks} still), seed {args.seed}, ranges {'unknown' if args.no_ranges else 'known'}"
        f"; {'one after the other' if args.sequential else 'interleaved'}; medians of CPU time"
    )
    base = "arrays"
    names = list(results)
    print(
        f"{'':24}"
        + "".join(f"{n:>12}" for n in names)
        + "".join(f"{n + '/' + base:>20}" for n in names if n != base)
    )
    for col, label in ((0, "add_* (us/list)"), (1, "update (ms)")):
        med = {n: statistics.median(t[col] for t in results[n][0]) for n in names}
        print(
            f"{label:24}"
            + "".join(f"{med[n]:12.2f}" for n in names)
            + "".join(f"{med[n] / med[base]:20.2f}" for n in names if n != base)
        )
    per_tick = {  # all the lists of a tick, and its update
        n: statistics.median(t[0] * args.rovers / 1e3 + t[1] for t in results[n][0]) for n in names
    }
    print(
        f"{'both, per tick (ms)':24}"
        + "".join(f"{per_tick[n]:12.2f}" for n in names)
        + "".join(f"{per_tick[n] / per_tick[base]:20.2f}" for n in names if n != base)
    )


def _fields(cfg: Any) -> dict[str, float]:
    return {
        k: getattr(cfg, k)
        for k in ("sense_up_dbm", "sense_down_dbm", "debounce_s", "stale_s", "lost_s")
    }


if __name__ == "__main__":
    main()
