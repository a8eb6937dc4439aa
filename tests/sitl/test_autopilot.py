"""The simulated rover on the wire, as ArduPilot Rover behaves (through the real codec)."""

from __future__ import annotations

import math
from typing import Any

import pytest

from gcs_rv.link.outbound import (
    VelocityFrame,
    arm_request,
    command_long,
    message_interval_request,
    set_gps_global_origin,
    set_mode_request,
    velocity_setpoint,
)
from gcs_rv.protocol import load_dialect
from sitl.autopilot import AutopilotConfig
from sitl.engine import Simulation
from sitl.scenario import FIELD_RADIO, RoverSpec, Scenario
from tests.sitl.wire import Wire, texts

D = load_dialect()


def one_rover(yaw_deg: float = 30.0, **ap: Any) -> tuple[Simulation, Wire]:
    scenario = Scenario(
        name="one",
        description="",
        rovers=(RoverSpec(1, 0.0, 0.0, yaw_deg), RoverSpec(2, 300.0, 300.0)),
        leader=2,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=1.0,
        radio=FIELD_RADIO,
    )
    sim = Simulation(scenario, D, seed=0, autopilot=AutopilotConfig(wp_speed_m_s=2.0, **ap))
    return sim, Wire(sim)


def ack(wire: Wire, system_id: int, request: Any) -> int:
    replies = wire.send(system_id, command_long(request, 0))
    (a,) = [m for m in replies if m.get_type() == "COMMAND_ACK"]
    assert a.command == request.command
    assert a.target_system == 255
    return int(a.result)


def guided_and_armed(wire: Wire) -> None:
    assert ack(wire, 1, set_mode_request(1, "GUIDED")) == D.MAV_RESULT_ACCEPTED
    assert ack(wire, 1, arm_request(1, True)) == D.MAV_RESULT_ACCEPTED


def run(sim: Simulation, wire: Wire, seconds: float, resend: Any = None, hz: float = 2.0) -> None:
    steps = round(seconds / 0.05)
    every = round(1.0 / hz / 0.05)
    for i in range(steps):
        if resend is not None and i % every == 0:
            wire.send(1, resend)
        sim.step(0.05)


def test_heartbeat_reports_rover_mode_and_armed_flag() -> None:
    sim, wire = one_rover()
    sim.step(0.05)
    hb = next(m for m in wire.drain() if m.get_type() == "HEARTBEAT")
    assert (hb.type, hb.autopilot, hb.custom_mode) == (
        D.MAV_TYPE_GROUND_ROVER,
        D.MAV_AUTOPILOT_ARDUPILOTMEGA,
        4,
    )
    assert not hb.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED
    guided_and_armed(wire)
    run(sim, wire, 1.0)
    hb = [m for m in wire.drain() if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1][-1]
    assert hb.custom_mode == 15
    assert hb.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED


@pytest.mark.parametrize("frame", [VelocityFrame.BODY_NED, VelocityFrame.BODY_OFFSET_NED])
def test_body_frame_velocity_moves_at_that_speed_relative_to_its_yaw(frame: VelocityFrame) -> None:
    sim, wire = one_rover(yaw_deg=30.0)
    guided_and_armed(wire)
    msg = velocity_setpoint(1, 0.6, 0.0, frame=frame)  # straight ahead at 0.6 m/s
    run(sim, wire, 10.0, resend=msg)
    rover = sim.rovers[1]
    assert rover.body.speed_m_s == pytest.approx(0.6, abs=1e-6)
    heading = math.degrees(math.atan2(rover.body.y_m, rover.body.x_m))
    assert heading == pytest.approx(30.0, abs=0.5)


def test_a_body_vector_resent_is_reapplied_to_the_current_yaw_so_the_rover_circles() -> None:
    sim, wire = one_rover(yaw_deg=0.0)
    guided_and_armed(wire)
    run(sim, wire, 20.0, resend=velocity_setpoint(1, 0.5, 0.5), hz=5.0)  # 45 deg right, again
    yaws = sim.rovers[1].body.yaw_rad
    assert abs(math.degrees(yaws)) > 45.0 + 10.0  # it kept turning past the first heading


def test_local_ned_velocity_is_a_heading_in_the_yaw_frame() -> None:
    sim, wire = one_rover(yaw_deg=-70.0)
    guided_and_armed(wire)
    msg = velocity_setpoint(1, 0.0, 0.8, frame=VelocityFrame.LOCAL_NED)  # due east
    run(sim, wire, 12.0, resend=msg)
    body = sim.rovers[1].body
    assert math.degrees(body.yaw_rad) == pytest.approx(90.0, abs=1.0)
    assert body.speed_m_s == pytest.approx(0.8, abs=1e-6)


