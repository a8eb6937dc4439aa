"""The paper's 60-robot simulation (Sec. 7) through the real programs: `gcs-rv demo
--headless --scenario sim-60` runs rv-sitl, four companion processes of 15-16 rovers each and
the station on loopback, at half real time (a 2-core machine holds that with room to spare;
at real time it is saturated). The paper's two trials differ in their rendezvous point:
leader 1 and leader 30. Each must gather every rover at its leader with the true graph
connected at every ground-truth frame, no collision and no command above S_m.

Issue 9 asks the same of sim-60 with 30 % packet loss and 200 ms latency on every rover's
autopilot link to the station (a fault in the scenario file): every rover gathers healthy, the
true graph connected. CI's 20 minutes hold two of these runs beside the rest, not three (a CI
run with a third took 18.5 minutes), so the second trial, leader 30, is the one run through
the lossy link: it must show everything the first trial shows, and the loss besides. (Before
the station engaged rovers that were not ready at start, three rovers whose heartbeats the
loss had hidden at that moment were never set to GUIDED and were called faulty 30 s later.)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from sitl.scenario import FaultSpec, sim_60
from tests.e2e import scenario_file
from tests.e2e.demo import assert_gathered, run_demo
from tests.e2e.test_faults import heartbeat_rate_hz

S_M = 0.5  # sim-60's maximum speed (Sec. 7)

pytestmark = pytest.mark.xdist_group("fleet")


def test_sim_60_first_trial_gathers_every_rover_at_leader_1(tmp_path: Path) -> None:
    rc, s, out = run_demo(tmp_path, "sim-60", "--leader", "1", speedup=0.5, timeout_s=480.0)
    assert_gathered(rc, s, out, 1, S_M)
    assert_every_rover_arrived_healthy(s, 1)


def test_sim_60_second_trial_gathers_at_leader_30_through_a_lossy_slow_station_link(
    tmp_path: Path,
) -> None:
    lossy = FaultSpec("gcs_link", rover=0, loss=0.3, latency_s=0.2)
    trial = dataclasses.replace(sim_60(), leader=30)
    path = scenario_file.write(tmp_path / "sim-60-lossy.toml", trial, lossy)
    rc, s, out = run_demo(
        tmp_path, "sim-60", "--scenario-file", str(path), speedup=0.5, timeout_s=480.0
    )
    assert_gathered(rc, s, out, 30, S_M)
    assert_every_rover_arrived_healthy(s, 30)
    rates = heartbeat_rate_hz(tmp_path / "run.mcap")
    assert len(rates) == 60, sorted(rates)
    # 1 Hz less 30 %, over the fleet; each rover's own rate varies more (about 100 beats
    # each: a 3-sigma band is +-0.14 Hz, and one in 60 fell outside 0.55-0.85 in CI)
    mean_hz = sum(rates.values()) / len(rates)
    assert 0.62 <= mean_hz <= 0.78, rates
    assert all(0.4 <= hz <= 0.95 for hz in rates.values()), rates


def assert_every_rover_arrived_healthy(s: dict[str, Any], leader: int) -> None:
    rovers = s["rovers"]
    assert len(rovers) == 60
    left = {r: v for r, v in rovers.items() if not v["arrived"] or v["faulty"] or v["lost"]}
    assert left == {}, f"not gathered as healthy rovers: {sorted(left)}"
    # Every rover but the leader drove: the leader never targets anyone.
    assert rovers[str(leader)]["targets"] == []
    assert all(v["targets"] for r, v in rovers.items() if r != str(leader))
