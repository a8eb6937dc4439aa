"""Shared builders for the link tests: sample messages of every kind, and garbage."""

from __future__ import annotations

import random
from typing import Any

from gcs_rv import protocol as p
from gcs_rv.link import PeerCodec
from tests.protocol.wire_samples import (
    OBSTACLE,
    RENDEZVOUS,
    ROVER,
    THREE_NEIGHBOURS,
    hundred_neighbours,
    link_state,
)


def dialect() -> Any:
    return p.load_dialect()


def rover_heartbeat(custom_mode: int = 15, armed: bool = False) -> Any:
    """A heartbeat as ArduPilot Rover sends it (MAV_TYPE_GROUND_ROVER, ARDUPILOTMEGA)."""
    return dialect().MAVLink_heartbeat_message(10, 3, 1 | (128 if armed else 0), custom_mode, 4, 3)


def every_dialect_message() -> list[Any]:
    """At least one message of every dialect type, paged ones with several pages."""
    return [
        *p.encode_neighbour_list(ROVER, 12.5, THREE_NEIGHBOURS, list_seq=1),
        *p.encode_neighbour_list(ROVER, 13.5, hundred_neighbours(), list_seq=2),
        p.encode_obstacle_state(OBSTACLE),
        *p.encode_link_state(link_state(60)),
        p.encode_rendezvous_status(RENDEZVOUS),
    ]


def marked(i: int) -> Any:
    """A valid message that carries the index i, of one of several types in turn."""
    d = dialect()
    kind = i % 4
    if kind == 0:
        return d.MAVLink_heartbeat_message(10, 3, 1, i, 4, 3)
    if kind == 1:
        return d.MAVLink_named_value_int_message(i, b"mark", i)
    if kind == 2:
        return p.encode_rendezvous_status(
            p.RendezvousStatus(ROVER, i / 1000.0, p.RendezvousState.WAITING, 2, 2, 1, 1)
        )
    return p.encode_neighbour_list(ROVER, i / 1000.0, THREE_NEIGHBOURS, list_seq=i)[0]


def mark_of(msg: Any) -> int | None:
    name = msg.get_type()
    if name == "HEARTBEAT":
        return int(msg.custom_mode)
    if name == "NAMED_VALUE_INT":
        return int(msg.value)
    if name in ("GCSRV_RENDEZVOUS_STATUS", "GCSRV_NEIGHBOUR_LIST"):
        return int(msg.time_boot_ms)
    return None


def garbage(rnd: random.Random, valid: list[bytes]) -> bytes:
    """Random bytes, or a valid frame mutated, truncated or given an impossible header."""
    kind = rnd.randrange(6)
    frame = bytearray(rnd.choice(valid))
    if kind == 0:
        return rnd.randbytes(rnd.randrange(1, 300))
    if kind == 1:  # flip 1-3 bytes anywhere, header included
        for _ in range(rnd.randrange(1, 4)):
            frame[rnd.randrange(len(frame))] ^= rnd.randrange(1, 256)
        return bytes(frame)
    if kind == 2:  # truncated
        return bytes(frame[: rnd.randrange(1, len(frame))])
    if kind == 3:  # a magic byte and a huge length, then junk
        return bytes([0xFD, 0xFF, 0, 0, 0, 1, 1]) + rnd.randbytes(rnd.randrange(0, 40))
    if kind == 4:  # unknown message id
        frame[7:10] = (44999).to_bytes(3, "little")
        return bytes(frame)
    return bytes([0xFE]) + rnd.randbytes(rnd.randrange(0, 20))  # MAVLink 1 noise


def packer(system_id: int = ROVER, component_id: int = 191) -> PeerCodec:
    return PeerCodec(dialect(), system_id, component_id, datagram=False)
