"""The ground-truth listener: each frame once to the recorder, Proposition 1 checked."""

from __future__ import annotations

import json
from typing import Any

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
