"""A sweep's CSV (one row per run) and its figures (matplotlib, Agg: no display needed).

- success.png: the runs that gathered, that gathered partly (the station declared the rest
  gathered without a healthy rover: `stranded`) and that timed out;
- time.png: T against its lower bound T_lb, with T = T_lb drawn (no run can be below it);
- paths.png: each rover's path driven against its shortest path to the leader in G.
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sitl.sweep.runner import Done, Row

FIELDS = [f.name for f in dataclasses.fields(Row)]


def write_csv(path: Path, done: Sequence[Done]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for d in done:
            w.writerow({k: "" if v is None else v for k, v in dataclasses.asdict(d.row).items()})


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def write_plots(out: Path, done: Sequence[Done], title: str) -> list[Path]:
    rows = [d.row for d in done]
    written = [out / "success.png", out / "time.png", out / "paths.png"]
    gathered = sum(r.outcome == "gathered" for r in rows)
    partial = sum(r.outcome == "partial" for r in rows)
    fig, ax = plt.subplots(figsize=(4, 3.5))
    ax.bar(
        ["gathered", "partial", "timeout"],
        [gathered, partial, len(rows) - gathered - partial],
        color=["tab:green", "tab:orange", "tab:red"],
    )
    ax.set_ylabel("runs")
    ax.set_title(f"{title}\nsuccess {gathered}/{len(rows)}", fontsize=9)
    fig.tight_layout()
    fig.savefig(written[0], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4.5, 4))
    pts = [(r.T_lb_s, r.T_s) for r in rows if r.T_s is not None]
    if pts:
        xs, ys = zip(*pts, strict=True)
        ax.scatter(xs, ys, s=14)
        top = max(max(xs), max(ys))
        ax.plot([0, top], [0, top], "k--", lw=0.8, label="T = T_lb")
        ax.legend(fontsize=8)
    ax.set_xlabel("T_lb (s)")
    ax.set_ylabel("time to gather T (s)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(written[1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4.5, 4))
    pairs = [p for d in done for p in d.paths]
    if pairs:
        xs, ys = zip(*pairs, strict=True)
        ax.scatter(xs, ys, s=5, alpha=0.5)
        top = max(max(xs), max(ys))
        ax.plot([0, top], [0, top], "k--", lw=0.8, label="path = shortest path")
        ax.legend(fontsize=8)
    ax.set_xlabel("shortest path to the leader in G (m)")
    ax.set_ylabel("path driven (m)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(written[2], dpi=110)
    plt.close(fig)
    return written
