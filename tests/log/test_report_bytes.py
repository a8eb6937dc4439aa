"""The recorder's spelled-out JSON of a neighbour report is json_bytes of its payload's dicts.

`report_input_bytes` writes the core input "report" without a dict per neighbour (it runs for
every list received); a replay reads it back as JSON, so it must be the very bytes the generic
encoder writes, for any value a report may hold: NaN and infinities (null), -0.0, ints and
bools where floats are expected, None.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.log.convert import json_bytes, report_input_bytes
from gcs_rv.station.recording import report_payload

ODD = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, 1, True, -61.25, None])
REAL = st.one_of(st.floats(allow_nan=True, allow_infinity=True), ODD)
WIRE = st.integers(-18000, 18000).map(lambda c: c * math.pi / 18000.0)  # as the lists' floats
ID = st.one_of(st.integers(0, 255), st.sampled_from([True, 2.0]))


def neighbours(real: st.SearchStrategy[object]) -> st.SearchStrategy[tuple[Neighbour, ...]]:
    one = st.builds(Neighbour, ID, real, real, st.one_of(st.none(), real), real)
    return st.lists(one, max_size=40).map(tuple)


def generic(t_s: float, report: NeighbourReport) -> bytes:
    return json_bytes({"kind": "report", "t_s": t_s, "payload": report_payload(report)})


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(st.floats(), ODD),
    st.integers(0, 255),
    st.one_of(st.floats(), ODD),
    st.one_of(neighbours(REAL), neighbours(WIRE)),
    st.one_of(st.none(), st.floats()),
)
def test_report_bytes_are_the_generic_encoders(
    t_s: float, rover: int, report_t_s: float, nbs: tuple[Neighbour, ...], yaw: float | None
) -> None:
    report = NeighbourReport(rover, report_t_s, nbs, yaw)
    assert report_input_bytes(t_s, report) == generic(t_s, report)
    assert report_input_bytes(t_s, report) == generic(t_s, report)  # the text table warm


def test_a_plain_report() -> None:
    report = NeighbourReport(7, 2.25, (Neighbour(2, 0.5, -61.25, 3.5, 0.75),), -0.125)
    assert report_input_bytes(3.0, report) == (
        b'{"kind":"report","t_s":3.0,"payload":{"rover_id":7,"t_s":2.25,"neighbours":'
        b'[{"rover_id":2,"bearing_rad":0.5,"rssi_dbm":-61.25,"range_m":3.5,"quality":0.75}],'
        b'"yaw_rad":-0.125}}'
    )
