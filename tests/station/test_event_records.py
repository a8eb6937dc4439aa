"""The station's events go to its recorder as plain dicts, unless the recorder keeps nothing.

`NoRecorder` (`--no-log`) is handed nothing: at 1000 rovers a creeping tick publishes some 90
events (edges up and down, the tree rebuilt), and a dict built per event for a recorder that
drops it was a share of the tick (docs/benchmarks.md). A recorder that records gets every
event, in order, as `dataclasses.asdict` gives it; listeners get them either way.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.recording import NoRecorder, NullRecorder
from gcs_rv.station.station import Station, StationConfig, StationEvent


class Kept(NullRecorder):
    def __init__(self) -> None:
        self.events: list[tuple[float, dict[str, Any]]] = []

    def event(self, t_s: float, event: dict[str, Any]) -> None:
        self.events.append((t_s, event))


class Refusing(NoRecorder):
    def event(self, t_s: float, event: dict[str, Any]) -> None:
        raise AssertionError("a recorder that keeps nothing was handed an event")


def _station(recorder: NullRecorder) -> tuple[Station, list[StationEvent]]:
    clock = lambda: 50.0  # noqa: E731
    link = Link(LinkConfig("udpin:127.0.0.1:0"), clock, clock)  # never opened
    station = Station(link, StationConfig(root=1, profile=FIELD), clock=clock, recorder=recorder)
    heard: list[StationEvent] = []
    station.on_event(heard.append)
    return station, heard


def test_a_recording_recorder_gets_every_event_as_a_dict() -> None:
    kept = Kept()
    station, heard = _station(kept)
    station.emit("phase", detail="starting")
    station.emit("hold", 3, 4, detail="faulty", warning=True)
    assert [e.kind for e in heard] == ["phase", "hold"]
    assert kept.events == [(e.t_s, dataclasses.asdict(e)) for e in heard]
    assert kept.events[1][1]["rover_id"] == 3 and kept.events[1][1]["warning"] is True


def test_a_recorder_that_keeps_nothing_is_handed_no_event() -> None:
    station, heard = _station(Refusing())
    station.emit("phase", detail="starting")
    station.emit("hold", 3, detail="faulty", warning=True)
    assert [e.kind for e in heard] == ["phase", "hold"] and station.events_total == 2
    assert list(station.events) == heard
