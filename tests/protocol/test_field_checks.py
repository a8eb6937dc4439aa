"""Values that cannot go on the wire raise on encode; absurd received values raise on decode."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv import protocol as p
from gcs_rv.protocol import units

OK = p.NeighbourEntry(system_id=3, bearing_rad=0.5, rssi_dbm=-50.0, range_m=2.0, quality=0.5)


@pytest.mark.parametrize(
    "entry",
    [
        p.NeighbourEntry(0, 0.0, -50.0, None, 0.5),
        p.NeighbourEntry(251, 0.0, -50.0, None, 0.5),
        p.NeighbourEntry(3, math.nan, -50.0, None, 0.5),
        p.NeighbourEntry(3, 0.0, math.inf, None, 0.5),
        p.NeighbourEntry(3, 0.0, -50.0, -1.0, 0.5),
        p.NeighbourEntry(3, 0.0, -50.0, None, 1.5),
    ],
)
def test_unrepresentable_entries_raise(entry: p.NeighbourEntry) -> None:
    with pytest.raises(p.FieldValueError):
        p.encode_neighbour_list(7, 1.0, [entry], list_seq=0)


def test_magnitudes_beyond_the_wire_range_saturate() -> None:
    assert units.distance_to_cm(1e6) == 65534
    assert units.rssi_to_cdbm(-400.0) == -32768
    assert units.age_to_ds(1e9) == 65535


def test_bearings_wrap_into_the_half_open_turn() -> None:
    assert units.bearing_to_cdeg(-math.pi) == 18000
    assert units.bearing_to_cdeg(3 * math.pi / 2) == -9000
    assert units.bearing_from_cdeg(-18000) == math.pi
    assert units.wrap_bearing_rad(-math.pi) == math.pi


def _received(**changes: Any) -> Any:
    (msg,) = p.encode_neighbour_list(7, 1.0, [OK], list_seq=0)
    for name, value in changes.items():
        setattr(msg, name, value)
    return msg


@pytest.mark.parametrize(
    "changes",
    [
        {"count": 31},
        {"page": 1},
        {"page_count": 0},
        {"rover_id": 0},
        {"neighbour_id": [0] * 30},
        {"bearing": [18001] + [0] * 29},
        {"quality": [101] + [0] * 29},
    ],
)
def test_absurd_neighbour_pages_raise(changes: dict[str, Any]) -> None:
    with pytest.raises(p.FieldValueError):
        p.validate(_received(**changes))


def test_absurd_link_state_and_status_raise() -> None:
    (lsa,) = p.encode_link_state(p.LinkStateAdvert(4, 1, 0.0, (p.LinkStateEdge(2, 1.0),)))
    lsa.weight = [math.nan] + [0.0] * 48
    with pytest.raises(p.FieldValueError):
        p.validate(lsa)
    status = p.encode_rendezvous_status(
        p.RendezvousStatus(4, 0.0, p.RendezvousState.IDLE, None, None, None, None)
    )
    status.state = 99
    with pytest.raises(p.FieldValueError):
        p.validate(status)
    obstacle = p.encode_obstacle_state(p.ObstacleState(4, 0.0, True, 0.0, None, None))
    obstacle.safe = 2
    with pytest.raises(p.FieldValueError):
        p.validate(obstacle)


page_changes = st.fixed_dictionaries(
    {},
    optional={
        "count": st.integers(0, 255),
        "page": st.integers(0, 255),
        "page_count": st.integers(0, 255),
        "rover_id": st.integers(0, 255),
        "neighbour_id": st.lists(st.integers(0, 255), min_size=30, max_size=30),
        "bearing": st.lists(st.integers(-32768, 32767), min_size=30, max_size=30),
        "quality": st.lists(st.integers(0, 255), min_size=30, max_size=30),
    },
)


@settings(max_examples=200, deadline=None)
@given(page_changes)
def test_the_fast_page_check_agrees_with_the_decoder(changes: dict[str, Any]) -> None:
    msg = _received(**changes)
    try:
        p.decode_neighbour_page(msg)
    except p.FieldValueError:
        decodes = False
    else:
        decodes = True
    try:
        p.validate(msg)
    except p.FieldValueError:
        valid = False
    else:
        valid = True
    assert valid == decodes


def _scalar_decode(msg: Any) -> tuple[Any, ...]:
    """The page as the per-entry conversions of units.py read it (the reference)."""
    if msg.count > 30 or msg.page_count < 1 or msg.page >= msg.page_count:
        raise p.FieldValueError("header")
    entries = tuple(
        p.NeighbourEntry(
            units.check_system_id("neighbour_id", msg.neighbour_id[i]),
            units.bearing_from_cdeg(msg.bearing[i]),
            units.rssi_from_cdbm(msg.rssi[i]),
            units.distance_from_cm(msg.distance[i]),
            units.quality_from_percent(msg.quality[i]),
        )
        for i in range(msg.count)
    )
    yaw = None if msg.yaw == 0x7FFF else units.bearing_from_cdeg(msg.yaw)
    return units.check_system_id("rover_id", msg.rover_id), entries, yaw


@settings(max_examples=300, deadline=None)
@given(
    page_changes,
    st.lists(st.integers(-32768, 32767), min_size=30, max_size=30),
    st.lists(st.sampled_from([0, 1, 250, 65534, 65535]), min_size=30, max_size=30),
    st.sampled_from([0x7FFF, 18000, -18000, 0, 123]),
)
def test_the_column_decoder_agrees_with_the_per_entry_conversions(
    changes: dict[str, Any], rssi: list[int], distance: list[int], yaw: int
) -> None:
    msg = _received(**changes, rssi=rssi, distance=distance, yaw=yaw)
    try:
        want = _scalar_decode(msg)
    except p.FieldValueError:
        with pytest.raises(p.FieldValueError):
            p.decode_neighbour_page(msg)
        return
    page = p.decode_neighbour_page(msg)
    assert (page.rover_id, page.neighbours, page.yaw_rad) == want
    assert [type(v) for e in page.neighbours for v in (e.bearing_rad, e.rssi_dbm)] == [float] * (
        2 * len(page.neighbours)
    )
