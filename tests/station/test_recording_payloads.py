"""The core inputs the station records are exactly the dataclasses' own dicts.

CoreFeed spells the payloads out instead of calling `dataclasses.asdict` (it runs for every
neighbour list); a replay rebuilds the inputs from them, so they must not drift apart.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.model import Neighbour, NeighbourReport, Telemetry
from gcs_rv.station.recording import CoreFeed, NullRecorder, replay_input, report_payload


class Inputs(NullRecorder):
    def __init__(self) -> None:
        self.inputs: list[tuple[str, dict[str, Any]]] = []

    def core_input(self, t_s: float, kind: str, payload: dict[str, Any]) -> None:
        self.inputs.append((kind, payload))


REPORTS = [
    NeighbourReport(3, 1.5, (), None),
    NeighbourReport(
        7,
        2.25,
        (Neighbour(2, 0.5, -61.25, 3.5, 0.75), Neighbour(9, -3.0, -79.0, None, 1.0)),
        -0.125,
    ),
]


def test_report_payload_is_asdict() -> None:
    for report in REPORTS:
        assert report_payload(report) == dataclasses.asdict(report)


def test_recorded_inputs_are_asdict_and_replay_to_the_same_inputs() -> None:
    rec = Inputs()
    feed = CoreFeed(RendezvousController(1), rec)
    telemetry = [Telemetry(4, 3.0, 0.2, None), Telemetry(5, 3.5, 0.0, 1.25)]
    for report in REPORTS:
        feed.add_report(report)
    for tel in telemetry:
        feed.add_telemetry(tel)
    expected = [("report", dataclasses.asdict(r)) for r in REPORTS]
    expected += [("telemetry", dataclasses.asdict(t)) for t in telemetry]
    assert rec.inputs == expected
    fresh = RendezvousController(1)
    for kind, payload in rec.inputs:
        replay_input(fresh, kind, payload.get("t_s", 0.0), payload)
    assert fresh.topology._reported_t_s == feed.controller.topology._reported_t_s
    assert fresh._latest.telemetry == feed.controller._latest.telemetry
