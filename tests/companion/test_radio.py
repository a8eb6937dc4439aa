"""The mesh radio: frames packed into datagrams, a socket drained at each wakeup, prefilter."""

from __future__ import annotations

from typing import Any

from companion.radio import MeshRadio, _drop_known
from gcs_rv.link import PeerCodec, parse_endpoint
from gcs_rv.protocol import LinkStateAdvert, LinkStateEdge, encode_link_state, load_dialect
from tests.companion.live import until

D = load_dialect()


def advert_pages(origin: int, seq: int, edges: int = 3) -> list[Any]:
    edge_list = tuple(LinkStateEdge(n, 1.0) for n in range(2, 2 + edges))
    return encode_link_state(LinkStateAdvert(origin, seq, 0.0, edge_list))


async def test_two_radios_exchange_every_datagram_even_when_the_loop_was_busy() -> None:
    got: list[Any] = []
    a = MeshRadio(1, 191, parse_endpoint("udpin:127.0.0.1:0"), [], got.append)
    await a.open()
    address = a.local_address
    assert address is not None
    b = MeshRadio(
        2,
        191,
        parse_endpoint("udpin:127.0.0.1:0"),
        [parse_endpoint(f"udpout:127.0.0.1:{address[1]}")],
        lambda m: None,
    )
    await b.open()
    try:
        for seq in range(1, 301):  # 300 datagrams before the loop gets a turn
            assert b.send(advert_pages(2, seq)) == 1
        await until(lambda: len(got) == 300, 5.0, "all 300 adverts")
        assert [m.seq for m in got] == list(range(1, 301))
        assert {m.get_srcSystem() for m in got} == {2}
    finally:
        a.close()
        b.close()


async def test_a_round_is_packed_into_as_few_datagrams_as_fit() -> None:
    got: list[Any] = []
    a = MeshRadio(1, 191, parse_endpoint("udpin:127.0.0.1:0"), [], got.append)
    await a.open()
    address = a.local_address
    assert address is not None
    b = MeshRadio(
        2,
        191,
        parse_endpoint("udpin:127.0.0.1:0"),
        [parse_endpoint(f"udpout:127.0.0.1:{address[1]}")],
        lambda m: None,
    )
    await b.open()
    try:
        pages = [p for seq in range(1, 11) for p in advert_pages(2, seq, edges=40)]
        sent = b.send(pages)
        assert 1 < sent < len(pages)  # ~250 bytes a page, 1400 a datagram
        await until(lambda: len(got) == 10, 5.0, "ten adverts")
    finally:
        a.close()
        b.close()


def test_the_prefilter_drops_frames_and_passes_anything_odd_through_whole() -> None:
    codec = PeerCodec(D, 2, 191, datagram=True)
    frames = [codec.pack(p) for seq in (1, 2, 3) for p in advert_pages(2, seq)]
    datagram = b"".join(frames)
    kept = _drop_known(datagram, lambda msg_id, sender, payload: payload[0] == 2)  # seq 2
    assert kept == frames[0] + frames[2]
    assert _drop_known(b"junk" + datagram, lambda *_: True) == b"junk" + datagram
    truncated = datagram[:-3]
    assert _drop_known(truncated, lambda *_: True) == truncated
    assert _drop_known(datagram, lambda *_: True) == b""
