"""GCSRV_OBSTACLE_STATE and GCSRV_RENDEZVOUS_STATUS <-> plain values.

Why this exists: the two single-page messages of the dialect, converted between SI units and
wire units in one place, with every received field checked.
"""

from __future__ import annotations

from typing import Any

from gcs_rv.protocol import units
from gcs_rv.protocol.dialect import load
from gcs_rv.protocol.errors import FieldValueError
from gcs_rv.protocol.model import ObstacleState, RendezvousState, RendezvousStatus

OBSTACLE_MSG_ID = 45001
RENDEZVOUS_MSG_ID = 45003


def encode_obstacle_state(state: ObstacleState) -> Any:
    nearest_cdeg = (
        0 if state.nearest_bearing_rad is None else units.bearing_to_cdeg(state.nearest_bearing_rad)
    )
    return load().MAVLink_gcsrv_obstacle_state_message(
        time_boot_ms=units.time_to_ms(state.t_s),
        rover_id=units.check_system_id("rover_id", state.rover_id),
        safe=1 if state.safe else 0,
        safe_bearing=units.bearing_to_cdeg(state.safe_bearing_rad),
        nearest_distance=units.distance_to_cm(state.nearest_m),
        nearest_bearing=nearest_cdeg,
    )


def decode_obstacle_state(msg: Any) -> ObstacleState:
    if msg.safe not in (0, 1):
        raise FieldValueError(f"safe flag {msg.safe} is neither 0 nor 1")
    nearest_m = units.distance_from_cm(msg.nearest_distance)
    nearest_bearing = units.bearing_from_cdeg(msg.nearest_bearing)
    return ObstacleState(
        rover_id=units.check_system_id("rover_id", msg.rover_id),
        t_s=msg.time_boot_ms / 1000.0,
        safe=msg.safe == 1,
        safe_bearing_rad=units.bearing_from_cdeg(msg.safe_bearing),
        nearest_m=nearest_m,
        nearest_bearing_rad=None if nearest_m is None else nearest_bearing,
    )


def _id_or_zero(name: str, system_id: int | None) -> int:
    return 0 if system_id is None else units.check_system_id(name, system_id)


def encode_rendezvous_status(status: RendezvousStatus) -> Any:
    depth = units.UINT8_MAX if status.depth is None else status.depth
    if not 0 <= depth <= units.UINT8_MAX - 1 and status.depth is not None:
        raise FieldValueError(f"depth must be in 0-254, got {status.depth}")
    return load().MAVLink_gcsrv_rendezvous_status_message(
        time_boot_ms=units.time_to_ms(status.t_s),
        rover_id=units.check_system_id("rover_id", status.rover_id),
        state=int(status.state),
        target_id=_id_or_zero("target_id", status.target_id),
        parent_id=_id_or_zero("parent_id", status.parent_id),
        leader_id=_id_or_zero("leader_id", status.leader_id),
        depth=depth,
    )


def _optional_id(name: str, system_id: int) -> int | None:
    return None if system_id == 0 else units.check_system_id(name, system_id)


def decode_rendezvous_status(msg: Any) -> RendezvousStatus:
    try:
        state = RendezvousState(msg.state)
    except ValueError as exc:
        raise FieldValueError(f"unknown rendezvous state {msg.state}") from exc
    return RendezvousStatus(
        rover_id=units.check_system_id("rover_id", msg.rover_id),
        t_s=msg.time_boot_ms / 1000.0,
        state=state,
        target_id=_optional_id("target_id", msg.target_id),
        parent_id=_optional_id("parent_id", msg.parent_id),
        leader_id=_optional_id("leader_id", msg.leader_id),
        depth=None if msg.depth == units.UINT8_MAX else msg.depth,
    )
