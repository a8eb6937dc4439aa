"""Byte-literal round trips that pin the wire format of every dialect message.

Each test encodes plain values, packs them with a fixed source (system 7, component 191,
sequence from 0), compares with bytes written down here, then decodes those bytes and
compares with the values. A change of the XML, of the field order or of a unit conversion
fails here first: if it was meant, regenerate the literals and say so in the commit.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest

from gcs_rv import protocol as p
from tests.protocol.wire_samples import (
    COMPANION,
    OBSTACLE,
    OBSTACLE_CLEAR,
    RENDEZVOUS,
    RENDEZVOUS_LEADER,
    ROVER,
    THREE_NEIGHBOURS,
    hundred_neighbours,
    link_state,
)

THREE_NEIGHBOURS_WIRE = (
    bytes.fromhex(
        "fdfc00000007bfc8af00d4300000290094117fbd504600000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000fae7c1e068f7000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "00000000d204ffff000000000000000000000000000000000000000000000000000000000000000000000000"
        "000000000000000000000000000000000000000007000103030cfa0000000000000000000000000000000000"
        "000000000000000000005a196400000000000000000000000000000000000000000000000000000016f4c1d0"
    ),
)

EMPTY_LIST_WIRE = (
    bytes.fromhex(
        "fdfc00000007bfc8af00d43000002a0000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000070001000000000000000000000000000000000000000000"
        "00000000000000000000000000000000000000000000000000000000000000000000000000000000ff7f4bba"
    ),
)

HUNDRED_NEIGHBOURS_WIRE = (
    bytes.fromhex(
        "fdfc00000007bfc8af00204e0000ffff64baccbb34bd9cbe04c06cc1d4c23cc4a4c50cc774c8dcc944cbaccc"
        "14ce7ccfe4d04cd2b4d31cd584d6ecd754d9bcda24dc8cddf4de5ce0c4e12ce348f416f4e4f3b2f380f34ef3"
        "1cf3eaf2b8f286f254f222f2f0f1bef18cf15af128f1f6f0c4f092f060f02ef0fcefcaef98ef66ef34ef02ef"
        "d0ee9eeeffff57007c00a100ffffeb0010013501ffff7f01a401c901ffff130238025d02ffffa702cc02f102"
        "ffff3b0360038503ffffcf03f4031904ffff63040700041e0102030405060708090a0b0c0d0e0f1011121314"
        "15161718191a1b1c1d1e000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1dff7f6b6a"
    ),
    bytes.fromhex(
        "fdfc00000007bfc8af00204e0000ffff94e4fce564e7cce834ea9ceb04ed6ceed4ef3cf1a4f20cf474f5dcf6"
        "44f8acf914fb7cfce4fd4cffb4001c028403ec045406bc0724098c0af40b5c0d6cee3aee08eed6eda4ed72ed"
        "40ed0eeddcecaaec78ec46ec14ece2ebb0eb7eeb4ceb1aebe8eab6ea84ea52ea20eaeee9bce98ae958e926e9"
        "f4e8c2e88804ad04fffff7041c054105ffff8b05b005d505ffff1f0644066906ffffb306d806fd06ffff4707"
        "6c079107ffffdb0700082508ffff6f089408b9080701041e1f202122232425262728292a2b2c2d2e2f303132"
        "333435363738393a3b3c1e1f202122232425262728292a2b2c2d2e2f303132333435363738393a3bff7fbd1d"
    ),
    bytes.fromhex(
        "fdfc00000007bfc8af00204e0000ffffc40e2c109411fc126414cc1534179c18041a6c1bd41c3c1ea41f0c21"
        "7422dc234425ac2614287c29e42a4c2cb42d1c2f8430ec315433bc3424368c3790e85ee82ce8fae7c8e796e7"
        "64e732e700e7cee69ce66ae638e606e6d4e5a2e570e53ee50ce5dae4a8e476e444e412e4e0e3aee37ce34ae3"
        "18e3e6e2ffff030928094d09ffff9709bc09e109ffff2b0a500a750affffbf0ae40a090bffff530b780b9d0b"
        "ffffe70b0c0c310cffff7b0ca00cc50cffff0f0d0702041e3d3e3f404142434445464748494a4b4c4d4e4f50"
        "5152535455565758595a3c3d3e3f404142434445464748494a4b4c4d4e4f50515253545556575859ff7f5785"
    ),
    bytes.fromhex(
        "fdfc00000007bfc8af00204e0000fffff4385c3ac43b2c3d943efc3f6441cc4234449c450000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000b4e282e250e21ee2ece1bae1"
        "88e156e124e1f2e0000000000000000000000000000000000000000000000000000000000000000000000000"
        "00000000340d590dffffa30dc80ded0dffff370e5c0e810e0000000000000000000000000000000000000000"
        "00000000000000000000000000000000000000000703040a5b5c5d5e5f606162636400000000000000000000"
        "000000000000000000005a5b5c5d5e5f606162630000000000000000000000000000000000000000ff7f8da6"
    ),
)

OBSTACLE_WIRE = (
    bytes.fromhex("fd0b00000007bfc9af00d430000048f45500e80307246a"),
    bytes.fromhex("fd0c00000007bfc9af00c83200000000ffff000007016968"),
)

LINK_STATE_60_WIRE = (
    bytes.fromhex(
        "fdff00000007bfcaaf00701101000000803e0000003f0000403f0000803f0000a03f0000c03f0000e03f0000"
        "0040000010400000204000003040000040400000504000006040000070400000804000008840000090400000"
        "98400000a0400000a8400000b0400000b8400000c0400000c8400000d0400000d8400000e0400000e8400000"
        "f0400000f84000000041000004410000084100000c4100001041000014410000184100001c41000020410000"
        "24410000284100002c4100003041000034410000384100003c4100004041000044410f000700023101020304"
        "05060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f202122232425262728292a2b2c2d2e2f30"
        "311fb1"
    ),
    bytes.fromhex(
        "fdd900000007bfcaaf00701101000000484100004c4100005041000054410000584100005c41000060410000"
        "64410000684100006c4100007041000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "000000000000000000000000000000000000000000000000000000000000000000000f000701020b32333435"
        "363738393a3b3c7786"
    ),
)

RENDEZVOUS_WIRE = (
    bytes.fromhex("fd0a00000007bfcbaf00b88201000702030301027dfb"),
    bytes.fromhex("fd0900000007bfcbaf00000000000101000001d88a"),
)


def pack_all(msgs: list[Any]) -> tuple[bytes, ...]:
    mav = p.load_dialect().MAVLink(None, ROVER, COMPANION)
    return tuple(bytes(m.pack(mav)) for m in msgs)


def unpack(frame: bytes) -> Any:
    return p.load_dialect().MAVLink(None).decode(bytearray(frame))


def assert_close(got: object, want: object, tol: float = 1e-9) -> None:
    """Equal, with floats compared to `tol` (wire quantisation), recursing into values."""
    if dataclasses.is_dataclass(got) and not isinstance(got, type):
        assert type(got) is type(want)
        for f in dataclasses.fields(got):
            assert_close(getattr(got, f.name), getattr(want, f.name), tol)
    elif isinstance(got, tuple):
        assert isinstance(want, tuple)
        assert len(got) == len(want)
        for a, b in zip(got, want, strict=True):
            assert_close(a, b, tol)
    elif isinstance(got, float) and not isinstance(want, bool):
        assert isinstance(want, int | float)
        assert math.isclose(got, want, rel_tol=0.0, abs_tol=tol), (got, want)
    else:
        assert got == want


def reassemble(frames: tuple[bytes, ...]) -> p.NeighbourList:
    assembler = p.NeighbourListAssembler()
    results = [assembler.add(unpack(f), now_s=0.0) for f in frames]
    assert all(r is None for r in results[:-1])
    last = results[-1]
    assert last is not None
    return last


def test_three_neighbours_on_one_page() -> None:
    yaw = math.radians(-30.5)  # the rover's own heading at the scan: 0xf416 cdeg at the end
    frames = pack_all(
        p.encode_neighbour_list(ROVER, 12.5, THREE_NEIGHBOURS, list_seq=41, yaw_rad=yaw)
    )
    assert frames == THREE_NEIGHBOURS_WIRE
    got = reassemble(frames)
    assert_close(got, p.NeighbourList(ROVER, 12.5, 41, THREE_NEIGHBOURS, yaw_rad=yaw))


def test_empty_list_is_one_page_with_no_entry() -> None:
    frames = pack_all(p.encode_neighbour_list(ROVER, 12.5, (), list_seq=42))
    assert frames == EMPTY_LIST_WIRE
    assert reassemble(frames) == p.NeighbourList(ROVER, 12.5, 42, ())


def test_hundred_neighbours_travel_as_four_pages() -> None:
    hundred = hundred_neighbours()
    frames = pack_all(p.encode_neighbour_list(ROVER, 20.0, hundred, list_seq=65535))
    assert frames == HUNDRED_NEIGHBOURS_WIRE
    assert len(frames) == 4
    assert all(len(f) <= 10 + 255 + 2 for f in frames)
    pages = [unpack(f) for f in frames]
    assert [(m.page, m.page_count, m.count) for m in pages] == [
        (0, 4, 30),
        (1, 4, 30),
        (2, 4, 30),
        (3, 4, 10),
    ]
    # quantisation: 0.01 deg, 0.01 dBm, 1 cm, 1 %
    assert_close(reassemble(frames), p.NeighbourList(ROVER, 20.0, 65535, hundred), tol=5e-3)


def test_obstacle_state() -> None:
    frames = pack_all([p.encode_obstacle_state(OBSTACLE), p.encode_obstacle_state(OBSTACLE_CLEAR)])
    assert frames == OBSTACLE_WIRE
    assert_close(p.decode_obstacle_state(unpack(frames[0])), OBSTACLE)
    assert p.decode_obstacle_state(unpack(frames[1])) == OBSTACLE_CLEAR


def test_link_state_of_sixty_edges_travels_as_two_pages() -> None:
    advert = link_state(60)
    frames = pack_all(p.encode_link_state(advert))
    assert frames == LINK_STATE_60_WIRE
    assembler = p.LinkStateAssembler()
    assert assembler.add(unpack(frames[0]), now_s=0.0) is None
    assert assembler.add(unpack(frames[1]), now_s=0.0) == advert


def test_rendezvous_status() -> None:
    frames = pack_all(
        [p.encode_rendezvous_status(RENDEZVOUS), p.encode_rendezvous_status(RENDEZVOUS_LEADER)]
    )
    assert frames == RENDEZVOUS_WIRE
    assert p.decode_rendezvous_status(unpack(frames[0])) == RENDEZVOUS
    assert p.decode_rendezvous_status(unpack(frames[1])) == RENDEZVOUS_LEADER


@pytest.mark.parametrize(
    ("frame", "msg_id"),
    [
        (THREE_NEIGHBOURS_WIRE[0], 45000),
        (OBSTACLE_WIRE[0], 45001),
        (LINK_STATE_60_WIRE[0], 45002),
        (RENDEZVOUS_WIRE[0], 45003),
    ],
)
def test_frames_are_mavlink2_from_the_companion(frame: bytes, msg_id: int) -> None:
    assert frame[0] == 0xFD
    assert (frame[5], frame[6]) == (ROVER, COMPANION)
    assert int.from_bytes(frame[7:10], "little") == msg_id
