"""Encounters with release hysteresis, and the leader's drive to a goal by odometry."""

from __future__ import annotations

import math

import pytest

from gcs_rv.core.encounter import EncounterConfig, Encounters
from gcs_rv.core.goal import GoalDrive
from gcs_rv.core.model import Goal, Neighbour


def test_encounter_by_range_holds_until_the_release_range() -> None:
    enc = Encounters(EncounterConfig(encounter_range_m=0.5, release_range_m=0.8))
    seq = [1.0, 0.6, 0.5, 0.7, 0.8, 0.81, 0.7]
    got = []
    for range_m in seq:

        def sensed(a: int, b: int, r: float = range_m) -> Neighbour:
            return Neighbour(b, 0.0, -30.0, r)

        got.append(enc.met(1, 2, sensed))
    assert got == [False, False, True, True, True, False, False]


def test_encounter_by_rssi_when_no_range_and_by_the_other_end_when_one_is_silent() -> None:
    enc = Encounters(EncounterConfig(encounter_rssi_dbm=-22.0, release_db=4.0))
    reading = {"rssi": -30.0}

    def sensed(a: int, b: int) -> Neighbour | None:
        return Neighbour(a, 0.0, reading["rssi"]) if (a, b) == (2, 1) else None

    out = []
    for rssi in (-30.0, -22.0, -25.9, -26.1):
        reading["rssi"] = rssi
        out.append(enc.met(1, 2, sensed))
    assert out == [False, True, True, False]
    assert enc.met(1, 3, sensed) is False


@pytest.mark.parametrize(
    ("release_range_m", "release_db", "ok"),
    [(3.0, 6.0, True), (2.0, 0.0, True), (1.9, 6.0, False), (3.0, -0.1, False)],
)
def test_the_release_may_equal_the_encounter_but_not_be_tighter(
    release_range_m: float, release_db: float, ok: bool
) -> None:
    """(The encounter range is 2 m.) A release as tight as the encounter is no hysteresis,
    which is allowed; a tighter one would release a pair the moment it met."""
    if ok:
        EncounterConfig(release_range_m=release_range_m, release_db=release_db)
    else:
        with pytest.raises(ValueError, match="looser"):
            EncounterConfig(release_range_m=release_range_m, release_db=release_db)


def test_forgetting_a_rover_keeps_every_pair_without_it() -> None:
    enc = Encounters()
    for a, b in ((1, 2), (2, 3), (3, 4), (4, 1)):
        assert enc.observe(a, b, 1.0, -30.0)
    enc.forget(4)
    assert enc._met == {(1, 2), (2, 3)}


def test_goal_distance_comes_from_the_leaders_own_ground_speed() -> None:
    drive = GoalDrive(Goal(heading_rad=math.radians(90), distance_m=1.0, speed_m_s=0.25))
    drive.advance(0.0, 0.25)
    cmd = drive.command(1, yaw_rad=math.radians(30))
    assert cmd.heading_rad == pytest.approx(math.radians(60))
    assert cmd.speed_m_s == pytest.approx(0.25)
    for t in (1.0, 2.0, 3.0):
        drive.advance(t, 0.25)
        assert not drive.reached
    drive.advance(4.0, 0.25)
    assert drive.reached
    assert drive.command(1, 0.0).speed_m_s == 0.0
