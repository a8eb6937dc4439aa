"""The in-process mode (sitl/inprocess): the engine's world, the companions' own pure core and
the station's controller in one loop, no sockets, no wall clock.

Asserted: the paper's Scenario 1 ends as the paper reports (Sec. 5.4.1); a random fleet
gathers with the true graph connected throughout (Proposition 1) and no faster than its
lower bound; and the controller decides from what rovers sense alone -- the same run with
every position stream withheld decides exactly the same, the core is handed nothing but
neighbour reports, obstacle advice and each autopilot's own yaw and speed, and the station
side does not import the world.

A tick of 0.1 s (rv-sitl's is 0.05 s) keeps these runs short; the outcome is the same.
"""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

from gcs_rv.core.model import NeighbourReport, ObstacleAdvice, Telemetry
from sitl.inprocess.run import InProcessConfig, RunResult, run_scenario
from sitl.scenario import FaultSpec, paper_1, random_fleet

R0, R1, R2, R3 = 1, 2, 3, 4
FAST = InProcessConfig(dt_s=0.1)
RANDOM_ROVERS, RANDOM_SEED = 7, 3


def first(result: RunResult, kind: str, rover: int, other: int | None = None) -> float:
    return next(
        t for t, k, r, o in result.events if k == kind and r == rover and other in (None, o)
    )


def test_paper_1_r2_meets_r1_then_both_go_to_r0() -> None:
    res = run_scenario(paper_1(), seed=0, config=FAST)

    assert res.outcome == "gathered"
    assert res.targets[R2] == [R1, R0]
    assert res.targets[R3] == [R0]
    assert res.targets[R1] == [R0]
    # R1 waits for R2 and sets off for R0 once R2 has met it
    assert res.states[R1] == ["waiting", "moving", "arrived"]
    assert res.states[R3] == ["moving", "arrived"]
    assert first(res, "encounter", R2, R1) <= first(res, "retargeted", R2, R0)
    # R3 drives straight to R0 and is there first
    assert first(res, "encounter", R3, R0) < first(res, "encounter", R1, R0)
    assert res.connectivity_violations == 0 and res.connectivity_checks > 100
    assert res.collisions == 0
    assert 0.0 < res.max_commanded_speed_m_s <= 0.2 + 1e-9
    assert res.time_to_gather_s is not None and res.time_to_gather_s >= res.lower_bound_s
    assert res.excluded == []


@pytest.fixture(scope="module")
def blind() -> RunResult:
    """A random fleet whose autopilots send no position at all."""
    scenario = random_fleet(RANDOM_ROVERS, RANDOM_SEED)
    cfg = dataclasses.replace(FAST, send_position=False)
    return run_scenario(scenario, seed=RANDOM_SEED, config=cfg)


def test_a_random_fleet_gathers_with_the_graph_connected_throughout(blind: RunResult) -> None:
    assert blind.outcome == "gathered"
    assert blind.connectivity_violations == 0 and blind.connectivity_checks > 10
    assert blind.time_to_gather_s is not None
    assert blind.time_to_gather_s >= blind.lower_bound_s > 0
    assert blind.max_commanded_speed_m_s <= 0.5 + 1e-9
    for rover in range(2, RANDOM_ROVERS + 1):
        assert blind.states[rover][-1] == "arrived", rover
        assert blind.path_m[rover] > 0.0
    assert len(blind.shortest_path_m) == RANDOM_ROVERS - 1


def test_the_controller_decides_the_same_without_any_position(blind: RunResult) -> None:
    scenario = random_fleet(RANDOM_ROVERS, RANDOM_SEED)
    seen = run_scenario(scenario, seed=RANDOM_SEED, config=FAST)
    assert seen == blind  # every decision, time and metric, to the bit


def test_the_core_is_handed_only_what_rovers_sense(blind: RunResult) -> None:
    assert set(blind.core_inputs) == {"NeighbourReport", "Telemetry", "ObstacleAdvice"}
    assert all(n > 0 for n in blind.core_inputs.values())
    positional = {"x", "y", "x_m", "y_m", "lat", "lon", "position", "north_m", "east_m"}
    for kind in (NeighbourReport, Telemetry, ObstacleAdvice):
        assert not {f.name for f in dataclasses.fields(kind)} & positional


def test_the_station_side_does_not_import_the_world() -> None:
    source = Path(__file__).resolve().parents[2] / "sitl" / "inprocess" / "station.py"
    tree = ast.parse(source.read_text())
    imported = {
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    } | {a.name for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names}
    assert "sitl.inprocess.companions" in imported  # the probe reads real imports
    world = ("sitl.engine", "sitl.world", "sitl.kinematics", "sitl.scenario", "sitl.radio")
    assert not imported & set(world)


def test_a_wandering_rover_is_excluded_and_the_rest_gather_connected() -> None:
    """Sec. 5.4.2's fault in a random fleet: a rover wanders once driven, still talking."""
    base = random_fleet(RANDOM_ROVERS, RANDOM_SEED)
    wanderer = 5
    scenario = dataclasses.replace(
        base, faults=(FaultSpec("mobility", rover=wanderer, on_driven=True),)
    )
    res = run_scenario(scenario, seed=RANDOM_SEED, config=FAST)
    assert res.outcome == "gathered"
    assert res.excluded == [wanderer]
    assert res.states[wanderer][-1] == "faulty"
    assert res.connectivity_violations == 0
    for rover in set(range(2, RANDOM_ROVERS + 1)) - {wanderer}:
        assert res.states[rover][-1] == "arrived", rover


def test_a_healthy_rover_cut_off_for_good_makes_the_run_partial_not_gathered() -> None:
    """R2 loses both its links once it has driven a second: it is unreachable, held for, then
    no longer counted, and the station declares the rest gathered. The run must say that R2,
    healthy, never arrived."""
    cut = tuple(
        FaultSpec("link_cut", rover=R2, other=o, trigger=R2, after_driven_s=1.0) for o in (R1, R3)
    )
    res = run_scenario(dataclasses.replace(paper_1(), faults=cut), seed=0, config=FAST)
    assert res.time_to_gather_s is not None  # the station declared gathered ...
    assert res.outcome == "partial" and res.stranded == [R2]  # ... without R2
    assert "unreachable" in res.states[R2]
    for rover in (R1, R3):
        assert res.states[rover][-1] == "arrived", rover
