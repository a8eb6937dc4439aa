"""The companion's handling of what its peers send, fuzzed: the mesh radio's datagrams
(Algorithm 2's link-state adverts from other companions) and the station's role messages.

Fed through the real code: a `Companion`'s own handlers behind a real `MeshRadio`'s datagram
callback, and a real `Link`'s transport callback for the station link. Companions 3 and 4
advertise each other honestly (the edge 3-4 must appear); companion 6 advertises 5, and "5"
sends adverts naming 6 that are malformed. Nothing raises, every drop is counted, and the
companion's graph never holds an edge of 5.
"""

from __future__ import annotations

import time
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from companion import cli
from companion import config as cfg
from companion.clock import SpeedupClock
from companion.radio import MeshRadio
from companion.service import Companion
from gcs_rv import protocol as p
from gcs_rv.link import Identity, Link, LinkConfig, PeerCodec
from gcs_rv.link.transport import Transport
from tests.security.frames import raw_advert, sender
from tests.security.test_fuzz_codec import damaged

NAN, INF = float("nan"), float("inf")
ME = 2
RELAY = ("127.0.0.1", 40299)  # the air relay: every companion's frames come from it
BAD_ADVERTS = {
    "nan_weight": [(6, NAN)],
    "inf_weight": [(6, INF)],
    "negative_weight": [(6, -2.0)],
    "neighbour_0": [(0, 1.0), (6, 1.0)],
    "neighbour_255": [(6, 1.0), (255, 1.0)],
    "lists_itself": [(5, 1.0), (6, 1.0)],
    "repeats_an_edge": [(6, 1.0), (6, 1.0)],
}


class _Now:
    def __init__(self) -> None:
        self.t_s = 0.0

    def __call__(self) -> float:
        return self.t_s


def _companion(now: _Now) -> tuple[Companion, MeshRadio]:
    settings = cfg.check(cfg.Settings(rover_id=ME))
    endpoints, source = cli.resolve(settings)
    comp = Companion(settings, endpoints, source, clock=SpeedupClock(1.0, base=now))
    radio = MeshRadio(
        ME, 191, endpoints.radio_listen, [], comp._on_radio_message, prefilter=comp._known_copy
    )
    return comp, radio


def _edges_of(comp: Companion) -> set[tuple[int, int]]:
    return set(comp.flooder.edges)


def _frame(codecs: dict[int, PeerCodec], origin: int, msg: Any) -> bytes:
    return codecs.setdefault(origin, sender(origin)).pack(msg)


def _round(
    comp: Companion,
    radio: MeshRadio,
    now: _Now,
    seq: int,
    extra: list[bytes],
    bad: str,
    codecs: dict[int, PeerCodec],
) -> None:
    grams = [
        _frame(codecs, 3, raw_advert(3, [(4, 1.0)], seq=seq)),
        _frame(codecs, 4, raw_advert(4, [(3, 1.0)], seq=seq)),
        _frame(codecs, 6, raw_advert(6, [(5, 1.0)], seq=seq)),
        _frame(codecs, 5, raw_advert(5, BAD_ADVERTS[bad], seq=seq)),
        *extra,
    ]
    for gram in grams:
        radio.on_datagram(gram, RELAY)
    comp.flood_round(seq)
    now.t_s += 1.0


@settings(max_examples=80, deadline=None)
@given(
    bad=st.sampled_from(sorted(BAD_ADVERTS)),
    noise=st.lists(st.one_of(st.binary(max_size=200), damaged()), max_size=8),
)
def test_no_edge_from_a_malformed_advert(bad: str, noise: list[bytes]) -> None:
    now = _Now()
    comp, radio = _companion(now)
    codecs: dict[int, PeerCodec] = {}
    for seq in range(1, 4):
        _round(comp, radio, now, seq, noise, bad, codecs)
    edges = _edges_of(comp)
    assert (3, 4) in edges
    assert not any(5 in e for e in edges), (bad, edges)
    (codec,) = radio._rx.values()
    counted = codec.counters.bad_value + comp.flooder.counters.malformed_adverts
    counted += comp.flooder.counters.bad_pages
    assert counted >= 3, (bad, codec.counters, comp.flooder.counters)


