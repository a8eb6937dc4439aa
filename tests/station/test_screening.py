"""The station's column check of a received list names the same fault as the entry walk."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.protocol import NeighbourColumns
from gcs_rv.station import screening

RSSI = st.sampled_from([-130.0, -130.01, -60.0, 30.0, 30.01, float("nan"), float("-inf")])


@settings(max_examples=400, deadline=None)
@given(st.integers(1, 6), st.lists(st.tuples(st.integers(1, 6), RSSI), max_size=8))
def test_columns_fault_is_list_fault(rover: int, entries: list[tuple[int, float]]) -> None:
    ids = tuple(i for i, _ in entries)
    rssis = tuple(r for _, r in entries)
    n = len(entries)
    cols = NeighbourColumns(rover, 1.0, 3, ids, (0.5,) * n, rssis, (None,) * n, (1.0,) * n, None)
    assert screening.columns_fault(cols) == screening.list_fault(cols.to_list())
