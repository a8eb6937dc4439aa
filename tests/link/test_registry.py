"""The vehicle registry on a fake clock: appear, modes, telemetry, link quality, lost, back."""

from __future__ import annotations

from typing import Any

import pytest

from gcs_rv.link import VehicleAppeared, VehicleBack, VehicleLost, VehicleRegistry
from gcs_rv.link.modes import mode_name, rover_mode_number
from tests.link.helpers import dialect, packer, rover_heartbeat


def received(codec: Any, msg: Any) -> Any:
    """The message as the registry gets it: packed by its sender and decoded."""
    return dialect().MAVLink(None).decode(bytearray(codec.pack(msg)))


def test_a_heartbeat_makes_a_vehicle_with_its_mode_by_name() -> None:
    reg, rover = VehicleRegistry(), packer(3, 1)
    event = reg.observe(received(rover, rover_heartbeat(15, armed=True)), now_s=10.0)
    assert isinstance(event, VehicleAppeared)
    assert event.key == (3, 1)
    state = reg.get((3, 1))
    assert state is not None
    assert (state.mode, state.armed, state.custom_mode, state.lost) == ("GUIDED", True, 15, False)
    reg.observe(received(rover, rover_heartbeat(4)), now_s=11.0)
    state = reg.get((3, 1))
    assert state is not None
    assert (state.mode, state.armed) == ("HOLD", False)


def test_mode_names_come_from_the_dialect() -> None:
    assert rover_mode_number("guided") == 15
    assert rover_mode_number("HOLD") == 4
    assert mode_name(10, 3, 10) == "AUTO"
    assert mode_name(2, 3, 10) is None  # a quadcopter is not a rover
    assert mode_name(10, 3, 99) == "MODE_99"


def test_messages_before_a_heartbeat_make_no_vehicle() -> None:
    reg, rover = VehicleRegistry(), packer(3, 1)
    d = dialect()
    assert reg.observe(received(rover, d.MAVLink_vfr_hud_message(0, 1.0, 0, 0, 0, 0)), 0.0) is None
    assert reg.keys() == []


def test_battery_speed_and_link_quality() -> None:
    reg, rover, d = VehicleRegistry(quality_window_s=1.0), packer(3, 1), dialect()
    reg.observe(received(rover, rover_heartbeat()), 0.0)
    sys_status = d.MAVLink_sys_status_message(0, 0, 0, 0, 12600, -1, 76, 0, 0, 0, 0, 0, 0)
    reg.observe(received(rover, sys_status), 0.1)
    reg.observe(received(rover, d.MAVLink_vfr_hud_message(0, 0.42, 0, 0, 0, 0)), 0.2)
    for i in range(20):  # every 4th lost on the way
        msg = received(rover, rover_heartbeat())
        if i % 4 != 3:
            reg.observe(msg, 0.3 + i * 0.05)
    reg.observe(received(rover, rover_heartbeat()), 1.3)
    state = reg.get((3, 1))
    assert state is not None
    assert state.battery_voltage_v == 12.6
    assert state.battery_remaining == 0.76
    assert state.ground_speed_m_s == pytest.approx(0.42)
    assert state.link.packet_loss == pytest.approx(3 / 18)  # first 1 s window: 15 got, 3 lost
    assert 10.0 < state.link.message_rate_hz < 25.0


def test_silence_makes_a_vehicle_lost_and_a_heartbeat_brings_it_back() -> None:
    reg, rover = VehicleRegistry(lost_after_s=5.0), packer(3, 1)
    reg.observe(received(rover, rover_heartbeat()), 0.0)
    assert reg.check(4.9) == []
    lost = reg.check(5.0)
    assert lost == [VehicleLost((3, 1), 5.0)]
    assert reg.check(6.0) == []  # said once
    state = reg.get((3, 1))
    assert state is not None
    assert state.lost
    back = reg.observe(received(rover, rover_heartbeat()), 7.0)
    assert isinstance(back, VehicleBack)
    assert not back.state.lost
