"""Commands against a small rover peer on loopback that answers at once, late, never, or no."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest

from gcs_rv.link import CommandRejectedError, CommandTimeoutError, Link, MavResult, Received
from gcs_rv.link.outbound import MAV_CMD_COMPONENT_ARM_DISARM, MAV_CMD_DO_SET_MODE
from tests.link.helpers import dialect, rover_heartbeat
from tests.link.live import ROVER_ID, pair


class FakeAutopilot:
    """Answers COMMAND_LONG like a rover would, with the behaviour each test asks for."""

    def __init__(self, rover: Link, late_s: float = 0.0) -> None:
        self.rover, self.late_s = rover, late_s
        self.seen: list[tuple[int, int]] = []  # (command, confirmation)
        self.timers: list[asyncio.TimerHandle] = []
        rover.on("COMMAND_LONG", self.on_command)
        rover.on("SET_GPS_GLOBAL_ORIGIN", self.on_origin)

    def ack(self, command: int, result: int) -> None:
        self.rover.send(dialect().MAVLink_command_ack_message(command, result, 0, 0, 255, 190))

    def on_command(self, got: Received) -> None:
        m = got.msg
        self.seen.append((m.command, m.confirmation))
        if m.command == MAV_CMD_COMPONENT_ARM_DISARM:
            self.ack(m.command, MavResult.ACCEPTED if m.param1 == 1 else MavResult.DENIED)
        elif m.command == MAV_CMD_DO_SET_MODE and m.confirmation == 0 and self.late_s:
            loop = asyncio.get_running_loop()
            self.timers.append(loop.call_later(self.late_s, self.ack, m.command, 0))
        elif m.command == MAV_CMD_DO_SET_MODE and not self.late_s:
            self.ack(m.command, MavResult.ACCEPTED)
        # anything else: never answered

    def on_origin(self, got: Received) -> None:
        m = got.msg
        self.rover.send(
            dialect().MAVLink_gps_global_origin_message(m.latitude, m.longitude, m.altitude, 0)
        )

    def close(self) -> None:
        for t in self.timers:
            t.cancel()


async def _ready(station: Link, rover: Link) -> None:
    rover.send(rover_heartbeat())
    async with asyncio.timeout(2.0):
        while (ROVER_ID, 1) not in station.registry:  # noqa: ASYNC110
            await asyncio.sleep(0.005)


@pytest.mark.parametrize("transport", ["udp", "tcp"])
async def test_accepted_and_denied(transport: str) -> None:
    async with pair(transport) as (station, rover):
        peer = FakeAutopilot(rover)
        await _ready(station, rover)
        ack = await station.arm(ROVER_ID)
        assert (ack.result, ack.attempts) == (MavResult.ACCEPTED, 1)
        with pytest.raises(CommandRejectedError) as denied:
            await station.arm(ROVER_ID, False)
        assert denied.value.ack.result is MavResult.DENIED
        assert (await station.set_mode(ROVER_ID, "GUIDED")).result is MavResult.ACCEPTED
        peer.close()


async def test_a_late_answer_is_taken_after_a_resend() -> None:
    async with pair("udp", command_timeout_s=0.15) as (station, rover):
        peer = FakeAutopilot(rover, late_s=0.2)
        await _ready(station, rover)
        ack = await station.set_mode(ROVER_ID, "HOLD")
        assert ack.attempts == 2
        assert ack.elapsed_s >= 0.2
        assert peer.seen[:2] == [(MAV_CMD_DO_SET_MODE, 0), (MAV_CMD_DO_SET_MODE, 1)]
        peer.close()


async def test_no_answer_times_out_after_bounded_retries() -> None:
    async with pair("udp", command_timeout_s=0.1) as (station, rover):
        peer = FakeAutopilot(rover)
        await _ready(station, rover)
        with pytest.raises(CommandTimeoutError) as timeout:
            await station.set_message_interval(ROVER_ID, "ATTITUDE", 10.0)
        assert timeout.value.attempts == 3
        assert [c for _, c in peer.seen] == [0, 1, 2]
        peer.close()


async def test_ekf_origin_and_velocity_setpoint_reach_the_rover() -> None:
    async with pair("udp") as (station, rover):
        peer = FakeAutopilot(rover)
        setpoints = rover.subscribe("SET_POSITION_TARGET_LOCAL_NED")
        await _ready(station, rover)
        assert await station.set_ekf_origin(ROVER_ID, 47.397742, 8.545594, 488.0)
        assert station.send_velocity(ROVER_ID, 0.2, -0.1) == 1
        got: Any = (await setpoints.get(2.0)).msg
        assert (got.target_system, got.coordinate_frame, got.type_mask) == (ROVER_ID, 8, 3559)
        assert (got.vx, got.vy) == pytest.approx((0.2, -0.1))
        peer.close()
