"""Neighbour detection: RSSI filter, hysteresis (DESIGN 4.6), encounters (DESIGN 4.7)."""

from __future__ import annotations

import math

import pytest

from companion.doa import DoaEstimate
from companion.neighbours import Detection, DetectionConfig, NeighbourTracker
from gcs_rv.core.encounter import EncounterConfig

CFG = DetectionConfig(
    sense_up_dbm=-80.0,
    sense_down_dbm=-83.0,
    debounce_s=2.0,
    stale_s=3.0,
    rssi_tau_s=0.0,
    stability_sweeps=4,
)


def est(rssi_dbm: float, bearing_deg: float = 10.0, confidence: float = 1.0) -> DoaEstimate:
    return DoaEstimate(math.radians(bearing_deg), rssi_dbm, confidence)


def detection(tracker: NeighbourTracker, n: int = 2) -> Detection | None:
    view = tracker.view(n)
    return None if view is None else view.detection


def test_up_after_the_debounce_down_below_the_lower_threshold() -> None:
    t = NeighbourTracker(1, CFG)
    t.update({2: est(-79.0)}, 0.0)
    assert detection(t) is Detection.PENDING and t.entries() == ()
    t.update({2: est(-79.0)}, 1.0)
    assert detection(t) is Detection.PENDING
    t.update({2: est(-79.0)}, 2.0)
    assert detection(t) is Detection.UP
    assert [e.system_id for e in t.entries()] == [2] and t.edge_weights() == {2: 1.0}
    t.update({2: est(-82.0)}, 3.0)  # inside the band: stays up
    assert detection(t) is Detection.UP
    t.update({2: est(-84.0)}, 4.0)
    assert detection(t) is None  # down and below sense_down: no longer tracked
    assert t.entries() == ()


def test_a_pending_neighbour_that_dips_into_the_band_starts_over() -> None:
    t = NeighbourTracker(1, CFG)
    t.update({2: est(-79.0)}, 0.0)
    t.update({2: est(-81.0)}, 1.0)
    assert detection(t) is Detection.DOWN
    t.update({2: est(-79.0)}, 2.0)
    t.update({2: est(-79.0)}, 3.5)
    assert detection(t) is Detection.PENDING  # the debounce counts from 2.0 s


def test_a_silent_neighbour_goes_stale() -> None:
    t = NeighbourTracker(1, CFG)
    for s in (0.0, 1.0, 2.0):
        t.update({2: est(-70.0)}, s)
    assert detection(t) is Detection.UP
    t.update({}, 4.0)
    assert detection(t) is Detection.UP
    t.expire(5.1)
    assert detection(t) is None


def test_the_filter_smooths_one_bad_sweep() -> None:
    t = NeighbourTracker(1, DetectionConfig(rssi_tau_s=2.0, debounce_s=0.0))
    for s in range(6):
        t.update({2: est(-70.0)}, float(s))
    t.update({2: est(-95.0)}, 6.0)  # one deep fade
    view = t.view(2)
    assert view is not None and view.detection is Detection.UP
    assert view.rssi_dbm == pytest.approx(-70.0 - 25.0 * (1 - math.exp(-0.5)))


def test_quality_is_confidence_times_steadiness() -> None:
    t = NeighbourTracker(1, CFG)
    t.update({2: est(-70.0, confidence=0.8)}, 0.0)
    t.update({}, 1.0)
    view = t.view(2)
    assert view is not None and view.quality == pytest.approx(0.8 * 0.5)


def test_older_bearings_are_turned_to_the_latest_yaw() -> None:
    t = NeighbourTracker(1, CFG)
    t.update({2: est(-70.0, 30.0), 3: est(-70.0, 0.0)}, 0.0, yaw_rad=0.0)
    t.update({3: est(-70.0, -20.0)}, 1.0, yaw_rad=math.radians(20.0))
    two, three = t.view(2), t.view(3)
    assert two is not None and three is not None
    assert math.degrees(two.bearing_rad) == pytest.approx(10.0)  # turned right 20: 30 -> 10
    assert math.degrees(three.bearing_rad) == pytest.approx(-20.0)
    assert t.yaw_rad == pytest.approx(math.radians(20.0))


def test_encounters_by_range_and_by_rssi_with_release_hysteresis() -> None:
    cfg = DetectionConfig(
        debounce_s=0.0, rssi_tau_s=0.0, encounter=EncounterConfig(2.0, 3.0, -22.0, 6.0)
    )
    t = NeighbourTracker(1, cfg)
    t.update({2: est(-40.0), 3: est(-21.0)}, 0.0, ranges_m={2: 1.5})
    t.update({2: est(-40.0), 3: est(-21.0)}, 0.5, ranges_m={2: 1.5})
    assert t.encountered == {2, 3}
    t.update({2: est(-40.0), 3: est(-26.0)}, 1.0, ranges_m={2: 2.5})
    assert t.encountered == {2, 3}  # inside the release margins
    t.update({2: est(-40.0), 3: est(-29.0)}, 1.5, ranges_m={2: 3.5})
    assert t.encountered == frozenset()
    assert t.edge_weights() == {2: 3.5, 3: 1.0}  # range where known, else 1


def test_its_own_id_is_never_a_neighbour() -> None:
    t = NeighbourTracker(1, DetectionConfig(debounce_s=0.0))
    t.update({1: est(-30.0)}, 0.0)
    assert t.views() == ()


def test_bad_configurations_are_refused() -> None:
    with pytest.raises(ValueError, match="sense_down"):
        DetectionConfig(sense_up_dbm=-85.0, sense_down_dbm=-80.0)
    with pytest.raises(ValueError, match="stability"):
        DetectionConfig(stability_sweeps=0)


def test_ranges_are_filtered_like_the_rssi() -> None:
    t = NeighbourTracker(1, DetectionConfig(debounce_s=0.0, rssi_tau_s=1.0))
    t.update({2: est(-60.0)}, 0.0, ranges_m={2: 1.0})
    t.update({2: est(-60.0)}, 1.0, ranges_m={2: 1.2})
    view = t.view(2)
    assert view is not None
    assert view.range_m == pytest.approx(1.0 + 0.2 * (1 - math.exp(-1.0)))
