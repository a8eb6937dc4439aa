"""Builders of the messages we send: heartbeat, commands, velocity setpoints, EKF origin.

Why this exists: each outbound message has rules that are easy to get wrong at the call site
(units on the wire, a type_mask that ignores everything but velocity, a target system that
must never be 0 for motion); building them here, from SI values, checks the rules once.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass
from typing import Any

from gcs_rv.link.commands import CommandRequest
from gcs_rv.link.modes import rover_mode_number
from gcs_rv.protocol import load_dialect
from gcs_rv.protocol.fastcodec import FramePacker

MAV_CMD_DO_SET_MODE = 176
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
FORCE_ARM_MAGIC = 21196.0
# Velocity only: position, vz, acceleration, yaw and yaw rate ignored (DESIGN §4.3).
VELOCITY_TYPE_MASK = 3559


class TargetError(ValueError):
    """A motion or command target that is not one vehicle (system id must be 1-250)."""


class VelocityFrame(enum.IntEnum):
    LOCAL_NED = 1
    BODY_NED = 8
    BODY_OFFSET_NED = 9


@dataclass(frozen=True, slots=True)
class Identity:
    """Who we are on the link: our system and component id, and the MAV_TYPE we announce."""

    system_id: int
    component_id: int
    mav_type: int

    @staticmethod
    def ground_station() -> Identity:
        return Identity(255, 190, 6)  # MAV_COMP_ID_MISSIONPLANNER, MAV_TYPE_GCS

    @staticmethod
    def companion(rover_id: int) -> Identity:
        return Identity(check_target(rover_id), 191, 18)  # ONBOARD_COMPUTER, ONBOARD_CONTROLLER


def check_target(system_id: int) -> int:
    if not 1 <= system_id <= 250:
        raise TargetError(f"target system must be 1-250, got {system_id}")
    return system_id


def heartbeat(identity: Identity) -> Any:
    # MAV_AUTOPILOT_INVALID (8), MAV_STATE_ACTIVE (4)
    return load_dialect().MAVLink_heartbeat_message(identity.mav_type, 8, 0, 0, 4, 3)


def command_long(req: CommandRequest, confirmation: int) -> Any:
    return load_dialect().MAVLink_command_long_message(
        check_target(req.target_system),
        req.target_component,
        req.command,
        min(confirmation, 255),
        *req.params,
    )


def _params(*values: float) -> tuple[float, float, float, float, float, float, float]:
    p = (*values, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6])


def set_mode_request(system_id: int, mode: str, component_id: int = 1) -> CommandRequest:
    custom_mode = float(rover_mode_number(mode))
    return CommandRequest(
        check_target(system_id),
        component_id,
        MAV_CMD_DO_SET_MODE,
        _params(float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), custom_mode),
    )


def arm_request(
    system_id: int, arm: bool, *, force: bool = False, component_id: int = 1
) -> CommandRequest:
    return CommandRequest(
        check_target(system_id),
        component_id,
        MAV_CMD_COMPONENT_ARM_DISARM,
        _params(1.0 if arm else 0.0, FORCE_ARM_MAGIC if force else 0.0),
    )


def message_interval_request(
    system_id: int, message_id: int, rate_hz: float | None, component_id: int = 1
) -> CommandRequest:
    """Stream `message_id` at rate_hz; None stops it (interval -1), as the spec says."""
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate must be a positive number of Hz, got {rate_hz}")
    interval_us = -1.0 if rate_hz is None else 1e6 / rate_hz
    return CommandRequest(
        check_target(system_id),
        component_id,
        MAV_CMD_SET_MESSAGE_INTERVAL,
        _params(float(message_id), interval_us),
    )


def check_velocity(vx_m_s: float, vy_m_s: float) -> None:
    if not (math.isfinite(vx_m_s) and math.isfinite(vy_m_s)):
        raise ValueError(f"velocity must be finite, got ({vx_m_s}, {vy_m_s})")


def _velocity_fields(
    system_id: int,
    vx_m_s: float,
    vy_m_s: float,
    frame: VelocityFrame,
    time_boot_ms: int,
    component_id: int,
) -> tuple[Any, ...]:
    """SET_POSITION_TARGET_LOCAL_NED's fields (in its constructor's order), checked."""
    check_velocity(vx_m_s, vy_m_s)
    return (
        time_boot_ms & 0xFFFFFFFF,
        check_target(system_id),
        component_id,
        int(frame),
        VELOCITY_TYPE_MASK,
        0.0,
        0.0,
        0.0,
        vx_m_s,
        vy_m_s,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    )


def velocity_setpoint(
    system_id: int,
    vx_m_s: float,
    vy_m_s: float,
    *,
    frame: VelocityFrame = VelocityFrame.BODY_NED,
    time_boot_ms: int = 0,
    component_id: int = 1,
) -> Any:
    """SET_POSITION_TARGET_LOCAL_NED, velocity only (x forward, y right in body frames)."""
    fields = _velocity_fields(system_id, vx_m_s, vy_m_s, frame, time_boot_ms, component_id)
    return load_dialect().MAVLink_set_position_target_local_ned_message(*fields)


@functools.cache
def velocity_packer() -> FramePacker:
    """Frames SET_POSITION_TARGET_LOCAL_NED without a pymavlink message (see fastcodec)."""
    return FramePacker(load_dialect(), "SET_POSITION_TARGET_LOCAL_NED")


def velocity_payload(
    system_id: int,
    vx_m_s: float,
    vy_m_s: float,
    *,
    frame: VelocityFrame = VelocityFrame.BODY_NED,
    time_boot_ms: int = 0,
    component_id: int = 1,
) -> bytes:
    """The payload of `velocity_setpoint`'s message, as its `pack` would lay it out (the
    same checks, the same errors), to frame with `PeerCodec.pack_payload`."""
    fields = _velocity_fields(system_id, vx_m_s, vy_m_s, frame, time_boot_ms, component_id)
    return velocity_packer().payload(*fields)


def check_setpoint(system_id: int, vx_m_s: float, vy_m_s: float) -> None:
    """`velocity_payload`'s checks of a setpoint, in its order (the velocity, then the target),
    raising as it raises."""
    check_velocity(vx_m_s, vy_m_s)
    check_target(system_id)


class VelocityFramer:
    """SET_POSITION_TARGET_LOCAL_NED frames of one tick's setpoints (one time, one coordinate
    frame): `frame(seq, src, comp, system_id, vx, vy)` gives what `packer.frame` gives of
    `velocity_payload(system_id, vx, vy, ...)`, for a setpoint `check_setpoint` passed, in
    one struct pack and one CRC call (tests/link/test_fast_send.py holds them equal).

    Why this exists: at 1000 rovers a setpoint a rover is sent every tick, and a checked
    tuple of fields, then a second pack of them, cost 2.0 us a setpoint against 1.3 here.
    The fields are `_velocity_fields`' in wire order (`packer.wire_names`), split once round
    the three a setpoint sets (vx, vy, target_system). The coordinate frame is the last field
    on the wire and never 0 (VelocityFrame), so MAVLink 2 trims nothing and `packer.sealed`
    makes the frame (its docstring says how).
    """

    def __init__(
        self, packer: FramePacker, frame: VelocityFrame, time_boot_ms: int, component_id: int = 1
    ) -> None:
        fields = _velocity_fields(1, 0.0, 0.0, frame, time_boot_ms, component_id)
        wire = packer.wire_order(fields)
        names = packer.wire_names
        vx, vy, target = names.index("vx"), names.index("vy"), names.index("target_system")
        if not (vy == vx + 1 < target) or not wire[-1]:
            raise ValueError(f"{names}: not the layout this framer packs")
        self._head = packer.head
        self._before = (*packer.ids, *wire[:vx])  # (ids: after seq, system and component)
        self._between = wire[vy + 1 : target]
        self._after = (*wire[target + 1 :], packer.crc_extra)
        self._pack = packer.sealed.pack
        self._crc = packer.crc

    def frame(
        self,
        seq: int,
        src_system: int,
        src_component: int,
        system_id: int,
        vx_m_s: float,
        vy_m_s: float,
    ) -> bytes:
        packed: bytes = self._pack(
            *self._head,
            seq,
            src_system,
            src_component,
            *self._before,
            vx_m_s,
            vy_m_s,
            *self._between,
            system_id,
            *self._after,
        )
        # the CRC (of all but the magic) in the CRC extra's place, here rather than in a
        # method of the packer's (a call less a setpoint: 1.55 -> 1.30 us, with the link's work)
        return packed[:-1] + self._crc(packed[1:], 0xFFFF).to_bytes(2, "little")


def set_gps_global_origin(
    system_id: int, lat_deg: float, lon_deg: float, alt_m: float, time_usec: int = 0
) -> Any:
    """SET_GPS_GLOBAL_ORIGIN (degE7, mm): gives a GPS-less rover the EKF origin it needs."""
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0 and math.isfinite(alt_m)):
        raise ValueError(f"not a position: {lat_deg}, {lon_deg}, {alt_m}")
    return load_dialect().MAVLink_set_gps_global_origin_message(
        check_target(system_id),
        round(lat_deg * 1e7),
        round(lon_deg * 1e7),
        round(alt_m * 1000),
        time_usec,
    )
