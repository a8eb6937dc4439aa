"""The station's collector settings: spaced out, never off, and cyclic garbage still freed."""

from __future__ import annotations

import gc
import weakref
from collections.abc import Iterator

import pytest

from gcs_rv.station.collector import GEN0_THRESHOLD, tune_collector


@pytest.fixture
def restore_gc() -> Iterator[None]:
    threshold, enabled = gc.get_threshold(), gc.isenabled()
    yield
    gc.unfreeze()
    gc.set_threshold(*threshold)
    if enabled:
        gc.enable()


class _Node:
    def __init__(self) -> None:
        self.me = self  # a reference cycle: only the collector frees it


@pytest.mark.usefixtures("restore_gc")
def test_tune_collector_spaces_generation_0_and_keeps_the_collector_on() -> None:
    _, gen1, gen2 = gc.get_threshold()
    tune_collector()
    assert gc.isenabled()
    assert gc.get_threshold() == (GEN0_THRESHOLD, gen1, gen2)
    assert gc.get_freeze_count() > 0  # the start-up heap is out of the scans
    # garbage made after start-up is still collected, by the threshold alone
    node = _Node()
    ref = weakref.ref(node)
    del node
    for _ in range(3):
        _ = [[] for _ in range(3 * GEN0_THRESHOLD)]
    assert ref() is None


@pytest.mark.usefixtures("restore_gc")
def test_tune_collector_refuses_to_disable_it() -> None:
    before = gc.get_threshold()
    with pytest.raises(ValueError, match="disable"):
        tune_collector(0)
    assert gc.get_threshold() == before
