"""Obstacle state (eqs. 8-10) from the autopilot's OBSTACLE_DISTANCE and DISTANCE_SENSOR."""

from __future__ import annotations

import math
from typing import Any

import pytest

from companion.obstacles import (
    DistanceSensors,
    ObstacleConfig,
    RateLimiter,
    TargetBearing,
    obstacle_state,
    sectors_from_obstacle_distance,
)
from gcs_rv.core.control import ControlConfig
from gcs_rv.protocol import load_dialect

D = load_dialect()
CFG = ObstacleConfig(
    ControlConfig(gamma2_m=1.0, safe_distance_m=1.0, safe_cone_rad=math.radians(30))
)


def sonar(
    cm: list[int],
    *,
    offset_deg: float = -90.0,
    step_deg: float = 10.0,
    frame: int = 12,
    max_cm: int = 600,
) -> Any:
    """OBSTACLE_DISTANCE as the simulator (and ArduPilot's proximity library) sends it."""
    slots = cm + [65535] * (72 - len(cm))
    msg = D.MAVLink_obstacle_distance_message(
        0, D.MAV_DISTANCE_SENSOR_ULTRASOUND, slots, 0, 20, max_cm, step_deg, offset_deg, frame
    )
    mav = D.MAVLink(None)
    return mav.decode(bytearray(msg.pack(mav)))  # as it arrives: through the wire format


def test_sectors_skip_unused_slots_and_readings_below_min_and_cap_at_max() -> None:
    sectors = sectors_from_obstacle_distance(sonar([150, 10, 9000, 65535, 300]))
    assert [(round(math.degrees(b)), d) for b, d in sectors] == [(-90, 1.5), (-70, 6.0), (-50, 3.0)]


def test_a_north_aligned_frame_is_rotated_into_the_body_frame() -> None:
    msg = sonar([200], offset_deg=90.0, frame=D.MAV_FRAME_LOCAL_NED)
    assert sectors_from_obstacle_distance(msg, None) == ()  # needs the yaw
    ((bearing, _),) = sectors_from_obstacle_distance(msg, math.radians(90.0))
    assert math.degrees(bearing) == pytest.approx(0.0)  # east, facing east: dead ahead


def clear_ahead_but(blocked: dict[int, float]) -> list[tuple[float, float]]:
    return [(math.radians(a), blocked.get(a, 6.0)) for a in range(-90, 91, 10)]


def test_safe_when_the_target_cone_is_clear_and_the_nearest_obstacle_is_reported() -> None:
    sectors = clear_ahead_but({-80: 0.5})
    target = TargetBearing(0.0, None, None)
    state = obstacle_state(3, 1.0, sectors, CFG, target, None, max_range_m=6.0)
    assert state.safe and state.safe_bearing_rad == 0.0
    assert state.nearest_m == 0.5 and state.nearest_bearing_rad == pytest.approx(math.radians(-80))


def test_blocked_toward_the_target_gives_the_nearest_free_direction() -> None:
    sectors = clear_ahead_but({0: 0.4, 10: 0.6, 20: 0.7, 30: 0.6, 40: 0.8})
    state = obstacle_state(
        3, 1.0, sectors, CFG, TargetBearing(math.radians(5), None, None), None, max_range_m=6.0
    )
    assert not state.safe
    assert math.degrees(state.safe_bearing_rad) == pytest.approx(-50, abs=1)  # the nearer gap


def test_the_target_bearing_is_corrected_for_the_turn_since_the_scan() -> None:
    sectors = clear_ahead_but({-60: 0.5, -50: 0.5, -40: 0.5})
    # measured dead ahead at yaw 0; the rover has since turned 30 deg right: now at -30 deg
    target = TargetBearing(0.0, 0.0, None)
    assert obstacle_state(3, 1.0, sectors, CFG, target, None, 6.0).safe
    assert not obstacle_state(3, 1.0, sectors, CFG, target, math.radians(30), 6.0).safe


def test_nothing_sensed_means_no_nearest() -> None:
    state = obstacle_state(3, 1.0, clear_ahead_but({}), CFG, None, None, max_range_m=6.0)
    assert state.safe and state.nearest_m is None and state.nearest_bearing_rad is None


def test_distance_sensors_by_orientation_with_a_timeout() -> None:
    sensors = DistanceSensors(timeout_s=0.5)
    forward = D.MAVLink_distance_sensor_message(0, 20, 400, 80, 0, 0, 0, 0)
    right = D.MAVLink_distance_sensor_message(0, 20, 400, 250, 0, 1, 2, 0)
    down = D.MAVLink_distance_sensor_message(0, 20, 400, 30, 0, 2, 25, 0)
    sensors.add(forward, 0.0)
    sensors.add(right, 0.4)
    sensors.add(down, 0.4)
    assert [(round(math.degrees(b)), d) for b, d in sensors.sectors(0.45)] == [(0, 0.8), (90, 2.5)]
    assert [round(math.degrees(b)) for b, _ in sensors.sectors(0.7)] == [90]


def test_the_rate_limiter_passes_a_source_at_the_limit_despite_jitter() -> None:
    gate = RateLimiter(10.0)
    times = [0.0, 0.095, 0.2, 0.205, 0.31, 0.4, 0.35]
    assert [gate.ready(t) for t in times] == [True, True, True, False, True, True, False]
    assert gate.ready(0.0)  # the sensor's clock went far back (it rebooted): start again
