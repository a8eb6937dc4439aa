"""The sensor feed's wire format (sitl/ports.py): what rv-sitl writes the companion reads back
exactly, and anything else is a FeedError, never another exception."""

from __future__ import annotations

import math

import orjson
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sitl.ports import FeedError, sweep_from_json, sweep_to_json
from sitl.sensors import ScanStep, Sweep

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
ids = st.integers(1, 250)
readings = st.dictionaries(ids, finite, max_size=8)


@st.composite
def sweeps(draw: st.DrawFn) -> Sweep:
    steps = draw(st.lists(st.builds(ScanStep, finite, finite, readings), min_size=1, max_size=4))
    return Sweep(
        draw(ids),
        draw(finite),
        draw(finite),
        draw(finite),
        draw(finite),
        tuple(steps),
        draw(readings),
        draw(readings),
    )


@given(sweeps())
def test_every_value_arrives_as_it_was_sent(sweep: Sweep) -> None:
    assert sweep_from_json(sweep_to_json(sweep)) == sweep


def _datagram(**changes: object) -> bytes:
    d = {
        "type": "sweep",
        "rover": 3,
        "t_start_s": 1.0,
        "t_end_s": 1.0,
        "yaw_start_rad": 0.0,
        "yaw_end_rad": 0.0,
        "steps": [[1.0, 0.0, {"2": -60.0}]],
        "ranges_m": {"2": 1.5},
        "bearings_rad": {"2": 0.25},
    }
    return orjson.dumps(d | changes)


def test_a_well_formed_datagram_parses() -> None:
    sweep = sweep_from_json(_datagram())
    assert sweep.steps[0].rssi_dbm == {2: -60.0} and sweep.bearings_rad == {2: 0.25}


@pytest.mark.parametrize(
    "changes",
    [
        {"type": "truth"},
        {"steps": []},
        {"steps": [[1.0, 0.0, {"two": -60.0}]]},  # a key that is not an id
        {"steps": [[1.0, 0.0, {"2": "loud"}]]},
        {"steps": [[1.0, 0.0, {"2": None}]]},  # how orjson writes a NaN
        {"steps": [[1.0, 0.0]]},
        {"ranges_m": {"2": [1.0]}},
        {"bearings_rad": {"2": None}},
        {"bearings_rad": [0.25]},
        {"rover": "three"},
        {"t_start_s": None},
    ],
)
def test_a_malformed_datagram_is_a_feed_error(changes: dict[str, object]) -> None:
    with pytest.raises(FeedError):
        sweep_from_json(_datagram(**changes))


@given(st.binary(max_size=300))
def test_random_bytes_are_a_feed_error_or_a_sweep(data: bytes) -> None:
    try:
        sweep = sweep_from_json(data)
    except FeedError:
        return
    assert all(math.isfinite(v) for s in sweep.steps for v in s.rssi_dbm.values())


@given(st.integers(0, 200))
def test_a_truncated_datagram_is_a_feed_error(cut: int) -> None:
    data = _datagram()
    with pytest.raises(FeedError):
        sweep_from_json(data[: min(cut, len(data) - 1)])
