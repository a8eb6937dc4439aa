"""The ground-truth listener: each frame once to the recorder, Proposition 1 checked."""

from __future__ import annotations

import json
from typing import Any

import pytest

from gcs_rv.station.truth import TruthListener, TruthState


def frame(t_s: float, links: list[tuple[int, int]], powered: dict[int, bool]) -> bytes:
    rovers = [{"id": r, "x_m": 0.0, "y_m": 0.0, "powered": p} for r, p in powered.items()]
    return json.dumps(
        {"t_s": t_s, "rovers": rovers, "links": [{"a": a, "b": b} for a, b in links]}
    ).encode()


def test_frames_are_handed_on_once_and_connectivity_is_checked() -> None:
    state = TruthState()
    seen: list[dict[str, Any]] = []
    excluded: set[int] = set()
    listener = TruthListener(state, lambda: excluded, lambda: True, seen.append)
    everyone = {1: True, 2: True, 3: True}
    listener.datagram_received(frame(1.0, [(1, 2), (2, 3)], everyone), ("127.0.0.1", 1))
    listener.datagram_received(frame(2.0, [(1, 2)], everyone), ("127.0.0.1", 1))  # 3 cut off
    excluded.add(3)  # faulty: it no longer counts
    listener.datagram_received(frame(3.0, [(1, 2)], everyone), ("127.0.0.1", 1))
    listener.datagram_received(b"not json", ("127.0.0.1", 1))
    assert [f["t_s"] for f in seen] == [1.0, 2.0, 3.0]
    assert state.disconnected_at_s == [2.0]
    assert state.connectivity_held is False
    assert state.malformed == 1
    assert state.positions() == {1: (0.0, 0.0), 2: (0.0, 0.0), 3: (0.0, 0.0)}


@pytest.mark.parametrize(
    ("excluded", "powered"),
    [({2}, {1: True, 2: True, 3: True}), (set(), {1: True, 2: False, 3: True})],
    ids=["faulty", "powered off"],
)
def test_a_rover_that_does_not_count_bridges_nothing(
    excluded: set[int], powered: dict[int, bool]
) -> None:
    """1 and 3 hear each other only through 2: with 2 faulty (excluded) or powered off, the
    rovers that count are cut apart, though the frame's links join all three."""
    state = TruthState()
    listener = TruthListener(state, lambda: excluded, lambda: True)
    listener.datagram_received(frame(1.0, [(1, 2), (2, 3)], powered), ("127.0.0.1", 1))
    assert state.disconnected_at_s == [1.0]


def test_one_rover_or_none_counting_is_no_disconnection() -> None:
    state = TruthState()
    excluded = {1, 2}
    listener = TruthListener(state, lambda: excluded, lambda: True)
    listener.datagram_received(frame(1.0, [], {1: True, 2: True, 3: True}), ("127.0.0.1", 1))
    excluded.add(3)  # nobody counts
    listener.datagram_received(frame(2.0, [], {1: True, 2: True, 3: True}), ("127.0.0.1", 1))
    assert state.checked == 2
    assert state.disconnected_at_s == []
    assert state.connectivity_held is True


def test_frames_before_the_run_are_kept_not_checked() -> None:
    state = TruthState()
    active = False
    listener = TruthListener(state, set[int], lambda: active)
    listener.datagram_received(frame(1.0, [], {1: True, 2: True}), ("127.0.0.1", 1))
    assert (state.frames, state.checked, state.connectivity_held) == (1, 0, None)
    assert state.frame is not None and state.frame["t_s"] == 1.0
    active = True
    listener.datagram_received(frame(2.0, [], {1: True, 2: True}), ("127.0.0.1", 1))
    assert (state.frames, state.checked, state.disconnected_at_s) == (2, 1, [2.0])


def test_a_rover_and_its_name_are_read_from_the_latest_frame() -> None:
    state = TruthState()
    assert (state.rover(1), state.names(), state.positions()) == (None, {}, {})
    state.frame = {
        "rovers": [
            {"id": 1, "name": "R0", "x_m": 1.5, "y_m": -2.0},
            {"id": 2, "x_m": 3.0, "y_m": 4.0},  # no name
            {"id": 3, "name": None, "x_m": 0.0, "y_m": 0.0},
        ]
    }
    assert state.rover(2) == {"id": 2, "x_m": 3.0, "y_m": 4.0}
    first = state.rover(1)
    assert first is not None and first["name"] == "R0"
    assert state.rover(9) is None
    assert state.names() == {1: "R0", 2: "", 3: ""}
    assert state.positions() == {1: (1.5, -2.0), 2: (3.0, 4.0), 3: (0.0, 0.0)}
