"""A snapshot of the main screen on a fixed scenario: the paper's field graph, R2 driving to
R1, R1 waiting, R3 driving to R0 -- fed to the station as neighbour lists, no sockets."""

from __future__ import annotations

import math
from typing import Any

from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Phase, Station, StationConfig
from gcs_rv.station.truth import TruthState
from gcs_rv.tui.app import GroundStation

# Bearings and RSSI as each rover senses the others (paper-1 at the start).
SENSED = {
    1: {2: (0.0, -78.6), 4: (24.0, -78.4)},
    2: {1: (90.0, -78.6), 3: (-90.0, -74.0)},
    3: {2: (0.0, -74.3), 4: (-24.0, -78.5)},
    4: {1: (-66.0, -78.5), 3: (66.0, -78.3)},
}
POSITIONS = {1: (0.0, 0.0), 2: (37.5, 0.0), 3: (67.5, 0.0), 4: (33.75, 15.0)}


class FixedClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def field_station() -> tuple[Station, TruthState]:
    clock = FixedClock()
    link = Link(LinkConfig("udpin:127.0.0.1:0"), clock, clock)  # never opened: no sockets
    station = Station(link, StationConfig(root=1, profile=FIELD), clock=clock)
    for step in range(6):
        clock.t = 100.0 + step
        for rover, seen in SENSED.items():
            neighbours = tuple(
                Neighbour(n, math.radians(b), rssi) for n, (b, rssi) in sorted(seen.items())
            )
            station.feed.add_report(NeighbourReport(rover, station.now_s(), neighbours))
        if step == 3:
            station.feed.start(station.now_s())
            station.phase = Phase.RUNNING
        station.tick()
    truth = TruthState()
    truth.frame = {
        "t_s": 5.0,
        "rovers": [
            {"id": r, "name": f"R{r - 1}", "x_m": x, "y_m": y, "powered": True}
            for r, (x, y) in POSITIONS.items()
        ],
        "links": [],
    }
    return station, truth


def test_main_screen(snap_compare: Any) -> None:
    station, truth = field_station()
    while len(station.events) > 6:  # fewer lines than the log shows: no scroll bar to race
        station.events.popleft()
    station.events_total = len(station.events)
    app = GroundStation(station, truth, wall_clock=lambda: 100.0)

    async def settle(pilot: Any) -> None:
        await pilot.pause(0.5)  # let the event log lay out (its scroll bar) before the shot
        app.event_log.scroll_end(animate=False, immediate=True)
        await pilot.pause()

    assert snap_compare(app, terminal_size=(160, 48), run_before=settle)