def setpoint(frame: int, mask: int, vx: float, vy: float, x: float = 0.0) -> Any:
    """SET_POSITION_TARGET_LOCAL_NED with a hand-written frame and type_mask."""
    return D.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, frame, mask, x, 0, 0, vx, vy, 0, 0, 0, 0, 0.3, 0.2
    )


YAWS_IGNORED = 0b1100_0000_0000
ACC_XY_IGNORED = 0b0_1100_0000  # az (bit 8) not ignored: Rover looks at ax and ay only


def test_local_offset_ned_velocity_is_a_heading_in_the_yaw_frame() -> None:
    sim, wire = one_rover(yaw_deg=10.0)
    guided_and_armed(wire)
    msg = setpoint(D.MAV_FRAME_LOCAL_OFFSET_NED, 3559, -0.5, -0.5)  # south-west
    run(sim, wire, 14.0, resend=msg)
    body = sim.rovers[1].body
    assert math.degrees(body.yaw_rad) == pytest.approx(-135.0, abs=1.0)
    assert body.speed_m_s == pytest.approx(math.hypot(0.5, 0.5), abs=1e-6)


def test_the_mask_is_read_as_rover_defines_it_x_and_y_bits_only() -> None:
    # acceleration ignored by its x and y bits alone is accepted (az is never looked at)
    sim, wire = one_rover(yaw_deg=0.0)
    guided_and_armed(wire)
    msg = setpoint(D.MAV_FRAME_BODY_NED, 0b111 | ACC_XY_IGNORED | YAWS_IGNORED, 0.7, 0.0)
    assert wire.send(1, msg) == []
    run(sim, wire, 4.0, resend=msg)
    assert sim.rovers[1].body.speed_m_s == pytest.approx(0.7)
    # vx ignored alone ignores the velocity: with yaw and yaw rate ignored too, no target
    sim, wire = one_rover(yaw_deg=0.0)
    guided_and_armed(wire)
    vx_ignored = setpoint(D.MAV_FRAME_BODY_NED, 0b1111 | 0b111 << 6 | YAWS_IGNORED, 0.7, 0.0)
    run(sim, wire, 3.0, resend=vx_ignored)
    assert sim.rovers[1].body.speed_m_s == 0.0
    # x ignored alone ignores the position: the velocity drives (east), not the point ahead
    sim, wire = one_rover(yaw_deg=0.0)
    guided_and_armed(wire)
    msg = setpoint(D.MAV_FRAME_LOCAL_NED, 0b001 | 0b111 << 6 | YAWS_IGNORED, 0.0, 0.6, x=10.0)
    run(sim, wire, 12.0, resend=msg)
    body = sim.rovers[1].body
    assert math.degrees(body.yaw_rad) == pytest.approx(90.0, abs=1.0)
    assert body.speed_m_s == pytest.approx(0.6)


def test_yaw_and_yaw_rate_both_given_set_no_target_nor_renew_the_timeout() -> None:
    sim, wire = one_rover()
    guided_and_armed(wire)
    run(sim, wire, 4.0, resend=velocity_setpoint(1, 1.0, 0.0))
    both = setpoint(D.MAV_FRAME_BODY_NED, 0b111 | 0b111 << 6, 0.4, 0.0)  # yaw and yaw rate
    t_last = sim.now_s - 0.45
    run(sim, wire, 2.5, resend=both)  # 2.95 s after the last velocity: still at 1 m/s
    assert sim.now_s - t_last < 3.0
    assert sim.rovers[1].body.speed_m_s == pytest.approx(1.0)
    run(sim, wire, 1.5, resend=both)  # 4.45 s after it: stopped on the first target's clock
    assert sim.rovers[1].body.speed_m_s == 0.0
    assert "target not received last 3.0 secs, stopping" in texts(wire.drain())


def test_speed_is_capped_at_wp_speed() -> None:
    sim, wire = one_rover()
    guided_and_armed(wire)
    run(sim, wire, 6.0, resend=velocity_setpoint(1, 9.0, 0.0))
    assert sim.rovers[1].body.speed_m_s == pytest.approx(2.0)


def test_unsupported_frames_and_acceleration_masks_are_refused() -> None:
    sim, wire = one_rover()
    guided_and_armed(wire)
    global_frame = D.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, D.MAV_FRAME_GLOBAL, 3559, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0
    )
    run(sim, wire, 3.0, resend=global_frame)
    assert sim.rovers[1].body.speed_m_s == 0.0
    with_accel = D.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, D.MAV_FRAME_BODY_NED, 0b110000000111, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0
    )
    replies = wire.send(1, with_accel)
    assert texts(replies) == ["Ignoring SET_POSITION_TARGET_LOCAL_NED; set ACC_IGNORE in mask"]
    run(sim, wire, 2.0)
    assert sim.rovers[1].body.speed_m_s == 0.0


