"""The paper's 60-robot simulation (Sec. 7) through the real programs: `gcs-rv demo
--headless --scenario sim-60` runs rv-sitl, four companion processes of 15-16 rovers each and
the station on loopback, at half real time (a 2-core machine holds that with room to spare;
at real time it is saturated). The paper's two trials differ in their rendezvous point:
leader 1 and leader 30. Each must gather every rover at its leader with the true graph
connected at every ground-truth frame, no collision and no command above S_m.

Issue 9: the first trial again with 30 % packet loss and 200 ms latency on every rover's
autopilot link to the station (a fault in the scenario file): still every rover gathers
healthy, with the true graph connected. (Before the station engaged rovers that were not
ready at start, three rovers whose heartbeats the loss had hidden at that moment were never
set to GUIDED and were called faulty 30 s later.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from sitl.scenario import FaultSpec, sim_60
from tests.e2e import scenario_file
from tests.e2e.demo import assert_gathered, run_demo
from tests.e2e.test_faults import heartbeat_rate_hz

S_M = 0.5  # sim-60's maximum speed (Sec. 7)

pytestmark = pytest.mark.xdist_group("fleet")


@pytest.mark.parametrize("leader", [1, 30])
def test_sim_60_gathers_every_rover_at_its_leader(tmp_path: Path, leader: int) -> None:
    rc, s, out = run_demo(tmp_path, "sim-60", "--leader", str(leader), speedup=0.5, timeout_s=480.0)
    assert_gathered(rc, s, out, leader, S_M)
    assert_every_rover_arrived_healthy(s, leader)


@pytest.mark.long  # 190-240 s: with it a CI run took 18.5 of its 20 minutes; `make test-long`
def test_sim_60_gathers_through_a_lossy_slow_station_link(tmp_path: Path) -> None:
    lossy = FaultSpec("gcs_link", rover=0, loss=0.3, latency_s=0.2)
    path = scenario_file.write(tmp_path / "sim-60-lossy.toml", sim_60(), lossy)
    rc, s, out = run_demo(
        tmp_path, "sim-60", "--scenario-file", str(path), speedup=0.5, timeout_s=480.0
    )
    assert_gathered(rc, s, out, 1, S_M)
    assert_every_rover_arrived_healthy(s, 1)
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
