"""The recorder's JSON (`json_bytes`, orjson) reads back as the standard library wrote it.

The station records every message as JSON; replay, rerun, report and the schema checks read
it back with `json.loads`. orjson writes some numbers differently (`1e-7` for `1e-07`) and
non-ASCII text as UTF-8, so what must hold is the parsed value: for any value a record may
hold, `json.loads(json_bytes(v))` equals what the standard library's encoder wrote (after
`finite`: NaN and infinities as null), the neighbour report included, -0.0, bools, ints
beyond 64 bits (written the standard library's way) and int keys alike.
"""

from __future__ import annotations

import json
import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.log.convert import finite, json_bytes, report_input_bytes
from gcs_rv.station.recording import report_payload

ODD = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, 1, True, -61.25, None])
REAL = st.one_of(st.floats(allow_nan=True, allow_infinity=True), ODD)
WIRE = st.integers(-18000, 18000).map(lambda c: c * math.pi / 18000.0)  # as the lists' floats
ID = st.one_of(st.integers(0, 255), st.sampled_from([True, 2.0]))
# ints of any size: beyond 64 bits orjson refuses them and the standard library writes them
SCALAR = st.one_of(st.none(), st.booleans(), st.integers(), REAL, st.text(max_size=8))
KEY = st.one_of(st.text(max_size=6), st.integers(-1000, 1000))
VALUES = st.recursive(
    SCALAR,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.lists(inner, max_size=4).map(tuple),
        st.dictionaries(KEY, inner, max_size=4),
    ),
    max_leaves=20,
)


def stdlib(obj: Any) -> Any:
    """What the recorder wrote before orjson, read back."""
    return json.loads(json.dumps(finite(obj), separators=(",", ":"), allow_nan=False))


def same(a: Any, b: Any) -> bool:
    """Equal as JSON values, -0.0 told from 0.0 (json.loads keeps the sign)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


@settings(max_examples=400, deadline=None)
@given(VALUES)
def test_json_bytes_reads_back_as_the_standard_library_wrote_it(value: Any) -> None:
    assert same(json.loads(json_bytes(value)), stdlib(value))


def neighbours(real: st.SearchStrategy[object]) -> st.SearchStrategy[tuple[Neighbour, ...]]:
    one = st.builds(Neighbour, ID, real, real, st.one_of(st.none(), real), real)
    return st.lists(one, max_size=40).map(tuple)


@settings(max_examples=200, deadline=None)
@given(
    st.one_of(st.floats(), ODD),
    st.integers(0, 255),
    st.one_of(st.floats(), ODD),
    st.one_of(neighbours(REAL), neighbours(WIRE)),
    st.one_of(st.none(), st.floats()),
)
def test_a_report_reads_back_as_its_payload(
    t_s: float, rover: int, report_t_s: float, nbs: tuple[Neighbour, ...], yaw: float | None
) -> None:
    report = NeighbourReport(rover, report_t_s, nbs, yaw)
    expected = stdlib({"kind": "report", "t_s": t_s, "payload": report_payload(report)})
    assert same(json.loads(report_input_bytes(t_s, report)), expected)


def test_a_plain_report() -> None:
    report = NeighbourReport(7, 2.25, (Neighbour(2, 0.5, -61.25, 3.5, 0.75),), -0.125)
    assert report_input_bytes(3.0, report) == (
        b'{"kind":"report","t_s":3.0,"payload":{"rover_id":7,"t_s":2.25,"neighbours":'
        b'[{"rover_id":2,"bearing_rad":0.5,"rssi_dbm":-61.25,"range_m":3.5,"quality":0.75}],'
        b'"yaw_rad":-0.125}}'
    )


def test_what_orjson_refuses_is_written_the_standard_way() -> None:
    assert json.loads(json_bytes({"big": 2**70, "nan": math.nan})) == {"big": 2**70, "nan": None}
