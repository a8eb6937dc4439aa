"""The raw lane against the per-message way: the same frames, the same state, to the counter.

Two stations' receive paths (a real `Link` with its real codec, `Inbound`, `CoreFeed`, the
controller; only the socket is replaced, by a transport that drops what is sent) are fed the
same datagrams at the same times: one takes neighbour lists as messages (`raw=False`, what a
recording station does), the other by the raw lane. At every tick both drain (`expire`) and
step, and everything either could have made differently must be equal: the topology's links
and heard sets, G, the step's tree, the controller's scan yaws, the drops by reason, the
assembler's counts, every peer's counters, the registry, the rovers' inputs (last list
included), and the link's handler errors.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Hashable
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.profile import SIM
from gcs_rv.link import Link, LinkConfig, PeerCodec
from gcs_rv.protocol import load_dialect
from gcs_rv.station.clock import VehicleClock
from gcs_rv.station.inputs import COMPANION, Inbound
from gcs_rv.station.recording import CoreFeed, NoRecorder
from gcs_rv.station.wiring import wire_inbound

D = load_dialect()
ROVERS = (1, 2, 3, 4)


class DropTransport:
    datagram = True

    def __init__(self) -> None:
        self.fixed_peers: list[Hashable] = []

    def write(self, peer: Hashable, data: bytes) -> bool:
        return True


def lane_on(link: Link) -> bool:
    return link._lane is not None


class Side:
    """One station's receive path, lists by the raw lane or as messages."""

    def __init__(self, raw: bool, link: Link | None = None, vehicle_clock: bool = False) -> None:
        self.now_s = 0.0  # the link's clock, and the station's unless `vehicle_clock`
        if link is None:
            config = LinkConfig("udpin:0.0.0.0:0", max_peers=64)
            link = Link(config, lambda: self.now_s, time.time)
            link._transport = DropTransport()  # type: ignore[assignment]
        self.link = link
        self.feed = CoreFeed(RendezvousController(1, SIM.core_config()), NoRecorder())
        self.inbound = Inbound(self.feed, trusted=lambda s: not link.conflicted(s))
        # as Station with --vehicle-clock: its time read off the lists (a fake wall clock)
        self.clock = VehicleClock(2.0, wall=lambda: self.now_s) if vehicle_clock else None
        station_now = self.clock.now_s if self.clock is not None else lambda: self.now_s
        wire_inbound(link, self.inbound, station_now, raw=raw, vehicle_clock=self.clock)
        assert lane_on(link) == raw

    def tick(self) -> dict[str, Any]:
        inbound, controller = self.inbound, self.feed.controller
        inbound.expire(self.now_s)
        result = self.feed.step(self.now_s)
        topology = controller.topology
        rovers = {
            r: (i.lists, i.last_list_s, i.last_list, i.yaw_rad)
            for r, i in sorted(inbound.rovers.items())
        }
        return {
            "links": topology._link_states(),
            "heard": topology._heard_sets(),
            "graph": sorted(topology.graph.edges(data=True)),
            "parent": result.tree.parent,
            "yaws": controller._latest.scan_yaws.as_dict(),
            "drops": dict(inbound.drops),
            "pages": dataclasses.astuple(inbound.lists.stats),
            "counters": self.link.peer_counters(),
            "registry": self.link.registry.vehicles(),
            "conflicts": self.link.sources.conflicts(),
            "rovers": rovers,
            "errors": (self.link.handler_errors, inbound.lane_errors),
            "clock": None if self.clock is None else (self.clock.now_s(), self.clock._sources),
        }


def _page(draw: st.DrawFn, rover: int, seq: int, t_ms: int) -> Any:
    """One GCSRV_NEIGHBOUR_LIST page, mostly sound, now and then absurd in one field."""
    n = draw(st.integers(0, 8))
    ids = draw(st.lists(st.integers(1, 6), min_size=n, max_size=n))  # self and repeats
    if draw(st.integers(0, 2)):  # mostly a sound list of distinct others
        ids = [i for i in ROVERS if i != rover]
        n = len(ids)
    bad = draw(st.sampled_from(["id", "bearing", "quality", "rssi", "count", "yaw", *[""] * 12]))
    bearing = [draw(st.sampled_from([0, 9000, -9000, 18000, -18000, 1234])) for _ in ids]
    rssi = [draw(st.sampled_from([-5000, -7000, -7900, -8500, 2900])) for _ in ids]
    distance = [draw(st.sampled_from([100, 250, 0xFFFF])) for _ in ids]
    quality = [draw(st.sampled_from([0, 50, 100])) for _ in ids]
    count, yaw = n, draw(st.sampled_from([0, 4500, 18000, 0x7FFF]))
    if bad and n:
        k = draw(st.integers(0, n - 1))
        if bad == "id":
            ids[k] = draw(st.sampled_from([0, 251, 255]))
        elif bad == "bearing":
            bearing[k] = draw(st.sampled_from([18001, -18001, 32767]))
        elif bad == "quality":
            quality[k] = 101
        elif bad == "rssi":
            rssi[k] = draw(st.sampled_from([-13001, -13000, 3000, 3001, -32768]))
    if bad == "count":
        count = draw(st.sampled_from([31, 255, n + 1]))
    if bad == "yaw":
        yaw = draw(st.sampled_from([18001, -18001, -32768]))

    def pad(v: list[int]) -> list[int]:
        return v + [0] * (30 - len(v))

    sender_id = rover if draw(st.integers(0, 9)) else draw(st.sampled_from([0, 7, 251]))
    return D.MAVLink_gcsrv_neighbour_list_message(
        t_ms, seq, sender_id, 0, 1, count, pad(ids), pad(bearing), pad(rssi), pad(distance),
        pad(quality), yaw,
    )  # fmt: skip


