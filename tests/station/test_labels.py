"""How the station names a rover to the operator: the system id, after the simulator's name
where ground truth gives one (the paper's R0-R3 are system ids 1-4, so "R2" alone misleads)."""

from __future__ import annotations

from gcs_rv.labels import rover_label
from gcs_rv.station.station import StationEvent
from gcs_rv.station.truth import TruthState


def test_a_rover_is_its_name_and_system_id_or_its_system_id() -> None:
    names = {1: "R0", 2: "R1"}
    assert rover_label(2, names) == "R1#2"
    assert rover_label(3, names) == "#3"
    assert rover_label(3) == "#3"


def test_an_event_names_both_rovers_the_same_way() -> None:
    e = StationEvent(12.0, "retargeted", 3, 4, "with R3")
    assert e.text({3: "R2", 4: "R3"}) == "R2#3 retargeted -> R3#4 with R3"
    assert e.text() == "#3 retargeted -> #4 with R3"


def test_names_come_from_the_ground_truth_frame() -> None:
    truth = TruthState()
    assert truth.names() == {}
    truth.frame = {"rovers": [{"id": 1, "name": "R0"}, {"id": 2, "name": ""}]}
    assert truth.names() == {1: "R0", 2: ""}
    assert rover_label(2, truth.names()) == "#2"
