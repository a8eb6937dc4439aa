"""Skid-steer kinematics as GUIDED drives them: acceleration and turn-rate limits, a pivot
before a large turn, and an obstacle that stops the rover and counts one collision per contact
(a small one too: it leaves radio links up but still blocks motion). Driven over the real codec."""

from __future__ import annotations

import itertools
import math

import pytest

from gcs_rv.link.outbound import VelocityFrame, arm_request, command_long, set_mode_request
from gcs_rv.link.outbound import velocity_setpoint as setpoint
from gcs_rv.protocol import load_dialect
from sitl.autopilot import AutopilotConfig
from sitl.engine import Simulation
from sitl.kinematics import KinematicsConfig
from sitl.scenario import FIELD_RADIO, RoverSpec, Scenario
from sitl.world import Circle, Obstacle
from tests.sitl.wire import Wire

D = load_dialect()
DT_S = 0.05
KIN = KinematicsConfig()  # 1 m/s^2, 90 deg/s, pivot beyond 60 deg, a 0.3 m disc


def driven(obstacles: tuple[Obstacle, ...] = ()) -> tuple[Simulation, Wire]:
    """Rover 1 at the origin facing north (+x), GUIDED and armed; rover 2 far away."""
    scenario = Scenario(
        name="yard",
        description="",
        rovers=(RoverSpec(1, 0.0, 0.0, 0.0), RoverSpec(2, 300.0, 300.0)),
        leader=2,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=1.0,
        radio=FIELD_RADIO,
        obstacles=obstacles,
        kinematics=KIN,
    )
    sim = Simulation(scenario, D, seed=0, autopilot=AutopilotConfig(wp_speed_m_s=2.0))
    wire = Wire(sim)
    for request in (set_mode_request(1, "GUIDED"), arm_request(1, True)):
        wire.send(1, command_long(request, 0))
    assert sim.rovers[1].autopilot.mode == 15 and sim.rovers[1].autopilot.armed
    return sim, wire


def trace(sim: Simulation, wire: Wire, msg: object, seconds: float) -> list[tuple[float, float]]:
    """(speed, yaw) after every step, the setpoint resent at 2 Hz."""
    out = []
    for i in range(round(seconds / DT_S)):
        if i % 10 == 0:
            wire.send(1, msg)
        sim.step(DT_S)
        body = sim.rovers[1].body
        out.append((body.speed_m_s, body.yaw_rad))
    return out


def test_speed_rises_no_faster_than_the_acceleration_limit() -> None:
    sim, wire = driven()
    speeds = [v for v, _ in trace(sim, wire, setpoint(1, 1.5, 0.0), 3.0)]
    steps = [b - a for a, b in itertools.pairwise([0.0, *speeds])]
    assert max(steps) <= KIN.max_accel_m_s2 * DT_S + 1e-9
    assert speeds[round(0.5 / DT_S) - 1] == pytest.approx(0.5, abs=1e-6)
    assert speeds[-1] == pytest.approx(1.5)


def test_a_turn_about_pivots_on_the_spot_at_the_turn_rate_limit() -> None:
    sim, wire = driven()
    south = setpoint(1, -1.0, -0.01, frame=VelocityFrame.LOCAL_NED)  # just off due south
    samples = trace(sim, wire, south, 4.0)
    yaws = [0.0] + [yaw for _, yaw in samples]
    turns = [abs(math.remainder(b - a, math.tau)) for a, b in itertools.pairwise(yaws)]
    assert max(turns) == pytest.approx(KIN.max_turn_rate_rad_s * DT_S)  # at the limit, never past
    off_rad = [(v, abs(math.remainder(math.pi - yaw, math.tau))) for v, yaw in samples]
    pivot = [v for v, off in off_rad if off > KIN.pivot_angle_rad]
    assert pivot and all(v == 0.0 for v in pivot)  # no speed until within the pivot angle
    assert abs(math.degrees(samples[-1][1])) == pytest.approx(179.4, abs=1.0)
    assert samples[-1][0] > 0.5


@pytest.mark.parametrize(
    "obstacle",
    [
        Circle((3.0, 0.0), 1.0),  # large: blocks line of sight too
        Circle((3.0, 0.0), 0.2, blocks_los=False),  # a bollard: radio passes, the rover does not
    ],
)
def test_touching_an_obstacle_stops_the_rover_and_counts_one_collision(obstacle: Circle) -> None:
    sim, wire = driven((obstacle,))
    trace(sim, wire, setpoint(1, 1.0, 0.0), 8.0)  # keeps pushing into it for seconds
    rover = sim.rovers[1]
    assert rover.body.speed_m_s == 0.0
    assert rover.collisions == 1
    gap_m = math.dist(rover.body.position, obstacle.centre) - obstacle.radius_m
    assert 0.0 < gap_m - KIN.radius_m < 0.1  # stopped at the surface, never inside
    assert sim.truth()["rovers"][0]["collisions"] == 1
    sim.set_pose(1, 0.0, 0.0, 0.0, 0.0)  # carried back to the start: the contact is over
    trace(sim, wire, setpoint(1, 1.0, 0.0), 8.0)  # and into it again: a second collision
    assert rover.collisions == 2 and rover.body.speed_m_s == 0.0
