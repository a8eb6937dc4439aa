"""The TUI driven by Textual's pilot over a live simulated fleet (rv-sitl and companions)."""

from __future__ import annotations

import asyncio

import pytest

from gcs_rv.tui.app import GroundStation, tui_app
from gcs_rv.tui.screens import ConfirmScreen
from tests.link.live import until
from tests.tui.stack import fleet

GUIDED, HOLD = 15, 4

# One fleet (simulator, companions, station) at a time: two on a 2-core machine starve both.
pytestmark = pytest.mark.xdist_group("fleet")


async def test_start_asks_first_then_guides_and_arms_every_rover() -> None:
    async with fleet() as stack:
        app = GroundStation(stack.station)
        async with app.run_test(size=(160, 48)) as pilot:
            await pilot.press("s")
            await pilot.pause()
            assert isinstance(app.screen, ConfirmScreen)
            modes = {r: a.autopilot.mode for r, a in stack.sim.rovers.items()}
            assert set(modes.values()) == {HOLD}  # nothing moved before the operator said yes
            await pilot.press("y")
            rovers = stack.sim.rovers.values()
            await until(
                lambda: all(r.autopilot.mode == GUIDED and r.autopilot.armed for r in rovers), 10.0
            )
            await until(lambda: stack.station.controller.started, 5.0)
            assert stack.station.phase.value == "running"


async def test_with_start_it_starts_by_itself_once_the_fleet_is_ready() -> None:
    """`gcs-rv run --start --expect 4` in the TUI: no key, no question, the headless rule."""
    async with fleet() as stack:
        app = tui_app(stack.station, None, start=True, expect=4)
        async with app.run_test(size=(160, 48)):
            rovers = stack.sim.rovers.values()
            await until(
                lambda: all(r.autopilot.mode == GUIDED and r.autopilot.armed for r in rovers), 20.0
            )
            assert not isinstance(app.screen, ConfirmScreen)
            await until(lambda: stack.station.phase.value == "running", 5.0)
            assert stack.station.controller.started


async def test_with_start_it_waits_for_the_rovers_expected() -> None:
    async with fleet() as stack:
        app = tui_app(stack.station, None, start=True, expect=5)  # paper-1 has four
        async with app.run_test(size=(160, 48)) as pilot:
            await asyncio.sleep(2.0)  # 20 simulated s: the gate would have opened for four
            await pilot.pause()
            assert {a.autopilot.mode for a in stack.sim.rovers.values()} == {HOLD}
            assert stack.station.phase.value == "waiting for the fleet"


async def test_pause_puts_every_simulated_rover_in_hold() -> None:
    async with fleet() as stack:
        app = GroundStation(stack.station)
        async with app.run_test(size=(160, 48)) as pilot:
            await pilot.press("s")
            await pilot.pause()
            await pilot.press("y")
            rovers = list(stack.sim.rovers.values())
            await until(lambda: all(r.autopilot.mode == GUIDED for r in rovers), 10.0)
            await asyncio.sleep(0.5)
            await pilot.press("p")
            await until(lambda: all(r.autopilot.mode == HOLD for r in rovers), 10.0)
            assert stack.station.phase.value == "paused"
            await pilot.press("p")  # resume
            await until(lambda: all(r.autopilot.mode == GUIDED for r in rovers), 10.0)


async def test_set_leader_on_the_selected_row_re_roots_the_tree() -> None:
    async with fleet() as stack:
        app = GroundStation(stack.station)
        async with app.run_test(size=(160, 48)) as pilot:
            await pilot.pause()
            await pilot.press("down", "down", "down")  # rows are R1..R4: select R4
            assert app.selected() == 4
            await pilot.press("l")
            await until(
                lambda: stack.station.result is not None and stack.station.result.tree.root == 4,
                10.0,
            )
            assert stack.station.controller.root == 4
            tree = stack.station.result.tree if stack.station.result else None
            assert tree is not None and tree.parent.get(1) in (2, 4)
