"""A run's outcome as its summary gives it: a gathering that left a rover behind (cut off
from the tree while it still talked, then no longer waited for) is "partial", not "gathered".
Seen in a paper-3 run on a loaded machine: R2 lost its link to R3 just before R1 powered
off, stayed unreachable, and the station declared the fleet gathered without it."""

from __future__ import annotations

from typing import Any

from gcs_rv.core.model import left_behind, run_outcome


def row(*states: str, arrived: bool = False, lost: bool = False) -> dict[str, Any]:
    return {"states": list(states), "arrived": arrived, "lost": lost, "faulty": False}


PAPER_3_LEFT = {
    "1": row("root", arrived=True),
    "2": row("waiting", "unreachable", "lost", lost=True),
    "3": row("moving", "unreachable"),
    "4": row("moving", "arrived", arrived=True),
}


def test_a_rover_that_ended_unreachable_makes_the_gathering_partial() -> None:
    assert left_behind(PAPER_3_LEFT) == [3]
    assert run_outcome("gathered", PAPER_3_LEFT) == "partial"


def test_lost_faulty_and_recovered_rovers_are_not_left_behind() -> None:
    rovers = {
        "1": row("root", arrived=True),
        "2": row("moving", "unreachable", "lost", lost=True),
        "3": row("moving", "faulty"),
        "4": row("moving", "unreachable", "moving", "arrived", arrived=True),
    }
    assert left_behind(rovers) == []
    assert run_outcome("gathered", rovers) == "gathered"


def test_other_outcomes_are_kept() -> None:
    assert run_outcome("timeout", PAPER_3_LEFT) == "timeout"
    assert run_outcome("aborted", PAPER_3_LEFT) == "aborted"
    assert run_outcome("gathered", {}) == "gathered"
