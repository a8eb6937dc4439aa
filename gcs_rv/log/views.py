"""What the replay shows of a snapshot: vehicle rows, the tree, the topology, the events (pure).

Why this exists: the replay app only moves these values into its widgets ("attributes down"),
so what it shows can be tested without a terminal. The topology drawing is the TUI's idea
(gcs_rv.tui.widgets.draw_topology) redone on plain values: the log may not import the TUI,
which imports the station's loop and the link.
"""

from __future__ import annotations

import math
from typing import Any

from rich.text import Text

from gcs_rv.labels import rover_label
from gcs_rv.log.timeline import Snapshot

COLUMNS = (
    "rover",
    "name",
    "state",
    "target",
    "parent",
    "cmd m/s",
    "x m",
    "y m",
    "speed",
    "mode",
    "power",
)
STATE_STYLE = {
    "root": "bold cyan",
    "moving": "green",
    "waiting": "yellow",
    "merged": "blue",
    "arrived": "bold green",
    "following": "cyan",
    "unreachable": "magenta",
    "faulty": "bold red",
    "lost": "red",
    "idle": "dim",
}


def names(snap: Snapshot) -> dict[int, str]:
    """The rovers' names in the snapshot's ground truth (display only)."""
    return {
        int(r["id"]): str(r["name"]) for r in (snap.truth or {}).get("rovers", []) if r.get("name")
    }


def _num(value: Any, spec: str) -> str:
    if not isinstance(value, int | float) or not math.isfinite(value):
        return "-"
    return f"{value:{spec}}"


def vehicle_rows(snap: Snapshot) -> list[tuple[str | Text, ...]]:
    d = snap.decision or {}
    states, targets, parent = d.get("states", {}), d.get("targets", {}), d.get("parent", {})
    commands = d.get("commands", {})
    truth = {str(r["id"]): r for r in (snap.truth or {}).get("rovers", [])}
    named = names(snap)
    rows: list[tuple[str | Text, ...]] = []
    for key in sorted(set(states) | set(truth), key=int):
        t = truth.get(key, {})
        state = states.get(key, "-")
        cmd = commands.get(key)
        rows.append(
            (
                rover_label(int(key)),
                str(t.get("name") or "-"),
                Text(state, style=STATE_STYLE.get(state, "")),
                rover_label(int(targets[key]), named) if targets.get(key) else "-",
                rover_label(int(parent[key]), named) if parent.get(key) else "-",
                _num(math.hypot(cmd[0] or 0.0, cmd[1] or 0.0), ".2f") if cmd else "-",
                _num(t.get("x_m"), ".1f"),
                _num(t.get("y_m"), ".1f"),
                _num(t.get("speed_m_s"), ".2f"),
                str(t.get("mode", "-")),
                ("on" if t.get("powered", True) else "OFF") if t else "-",
            )
        )
    return rows


def tree_text(snap: Snapshot) -> Text:
    d = snap.decision
    if d is None:
        return Text("no decision yet", style="dim")
    kids: dict[int, list[int]] = {}
    for child, par in d.get("parent", {}).items():
        kids.setdefault(int(par), []).append(int(child))
    states = d.get("states", {})
    named = names(snap)
    text = Text()

    def walk(node: int, depth: int) -> None:
        state = states.get(str(node), "")
        text.append(
            "  " * depth + f"{rover_label(node, named)} ", style="bold" if depth == 0 else ""
        )
        text.append(f"{state}\n", style=STATE_STYLE.get(state, "dim"))
        for child in sorted(kids.get(node, [])):
            walk(child, depth + 1)

    walk(int(d["root"]), 0)
    if d.get("unreachable"):
        lost = " ".join(rover_label(int(r), named) for r in d["unreachable"])
        text.append(f"unreachable: {lost}", style="magenta")
    return text