def _paged(draw: st.DrawFn, rover: int, seq: int, t_ms: int) -> list[Any]:
    """A list of 31-40 neighbours on two pages, in either order, now and then a page lost,
    repeated, or followed by a one-page list of the same sequence number."""
    n = draw(st.integers(31, 40))
    ids = list(range(11, 11 + n))  # distinct, none the rover itself
    pages = []
    for page, chunk in enumerate((ids[:30], ids[30:])):
        k = len(chunk)
        pages.append(
            D.MAVLink_gcsrv_neighbour_list_message(
                t_ms,
                seq,
                rover,
                page,
                2,
                k,
                chunk + [0] * (30 - k),
                [100] * 30,
                [-6000] * 30,
                [300] * 30,
                [80] * 30,
                0,
            )
        )
    pages = draw(st.permutations(pages))
    how = draw(st.sampled_from(["whole", "whole", "lose one", "repeat one", "one of one"]))
    if how == "lose one":  # incomplete, once a newer list comes
        pages = pages[:1]
    elif how == "repeat one":
        pages = [pages[0], *pages]
    elif how == "one of one":  # a one-page list with the seq of a set in progress
        first = pages[0]
        pages = [first, D.MAVLink_gcsrv_neighbour_list_message(
            t_ms, seq, rover, 0, 1, 0, [0] * 30, [0] * 30, [0] * 30, [0] * 30, [0] * 30, 0
        )]  # fmt: skip
    return pages


def _damaged(draw: st.DrawFn, frame: bytes) -> bytes:
    how = draw(st.sampled_from(["flip", "cut", "grow", "length", "two"]))
    b = bytearray(frame)
    if how == "flip":
        b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
    elif how == "cut":
        b = b[: draw(st.integers(1, len(b) - 1))]
    elif how == "grow":
        b += bytes(draw(st.integers(1, 5)))
    elif how == "length":
        b[1] = draw(st.integers(0, 255))
    else:
        b += frame  # two frames in one datagram
    return bytes(b)


@st.composite
def streams(draw: st.DrawFn) -> list[tuple[str, Any, bytes]]:
    """Datagrams (peer, bytes) and ticks ("tick"), as a fleet of companions would send them."""
    codecs = {r: PeerCodec(D, r, COMPANION, datagram=True) for r in ROVERS}
    out: list[tuple[str, Any, bytes]] = []
    for r in ROVERS:  # most companions beat first, so the registry counts their frames
        if draw(st.booleans()) or r == 1:
            beat = D.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3)
            out.append(("data", ("companion", r), codecs[r].pack(beat)))
    seqs = dict.fromkeys(ROVERS, 0)
    for k in range(draw(st.integers(0, 4))):  # a sound start, so that G has edges to lose
        for r in ROVERS:
            seqs[r] += 1
            ids = [i for i in ROVERS if i != r]
            sound = D.MAVLink_gcsrv_neighbour_list_message(
                100 * k, seqs[r], r, 0, 1, 3, ids + [0] * 27, [0] * 30, [-5000] * 30,
                [100] * 30, [90] * 30, 0,
            )  # fmt: skip
            out.append(("data", ("companion", r), codecs[r].pack(sound)))
        out.append(("tick", None, b""))
    for _ in range(draw(st.integers(1, 40))):
        what = draw(st.sampled_from(["list", "list", "list", "paged", "damaged", "again", "tick"]))
        if what == "tick":
            out.append(("tick", None, b""))
            continue
        r = draw(st.sampled_from(ROVERS))
        seqs[r] += draw(st.sampled_from([1, 1, 1, 0, -1, 2]))  # repeats, reorders, gaps
        seq, t_ms = seqs[r] % 65536, 100 * len(out)
        peer: Any = ("companion", r)
        if draw(st.integers(0, 19)) == 0:
            peer = ("impostor", r)  # a second source for the same key: a conflict
        if what == "paged":
            for msg in _paged(draw, r, seq, t_ms):
                out.append(("data", peer, codecs[r].pack(msg)))
            continue
        frame = codecs[r].pack(_page(draw, r, seq, t_ms))
        if what == "damaged":
            frame = _damaged(draw, frame)
        out.append(("data", peer, frame))
        if what == "again":
            out.append(("data", peer, frame))  # the very same datagram twice
    out.append(("tick", None, b""))
    return out


