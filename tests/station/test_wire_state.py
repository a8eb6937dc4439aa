from gcs_rv.core.model import RoverState
from gcs_rv.station.wire_state import wire_state


def test_every_core_state_has_its_own_wire_state() -> None:
    wires = [wire_state(s) for s in RoverState]
    assert len(set(wires)) == len(wires)
