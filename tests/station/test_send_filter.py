"""Which of a tick's commands the station sends (`Station._send`), against the rule plainly.

A command goes to its rover unless the rover is held, was never engaged (set to GUIDED and
armed in this run), has no autopilot heard, or its id is claimed by two sources. `_send`
decides it with sets made once a tick; here each command is judged one by one, by the link's
own `conflicted`, over random holds, engagements, silent autopilots and conflicts.
"""

from __future__ import annotations

import types
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.model import VelocityCommand
from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Station, StationConfig
from tests.link.helpers import packer, rover_heartbeat
from tests.link.test_fast_send import Wire

ROVERS = range(1, 7)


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
    station._send(types.SimpleNamespace(commands=commands, t_s=10.0))  # type: ignore[arg-type]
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


@settings(max_examples=60, deadline=None)
@given(
    listed_s=st.dictionaries(st.sampled_from(list(ROVERS)), st.floats(0.0, 12.0)),
    engaged=st.sets(st.sampled_from(list(ROVERS))),
)
def test_late_engagement_tries_the_rovers_not_engaged_whose_lists_are_fresh(
    listed_s: dict[int, float], engaged: set[int]
) -> None:
    """`_engage_late` asks who is not engaged first, then which of them has fresh lists:
    the rovers it tries are those of `ready_rovers` (a live autopilot, fresh lists) not yet
    engaged, in order."""
    link_clock = lambda: 0.0  # noqa: E731  # (the autopilots heard now: none lost)
    link = Link(LinkConfig("udpin:127.0.0.1:0"), link_clock, link_clock)
    link._transport = Wire()  # type: ignore[assignment]  # no socket here
    for rover in ROVERS:
        link.on_data(_peer(rover), packer(rover, 1).pack(rover_heartbeat()))
    wall_s = [0.0]
    station = Station(link, StationConfig(root=1, profile=FIELD), clock=lambda: wall_s[0])
    wall_s[0] = 10.0 / station.config.speedup  # station time 10 s: lists from 0 to 12 s
    for rover, t_s in listed_s.items():  # each rover's last list, at t_s of station time
        station.inbound.rover(rover).last_list_s = t_s
    station._engaged = set(engaged)
    tried: list[int] = []

    def spawn(coro: Any) -> None:
        tried.append(coro.cr_frame.f_locals["rover"])
        coro.close()

    station._spawn = spawn  # type: ignore[method-assign]
    station._engage_late(station.now_s())
    assert tried == [r for r in station.ready_rovers() if r not in engaged]
    assert station.now_s() == 10.0
