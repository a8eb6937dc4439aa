"""The vectorised hash table finds what was put in it, and nothing else."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.keyindex import KeyIndex

KEYS = st.integers(min_value=-(2**63) + 1, max_value=2**63 - 1)


@settings(max_examples=200, deadline=None)
@given(
    chunks=st.lists(st.lists(KEYS, max_size=200), max_size=8),
    others=st.lists(KEYS, max_size=50),
    narrow=st.booleans(),
)
def test_every_key_put_is_found_with_its_value(
    chunks: list[list[int]], others: list[int], narrow: bool
) -> None:
    table = KeyIndex()
    given_: dict[int, int] = {}
    for chunk in chunks:
        if narrow:  # keys that crowd into a few places: long probe runs
            chunk = [k % 97 for k in chunk]
        new = [k for k in dict.fromkeys(chunk) if k not in given_]
        values = list(range(len(given_), len(given_) + len(new)))
        table.put(np.array(new, dtype=np.int64), np.array(values, dtype=np.int64))
        given_.update(zip(new, values, strict=True))
        asked = list(given_) + others
        got = table.get(np.array(asked, dtype=np.int64)).tolist()
        assert got == [given_.get(k, -1) for k in asked]
