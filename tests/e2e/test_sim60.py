"""The paper's 60-robot simulation (Sec. 7) through the real programs: `gcs-rv demo
--headless --scenario sim-60` runs rv-sitl, four companion processes of 15-16 rovers each and
the station on loopback, at half real time (a 2-core machine holds that with room to spare;
at real time it is saturated). The paper's two trials differ in their rendezvous point:
leader 1 and leader 30. Each must gather every rover at its leader with the true graph
connected at every ground-truth frame, no collision and no command above S_m.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.e2e.demo import assert_gathered, run_demo

S_M = 0.5  # sim-60's maximum speed (Sec. 7)

pytestmark = pytest.mark.xdist_group("fleet")


@pytest.mark.parametrize("leader", [1, 30])
def test_sim_60_gathers_every_rover_at_its_leader(tmp_path: Path, leader: int) -> None:
    rc, s, out = run_demo(tmp_path, "sim-60", "--leader", str(leader), speedup=0.5, timeout_s=480.0)
    assert_gathered(rc, s, out, leader, S_M)
    rovers = s["rovers"]
    assert len(rovers) == 60
    left = {r: v for r, v in rovers.items() if not v["arrived"] or v["faulty"] or v["lost"]}
    assert left == {}, f"not gathered as healthy rovers: {sorted(left)}"
    # Every rover but the leader drove: the leader never targets anyone.
    assert rovers[str(leader)]["targets"] == []
    assert all(v["targets"] for r, v in rovers.items() if r != str(leader))
