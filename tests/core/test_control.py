"""Eq. (1), the speed law, the bearing correction and the obstacle switch (eqs. 8-10)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcs_rv.core.control import (
    ControlConfig,
    correct_bearing,
    safe_direction,
    speed_toward,
    velocity,
)

CFG = ControlConfig(max_speed_m_s=0.5, min_speed_m_s=0.05, k_range_per_s=0.1)
DEG = math.radians


def test_eq1_drives_along_the_bearing_in_the_body_frame() -> None:
    ahead = velocity(7, 0.0, 0.3, CFG)
    right = velocity(7, DEG(90), 0.3, CFG)
    left_back = velocity(7, DEG(-135), 0.3, CFG)
    assert (ahead.vx_m_s, ahead.vy_m_s) == pytest.approx((0.3, 0.0))
    assert (right.vx_m_s, right.vy_m_s) == pytest.approx((0.0, 0.3))  # y is right: clockwise
    assert left_back.heading_rad == pytest.approx(DEG(-135))
    assert ahead.rover_id == 7 and not ahead.avoiding_obstacle


@given(
    bearing=st.floats(-math.pi, math.pi),
    speed=st.floats(-10.0, 100.0),
    range_m=st.none() | st.floats(0.0, 1e6),
    rssi=st.floats(-150.0, 50.0),
)
def test_speed_is_never_above_s_m(
    bearing: float, speed: float, range_m: float | None, rssi: float
) -> None:
    assert velocity(1, bearing, speed, CFG).speed_m_s <= CFG.max_speed_m_s + 1e-12
    assert CFG.min_speed_m_s <= speed_toward(range_m, rssi, CFG) <= CFG.max_speed_m_s


def test_speed_from_range_is_proportional_then_clamped() -> None:
    assert speed_toward(2.0, -50.0, CFG) == pytest.approx(0.2)
    assert speed_toward(100.0, -50.0, CFG) == CFG.max_speed_m_s
    assert speed_toward(0.01, -50.0, CFG) == CFG.min_speed_m_s


def test_speed_from_rssi_is_faster_when_far() -> None:
    far, mid, near = (speed_toward(None, r, CFG) for r in (-80.0, -51.0, -22.0))
    assert far == CFG.max_speed_m_s and near == CFG.min_speed_m_s
    assert mid == pytest.approx((CFG.max_speed_m_s + CFG.min_speed_m_s) / 2)
    assert speed_toward(None, -95.0, CFG) == CFG.max_speed_m_s
    assert speed_toward(None, -10.0, CFG) == CFG.min_speed_m_s


def test_bearing_is_corrected_by_the_rovers_own_turn_since_the_scan() -> None:
    # The target was 30 deg right at scan time; the rover has since turned 50 deg right.
    assert correct_bearing(DEG(30), DEG(10), DEG(60)) == pytest.approx(DEG(-20))
    assert correct_bearing(DEG(170), DEG(-170), DEG(170)) == pytest.approx(DEG(-170))
    assert correct_bearing(DEG(30), None, DEG(60)) == pytest.approx(DEG(30))


def sonar(distances: dict[int, float], default: float = 5.0) -> list[tuple[float, float]]:
    """Sectors every 10 deg over the front 180 deg, as the paper's sonar ring gives them."""
    return [(DEG(a), distances.get(a, default)) for a in range(-90, 91, 10)]


def test_a_clear_front_keeps_the_target_bearing() -> None:
    d = safe_direction(sonar({}), DEG(20), CFG)
    assert d.safe and d.bearing_rad == pytest.approx(DEG(20))


def test_an_obstacle_dead_ahead_turns_the_rover_to_the_free_side_nearest_the_target() -> None:
    blocked = {a: 0.4 for a in range(-30, 31, 10)} | {a: 0.5 for a in range(40, 91, 10)}
    d = safe_direction(sonar(blocked), DEG(5), CFG)
    assert not d.safe
    assert DEG(-90) <= d.bearing_rad < DEG(-30)  # the only free run is on the left
    assert d.nearest_m == pytest.approx(0.4)
    cmd = velocity(1, DEG(5), 0.3, CFG, sonar(blocked))
    assert cmd.avoiding_obstacle and cmd.heading_rad == pytest.approx(d.bearing_rad)
    assert cmd.speed_m_s == pytest.approx(0.3)


def test_free_weights_favour_the_open_directions_within_a_run() -> None:
    # Free run -90..-40: the far-open sectors pull the centroid toward them.
    blocked = {a: 0.3 for a in range(-30, 91, 10)} | {-90: 1.2, -80: 1.2, -70: 1.2}
    d = safe_direction(sonar(blocked, default=6.0), 0.0, CFG)
    plain_mean = sum(DEG(a) for a in range(-90, -30, 10)) / 6
    assert d.bearing_rad > plain_mean  # pulled toward -60..-40 where it is far more open