def run_both(
    stream: list[tuple[str, Any, bytes]], vehicle_clock: bool = False
) -> tuple[list[Any], list[Any]]:
    old, lane = Side(False, vehicle_clock=vehicle_clock), Side(True, vehicle_clock=vehicle_clock)
    seen: tuple[list[Any], list[Any]] = ([], [])
    for step, (what, peer, data) in enumerate(stream):
        for side, states in ((old, seen[0]), (lane, seen[1])):
            side.now_s = 0.1 * step  # long enough for edges to come up (debounce)
            if what == "tick":
                states.append(side.tick())
            else:
                side.link.on_data(peer, data)
    return seen


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams())
def test_the_lane_makes_what_the_messages_make(stream: list[tuple[str, Any, bytes]]) -> None:
    old, lane = run_both(stream)
    for a, b in zip(old, lane, strict=True):
        for key in a:
            assert a[key] == b[key], key


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams())
def test_with_the_vehicle_clock_too(stream: list[tuple[str, Any, bytes]]) -> None:
    """The clock reads each list's time as it arrives, before the list takes the time."""
    old, lane = run_both(stream, vehicle_clock=True)
    for a, b in zip(old, lane, strict=True):
        for key in a:
            assert a[key] == b[key], key


def test_the_lane_keeps_frames_as_bytes_and_a_tap_takes_it_back() -> None:
    """The lane is taken only while no one wants the messages; a list still arrives either
    way, exactly once."""
    side = Side(raw=True)
    codec = PeerCodec(D, 2, COMPANION, datagram=True)
    page = D.MAVLink_gcsrv_neighbour_list_message(
        0, 1, 2, 0, 1, 1, [3] + [0] * 29, [0] * 30, [-5000] * 30, [100] * 30, [90] * 30, 0
    )
    side.link.on_data(("companion", 2), codec.pack(page))
    assert len(side.inbound._kept) == 1  # kept as bytes, not yet taken
    taps: list[Any] = []
    remove = side.link.add_tap(lambda direction, msg: taps.append(msg))
    assert not lane_on(side.link)
    page.list_seq = 2
    side.link.on_data(("companion", 2), codec.pack(page))
    assert [m.get_type() for m in taps] == ["GCSRV_NEIGHBOUR_LIST"]
    remove()
    assert lane_on(side.link)
    side.tick()
    assert side.inbound.rovers[2].lists == 2
    assert side.inbound.lists.stats.completed == 2
    last = side.inbound.rovers[2].last_list
    assert last is not None
    assert last.rssis_dbm == (-50.0,)


def test_a_type_the_registry_reads_cannot_be_taken_raw() -> None:
    """As bytes a frame only has its sequence number counted by the registry: a type it
    reads more of (a heartbeat, SYS_STATUS) must stay a message."""
    link = Side(raw=True).link
    for name in ("HEARTBEAT", "SYS_STATUS", "VFR_HUD"):
        with pytest.raises(ValueError, match="registry"):
            link.on_raw(name, lambda src, comp, payload: None)


def test_a_raw_taker_that_fails_is_counted_and_the_frames_after_it_still_go() -> None:
    """A taker that raises (a bug) costs its frame, counted in `handler_errors`, never the
    link's callback nor the frames after it (as a failing handler)."""
    link = Link(LinkConfig("udpin:0.0.0.0:0"), lambda: 0.0, time.time)
    link._transport = DropTransport()  # type: ignore[assignment]
    got: list[int] = []

    def taker(src: int, comp: int, payload: bytes | bytearray) -> None:
        got.append(src)
        if len(got) == 1:
            raise RuntimeError("a bug in the taker")

    link.on_raw("GCSRV_NEIGHBOUR_LIST", taker)
    assert lane_on(link)
    codec = PeerCodec(D, 2, COMPANION, datagram=True)
    page = D.MAVLink_gcsrv_neighbour_list_message(
        0, 1, 2, 0, 1, 1, [3] + [0] * 29, [0] * 30, [-5000] * 30, [100] * 30, [90] * 30, 0
    )
    for _ in range(3):
        link.on_data(("companion", 2), codec.pack(page))
    assert got == [2, 2, 2]
    assert link.handler_errors == 1
    assert link.peer_counters()[("companion", 2)].frames_ok == 3
