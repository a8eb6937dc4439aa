"""When a headless run starts: the ready set settled, connected, and no edge coming up."""

from __future__ import annotations

from gcs_rv.station.headless import FleetGate

Step = tuple[float, list[int], bool, bool]


def run(gate: FleetGate, steps: list[Step]) -> float | None:
    """The first time the gate opens over these (t_s, ready, connected, coming_up) steps."""
    for t_s, ready, connected, coming_up in steps:
        if gate.ready(t_s, ready, connected, coming_up):
            return t_s
    return None


def ticks(
    t0_s: float, t1_s: float, ready: list[int], connected: bool, coming_up: bool
) -> list[Step]:
    """The station's 0.2 s polls from t0_s up to (not including) t1_s, in one state."""
    n = round((t1_s - t0_s) / 0.2)
    return [(t0_s + 0.2 * i, ready, connected, coming_up) for i in range(n)]


def test_it_opens_settle_s_after_the_ready_set_last_changed_and_g_connected_it() -> None:
    steps = ticks(0.0, 2.0, [1, 2], True, False) + ticks(2.0, 4.0, [1, 2, 3], False, False)
    steps += ticks(4.0, 10.0, [1, 2, 3], True, False)
    opened = run(FleetGate(expect=None, settle_s=3.0, hold_s=10.0), steps)
    # 3 s after the last tick at which G did not connect them (3.8 s)
    assert opened is not None and abs(opened - 6.8) < 1e-9


def test_an_edge_coming_up_holds_it_until_the_edge_is_up() -> None:
    # G connected the fleet at 0 s; a marginal edge is pending from 2.4 s and up at 4.4 s.
    steps = ticks(0.0, 2.4, [1, 2, 3, 4], True, False) + ticks(2.4, 4.4, [1, 2, 3, 4], True, True)
    steps += ticks(4.4, 8.0, [1, 2, 3, 4], True, False)
    opened = run(FleetGate(expect=4, settle_s=3.0, hold_s=10.0), steps)
    assert opened is not None and abs(opened - 4.4) < 1e-9
    # Without the hold it would have opened at 3 s, before the edge was up.
    no_hold = [(t, r, c, False) for t, r, c, _ in steps]
    opened = run(FleetGate(expect=4, settle_s=3.0, hold_s=10.0), no_hold)
    assert opened is not None and abs(opened - 3.0) < 1e-9


def test_an_edge_that_never_comes_up_holds_it_only_hold_s() -> None:
    steps = ticks(0.0, 30.0, [1, 2], True, True)
    opened = run(FleetGate(expect=2, settle_s=3.0, hold_s=5.0), steps)
    assert opened is not None and abs(opened - 8.0) < 1e-9


def test_too_few_rovers_never_open_it() -> None:
    steps = ticks(0.0, 30.0, [1, 2, 3], True, False)
    assert run(FleetGate(expect=4, settle_s=3.0, hold_s=5.0), steps) is None
