"""The station when the leader is lost mid-run (issue 9), fed neighbour lists, no sockets.

The paper's field graph R0-R1, R0-R3, R1-R2, R2-R3 (system ids 1-4); R0 falls silent. With the
default `--on-leader-lost hold` every rover is commanded zero velocity, the event log and the
status line say the leader is lost, until the operator names a new one; with `next` the
station names R2 (id 3: two neighbours, the others one) itself.
"""

from __future__ import annotations

import math

from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.headless import progress_line
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Phase, Station, StationConfig

SENSED = {
    1: {2: (0.0, -78.6), 4: (24.0, -78.4)},
    2: {1: (90.0, -78.6), 3: (-90.0, -74.0)},
    3: {2: (0.0, -74.3), 4: (-24.0, -78.5)},
    4: {1: (-66.0, -78.5), 3: (66.0, -78.3)},
}


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def station(policy: str) -> tuple[Station, Clock]:
    clock = Clock()
    link = Link(LinkConfig("udpin:127.0.0.1:0"), clock, clock)  # never opened
    cfg = StationConfig(root=1, profile=FIELD, on_leader_lost=policy)
    return Station(link, cfg, clock=clock), clock


def run(st: Station, clock: Clock, steps: range, silent: set[int]) -> None:
    for step in steps:
        clock.t = 100.0 + step
        for rover, seen in SENSED.items():
            if rover in silent:
                continue
            neighbours = tuple(
                Neighbour(n, math.radians(b), rssi)
                for n, (b, rssi) in sorted(seen.items())
                if n not in silent
            )
            st.feed.add_report(NeighbourReport(rover, st.now_s(), neighbours))
        if step == 3:
            st.feed.start(st.now_s())
            st.phase = Phase.RUNNING
        st.tick()


def test_hold_every_rover_waits_and_the_operator_is_told_until_a_new_leader() -> None:
    st, clock = station("hold")
    run(st, clock, range(0, 8), silent=set())
    assert st.result is not None and any(c.speed_m_s > 0 for c in st.result.commands)
    assert st.status_note() == ""
    run(st, clock, range(8, 40), silent={1})
    kinds = [(e.kind, e.rover_id, e.warning) for e in st.events]
    assert ("leader_lost", 1, True) in kinds  # the core's event
    assert ("hold", 1, True) in kinds  # and the station's: what it does about it
    assert "LEADER #1 LOST" in st.status_note()
    assert "LEADER #1 LOST" in progress_line(st)
    assert st.controller.root == 1 and st.phase is Phase.RUNNING
    assert st.result.commands and all(c.speed_m_s == 0.0 for c in st.result.commands)
    assert {c.rover_id for c in st.result.commands} == {2, 3, 4}  # each one held, not dropped

    st.set_leader(3)  # the TUI's `l` on R2's row
    run(st, clock, range(40, 45), silent={1})
    assert st.controller.root == 3 and st.status_note() == ""
    moving = {c.rover_id for c in st.result.commands if c.speed_m_s > 0}
    assert moving == {2, 4}  # R1 and R3 set off for R2


def test_next_the_station_names_the_best_connected_rover_itself() -> None:
    st, clock = station("next")
    run(st, clock, range(0, 8), silent=set())
    run(st, clock, range(8, 40), silent={1})
    assert st.controller.root == 3
    leader = [e for e in st.events if e.kind == "leader"]
    assert len(leader) == 1 and leader[0].rover_id == 3
    assert "most neighbours" in leader[0].detail
    assert not any(e.kind == "hold" for e in st.events)
    assert st.status_note() == ""
    assert st.result is not None
    assert {c.rover_id for c in st.result.commands if c.speed_m_s > 0} == {2, 4}