def test_the_target_itself_in_front_is_not_an_obstacle() -> None:
    d = safe_direction(sonar({0: 0.8}), 0.0, CFG, target_range_m=0.9)
    assert d.safe


def test_boxed_in_it_heads_for_the_most_open_sector() -> None:
    d = safe_direction(sonar({60: 0.9}, default=0.2), 0.0, CFG)
    assert not d.safe and d.bearing_rad == pytest.approx(DEG(60))


@pytest.mark.parametrize(
    ("kwargs", "says"),
    [
        ({"max_speed_m_s": 0.1, "min_speed_m_s": 0.2}, "min_speed"),
        ({"min_speed_m_s": -0.01}, "min_speed"),
        ({"rssi_near_dbm": -80.0}, "rssi_near"),  # as near as far: no map from RSSI to speed
        ({"gamma2_m": 0.0}, "positive"),
        ({"k_range_per_s": 0.0}, "positive"),
    ],
)
def test_a_control_config_beyond_its_bounds_is_refused(kwargs: dict[str, float], says: str) -> None:
    with pytest.raises(ValueError, match=says):
        ControlConfig(**kwargs)


def test_a_control_config_at_its_bounds_is_taken() -> None:
    assert ControlConfig(min_speed_m_s=0.0).min_speed_m_s == 0.0
    assert ControlConfig(min_speed_m_s=0.2, max_speed_m_s=0.2).min_speed_m_s == 0.2


def test_no_usable_sector_leaves_the_way_clear() -> None:
    """Sectors with a NaN or a negative distance, or a NaN bearing, are no reading."""
    d = safe_direction([(0.0, math.nan), (0.1, -1.0), (math.nan, 0.5)], DEG(10), CFG)
    assert d.safe and d.bearing_rad == DEG(10) and d.nearest_m == math.inf


def test_an_obstacle_touching_the_sonar_ahead_blocks_the_way() -> None:
    assert not safe_direction(sonar({0: 0.0}), 0.0, CFG).safe


def test_the_cone_and_the_safe_distance_at_their_exact_bounds() -> None:
    """An obstacle at exactly the cone's half-width from the target blocks it; one at exactly
    the safe distance does not; a sector at exactly the safe distance is free."""
    assert not safe_direction(sonar({30: 0.4}), 0.0, CFG).safe
    assert safe_direction(sonar({0: CFG.safe_distance_m}), 0.0, CFG).safe
    # ahead and right blocked, the left at exactly the safe distance: the left is the run
    blocked = {a: 0.4 for a in range(-30, 91, 10)} | {a: 1.0 for a in range(-90, -39, 10)}
    d = safe_direction(sonar(blocked), 0.0, CFG)
    assert not d.safe and d.bearing_rad == pytest.approx(DEG(-65))


def test_the_cone_is_round_the_targets_bearing_not_straight_ahead() -> None:
    assert not safe_direction(sonar({60: 0.4}), DEG(60), CFG).safe


def test_an_obstacle_just_short_of_the_target_is_the_target() -> None:
    """What the sonar sees up to 0.2 m short of the target's range is taken for the target."""
    assert safe_direction(sonar({0: 0.9 - 0.2}), 0.0, CFG, target_range_m=0.9).safe
    assert not safe_direction(sonar({0: 0.9 - 0.21}), 0.0, CFG, target_range_m=0.9).safe


def test_of_two_free_runs_the_one_nearer_the_target_is_taken() -> None:
    blocked = {a: 0.4 for a in range(-30, 61, 10)}  # free: -90..-40 and 70..90
    d = safe_direction(sonar(blocked), DEG(50), CFG)
    assert not d.safe and d.bearing_rad == pytest.approx(DEG(80))


def test_the_free_weights_are_eq8s_complement_at_any_gamma2() -> None:
    """Eq. (8)'s 10^(-d/gamma2), complemented: with gamma2 = 2 m a sector 1.5 m open weighs
    1 - 10^-0.75 against 1 - 10^-2 for one 4 m open, in the run's weighted centroid."""
    cfg = ControlConfig(max_speed_m_s=0.5, min_speed_m_s=0.05, k_range_per_s=0.1, gamma2_m=2.0)
    blocked = {a: 0.3 for a in range(-30, 91, 10)} | {-90: 1.5}  # free: -90..-40
    run = [(DEG(a), 1.5 if a == -90 else 5.0) for a in range(-90, -39, 10)]
    weights = [1.0 - 10.0 ** (-d / 2.0) for _, d in run]
    centroid = sum(w * b for w, (b, _) in zip(weights, run, strict=True)) / sum(weights)
    d = safe_direction(sonar(blocked), 0.0, cfg)
    assert not d.safe and d.bearing_rad == pytest.approx(centroid, rel=1e-12)
