"""G from neighbour reports: both ends must sense, hysteresis, staleness, lost rovers."""

from __future__ import annotations

import math

import pytest

from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.core.topology import Topology, TopologyConfig

CFG = TopologyConfig(
    sense_up_dbm=-70.0, sense_down_dbm=-80.0, debounce_s=2.0, stale_s=3.0, lost_s=5.0
)


def report(
    rover: int, t_s: float, *seen: tuple[int, float], range_m: float | None = None
) -> NeighbourReport:
    return NeighbourReport(rover, t_s, tuple(Neighbour(n, 0.1, rssi, range_m) for n, rssi in seen))


def both(topo: Topology, t_s: float, rssi: float, range_m: float | None = None) -> None:
    topo.add_report(report(1, t_s, (2, rssi), range_m=range_m))
    topo.add_report(report(2, t_s, (1, rssi), range_m=range_m))


def test_an_edge_needs_both_ends_and_the_debounce() -> None:
    topo = Topology(CFG)
    for t in (0.0, 1.0, 2.0, 3.0):
        topo.add_report(report(1, t, (2, -60.0)))
        topo.add_report(report(2, t))  # 2 does not sense 1
        assert not topo.update(t).edges_up
    topo = Topology(CFG)
    changes = []
    for t in (0.0, 1.0, 2.0):
        both(topo, t, -60.0)
        changes.append(topo.update(t))
    assert [c.edges_up for c in changes] == [(), (), ((1, 2),)]
    assert topo.graph.edges[1, 2]["weight"] == 1.0


def test_hysteresis_keeps_the_edge_between_the_thresholds() -> None:
    topo = Topology(CFG)
    for t in (0.0, 1.0, 2.0):
        both(topo, t, -60.0)
        topo.update(t)
    assert topo.graph.has_edge(1, 2)
    both(topo, 3.0, -75.0)  # below sense_up, above sense_down: stays up
    assert not topo.update(3.0).edges_down
    both(topo, 4.0, -81.0)
    assert topo.update(4.0).edges_down == ((1, 2),)
    # Coming back needs the full debounce again, and a dip below sense_up restarts it.
    for t, rssi in ((5.0, -60.0), (6.0, -72.0), (7.0, -60.0), (8.0, -60.0)):
        both(topo, t, rssi)
        assert not topo.update(t).edges_up
    both(topo, 9.0, -60.0)
    assert topo.update(9.0).edges_up == ((1, 2),)


def test_a_silent_end_drops_the_edge_after_stale_and_the_rover_after_lost() -> None:
    topo = Topology(CFG)
    for t in (0.0, 1.0, 2.0):
        both(topo, t, -60.0)
        topo.update(t)
    topo.add_report(report(1, 3.0, (2, -60.0)))
    topo.add_report(report(1, 5.0, (2, -60.0)))
    assert not topo.update(5.0).edges_down  # 2's last sample is 3 s old: not yet stale
    topo.add_report(report(1, 5.5, (2, -60.0)))
    change = topo.update(5.5)
    assert change.edges_down == ((1, 2),) and change.lost == ()
    topo.add_report(report(1, 7.5, (2, -60.0)))
    change = topo.update(7.5)
    assert change.lost == (2,)
    assert set(topo.graph.nodes) == {1}
    assert topo.sensed(1, 2, 7.5) is not None  # 1 still hears something claiming to be 2


def test_a_heartbeat_keeps_a_rover_in_g_without_edges() -> None:
    topo = Topology(CFG)
    topo.add_report(report(1, 0.0))
    topo.note_alive(2, 0.0)
    assert topo.update(0.0).joined == (1, 2)
    topo.note_alive(2, 4.0)
    assert topo.update(6.0).lost == (1,)
    assert set(topo.graph.nodes) == {2}


def test_weight_is_the_mean_range_when_both_ends_report_one() -> None:
    topo = Topology(TopologyConfig(debounce_s=0.0))
    topo.add_report(NeighbourReport(1, 0.0, (Neighbour(2, 0.0, -50.0, 10.0),)))
    topo.add_report(NeighbourReport(2, 0.0, (Neighbour(1, 0.0, -50.0, 12.0),)))
    topo.update(0.0)
    assert topo.graph.edges[1, 2]["weight"] == pytest.approx(11.0)
    topo.add_report(NeighbourReport(2, 1.0, (Neighbour(1, 0.0, -50.0, None),)))
    topo.update(1.0)
    assert topo.graph.edges[1, 2]["weight"] == 1.0


@pytest.mark.parametrize(
    "bad",
    [
        Neighbour(1, 0.0, -50.0),  # a rover listing itself
        Neighbour(2, math.nan, -50.0),
        Neighbour(2, 0.0, math.inf),
        Neighbour(2, 0.0, -50.0, -1.0),
        Neighbour(2, 0.0, -50.0, math.nan),
    ],
)
def test_malformed_entries_never_make_an_edge(bad: Neighbour) -> None:
    topo = Topology(TopologyConfig(debounce_s=0.0))
    for t in (0.0, 1.0):
        topo.add_report(NeighbourReport(1, t, (bad,)))
        topo.add_report(NeighbourReport(2, t, (Neighbour(1, 0.0, -50.0),)))
        topo.update(t)
    assert topo.graph.number_of_edges() == 0


