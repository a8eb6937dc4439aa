"""The setpoint pacer (gcs_rv/station/pacing.py): every drive goes out, a held rover's stop
every tick for its first second and then at 2 Hz at least, and a new run of stops (after a
drive, or after the rover was sent nothing for a while) begins with the whole burst again;
and the station sends by it, over a real link and the real codec."""

from __future__ import annotations

import math
import types
from collections.abc import Hashable
from itertools import pairwise

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.model import VelocityCommand
from gcs_rv.link import Link, LinkConfig
from gcs_rv.protocol import load_dialect
from gcs_rv.station.pacing import HOLD_BURST_S, HOLD_RESEND_S, SetpointPacer
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Station, StationConfig
from tests.link.helpers import packer, rover_heartbeat
from tests.link.test_fast_send import Wire

PERIOD_S = 0.1


def stop(rover: int) -> VelocityCommand:
    return VelocityCommand(rover, 0.0, 0.0)


def sent_at(pacer: SetpointPacer, ticks: list[tuple[float, list[VelocityCommand]]]) -> list[float]:
    return [t_s for t_s, commands in ticks if pacer.due(commands, t_s)]


def test_a_held_rover_hears_every_tick_for_a_second_then_every_half_second() -> None:
    pacer = SetpointPacer(PERIOD_S)
    ticks = [(k * PERIOD_S, [stop(5)]) for k in range(30)]  # (5: no extra phase at 10 Hz)
    got = sent_at(pacer, ticks)
    assert got == pytest.approx([k * PERIOD_S for k in range(10)] + [1.4, 1.9, 2.4, 2.9])
    assert pacer.paced == 30 - len(got)


@pytest.mark.parametrize("tick_s", [0.099, 0.1, 0.101])
def test_ticks_a_little_early_or_late_still_resend_at_2_hz(tick_s: float) -> None:
    """A resend is due half a tick early: ticks 1 % early (five of them 0.495 s) do not push a
    stop to every sixth tick (0.59 s, under 2 Hz)."""
    pacer = SetpointPacer(PERIOD_S)
    got = sent_at(pacer, [(k * tick_s, [stop(5)]) for k in range(60)])
    after = [t for t in got if t >= HOLD_BURST_S]
    gaps = [b - a for a, b in pairwise(got[9:])]
    assert len(after) >= 8 and max(gaps) <= HOLD_RESEND_S + 0.01


def test_drives_go_every_tick_and_a_drive_restarts_the_burst() -> None:
    pacer = SetpointPacer(PERIOD_S)
    plan = [stop(10)] * 15 + [VelocityCommand(10, 0.0, -0.1)] + [stop(10)] * 12
    got = sent_at(pacer, [(k * PERIOD_S, [c]) for k, c in enumerate(plan)])
    first = [k * PERIOD_S for k in range(10)] + [1.4]
    drive = [1.5]
    again = [k * PERIOD_S for k in range(16, 26)]  # the burst from the stop at 1.6 s
    assert got == pytest.approx(first + drive + again)


def test_a_rover_sent_nothing_for_a_while_starts_a_new_run() -> None:
    """Barred or not engaged for a second (so not among the commands): its next stop goes out
    every tick again, as after a drive."""
    pacer = SetpointPacer(PERIOD_S)
    ticks = [(k * PERIOD_S, [stop(15)] if not 15 <= k < 25 else []) for k in range(40)]
    got = sent_at(pacer, ticks)
    assert got == pytest.approx(
        [k * PERIOD_S for k in range(10)] + [1.4] + [k * PERIOD_S for k in range(25, 35)] + [3.9]
    )


def test_rovers_held_at_once_are_resent_at_different_ticks() -> None:
    """Ten rovers told to hold at the same tick (every parent, at the start): once their
    bursts are over two of them are resent each tick, not all ten every fifth tick, and each
    still every half second at least."""
    pacer = SetpointPacer(PERIOD_S)
    sent: dict[int, list[float]] = {r: [] for r in range(1, 11)}
    per_tick = []
    for k in range(40):
        out = pacer.due([stop(r) for r in range(1, 11)], k * PERIOD_S)
        per_tick.append(len(out))
        for c in out:
            sent[c.rover_id].append(k * PERIOD_S)
    assert per_tick[:10] == [10] * 10  # the first second: everyone
    assert per_tick[15:] == [2] * 25
    for times in sent.values():
        assert max(b - a for a, b in pairwise(times)) <= HOLD_RESEND_S + 1e-9
        assert times[9] == pytest.approx(0.9)  # the whole first second


def test_rovers_are_paced_each_on_its_own_and_the_order_is_kept() -> None:
    pacer = SetpointPacer(PERIOD_S)
    for k in range(12):
        pacer.due([stop(1)], k * PERIOD_S)
    drive = VelocityCommand(7, 0.5, 0.0)
    out = pacer.due([stop(5), stop(1), drive, stop(9)], 12 * PERIOD_S)  # 1 is paced at 1.2 s
    assert [c.rover_id for c in out] == [5, 7, 9]


def test_a_nan_setpoint_is_not_taken_for_a_stop() -> None:
    """NaN is no stop: it goes on to the link, which refuses it as it always did."""
    pacer = SetpointPacer(PERIOD_S)
    bad = VelocityCommand(6, math.nan, 0.0)
    assert all(pacer.due([bad], k * PERIOD_S) == [bad] for k in range(20))