def test_velocity_is_ignored_outside_guided_and_while_disarmed() -> None:
    sim, wire = one_rover()
    msg = velocity_setpoint(1, 1.0, 0.0)
    run(sim, wire, 2.0, resend=msg)  # HOLD
    assert sim.rovers[1].body.speed_m_s == 0.0
    assert ack(wire, 1, set_mode_request(1, "GUIDED")) == D.MAV_RESULT_ACCEPTED
    run(sim, wire, 2.0, resend=msg)  # GUIDED but disarmed
    assert sim.rovers[1].body.speed_m_s == 0.0


def test_no_target_for_guid_timeout_stops_with_the_ardupilot_message() -> None:
    sim, wire = one_rover()
    guided_and_armed(wire)
    run(sim, wire, 4.0, resend=velocity_setpoint(1, 1.0, 0.0))
    assert sim.rovers[1].body.speed_m_s == pytest.approx(1.0)
    wire.drain()
    t_last = sim.now_s - 0.45  # the last setpoint went out at the start of the last 0.5 s
    speeds = []
    for _ in range(120):
        sim.step(0.05)
        speeds.append((sim.now_s - t_last, sim.rovers[1].body.speed_m_s))
    assert texts(wire.drain()) == ["target not received last 3.0 secs, stopping"]
    moving_until = max(t for t, v in speeds if v > 0.9)
    assert 2.9 <= moving_until <= 3.1
    assert all(v == 0.0 for t, v in speeds if t > 4.2)


def test_hold_stops_the_rover() -> None:
    sim, wire = one_rover()
    guided_and_armed(wire)
    run(sim, wire, 4.0, resend=velocity_setpoint(1, 1.0, 0.0))
    assert ack(wire, 1, set_mode_request(1, "HOLD")) == D.MAV_RESULT_ACCEPTED
    run(sim, wire, 1.5, resend=velocity_setpoint(1, 1.0, 0.0))
    assert sim.rovers[1].body.speed_m_s == 0.0
    assert sim.rovers[1].autopilot.mode == 4


def test_a_gps_less_rover_needs_an_origin_before_guided_and_arming() -> None:
    _, wire = one_rover(has_gps=False)
    assert ack(wire, 1, set_mode_request(1, "GUIDED")) == D.MAV_RESULT_FAILED
    assert ack(wire, 1, arm_request(1, True)) == D.MAV_RESULT_FAILED
    replies = wire.send(1, set_gps_global_origin(1, 40.0, -86.9, 190.0))
    assert [m.get_type() for m in replies] == ["GPS_GLOBAL_ORIGIN"]
    guided_and_armed(wire)


def test_message_intervals_change_the_stream_rates() -> None:
    sim, wire = one_rover()
    vfr = D.MAVLINK_MSG_ID_VFR_HUD
    assert ack(wire, 1, message_interval_request(1, vfr, 10.0)) == D.MAV_RESULT_ACCEPTED
    wire.drain()
    run(sim, wire, 2.0)
    count = sum(m.get_type() == "VFR_HUD" and m.get_srcSystem() == 1 for m in wire.drain())
    assert 19 <= count <= 21
    assert ack(wire, 1, message_interval_request(1, vfr, None)) == D.MAV_RESULT_ACCEPTED
    run(sim, wire, 2.0)
    assert not any(m.get_type() == "VFR_HUD" and m.get_srcSystem() == 1 for m in wire.drain())


def test_without_position_no_position_is_streamed() -> None:
    sim, wire = one_rover(send_position=False)
    run(sim, wire, 2.0)
    kinds = {m.get_type() for m in wire.drain() if m.get_srcSystem() == 1}
    assert {"HEARTBEAT", "ATTITUDE", "VFR_HUD", "SYS_STATUS"} <= kinds
    assert not kinds & {"GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"}


def test_a_fault_can_wait_until_another_rover_is_driven() -> None:
    from dataclasses import replace

    from sitl.scenario import FaultSpec

    base, _ = one_rover()
    fault = FaultSpec("power_off", rover=2, trigger=1, after_driven_s=2.0)
    sim = Simulation(
        replace(base.scenario, faults=(fault,)),
        D,
        seed=0,
        autopilot=AutopilotConfig(wp_speed_m_s=2.0),
    )
    wire = Wire(sim)
    powered = []
    run(sim, wire, 5.0)
    powered.append(sim.rovers[2].powered)  # nobody driven yet: no fault
    guided_and_armed(wire)
    run(sim, wire, 1.5, resend=velocity_setpoint(1, 0.5, 0.0))
    powered.append(sim.rovers[2].powered)
    run(sim, wire, 1.0, resend=velocity_setpoint(1, 0.5, 0.0))
    powered.append(sim.rovers[2].powered)
    assert powered == [True, True, False]
    assert sim.first_driven_s[1] == pytest.approx(5.05, abs=0.06)