def _layout(snap: Snapshot, nodes: list[int]) -> dict[int, tuple[float, float]]:
    truth = {int(r["id"]): r for r in (snap.truth or {}).get("rovers", [])}
    if all(n in truth for n in nodes):
        return {n: (float(truth[n]["y_m"]), float(truth[n]["x_m"])) for n in nodes}  # east, north
    step = 2 * math.pi / max(len(nodes), 1)
    return {n: (math.cos(i * step), math.sin(i * step)) for i, n in enumerate(nodes)}


def topology_text(snap: Snapshot, width: int, height: int) -> Text:
    """G as characters: rovers as labels, edges as dots, tree edges as bullets."""
    width, height = max(width, 10), max(height, 4)
    topo = snap.topology
    nodes = sorted(topo["nodes"]) if topo else []
    if not nodes:
        return Text("no topology yet", style="dim")
    assert topo is not None
    pos = _layout(snap, nodes)
    xs, ys = [p[0] for p in pos.values()], [p[1] for p in pos.values()]
    x0, y0 = min(xs), min(ys)
    sx = (width - 5) / ((max(xs) - x0) or 1.0)
    sy = (height - 2) / ((max(ys) - y0) or 1.0)
    cells = {
        n: (round((x - x0) * sx) + 1, height - 2 - round((y - y0) * sy))
        for n, (x, y) in pos.items()
    }

    grid = [[" "] * width for _ in range(height)]
    styles: dict[tuple[int, int], str] = {}
    parent = (snap.decision or {}).get("parent", {})
    tree = {frozenset((int(c), int(p))) for c, p in parent.items()}
    for edge in topo["edges"]:
        a, b = int(edge["a"]), int(edge["b"])
        if a not in pos or b not in pos:
            continue
        (ca, ra), (cb, rb) = cells[a], cells[b]
        is_tree = frozenset((a, b)) in tree
        steps = max(abs(cb - ca), abs(rb - ra), 1)
        for k in range(1, steps):
            c, r = ca + (cb - ca) * k // steps, ra + (rb - ra) * k // steps
            if 0 <= r < height and 0 <= c < width and (grid[r][c] == " " or is_tree):
                grid[r][c] = "•" if is_tree else "·"
                styles[(r, c)] = "blue" if is_tree else "dim"
    root = (snap.decision or {}).get("root")
    named = names(snap)
    for n in nodes:
        c, r = cells[n]
        for i, ch in enumerate(rover_label(n, named)):
            if 0 <= r < height and 0 <= c + i < width:
                grid[r][c + i] = ch
                styles[(r, c + i)] = "bold cyan" if n == root else "bold"
    return _styled(grid, styles)


def _styled(grid: list[list[str]], styles: dict[tuple[int, int], str]) -> Text:
    """The grid as Text, one append per run of cells of the same style."""
    text = Text()
    for r, row in enumerate(grid):
        run, run_style = "", ""
        for c, ch in enumerate(row):
            style = styles.get((r, c), "")
            if style != run_style and run:
                text.append(run, style=run_style)
                run = ""
            run, run_style = run + ch, style
        text.append(run + "\n", style=run_style)
    return text


def event_text(snap: Snapshot, lines: int = 12) -> Text:
    text = Text()
    named = names(snap)
    for e in snap.events[-lines:]:
        who = "" if e.get("rover_id") is None else f"{rover_label(int(e['rover_id']), named)} "
        other = "" if e.get("other_id") is None else f"-> {rover_label(int(e['other_id']), named)} "
        line = f"{e.get('t_s', 0.0):8.1f}  {who}{str(e.get('kind', '')).replace('_', ' ')} "
        text.append(
            line + f"{other}{e.get('detail', '')}".rstrip() + "\n",
            style="red" if e.get("warning") else "",
        )
    return text


def status_line(t_s: float, start_s: float, end_s: float, speed: float, playing: bool) -> str:
    span = max(end_s - start_s, 1e-9)
    frac = min(max((t_s - start_s) / span, 0.0), 1.0)
    bar = "█" * round(frac * 30)
    mode = "▶ playing" if playing else "⏸ paused"
    return f"{mode} x{speed:g}   t = {t_s:8.1f} s / {end_s:.1f} s  [{bar:<30}]"
