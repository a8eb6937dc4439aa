"""The neighbour tracker at its exact bounds (companion/neighbours.py): the detection
thresholds and the staleness at exactly their values, the ids a list can carry, a range
sensor's nonsense, the quality's window, what is listed and what is not. With `rssi_tau_s`
0 the filter takes each sample as it is, so a level can sit exactly on a threshold."""

from __future__ import annotations

import math

import pytest

from companion.doa import DoaEstimate
from companion.neighbours import Detection, DetectionConfig, NeighbourTracker, NeighbourView

RAW = DetectionConfig(rssi_tau_s=0.0)  # up -80, down -83, debounce 2 s, stale 3 s


def est(rssi_dbm: float, bearing_rad: float = 0.1, confidence: float = 1.0) -> DoaEstimate:
    return DoaEstimate(bearing_rad, rssi_dbm, confidence)


def seen(tracker: NeighbourTracker, n: int) -> NeighbourView:
    """Neighbour n's view, which must be there."""
    view = tracker.view(n)
    assert view is not None, f"{n} is not tracked"
    return view


def up(tracker: NeighbourTracker, n: int, rssi_dbm: float, t0_s: float = 0.0) -> float:
    """Neighbour n heard at `rssi_dbm` every half second until past the debounce: UP."""
    t_s = t0_s
    while t_s <= t0_s + 2.0:
        tracker.update({n: est(rssi_dbm)}, t_s)
        t_s += 0.5
    assert seen(tracker, n).detection is Detection.UP
    return t_s


@pytest.mark.parametrize(
    ("kwargs", "ok"),
    [
        ({"sense_up_dbm": -80.0, "sense_down_dbm": -80.0}, True),
        ({"sense_up_dbm": -80.0, "sense_down_dbm": -79.0}, False),
        ({"stability_sweeps": 1}, True),
        ({"stability_sweeps": 0}, False),
    ],
)
def test_the_detection_config_at_its_bounds(kwargs: dict[str, float], ok: bool) -> None:
    if ok:
        DetectionConfig(**kwargs)  # type: ignore[arg-type]
    else:
        with pytest.raises(ValueError, match=r"sense_down|stability"):
            DetectionConfig(**kwargs)  # type: ignore[arg-type]


def test_exactly_the_sense_up_level_comes_up_and_exactly_sense_down_holds_up() -> None:
    tracker = NeighbourTracker(1, RAW)
    t_s = up(tracker, 2, RAW.sense_up_dbm)
    tracker.update({2: est(RAW.sense_down_dbm)}, t_s)
    assert seen(tracker, 2).detection is Detection.UP
    tracker.update({2: est(RAW.sense_down_dbm - 0.5)}, t_s + 0.5)
    assert tracker.view(2) is None  # down, and too weak to be worth tracking


def test_a_stranger_at_exactly_sense_down_is_tracked_and_one_below_is_not() -> None:
    tracker = NeighbourTracker(1, RAW)
    tracker.update({2: est(RAW.sense_down_dbm), 3: est(RAW.sense_down_dbm - 0.5)}, 0.0)
    assert seen(tracker, 2).detection is Detection.DOWN
    assert tracker.view(3) is None


def test_a_track_lasts_exactly_the_stale_time() -> None:
    tracker = NeighbourTracker(1, RAW)
    tracker.update({2: est(-60.0)}, 0.0)
    tracker.expire(RAW.stale_s)
    assert tracker.view(2) is not None
    tracker.expire(RAW.stale_s + 0.25)
    assert tracker.view(2) is None


def test_a_sample_exactly_the_stale_time_later_is_filtered_into_the_track() -> None:
    tracker = NeighbourTracker(1, DetectionConfig())  # rssi_tau_s 1 s
    tracker.update({2: est(-60.0)}, 0.0)
    tracker.update({2: est(-70.0)}, 3.0)  # 3.0 s later: still the same track
    expected = -60.0 + (1.0 - math.exp(-3.0)) * -10.0
    assert seen(tracker, 2).rssi_dbm == pytest.approx(expected)


def test_only_the_ids_a_list_can_carry_are_taken_in() -> None:
    tracker = NeighbourTracker(5, RAW)
    tracker.update(
        {
            0: est(-60.0),
            1: est(-60.0),
            5: est(-60.0),  # itself: skipped, not counted
            250: est(-60.0),
            251: est(-60.0),
            3: est(math.nan),
            4: est(-60.0, bearing_rad=math.inf),
        },
        0.0,
    )
    assert [v.system_id for v in tracker.views()] == [1, 250]
    assert tracker.ignored == 4


def test_a_range_sensors_nonsense_is_no_range_and_a_first_range_is_taken_as_it_is() -> None:
    tracker = NeighbourTracker(1, DetectionConfig())
    tracker.update({2: est(-60.0), 3: est(-60.0), 4: est(-60.0)}, 0.0, ranges_m={2: -1.0})
    assert seen(tracker, 2).range_m is None
    tracker.update({2: est(-60.0), 3: est(-60.0)}, 0.5, ranges_m={2: 4.0, 3: math.inf})
    assert seen(tracker, 2).range_m == 4.0
    assert seen(tracker, 3).range_m is None
    tracker.update({4: est(-60.0)}, 0.6, ranges_m={4: 0.0})  # touching: a range of 0
    assert seen(tracker, 4).range_m == 0.0


def test_the_quality_is_over_the_last_stability_sweeps() -> None:
    tracker = NeighbourTracker(1, RAW)  # 4 sweeps
    for t_s, heard in ((0.0, True), (0.5, False), (1.0, True), (1.5, True), (2.0, False)):
        tracker.update({2: est(-60.0)} if heard else {}, t_s)
    # the last four: False, True, True, False (the first sweep has left the window)
    assert seen(tracker, 2).quality == pytest.approx(0.5)


def test_a_bearing_heard_at_a_known_yaw_stands_as_it_was_when_the_yaw_is_lost() -> None:
    tracker = NeighbourTracker(1, RAW)
    t_s = up(tracker, 2, -60.0)
    tracker.update({2: est(-60.0, bearing_rad=0.4)}, t_s, yaw_rad=0.5)
    tracker.update({}, t_s + 0.5, yaw_rad=None)  # a sweep without the rover's heading
    (entry,) = tracker.entries()
    assert entry.bearing_rad == 0.4


def test_only_neighbours_up_are_listed_and_weighted_and_the_encounter_is_shown() -> None:
    tracker = NeighbourTracker(1, RAW)
    t_s = up(tracker, 2, -20.0)  # near: met (RSSI at or above -22 dBm)
    tracker.update({2: est(-20.0), 3: est(-60.0)}, t_s)  # 3: heard once, pending
    assert seen(tracker, 3).detection is Detection.PENDING
    assert [e.system_id for e in tracker.entries()] == [2]
    assert tracker.edge_weights() == {2: 1.0}
    assert tracker.up_ids() == (2,) and [v.system_id for v in tracker.up()] == [2]
    assert seen(tracker, 2).encountered and not seen(tracker, 3).encountered
