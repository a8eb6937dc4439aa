"""The raw lane's checks and decoding on the bytes, held to the message's.

`check_payload` must say what `validate.check_neighbour_page` says of the decoded message,
and `decode_payloads` / `page_columns` give what `decode_page_columns` gives, for payloads
of any length (MAVLink 2 trims trailing zeros; a longer payload's extra bytes are ignored),
biased toward the edges of every checked field.
"""

from __future__ import annotations

import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.protocol import FieldValueError, load_dialect
from gcs_rv.protocol.neighbour_list import decode_page_columns
from gcs_rv.protocol.neighbour_raw import (
    SIZE,
    check_payload,
    decode_payloads,
    page_columns,
    time_boot_ms,
)
from gcs_rv.protocol.validate import check_neighbour_page

D = load_dialect()
CLS = D.MAVLink_gcsrv_neighbour_list_message
EDGES_I16 = [-32768, -18001, -18000, -17999, -1, 0, 1, 17999, 18000, 18001, 32767]


@st.composite
def payloads(draw: st.DrawFn) -> bytes:
    # half of them sound in every checked field, so that pages of many entries pass the
    # check too (the rest mostly fail it somewhere)
    sound = draw(st.booleans())
    count = draw(st.sampled_from([0, 1, 2, 5, 29, 30] if sound else [0, 1, 2, 5, 29, 30, 31, 255]))
    ids = [
        draw(st.sampled_from([1, 2, 7, 250] if sound else [0, 1, 2, 7, 250, 251, 255]))
        for _ in range(30)
    ]
    in_range = [b for b in EDGES_I16 if -18000 <= b <= 18000]
    bearing = [draw(st.sampled_from(in_range if sound else EDGES_I16)) for _ in range(30)]
    rssi = [draw(st.sampled_from(EDGES_I16)) for _ in range(30)]
    distance = [draw(st.sampled_from([0, 100, 65534, 65535])) for _ in range(30)]
    quality = [
        draw(st.sampled_from([0, 1, 100] if sound else [0, 1, 100, 101, 255])) for _ in range(30)
    ]
    page = draw(st.integers(0, 1 if sound else 3))
    msg = CLS(
        draw(st.integers(0, 2**32 - 1)),
        draw(st.integers(0, 65535)),
        draw(st.sampled_from([1, 3, 250] if sound else [0, 1, 3, 250, 251])),
        page,
        draw(st.integers(page + 1, 3) if sound else st.integers(0, 3)),
        count,
        ids,
        bearing,
        rssi,
        distance,
        quality,
        draw(st.sampled_from([*EDGES_I16, 0x7FFF])),
    )
    full: bytes = CLS.unpacker.pack(
        msg.time_boot_ms, msg.list_seq, *bearing, *rssi, *distance, msg.rover_id, msg.page,
        msg.page_count, count, *ids, *quality, msg.yaw,
    )  # fmt: skip
    cut = draw(st.sampled_from(["trim", "trim", "short", "long"]))
    if cut == "trim":
        return full.rstrip(b"\x00") or full[:1]
    if cut == "short":
        return full[: draw(st.integers(0, SIZE))]
    return full + bytes(draw(st.integers(1, 3)))


@st.composite
def encoded_pages(draw: st.DrawFn) -> bytes:
    """Pages as an encoder makes them, the slots past the count zero, trimmed as MAVLink 2
    trims them: the check reads up to the count's last quality, which the trimming cuts off
    when that quality (and all after it) is 0, and puts back only what it reads past. Half
    of them sound in every checked field (so that the trimmed ones pass the check), with
    their last quality 0 half the time."""
    count = draw(st.integers(0, 30))
    sound = draw(st.booleans())

    def column(good: list[int], bad: list[int]) -> list[int]:
        values = good if sound else good + bad
        return [draw(st.sampled_from(values)) if i < count else 0 for i in range(30)]

    qualities = column([100, 1], [0, 101])
    if count and draw(st.booleans()):
        qualities[count - 1] = 0
    fields = (
        draw(st.sampled_from([0, 1000])),
        draw(st.sampled_from([0, 7])),
        *column([0, 18000], [18001]),  # bearings
        *column([0, -5000], []),  # rssi
        *column([0, 65535], []),  # distances
        3 if sound else draw(st.sampled_from([0, 3, 251])),  # rover id
        0 if sound else draw(st.sampled_from([0, 1])),  # page
        draw(st.sampled_from([1, 2] if sound else [0, 1, 2])),  # page count
        count,
        *column([1, 250], [0, 251]),  # ids
        *qualities,
        draw(st.sampled_from([0, 0, 18001])),  # yaw
    )
    full: bytes = CLS.unpacker.pack(*fields)
    return full.rstrip(b"\x00") or full[:1]


@settings(max_examples=500, deadline=None)
@given(encoded_pages())
def test_a_trimmed_page_is_checked_as_its_message(payload: bytes) -> None:
    assert check_payload(payload) == (not raises(check_neighbour_page, decoded(payload)))


def decoded(payload: bytes) -> Any:
    """The message the link's decoder makes of a frame with this payload."""
    n = len(payload)
    body = bytes([0xFD, n, 0, 0, 0, 1, 191]) + (45000).to_bytes(3, "little") + payload
    crc = D.x25crc(body[1:] + bytes([CLS.crc_extra])).crc
    frame = bytearray(body + crc.to_bytes(2, "little"))
    return D.MAVLink(None).decode(frame)


def raises(check: Any, msg: Any) -> bool:
    try:
        check(msg)
    except FieldValueError:
        return True
    return False


@settings(max_examples=1000, deadline=None)
@given(payloads())
def test_the_check_on_the_bytes_is_the_message_check(payload: bytes) -> None:
    msg = decoded(payload)
    assert check_payload(payload) == (not raises(check_neighbour_page, msg))
    assert time_boot_ms(payload) == msg.time_boot_ms


@settings(max_examples=500, deadline=None)
@given(st.lists(payloads(), min_size=1, max_size=6))
def test_the_batch_decodes_as_the_message_decoder(batch: list[bytes]) -> None:
    kept = [p for p in batch if check_payload(p)]
    if not kept:
        return
    pages = decode_payloads(kept)
    for i, payload in enumerate(kept):
        msg = decoded(payload)
        bad = raises(decode_page_columns, msg)
        assert bool(pages.bad_yaw[i]) == bad
        if not bad:
            want = decode_page_columns(msg)
            got = page_columns(pages, i)
            assert got == want
            assert [type(x) for x in got.ranges_m] == [type(x) for x in want.ranges_m]
            assert (got.yaw_rad is None) == (want.yaw_rad is None)
            assert all(not math.isnan(b) for b in got.bearings_rad)


def test_every_bearing_is_checked_as_its_message() -> None:
    """All 65536 int16 bearings, as the only entry of an otherwise sound page: the check on
    the bytes passes exactly those the message's check passes (-18000..18000 cdeg)."""
    sound = [7] * 30, [-6000] * 30, [100] * 30, [50] * 30
    ids, rssi, distance, quality = sound
    for bearing in range(-32768, 32768):
        payload = CLS.unpacker.pack(
            1000, 7, bearing, *[0] * 29, *rssi, *distance, 3, 0, 1, 1, *ids, *quality, 0
        )
        assert check_payload(payload) is (-18000 <= bearing <= 18000), bearing
        if bearing in EDGES_I16:  # the message's own check draws the line there too
            assert check_payload(payload) is not raises(check_neighbour_page, decoded(payload))