def faulty(fault: Any) -> tuple[Simulation, Wire]:
    """one_rover's rover 1 facing north, rover 2 10 m east of it (a link up), and a fault."""
    from dataclasses import replace

    base, _ = one_rover(yaw_deg=0.0)
    rovers = (RoverSpec(1, 0.0, 0.0, 0.0), RoverSpec(2, 0.0, 10.0))
    scenario = replace(base.scenario, rovers=rovers, faults=(fault,))
    sim = Simulation(scenario, D, seed=0, autopilot=AutopilotConfig(2.0))
    return sim, Wire(sim)


@pytest.mark.parametrize("ignore", [True, False])
def test_a_mobility_fault_disobeys_but_the_rover_still_talks(ignore: bool) -> None:
    from sitl.scenario import FaultSpec

    sim, wire = faulty(FaultSpec("mobility", rover=1, at_s=1.0, ignore=ignore))
    guided_and_armed(wire)
    run(sim, wire, 12.0, resend=velocity_setpoint(1, 0.5, 0.0))  # straight ahead, north
    body = sim.rovers[1].body
    if ignore:
        assert body.x_m == pytest.approx(0.5, abs=0.05)  # driven for 1 s, then braked to a stop
        assert body.speed_m_s == 0.0
    else:  # wanders: not where it was sent (12 s north at 0.5 m/s would be ~5.75 m up)
        assert body.x_m < 5.0 and sim.rovers[1].path_m > 2.0
    heard = [m for m in wire.drain() if m.get_srcSystem() == 1]
    beats = [m for m in heard if m.get_type() == "HEARTBEAT"]
    assert len(beats) >= 11 and beats[-1].custom_mode == 15  # still GUIDED, still talking
    assert ack(wire, 1, set_mode_request(1, "HOLD")) == D.MAV_RESULT_ACCEPTED


def test_a_powered_off_rover_is_silent_everywhere() -> None:
    from sitl.scenario import FaultSpec

    sim, wire = faulty(FaultSpec("power_off", rover=1, at_s=3.0))
    run(sim, wire, 2.0)
    assert any(m.get_srcSystem() == 1 for m in wire.drain())
    assert sim.rovers[1].to_companion and sim.link_up(1, 2)
    run(sim, wire, 5.0)
    rover = sim.rovers[1]
    assert not any(m.get_srcSystem() == 1 for m in wire.drain())
    assert not rover.to_companion and not rover.sweeps  # nothing for its companion either
    assert wire.send(1, command_long(set_mode_request(1, "GUIDED"), 0)) == []  # no ack
    assert sim.radio_peers(2) == () and not sim.truth()["rovers"][0]["powered"]


def test_telemetry_reports_the_rovers_own_speed_yaw_and_position() -> None:
    sim, wire = one_rover(yaw_deg=30.0)
    guided_and_armed(wire)
    run(sim, wire, 10.0, resend=velocity_setpoint(1, 0.6, 0.0))
    wire.drain()
    run(sim, wire, 1.0, resend=velocity_setpoint(1, 0.6, 0.0))
    body = sim.rovers[1].body
    last = {m.get_type(): m for m in wire.drain() if m.get_srcSystem() == 1}
    assert last["VFR_HUD"].groundspeed == pytest.approx(0.6, abs=1e-3)
    assert last["VFR_HUD"].heading in (29, 30)  # whole degrees, truncated as ArduPilot does
    assert last["ATTITUDE"].yaw == pytest.approx(math.radians(30.0), abs=1e-3)
    local = last["LOCAL_POSITION_NED"]
    assert math.hypot(local.x - body.x_m, local.y - body.y_m) < 0.6 * 0.25 + 1e-3  # <= 1 period
    assert (local.vx, local.vy) == pytest.approx((0.6 * 0.866, 0.6 * 0.5), abs=1e-3)
    pos = last["GLOBAL_POSITION_INT"]
    north_m = (pos.lat / 1e7 - 40.0) * math.pi / 180 * 6_378_137.0
    assert north_m == pytest.approx(local.x, abs=0.2) and abs(pos.hdg - 3000) <= 1
    assert last["SYS_STATUS"].voltage_battery > 12000