def test_every_malformed_advert_once() -> None:
    for bad in sorted(BAD_ADVERTS):
        now = _Now()
        comp, radio = _companion(now)
        codecs: dict[int, PeerCodec] = {}
        for seq in range(1, 4):
            _round(comp, radio, now, seq, [], bad, codecs)
        assert not any(5 in e for e in _edges_of(comp)), bad
        assert (3, 4) in _edges_of(comp)


def _station_link(comp: Companion) -> Link:
    link = Link(
        LinkConfig("udpout:127.0.0.1:14550", identity=Identity.companion(ME)),
        time.monotonic,
        time.time,
    )
    link._transport = Transport(datagram=True, write_limit_bytes=1 << 16)
    comp._on_gcs_open(link)
    return link


def _status(rover_id: int, target_id: int) -> Any:
    return p.load_dialect().MAVLink_gcsrv_rendezvous_status_message(
        time_boot_ms=0,
        rover_id=rover_id,
        state=int(p.RendezvousState.TRACKING),
        target_id=target_id,
        parent_id=target_id,
        leader_id=1,
        depth=1,
    )


@settings(max_examples=150, deadline=None)
@given(
    rover_id=st.integers(0, 255),
    target_id=st.integers(0, 255),
    noise=st.lists(st.one_of(st.binary(max_size=200), damaged()), max_size=4),
)
def test_only_a_valid_role_for_this_rover_sets_its_target(
    rover_id: int, target_id: int, noise: list[bytes]
) -> None:
    now = _Now()
    comp, _ = _companion(now)
    link = _station_link(comp)
    station = sender(255, 190)
    for gram in noise:
        link.on_data(("127.0.0.1", 14550), gram)
    link.on_data(("127.0.0.1", 14550), station.pack(_status(rover_id, target_id)))
    valid = rover_id == ME and 0 <= target_id <= 250
    assert comp.target_id == (target_id or None if valid else None)


readings = st.dictionaries(
    st.integers(-5, 1000),
    st.one_of(st.floats(-100.0, -20.0), st.sampled_from([NAN, INF, -INF, 0.0, 100.0])),
    max_size=6,
)


@settings(max_examples=40, deadline=None)
@given(
    sweeps=st.lists(
        st.tuples(
            st.lists(readings, min_size=1, max_size=19),
            st.dictionaries(
                st.integers(0, 300), st.sampled_from([NAN, INF, -1.0, 3.5]), max_size=3
            ),
        ),
        min_size=1,
        max_size=6,
    ),
)
def test_any_sweep_never_stops_the_neighbour_lists(
    sweeps: list[tuple[list[dict[int, float]], dict[int, float]]],
) -> None:
    """Whatever a scan source delivers (ids that are no rover's, NaN or infinite levels,
    nonsense ranges), the companion keeps sending neighbour lists, each a valid one."""
    from companion.sweep import Sweep, SweepStep
    from gcs_rv.protocol.validate import validate

    now = _Now()
    comp, _ = _companion(now)
    link = _station_link(comp)
    comp.gcs.link = link
    sent: list[Any] = []
    link.add_tap(lambda direction, msg: sent.append(msg) if direction == "out" else None)
    for k, (steps, ranges) in enumerate(sweeps * 3):
        now.t_s = float(k)
        n = len(steps)
        sweep = Sweep(
            ME,
            now.t_s - 0.9,
            now.t_s,
            tuple(
                SweepStep(0.9 * i / max(n - 1, 1), -1.5 + 3.0 * i / max(n - 1, 1), r)
                for i, r in enumerate(steps)
            ),
            0.0,
            0.0,
            ranges,
        )
        comp.on_sweep(sweep)
        comp._last_sweep_wall_s = time.monotonic()
        comp.send_neighbour_list()
    assert comp.lists_unsendable == 0
    assert comp.lists_sent == 3 * len(sweeps)
    for msg in sent:
        if msg.get_type() == "GCSRV_NEIGHBOUR_LIST":
            validate(msg)
