"""The report's figures, drawn with matplotlib's object API on the Agg canvas (no pyplot).

Why this exists: one function per figure of the paper, from `ReportData` to a PNG of a fixed
pixel size, so a report of any run looks the same and tests can check the files. Ground-truth
plots put east to the right and north up (the simulator's frame is x north, y east).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import networkx as nx
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from gcs_rv.log.report_data import ReportData, Series

WIDTH_PX, HEIGHT_PX, DPI = 1000, 750, 100
MAX_PANELS = 6


def _figure() -> Figure:
    return Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI, layout="constrained")


def _label(data: ReportData, rover: int) -> str:
    name = data.name(rover)
    return f"{name} (id {rover})" + (" leader" if rover == data.root else "")


def _empty(ax: Axes, why: str) -> None:
    ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes, color="grey")


def _obstacles(ax: Axes, data: ReportData) -> None:
    for o in data.obstacles:
        if "circle" in o:
            x, y, r = o["circle"]
            ax.add_patch(Circle((y, x), r, color="0.6", alpha=0.7))
        elif "polygon" in o:
            ax.add_patch(Polygon([(y, x) for x, y in o["polygon"]], closed=True, color="0.5"))


def trajectories(data: ReportData, path: Path) -> None:
    """Figs. 6 and 8: every rover's path over the obstacle map."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_title("Trajectories (ground truth)")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    if not data.trajectories:
        _empty(ax, "no ground truth in this log")
    _obstacles(ax, data)
    for rover in sorted(data.trajectories):
        pts = data.trajectories[rover]
        line = ax.plot([p[1] for p in pts], [p[0] for p in pts], label=_label(data, rover))[0]
        ax.plot(pts[0][1], pts[0][0], "o", color=line.get_color())
        ax.plot(pts[-1][1], pts[-1][0], "*" if rover == data.root else "x", color=line.get_color())
    ax.set_aspect("equal", adjustable="datalim")
    if data.trajectories:
        ax.legend(loc="best", fontsize="small")
    fig.savefig(path)


def initial_graph(data: ReportData, path: Path) -> None:
    """Fig. 5: the graph G and the shortest-path tree when the rendezvous started."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_title("Initial graph G (dashed) and tree (arrows to the parent)")
    g = data.initial_graph
    if g is None or g.number_of_nodes() == 0:
        _empty(ax, "no topology recorded after the start")
        fig.savefig(path)
        return
    pos = {n: (p[1], p[0]) for n, p in data.start_positions.items() if n in g}
    if len(pos) < g.number_of_nodes():
        pos = {n: (float(x), float(y)) for n, (x, y) in nx.spring_layout(g, seed=1).items()}
    for a, b, w in g.edges(data="weight", default=1.0):
        (xa, ya), (xb, yb) = pos[a], pos[b]
        ax.plot([xa, xb], [ya, yb], "--", color="0.6")
        ax.text((xa + xb) / 2, (ya + yb) / 2, f"{w:g}", color="0.4", fontsize="small")
    for child, parent in data.initial_tree.items():
        if child in pos and parent in pos:
            (xc, yc), (xp, yp) = pos[child], pos[parent]
            ax.annotate(
                "", (xp, yp), (xc, yc), arrowprops={"arrowstyle": "->", "color": "tab:blue"}
            )
    for n, (x, y) in pos.items():
        color = "tab:red" if n == data.root else "tab:blue"
        ax.plot(x, y, "o", ms=14, color=color)
        ax.annotate(data.name(n), (x, y), xytext=(8, 8), textcoords="offset points")
    ax.set_aspect("equal", adjustable="datalim")
    fig.savefig(path)


def _per_rover(ax: Axes, data: ReportData, series: Series, ylabel: str) -> None:
    for rover in sorted(series):
        pts = series[rover]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], label=_label(data, rover))
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if series:
        ax.legend(loc="best", fontsize="small")


def rssi(data: ReportData, path: Path) -> None:
    """Fig. 7a: each rover's RSSI of its current target, as it reported it."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_title("RSSI to the target")
    if not data.rssi_to_target:
        _empty(ax, "no neighbour report of a target")
    _per_rover(ax, data, data.rssi_to_target, "RSSI (dBm)")
    fig.savefig(path)


def speeds(data: ReportData, path: Path) -> None:
    """Figs. 7b-d: commanded and actual speed over time, one panel per rover."""
    fig = _figure()
    rovers = sorted(set(data.commanded) - {data.root or -1})[:MAX_PANELS]
    if not rovers:
        _empty(fig.add_subplot(), "no command recorded")
        fig.savefig(path)
        return
    shown = len(set(data.commanded) - {data.root or -1})
    more = f" (first {len(rovers)} of {shown})" if shown > len(rovers) else ""
    fig.suptitle(f"Commanded and actual speed{more}")
    axes = fig.subplots(len(rovers), 1, sharex=True, squeeze=False)[:, 0]
    for ax, rover in zip(axes, rovers, strict=True):
        cmd = data.commanded[rover]
        ax.step([p[0] for p in cmd], [p[1] for p in cmd], where="post", label="commanded")
        actual = data.actual_hud.get(rover) or data.actual_truth.get(rover) or []
        source = "VFR_HUD" if data.actual_hud.get(rover) else "ground truth"
        ax.plot([p[0] for p in actual], [p[1] for p in actual], label=f"actual ({source})")
        ax.set_ylabel(f"{data.name(rover)}\nm/s")
        ax.legend(loc="upper right", fontsize="x-small")
    axes[-1].set_xlabel("time (s)")
    fig.savefig(path)


def connectivity(data: ReportData, path: Path) -> None:
    """Links and graph connectivity over time: ground truth and the station's own G."""
    fig = _figure()
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.set_title("Links and connectivity")
    for rows, label in ((data.truth_links, "true links"), (data.graph_edges, "edges of G")):
        if rows:
            top.step([r[0] for r in rows], [r[1] for r in rows], where="post", label=label)
            bottom.step([r[0] for r in rows], [int(r[2]) for r in rows], where="post", label=label)
    top.set_ylabel("links")
    bottom.set_ylabel("connected (1) / split (0)")
    bottom.set_yticks([0, 1])
    bottom.set_xlabel("time (s)")
    if data.truth_links or data.graph_edges:
        top.legend(loc="best", fontsize="small")
    else:
        _empty(top, "no links recorded")
    fig.savefig(path)


FIGURES: dict[str, Callable[[ReportData, Path], None]] = {
    "fig5_initial_graph.png": initial_graph,
    "fig6_trajectories.png": trajectories,
    "fig7a_rssi.png": rssi,
    "fig7bd_speed.png": speeds,
    "links_connectivity.png": connectivity,
}
