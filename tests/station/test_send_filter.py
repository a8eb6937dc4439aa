"""Which of a tick's commands the station sends (`Station._send`), against the rule plainly.

A command goes to its rover unless the rover is held, was never engaged (set to GUIDED and
armed in this run), has no autopilot heard, or its id is claimed by two sources. `_send`
decides it with sets made once a tick; here each command is judged one by one, by the link's
own `conflicted`, over random holds, engagements, silent autopilots and conflicts.
"""

from __future__ import annotations

import types
from collections.abc import Hashable

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.model import VelocityCommand
from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Station, StationConfig
from tests.link.helpers import packer, rover_heartbeat

ROVERS = range(1, 7)


class Wire:
    datagram = True
    local_address = None

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []
        self.written: list[tuple[Hashable, bytes]] = []

    def write(self, peer: Hashable, data: bytes) -> bool:
        self.written.append((peer, data))
        return True


def _peer(rover: int, second: bool = False) -> tuple[str, int]:
    return (f"10.0.{int(second)}.{rover}", 14550)


@settings(max_examples=100, deadline=None)
@given(
    heard=st.sets(st.sampled_from(list(ROVERS))),
    engaged=st.sets(st.sampled_from(list(ROVERS))),
    held=st.sets(st.sampled_from(list(ROVERS))),
    claimed=st.sets(st.sampled_from(list(ROVERS))),  # a second source speaks as its autopilot
)
def test_a_command_goes_out_as_the_rule_says(
    heard: set[int], engaged: set[int], held: set[int], claimed: set[int]
) -> None:
    clock = lambda: 10.0  # noqa: E731
    link = Link(LinkConfig("udpin:127.0.0.1:0"), clock, clock)
    wire = Wire()
    link._transport = wire  # type: ignore[assignment]  # no socket here
    for rover in sorted(heard):
        beat = packer(rover, 1)
        link.on_data(_peer(rover), beat.pack(rover_heartbeat()))
        if rover in claimed:  # the first source again after a second: a conflict
            link.on_data(_peer(rover, True), packer(rover, 1).pack(rover_heartbeat()))
            link.on_data(_peer(rover), beat.pack(rover_heartbeat()))
    station = Station(link, StationConfig(root=1, profile=FIELD), clock=clock)
    station._engaged, station._held = set(engaged), set(held)
    commands = tuple(VelocityCommand(r, 0.1 * r, -0.05 * r) for r in ROVERS)
    station._send(types.SimpleNamespace(commands=commands))  # type: ignore[arg-type]
    aps = station.autopilot_ids()
    want = [
        c.rover_id
        for c in commands
        if c.rover_id not in held
        and c.rover_id in engaged
        and c.rover_id in aps
        and not link.conflicted(c.rover_id)
    ]
    assert sorted(station.commanded) == want
    assert {peer for peer, _ in wire.written} == {_peer(r) for r in want}
    assert len(wire.written) == len(want)
    fastest = max((commands[r - 1].speed_m_s for r in want), default=0.0)
    assert station.record.max_speed_m_s == fastest
    assert all(link.conflicted(r) for r in claimed & heard)  # (the setup makes conflicts)
