"""`Link.send_velocity` framed without pymavlink sends what pymavlink's path sends.

Two links side by side, one forced onto pymavlink's `pack` (`_velocity_packer = None`), get
the same peers, routes and commands: the bytes each peer receives, the return values and the
counters must be equal, for random velocities, times, frames and sequence numbers, with a
congested peer now and then. With a tap, or when signing, the pymavlink path is taken and
the tap still gets the message object.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Hashable
from typing import Any

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gcs_rv.link import Link, LinkConfig, PeerCodec, SigningConfig, outbound
from gcs_rv.link.outbound import VelocityFrame, velocity_setpoint
from gcs_rv.protocol import encode_neighbour_list
from gcs_rv.protocol.fastcodec import FramePacker
from tests.link.helpers import dialect, packer, rover_heartbeat
from tests.protocol.test_fastcodec import describe
from tests.protocol.wire_samples import THREE_NEIGHBOURS

KEY = SigningConfig.key_from_passphrase("rendezvous")
PEERS = [("10.0.0.1", 14550), ("10.0.0.2", 14550), ("10.0.0.3", 14550)]


class Wire:
    """An in-memory datagram transport that keeps what was written, and can refuse."""

    datagram = True
    local_address = None

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []
        self.written: list[tuple[Hashable, bytes]] = []
        self.refuse = False

    def write(self, peer: Hashable, data: bytes) -> bool:
        if self.refuse:
            return False
        self.written.append((peer, data))
        return True


def _link(t_s: list[float], signing: SigningConfig | None = None) -> tuple[Link, Wire]:
    link = Link(LinkConfig("udpin:127.0.0.1:0", signing=signing), lambda: t_s[0], lambda: 1.75e9)
    wire = Wire()
    link._transport = wire  # type: ignore[assignment]  # no socket here
    for k, peer in enumerate(PEERS[:2]):  # rovers 1 and 2 each behind their own peer
        link.on_data(peer, packer(k + 1, 1).pack(rover_heartbeat()))
    link._peer(PEERS[2])  # a third peer that never spoke: reached only by broadcasts
    return link, wire


commands = st.lists(
    st.tuples(
        st.integers(1, 250),  # the target: 1 and 2 are routed, the others go to every peer
        st.floats(-20.0, 20.0),
        st.floats(-20.0, 20.0),
        st.sampled_from(list(VelocityFrame)),
        st.floats(0.0, 5e6),  # the clock, so time_boot_ms wraps too
        st.booleans(),  # the transport refuses
    ),
    max_size=40,
)


@settings(max_examples=60, deadline=None)
@given(cmds=commands, skip=st.integers(0, 255))
def test_fast_velocity_frames_are_pymavlink_frames(cmds: list[Any], skip: int) -> None:
    t_s = [0.0]
    fast, fast_wire = _link(t_s)
    slow, slow_wire = _link(t_s)
    slow._velocity_packer = None
    assert fast._velocity_packer is not None
    for link in (fast, slow):
        for _ in range(skip):  # sequence numbers anywhere in their cycle
            link.send(rover_heartbeat())
    for system_id, vx, vy, frame, clock_s, refuse in cmds:
        t_s[0] = clock_s
        fast_wire.refuse = slow_wire.refuse = refuse
        assert fast.send_velocity(system_id, vx, vy, frame) == slow.send_velocity(
            system_id, vx, vy, frame
        )
    assert fast_wire.written == slow_wire.written
    counters = [
        {p: dataclasses.asdict(c) for p, c in link.peer_counters().items()} for link in (fast, slow)
    ]
    assert counters[0] == counters[1]


def test_a_bad_velocity_or_target_raises_before_anything_is_sent() -> None:
    link, wire = _link([0.0])
    for args in ((1, float("nan"), 0.0), (0, 0.5, 0.0), (251, 0.5, 0.0)):
        try:
            link.send_velocity(*args)
        except ValueError:
            pass
        else:
            raise AssertionError(f"{args} was sent")
    assert wire.written == []
    assert all(c.frames_out == 0 for c in link.peer_counters().values())


def test_with_a_tap_the_message_is_built_and_tapped_as_before() -> None:
    t_s = [12.345]
    link, wire = _link(t_s)
    tapped: list[tuple[str, Any]] = []
    link.add_tap(lambda way, msg: tapped.append((way, msg)))
    assert link.send_velocity(2, 0.5, -0.25, VelocityFrame.LOCAL_NED) == 1
    ((way, msg),) = tapped
    want = velocity_setpoint(2, 0.5, -0.25, frame=VelocityFrame.LOCAL_NED, time_boot_ms=12345)
    tx = dialect().MAVLink(None, 255, 190)
    want.pack(tx)
    assert way == "out" and describe(msg) == describe(want)
    assert wire.written == [(PEERS[1], bytes(want.get_msgbuf()))]


def test_signed_links_sign_their_velocity_setpoints_through_pymavlink() -> None:
    signing = SigningConfig(KEY, link_id=3, require_signed=False)
    link, wire = _link([1.0], signing)
    assert link._velocity_packer is None
    assert link.send_velocity(1, 0.5, 0.0) == 1
    ((peer, frame),) = wire.written
    assert peer == PEERS[0] and frame[2] == 1 and len(frame) == frame[1] + 12 + 13
    assert frame[-13] == 3  # our link id in the signature
    rover = PeerCodec(dialect(), 1, 1, datagram=True, signing=signing, wall_clock=lambda: 1.75e9)
    (msg,) = rover.feed(frame)
    assert msg.get_signed() and msg.vx == 0.5 and msg.target_system == 1


def test_without_fastcrc_the_link_packs_through_pymavlink(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = types.ModuleType("fake_dialect")
    fake.__dict__.update(vars(dialect()))
    fake.mcrf4xx = None  # type: ignore[attr-defined]
    packer_without = FramePacker(fake, "SET_POSITION_TARGET_LOCAL_NED")
    monkeypatch.setattr(outbound, "velocity_packer", lambda: packer_without)
    link, wire = _link([2.0])
    assert link._velocity_packer is None
    assert link.send_velocity(1, 0.5, 0.0) == 1
    want = velocity_setpoint(1, 0.5, 0.0, time_boot_ms=2000).pack(_seq(dialect(), 0))
    assert wire.written == [(PEERS[0], want)]


def _seq(d: Any, seq: int) -> Any:
    tx = d.MAVLink(None, 255, 190)
    tx.seq = seq
    return tx


batches = st.lists(
    st.tuples(
        st.lists(
            st.tuples(st.integers(1, 250), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0)),
            max_size=12,
        ),
        st.sampled_from(list(VelocityFrame)),
        st.floats(0.0, 5e6),
        st.booleans(),
    ),
    max_size=8,
)


@settings(max_examples=60, deadline=None)
@given(ticks=batches, skip=st.integers(0, 255), pymavlink=st.booleans())
def test_a_batch_of_setpoints_is_each_sent_in_turn(
    ticks: list[Any], skip: int, pymavlink: bool
) -> None:
    """`send_velocities` against `send_velocity` one by one at the same time, on the fast
    path and (the batch's fallback) pymavlink's: the same bytes, peers, counts, counters."""
    t_s = [0.0]
    batch, batch_wire = _link(t_s)
    one, one_wire = _link(t_s)
    if pymavlink:
        batch._velocity_packer = None
    for link in (batch, one):
        for _ in range(skip):
            link.send(rover_heartbeat())
    for setpoints, frame, clock_s, refuse in ticks:
        t_s[0] = clock_s
        batch_wire.refuse = one_wire.refuse = refuse
        want = sum(one.send_velocity(s, vx, vy, frame) for s, vx, vy in setpoints)
        assert batch.send_velocities(setpoints, frame) == want
    assert batch_wire.written == one_wire.written
    counters = [
        {p: dataclasses.asdict(c) for p, c in link.peer_counters().items()} for link in (batch, one)
    ]
    assert counters[0] == counters[1]


@pytest.mark.parametrize(
    "bad", [(2, float("inf"), 0.0), (2, 0.5, float("nan")), (0, 0.5, 0.0), (251, 0.5, 0.0)]
)
def test_a_bad_setpoint_in_a_batch_raises_once_those_before_it_went(
    bad: tuple[int, float, float],
) -> None:
    link, wire = _link([0.0])
    with pytest.raises(ValueError, match="must be"):
        link.send_velocities([(1, 0.5, 0.0), bad, (2, 0.5, 0.0)])
    assert [peer for peer, _ in wire.written] == [PEERS[0]]


def test_a_framer_refuses_a_layout_it_does_not_pack() -> None:
    """The framer splits the wire round vx, vy and target_system, in that order, with a last
    field that is never 0: a packer that does not lay them out so is refused, not misframed."""
    other = FramePacker(dialect(), "SET_POSITION_TARGET_LOCAL_NED")
    other.wire_names = tuple(reversed(other.wire_names))
    with pytest.raises(ValueError, match="layout"):
        outbound.VelocityFramer(other, VelocityFrame.BODY_NED, 0)
    packer = FramePacker(dialect(), "SET_POSITION_TARGET_LOCAL_NED")
    with pytest.raises(ValueError, match="layout"):  # a last field of 0 would be trimmed
        outbound.VelocityFramer(packer, 0, 0)  # type: ignore[arg-type]


def test_a_batch_with_a_tap_goes_through_the_messages() -> None:
    link, wire = _link([1.5])
    tapped: list[Any] = []
    link.add_tap(lambda way, msg: tapped.append(msg))
    assert link.send_velocities([(1, 0.5, 0.0), (2, -0.5, 0.25)]) == 2
    assert [(m.target_system, m.vx, m.vy, m.time_boot_ms) for m in tapped] == [
        (1, 0.5, 0.0, 1500),
        (2, -0.5, 0.25, 1500),
    ]
    assert [peer for peer, _ in wire.written] == [PEERS[0], PEERS[1]]


MOVES = [("10.0.0.1", 14550), ("10.0.0.2", 14550), ("10.0.0.4", 14550)]
route_ops = st.lists(
    st.one_of(
        st.tuples(  # a tick's setpoints
            st.just("send"),
            st.lists(
                st.tuples(st.integers(1, 4), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0)),
                max_size=6,
            ),
        ),
        # rover r's autopilot (component 1) or companion (191) speaks from peer k: a route
        # made or moved, or a second source (a conflict)
        st.tuples(
            st.just("speak"), st.integers(1, 4), st.sampled_from([1, 191]), st.integers(0, 2)
        ),
        # a neighbour list from rover r's component (its companion, or as its autopilot)
        # at peer k: by the raw lane, whose routes are its own code
        st.tuples(st.just("list"), st.integers(1, 4), st.sampled_from([1, 191]), st.integers(0, 2)),
        st.tuples(st.just("gone"), st.integers(0, 2)),  # a peer drops (a stream's close)
        st.tuples(st.just("trust"), st.integers(1, 4), st.integers(0, 2)),  # the operator
    ),
    max_size=30,
)


@settings(max_examples=200, deadline=None)
@given(ops=route_ops)
@example(  # the peer rover 3's setpoints were kept for drops: they are not sent there
    ops=[
        ("speak", 3, 1, 1),
        ("send", [(3, 0.5, 0.0)]),
        ("gone", 1),
        ("send", [(3, 0.5, 0.0)]),
    ]
)
@example(  # rover 3's autopilot moves to the peer its companion is on, by a lane frame
    ops=[
        ("speak", 3, 191, 1),
        ("speak", 3, 1, 0),
        ("send", [(3, 0.5, 0.0)]),
        ("list", 3, 1, 1),
        ("send", [(3, 0.5, 0.0)]),
    ]
)
def test_a_batch_follows_routes_as_they_change(ops: list[Any]) -> None:
    """`send_velocities` keeps each routed target's peer between ticks: routes made, moved,
    conflicted, trusted and dropped in between, it still writes where `send_velocity`
    writes, one by one, on a twin link fed the same. The first link takes the lists by the
    raw lane, the twin as messages: the routes they learn must be the same too."""
    t_s = [1.0]
    links = [_link(t_s), _link(t_s)]
    links[0][0].on_raw("GCSRV_NEIGHBOUR_LIST", lambda src, comp, payload: None)
    assert links[0][0]._lane is not None and links[1][0]._lane is None
    for op in ops:
        outcomes = []
        for k, (link, _) in enumerate(links):
            if op[0] == "send":
                if k == 0:
                    outcomes.append(link.send_velocities(op[1]))
                else:
                    outcomes.append(sum(link.send_velocity(s, vx, vy) for s, vx, vy in op[1]))
            elif op[0] == "speak":
                _, rover, component, peer = op
                link.on_data(MOVES[peer], packer(rover, component).pack(rover_heartbeat()))
            elif op[0] == "list":
                _, rover, component, peer = op
                (page,) = encode_neighbour_list(rover, 1.0, THREE_NEIGHBOURS, list_seq=1)
                link.on_data(MOVES[peer], packer(rover, component).pack(page))
            elif op[0] == "gone":
                link.on_peer_gone(MOVES[op[1]])
            elif MOVES[op[2]] in link._peers:
                link.trust_source(op[1], 1, MOVES[op[2]])
        assert outcomes[:1] == outcomes[1:]
        lane, plain = links[0][0], links[1][0]
        assert lane._component_routes == plain._component_routes
        assert lane._routes == plain._routes
    assert links[0][1].written == links[1][1].written


def test_a_peer_gone_takes_every_route_to_it_even_one_the_operator_made() -> None:
    """trust_source routes a system to a peer that never spoke for it; that peer gone, its
    setpoints go where an unrouted system's go (every peer), not to the peer that is gone."""
    link, wire = _link([1.0])
    link.trust_source(1, 1, PEERS[2])  # rover 1's autopilot is behind PEERS[0]
    assert link.send_velocity(1, 0.5, 0.0) == 1 and wire.written[-1][0] == PEERS[2]
    assert link.send_velocities([(1, 0.5, 0.0)]) == 1  # (the batch keeps PEERS[2] for it)
    assert wire.written[-1][0] == PEERS[2]
    link.on_peer_gone(PEERS[2])
    wire.written.clear()
    assert link.send_velocity(1, 0.5, 0.0) == 2
    assert link.send_velocities([(1, 0.5, 0.0)]) == 2
    assert [peer for peer, _ in wire.written] == [PEERS[0], PEERS[1]] * 2
