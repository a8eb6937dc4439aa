"""The core's hierarchy states as the dialect's GCSRV_RENDEZVOUS_STATE (one mapping, here)."""

from __future__ import annotations

from gcs_rv.core.model import RoverState
from gcs_rv.protocol import RendezvousState

_WIRE = {
    RoverState.IDLE: RendezvousState.IDLE,
    RoverState.ROOT: RendezvousState.LEADER,
    RoverState.MOVING: RendezvousState.TRACKING,
    RoverState.WAITING: RendezvousState.WAITING,
    RoverState.MERGED: RendezvousState.MET,
    RoverState.ARRIVED: RendezvousState.ARRIVED,
    RoverState.FOLLOWING: RendezvousState.FOLLOWING,
    RoverState.UNREACHABLE: RendezvousState.UNREACHABLE,
    RoverState.FAULTY: RendezvousState.FAULTY,
    RoverState.LOST: RendezvousState.LOST,
}


def wire_state(state: RoverState) -> RendezvousState:
    return _WIRE[state]
