"""The TUI's views of the station: the vehicles table rows, the tree, the topology drawing.

Pure functions from the station's state to what a widget shows ("attributes down"), so the
app only moves values into widgets and the formatting can be tested without a terminal.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import networkx as nx
from rich.text import Text

from gcs_rv.core.model import RoverState, RoverView
from gcs_rv.station.station import Station

COLUMNS = (
    "rover",
    "link",
    "loss",
    "mode",
    "armed",
    "batt",
    "speed",
    "state",
    "target",
    "parent",
    "children",
    "bearing",
    "rssi",
    "cmd",
    "fault",
)

STATE_STYLE = {
    RoverState.ROOT: "bold cyan",
    RoverState.MOVING: "green",
    RoverState.WAITING: "yellow",
    RoverState.MERGED: "blue",
    RoverState.ARRIVED: "bold green",
    RoverState.FOLLOWING: "cyan",
    RoverState.UNREACHABLE: "magenta",
    RoverState.FAULTY: "bold red",
    RoverState.LOST: "red",
    RoverState.IDLE: "dim",
}


def _fmt(value: float | None, spec: str, unit: str = "") -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:{spec}}{unit}"


def vehicle_rows(
    station: Station, now_wall_s: float, names: Mapping[int, str] | None = None
) -> list[tuple[int, tuple[str | Text, ...]]]:
    """One row per rover (autopilot seen or in the plan), keyed by system id.

    `now_wall_s` is the link's clock (heartbeat ages are measured on it); `names` are the
    rovers' names where known (the simulator's), shown beside the system id.
    """
    names = names or {}
    views: Mapping[int, RoverView] = {
        v.rover_id: v for v in (station.result.views if station.result else ())
    }
    aps = station.autopilots()
    rows: list[tuple[int, tuple[str | Text, ...]]] = []
    for rover in sorted(set(views) | set(aps)):
        v, ap = views.get(rover), aps.get(rover)
        inputs = station.inbound.rovers.get(rover)
        seen = inputs.neighbours.get(v.target_id) if inputs and v and v.target_id else None
        cmd = station.commanded.get(rover)
        state = v.state if v else RoverState.IDLE
        age = None if ap is None else max(now_wall_s - ap.last_heartbeat_s, 0.0)
        fault = next(
            (
                e.detail
                for e in reversed(station.events)
                if e.kind == "fault" and e.rover_id == rover
            ),
            "",
        )
        rows.append(
            (
                rover,
                (
                    f"{rover} {names[rover]}" if rover in names else str(rover),
                    _fmt(age, ".1f", "s") if ap else "none",
                    _fmt(ap.link.packet_loss * 100 if ap else None, ".0f", "%"),
                    (ap.mode or "?") if ap else "-",
                    ("yes" if ap.armed else "no") if ap else "-",
                    _fmt(
                        ap.battery_remaining * 100
                        if ap and ap.battery_remaining is not None
                        else None,
                        ".0f",
                        "%",
                    ),
                    _fmt(ap.ground_speed_m_s if ap else None, ".2f"),
                    Text(state.value, style=STATE_STYLE[state]),
                    f"#{v.target_id}" if v and v.target_id else "-",
                    f"#{v.parent_id}" if v and v.parent_id else "-",
                    " ".join(f"#{c}" for c in v.children) if v and v.children else "-",
                    _fmt(math.degrees(seen.bearing_rad) if seen else None, "+.0f", "°"),
                    _fmt(seen.rssi_dbm if seen else None, ".0f"),
                    _fmt(cmd.speed_m_s if cmd else None, ".2f"),
                    Text(fault[:30], style="red") if fault else "",
                ),
            )
        )
    return rows


def tree_lines(station: Station) -> dict[int | None, list[int]]:
    """children by parent (None: the root's own entry) of the current shortest-path tree."""
    result = station.result
    if result is None:
        return {}
    tree = result.tree
    kids: dict[int | None, list[int]] = {None: [tree.root] if tree.root in tree.members else []}
    for child, parent in tree.parent.items():
        kids.setdefault(parent, []).append(child)
    for v in kids.values():
        v.sort()
    return kids


def draw_topology(
    graph: nx.Graph[int],
    tree_parent: Mapping[int, int],
    positions: Mapping[int, tuple[float, float]] | None,
    width: int,
    height: int,
    root: int | None = None,
    names: Mapping[int, str] | None = None,
) -> Text:
    """A character drawing of G: rovers as labels (their names where known, else `#id`),
    edges as dots, tree edges as lines.

    Positions are ground truth from the simulator when it gives them (display only), else a
    spring layout of the graph (seeded, so the drawing is stable).
    """
    width, height = max(width, 10), max(height, 4)
    nodes = sorted(graph.nodes)
    if not nodes:
        return Text("no rovers in the graph yet", style="dim")
    if positions and all(n in positions for n in nodes):
        pos = {n: (positions[n][1], positions[n][0]) for n in nodes}  # east right, north up
    else:
        pos = {n: (float(x), float(y)) for n, (x, y) in nx.spring_layout(graph, seed=1).items()}
    xs, ys = [p[0] for p in pos.values()], [p[1] for p in pos.values()]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    sx = (width - 4) / (x1 - x0 or 1.0)
    sy = (height - 2) / (y1 - y0 or 1.0)

    def cell(n: int) -> tuple[int, int]:
        x, y = pos[n]
        return round((x - x0) * sx) + 1, height - 2 - round((y - y0) * sy)

    grid = [[" "] * width for _ in range(height)]
    styles: dict[tuple[int, int], str] = {}
    tree_edges = {frozenset((c, p)) for c, p in tree_parent.items()}
    for a, b in graph.edges:
        (ca, ra), (cb, rb) = cell(a), cell(b)
        is_tree = frozenset((a, b)) in tree_edges
        steps = max(abs(cb - ca), abs(rb - ra), 1)
        for k in range(1, steps):
            c = ca + (cb - ca) * k // steps
            r = ra + (rb - ra) * k // steps
            if 0 <= r < height and 0 <= c < width and (grid[r][c] == " " or is_tree):
                grid[r][c] = "·" if not is_tree else "•"
                styles[(r, c)] = "blue" if is_tree else "dim"
    for n in nodes:
        c, r = cell(n)
        label = (names or {}).get(n) or f"#{n}"
        for i, ch in enumerate(label):
            if 0 <= r < height and 0 <= c + i < width:
                grid[r][c + i] = ch
                styles[(r, c + i)] = "bold cyan" if n == root else "bold"
    text = Text()
    for r, row in enumerate(grid):
        for c, ch in enumerate(row):
            text.append(ch, style=styles.get((r, c), ""))
        text.append("\n")
    return text