def test_a_late_older_report_changes_nothing() -> None:
    topo = Topology(TopologyConfig(debounce_s=0.0))
    both(topo, 5.0, -50.0)
    topo.update(5.0)
    topo.add_report(report(1, 1.0, (2, -95.0)))
    assert not topo.update(5.0).edges_down


def test_bad_thresholds_are_refused() -> None:
    with pytest.raises(ValueError, match="sense_down_dbm"):
        TopologyConfig(sense_up_dbm=-90.0, sense_down_dbm=-80.0)


def test_forwarded_edges_fill_in_only_where_an_end_is_not_heard_directly() -> None:
    topo = Topology(TopologyConfig(debounce_s=0.0, stale_s=3.0, lost_s=5.0))
    topo.note_alive(3, 0.0)  # 3 is alive (a heartbeat) but the station gets no list from it
    both(topo, 0.0, -90.0)  # 1 and 2 report each other, too weak for an edge
    topo.set_forwarded({(1, 2): 7.0, (2, 3): 4.0})
    topo.update(0.0)
    assert sorted(topo.graph.edges) == [(2, 3)]  # 1-2: the direct lists decide
    assert topo.graph.edges[2, 3]["weight"] == 4.0
    topo.set_forwarded({})
    assert topo.update(1.0).edges_down == ((2, 3),)


def test_a_neighbour_left_out_of_a_newer_list_is_down_at_once() -> None:
    topo = Topology(CFG)
    for t in (0.0, 1.0, 2.0):
        both(topo, t, -60.0)
        topo.update(t)
    assert topo.graph.has_edge(1, 2)
    topo.add_report(report(1, 2.5))  # 1 no longer lists 2
    assert topo.sensed(1, 2, 2.5) is None
    assert topo.update(2.5).edges_down == ((1, 2),)
    assert topo.sensed(2, 1, 2.5) is not None  # 2 still senses 1: one-sided


def test_coming_up_names_a_pending_edge_until_it_is_up_or_dropped() -> None:
    topo = Topology(CFG)
    topo.add_report(report(1, 0.0, (2, -60.0)))
    topo.add_report(report(2, 0.0, (1, -75.0)))  # 2 senses 1, below sense_up: not pending
    topo.update(0.0)
    assert topo.coming_up() == {(1, 2)}  # 1's sense of 2 is pending
    for t in (1.0, 2.0):
        both(topo, t, -60.0)
        topo.update(t)
        assert topo.coming_up() == {(1, 2)}  # up at 2 s, 2's sense of 1 pending from 1 s
    both(topo, 3.0, -60.0)
    topo.update(3.0)
    assert topo.graph.has_edge(1, 2) and topo.coming_up() == set()
    topo = Topology(CFG)
    topo.add_report(report(3, 0.0, (1, -60.0)))
    topo.update(0.0)
    assert topo.coming_up() == {(1, 3)}
    topo.add_report(report(3, 1.0, (1, -72.0)))  # a dip below sense_up: back to DOWN
    topo.update(1.0)
    assert topo.coming_up() == set()
    topo.add_report(report(3, 2.0, (1, -60.0)))
    topo.update(2.0 + CFG.stale_s + 0.1)  # and a pending sense that went stale is not
    assert topo.coming_up() == set()


def silent_then(gap_s: float, rssi: float) -> tuple[Topology, bool]:
    """1 and 2 up by t=2 s; then 1 falls silent for gap_s while 2 keeps listing it; then both
    list each other at `rssi`. Did the edge come straight back?"""
    topo = Topology(CFG)
    for t in (0.0, 1.0, 2.0):
        both(topo, t, -60.0)
        topo.update(t)
    assert topo.graph.has_edge(1, 2)
    t = 2.5
    while t < 2.0 + gap_s:
        topo.add_report(report(2, t, (1, -75.0)))
        topo.update(t)
        t += 0.5
    assert not topo.graph.has_edge(1, 2)  # 1's sense of 2 went stale
    both(topo, 2.0 + gap_s, rssi)
    return topo, bool(topo.update(2.0 + gap_s).edges_up)


def test_an_edge_down_by_silence_alone_comes_back_with_the_next_list() -> None:
    assert silent_then(4.0, -75.0)[1]  # between the thresholds: back at once, no debounce
    assert silent_then(4.0, -60.0)[1]
    # A silence longer than lost_s, or a weak first sample, goes through the debounce again.
    assert not silent_then(CFG.lost_s + 1.0, -75.0)[1]
    assert not silent_then(4.0, -81.0)[1]
    topo, back = silent_then(CFG.lost_s + 1.0, -60.0)
    assert not back
    for t in (CFG.lost_s + 4.0, CFG.lost_s + 5.0):  # the usual way
        both(topo, t, -60.0)
        topo.update(t)
    assert topo.graph.has_edge(1, 2)
