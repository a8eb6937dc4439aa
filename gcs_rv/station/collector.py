"""The garbage collector tuned for the station's control loop (issue 8).

A tick at 1000 rovers makes and drops on the order of 100,000 tracked objects (decoded
messages, neighbours, reports, views), nearly all freed by reference counting, never by the
collector. With CPython's default generation-0 threshold (700 allocations) that volume sets
off a young collection every few hundred rovers and, through them, full collections of a heap
that grows with the fleet; in bench/bench_station_tick.py they took 7 % of a tick at 1000
rovers on a quiet machine (docs/benchmarks.md, "Station scale").

`tune_collector` is called once, after start-up, by the station's entry point (gcs_rv/cli.py)
and by the bench, so that both run the same settings:

- `gc.freeze()` moves what start-up built (modules, the dialect's classes, the link, the
  station) to the permanent generation, which no later collection scans;
- generation 0 is collected every `GEN0_THRESHOLD` net allocations instead of 700. This only
  spaces collections out: every collection still runs, and cyclic garbage is still freed, a
  few thousand objects later. Generations 1 and 2 keep their thresholds.
"""

from __future__ import annotations

import gc

GEN0_THRESHOLD = 10_000


def tune_collector(gen0_threshold: int = GEN0_THRESHOLD) -> None:
    """Freeze the start-up heap and collect generation 0 less often (never disable it)."""
    if gen0_threshold <= 0:
        raise ValueError("gen0_threshold must be positive (0 would disable the collector)")
    gc.collect()
    gc.freeze()
    _, gen1, gen2 = gc.get_threshold()
    gc.set_threshold(gen0_threshold, gen1, gen2)
