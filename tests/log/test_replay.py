"""The replay: a seekable timeline of a recorded run, its views, and the Textual app driven by
its pilot (play/pause, speed, seek)."""

from __future__ import annotations

import io

import pytest

from gcs_rv.log.replay_app import SPEEDS, Player, ReplayApp
from gcs_rv.log.timeline import Timeline, load
from gcs_rv.log.views import event_text, status_line, topology_text, tree_text, vehicle_rows
from tests.log.conftest import RunLog


@pytest.fixture(scope="module")
def timeline(paper3: RunLog) -> Timeline:
    return load(io.BytesIO(paper3.data))


def test_the_timeline_spans_the_run_and_seeks_to_what_was_known(
    timeline: Timeline, paper3: RunLog
) -> None:
    assert timeline.start_ns == 0
    assert timeline.end_ns == round(paper3.recorded.end_s * 1e9)
    early, late = timeline.at(30 * 10**9), timeline.at(timeline.end_ns)
    assert early.decision is not None and early.decision["t_s"] == 30.0
    assert late.decision is not None and late.decision["gathered"]
    assert early.truth is not None and early.truth["t_s"] == 30.0
    assert early.topology is not None and early.topology["t_s"] <= 30.0
    # R1 (id 2) is powered off at 20 s: the station sees it lost a few seconds later
    assert any(e["kind"] == "rover_lost" for e in timeline.at(40 * 10**9).events)
    assert not any(e["kind"] == "rover_lost" for e in timeline.at(19 * 10**9).events)
    assert timeline.at(-1).decision is None


def test_the_views_show_vehicles_tree_topology_and_events(timeline: Timeline) -> None:
    snap = timeline.at(100 * 10**9)
    rows = {str(r[0]): r for r in vehicle_rows(snap)}
    assert set(rows) == {"#1", "#2", "#3", "#4"}  # system ids
    assert str(rows["#1"][1]) == "R0"  # the simulator's name
    assert str(rows["#1"][2]) == "root" and str(rows["#2"][10]) == "OFF"
    assert str(rows["#3"][3]) in ("R0#1", "R3#4")  # targets by name and id, as the TUI says
    tree = tree_text(snap).plain
    assert tree.startswith("R0#1 root") and "R3#4" in tree
    drawing = topology_text(snap, 60, 16).plain
    assert "R0#1" in drawing and "R3#4" in drawing and len(drawing.splitlines()) == 16
    assert "lost" in event_text(snap).plain
    assert "paused" in status_line(5.0, 0.0, 10.0, 2.0, False)


def test_the_player_clock() -> None:
    p = Player(0, 10 * 10**9)
    p.advance(1.0)
    assert p.t_ns == 10**9
    p.faster(2)
    assert p.speed == SPEEDS[2]
    p.faster(100)
    assert p.speed == 100.0
    p.advance(1.0)
    assert p.t_ns == 10 * 10**9 and not p.playing  # stops at the end
    p.seek(-5)
    assert p.t_ns == 0
    p.faster(-100)
    assert p.speed == 1.0


async def test_the_app_plays_pauses_changes_speed_and_seeks(timeline: Timeline) -> None:
    wall = [0.0]
    app = ReplayApp(timeline, speed=10.0, wall_clock=lambda: wall[0], tick_s=0.05)
    async with app.run_test(size=(140, 45)) as pilot:
        wall[0] = 1.0
        await pilot.pause(0.15)
        assert app.player.t_ns == 10 * 10**9  # one wall second at x10
        await pilot.press("space")
        assert not app.player.playing
        await pilot.press("plus")
        assert app.player.speed == 20.0
        await pilot.press("right")
        assert app.player.t_ns == 20 * 10**9
        await pilot.press("end")
        assert app.player.t_ns == timeline.end_ns
        await pilot.press("home")
        await pilot.press("right", "right", "right")
        assert app.player.t_ns == 30 * 10**9
        await pilot.pause()
        status = app.query_one("#status").render()
        assert "x20" in str(status) and "30.0 s" in str(status)
        table = app.query_one("#vehicles")
        assert table.row_count == 4  # type: ignore[attr-defined]
        await pilot.press("q")