def test_the_bounds_of_a_resend_and_of_a_new_run_are_exact() -> None:
    """At 4 Hz (times exact in binary) a stop is resent once 0.375 s (the resend less half a
    tick) has passed since the last, at exactly 0.375 s too; a rover sent nothing for exactly
    0.75 s (the resend and a tick) goes on where it was, and only a longer silence begins a
    new burst."""
    pacer = SetpointPacer(0.25)
    ticks = [0.0, 0.25, 0.5, 0.75, 1.0, 1.125, 1.375, 1.875, 2.125, 3.0, 3.25]
    got = sent_at(pacer, [(t_s, [stop(2)]) for t_s in ticks])  # (2: no extra phase at 4 Hz)
    # the burst to 1.0; 1.125 is 0.375 after 0.75; 1.875 goes as a resend, not a new burst,
    # so 2.125 waits; 3.0 comes 1.125 s after the last: a new burst, and 3.25 is in it
    assert got == [0.0, 0.25, 0.5, 0.75, 1.125, 1.875, 3.0, 3.25]


def test_a_pace_without_a_burst_resends_from_the_first_stop() -> None:
    pacer = SetpointPacer(0.25, burst_s=0.0)
    got = sent_at(pacer, [(k * 0.25, [stop(2)]) for k in range(9)])
    assert got == [0.0, 0.5, 1.0, 1.5, 2.0]


@pytest.mark.parametrize(
    ("period", "burst", "resend"),
    [(0.0, 1.0, 0.5), (0.1, -1.0, 0.5), (0.1, 1.0, 0.0), (math.nan, 1.0, 0.5)],
)
def test_a_pace_that_makes_no_sense_is_refused(period: float, burst: float, resend: float) -> None:
    with pytest.raises(ValueError, match="not a pace"):
        SetpointPacer(period, burst, resend)


@settings(max_examples=150, deadline=None)
@given(
    rate_hz=st.sampled_from([1.0, 2.0, 5.0, 10.0, 20.0]),
    jitter=st.lists(st.floats(0.8, 1.2), min_size=1, max_size=120),
    plan=st.lists(st.sampled_from(["stop", "drive", "none"]), min_size=1, max_size=120),
)
def test_no_held_rover_waits_longer_than_the_resend_for_its_stop(
    rate_hz: float, jitter: list[float], plan: list[str]
) -> None:
    """Over ticks up to a fifth late or early: every drive goes; the first stop of a run and
    every stop within its first burst go; between two stops of a run sent, never more than
    `resend_s` and a tick (the rover's last setpoint is never older than Rover's 3 s)."""
    period = 1.0 / rate_hz
    pacer = SetpointPacer(period)
    t_s, last_sent, run_start = 0.0, -math.inf, None
    for k, what in enumerate(plan):
        t_s += period * jitter[k % len(jitter)]
        commands = {
            "stop": [stop(8)],
            "drive": [VelocityCommand(8, 0.2 * (k % 2), 0.1)],  # (sideways too)
            "none": [],
        }[what]
        out = pacer.due(commands, t_s)
        if what == "drive":
            assert out == commands
            run_start = None
            last_sent = t_s
        elif what == "none":
            assert out == []
            if t_s - last_sent > HOLD_RESEND_S + period:
                run_start = None  # (a new run may begin later)
        else:
            new_run = run_start is None or t_s - last_sent > HOLD_RESEND_S + period
            if new_run or t_s - run_start < HOLD_BURST_S:  # type: ignore[operator]
                assert out == commands, (k, t_s)
            if new_run:
                run_start = t_s
            if out:
                last_sent = t_s
            else:
                assert t_s - last_sent < HOLD_RESEND_S, (k, t_s)


def test_the_station_sends_by_the_pacer() -> None:
    """Station._send over a real link: a held rover's stop reaches its peer every tick for a
    second, then at 2 Hz; a driving rover's setpoint every tick; each frame a real
    SET_POSITION_TARGET_LOCAL_NED, and `commanded` the last one sent."""
    t_s = [0.0]
    clock = lambda: t_s[0]  # noqa: E731
    link = Link(LinkConfig("udpin:127.0.0.1:0"), clock, clock)
    wire = Wire()
    link._transport = wire  # type: ignore[assignment]  # no socket here
    peers = {1: ("10.0.0.1", 14550), 2: ("10.0.0.2", 14550)}
    for rover, peer in peers.items():
        link.on_data(peer, packer(rover, 1).pack(rover_heartbeat()))
    config = StationConfig(root=9, profile=FIELD, control_rate_hz=10.0)
    station = Station(link, config, clock=clock)
    station._engaged = {1, 2}
    dialect = load_dialect().MAVLink(None)
    for k in range(30):
        t_s[0] = k * 0.1
        commands = (stop(1), VelocityCommand(2, 0.2, 0.05 * (k % 3)))
        station._send(types.SimpleNamespace(commands=commands, t_s=t_s[0]))  # type: ignore[arg-type]
    per_peer: dict[Hashable, int] = {}
    for to, data in wire.written:
        (msg,) = dialect.parse_buffer(data)
        assert msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
        per_peer[to] = per_peer.get(to, 0) + 1
    # rover 1: 11 in its burst (1 s and its phase, a tick), then 1.5, 2.0, 2.5
    assert per_peer == {peers[1]: 14, peers[2]: 30}
    assert station.pacer.paced == 16
    assert station.commanded[1] == stop(1) and station.commanded[2].vx_m_s == 0.2
