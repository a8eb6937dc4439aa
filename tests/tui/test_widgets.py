"""The TUI's pure views: the topology drawing and the tree shape."""

from __future__ import annotations

import networkx as nx

from gcs_rv.tui.widgets import draw_topology


def test_drawing_places_every_rover_and_marks_tree_edges() -> None:
    g: nx.Graph[int] = nx.Graph([(1, 2), (1, 4), (2, 3), (3, 4)])
    positions = {1: (0.0, 0.0), 2: (0.0, 30.0), 3: (30.0, 30.0), 4: (30.0, 0.0)}
    names = {1: "R1", 2: "R2", 3: "R3"}  # 4 has no name: drawn by its system id
    text = draw_topology(g, {2: 1, 4: 1, 3: 2}, positions, 40, 12, root=1, names=names).plain
    lines = text.splitlines()
    assert len(lines) == 12
    for label in ("R1", "R2", "R3", "#4"):
        assert label in text
    # north up, east right: R1 (0, 0) bottom left, R3 (30 N, 30 E) top right
    bottom = next(i for i, ln in enumerate(lines) if "R1" in ln)
    top = next(i for i, ln in enumerate(lines) if "R3" in ln)
    assert top < bottom
    assert lines[bottom].index("R1") < lines[top].index("R3")
    assert "•" in text  # tree edges
    assert "·" in text  # the non-tree edge 3-4


def test_without_positions_a_layout_is_drawn_and_an_empty_graph_says_so() -> None:
    g: nx.Graph[int] = nx.path_graph([5, 6, 7])
    text = draw_topology(g, {6: 5, 7: 6}, None, 30, 8).plain
    assert all(f"#{n}" in text for n in (5, 6, 7))
    assert "no rovers" in draw_topology(nx.Graph(), {}, None, 30, 8).plain


async def test_the_event_log_writes_each_event_once() -> None:
    from gcs_rv.tui.app import GroundStation
    from tests.tui.test_snapshot import field_station

    station, truth = field_station()
    app = GroundStation(station, truth, wall_clock=lambda: 100.0)
    async with app.run_test(size=(160, 48)) as pilot:
        await pilot.pause(0.6)  # a few refreshes
        assert len(app.event_log.lines) == station.events_total
        station.emit("phase", detail="one more")
        await pilot.pause(0.6)
        assert len(app.event_log.lines) == station.events_total
