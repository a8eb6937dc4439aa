"""The raw lane over real sockets: what a rover's companion sends over UDP on loopback (and
over TCP, frames split and joined by the stream) makes the same state by the lane as by
messages, signed links included.

Two station links listen; two companions (real `Link`s with the same identity, so the same
bytes when unsigned) send each the same messages: sound lists, an absurd field the link
drops, a self-listing the station drops, a list of two pages, a repeat. Then both stations
tick and must agree (the state compared is test_raw_lane's, times of arrival aside).
"""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator
from typing import Any

import pytest

from gcs_rv.link import Identity, Link, LinkConfig, SigningConfig
from gcs_rv.protocol import NeighbourEntry, encode_neighbour_list, load_dialect
from tests.link.live import until
from tests.station.test_raw_lane import Side

D = load_dialect()
COMPANION_3 = Identity(3, 191, 18)
KEY = bytes(range(32))


def _messages() -> list[Any]:
    near = [NeighbourEntry(i, 0.1 * i, -50.0 - i, 2.0, 0.9) for i in (1, 2, 4)]
    many = [NeighbourEntry(i, 0.0, -60.0, None, 0.5) for i in range(10, 45)]  # two pages
    itself = [NeighbourEntry(3, 0.0, -50.0, None, 1.0)]
    absurd = D.MAVLink_gcsrv_neighbour_list_message(
        0, 9, 3, 0, 1, 1, [1] + [0] * 29, [0] * 30, [0] * 30, [0] * 30, [101] * 30, 0
    )
    out: list[Any] = [D.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3)]
    out += encode_neighbour_list(3, 1.0, near, list_seq=1, yaw_rad=0.5)
    out += encode_neighbour_list(3, 1.1, near, list_seq=1)  # a repeat
    out.append(absurd)
    out += encode_neighbour_list(3, 1.2, itself, list_seq=10)
    out += encode_neighbour_list(3, 1.3, many, list_seq=11)
    out += encode_neighbour_list(3, 1.4, near[:2], list_seq=12)
    return out


@contextlib.asynccontextmanager
async def station_and_companion(
    transport: str, raw: bool, signing: SigningConfig | None
) -> AsyncIterator[tuple[Side, Link]]:
    listen, speak = ("udpin", "udpout") if transport == "udp" else ("tcpin", "tcp")
    async with Link.open(
        LinkConfig(f"{listen}:127.0.0.1:0", heartbeat_period_s=None, signing=signing)
    ) as station:
        address = station.local_address
        assert address is not None
        async with Link.open(
            LinkConfig(
                f"{speak}:127.0.0.1:{address[1]}",
                identity=COMPANION_3,
                heartbeat_period_s=None,
                signing=signing,
            )
        ) as companion:
            if transport == "tcp":
                await until(lambda: bool(station.peers()))
            yield Side(raw, station), companion


@pytest.mark.parametrize(
    ("transport", "signing"),
    [("udp", None), ("tcp", None), ("udp", SigningConfig(KEY, require_signed=True))],
)
async def test_over_real_sockets_the_lane_agrees(
    transport: str, signing: SigningConfig | None
) -> None:
    messages = _messages()
    states = []
    for raw in (False, True):
        async with station_and_companion(transport, raw, signing) as (side, companion):
            for msg in messages:
                companion.send(msg)
            await until(
                lambda: (
                    sum(c.frames_ok + c.bad_value for c in side.link.peer_counters().values())
                    >= len(messages)
                )
            )
            side.now_s = 1.0
            states.append(side.tick())
    old, lane = states
    for key in old:  # (not the wall-clock times of the registry, nor the bytes' counts:
        if key not in ("counters", "registry"):  # with signing, the signatures differ)
            assert old[key] == lane[key], key
    shape = [[(v.system_id, v.component_id, v.lost) for v in s["registry"]] for s in states]
    assert shape[0] == shape[1] == [(3, 191, False)]
    for a, b in zip(old["counters"].values(), lane["counters"].values(), strict=True):
        assert (a.frames_ok, a.bad_value, a.rejected) == (b.frames_ok, b.bad_value, b.rejected)
    assert lane["drops"] == {"lists_itself": 1}
    assert lane["pages"][:2] == (4, 1)  # completed (the two-page list once), duplicate
    assert [c.bad_value for c in lane["counters"].values()] == [1]
    assert len(lane["rovers"][3][2].rover_ids) == 2  # the last list
