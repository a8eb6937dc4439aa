"""Faults end to end (issue 9): `gcs-rv demo --headless --scenario-file` with the paper's field
geometry and a fault written into the scenario file for rv-sitl.

- 30 % packet loss and 200 ms latency on every rover's autopilot link to the ground station:
  paper-1 still ends as the paper says (R3 straight to R0, R2 to R1, R1 waits, then both to
  R0), and the true graph stayed connected. The loss is checked in the recording: each
  autopilot's heartbeats (1 Hz) reached the station at about 0.7 Hz.
- The leader R0 powered off mid-run, with `--on-leader-lost next`: the station says the leader
  is lost and names the next one by its rule (gcs_rv.core.leader), checked against G as the
  recording holds it at that moment; every other rover gathers there, and `gcs-rv replay
  --rerun` decides the same from the recorded inputs.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import networkx as nx
import pytest
from mcap.reader import make_reader

from gcs_rv.core.leader import next_leader
from sitl.scenario import FaultSpec, paper_1
from tests.e2e import scenario_file
from tests.e2e.demo import rover, run_demo

R0, R1, R2, R3 = 1, 2, 3, 4
S_M = 0.2
pytestmark = pytest.mark.xdist_group("fleet")


def heartbeat_rate_hz(log: Path) -> dict[int, float]:
    """Autopilot heartbeats the station received per (station) second, per rover."""
    times: dict[int, list[int]] = defaultdict(list)
    with log.open("rb") as f:
        for _, _, message in make_reader(f).iter_messages(topics=["/mavlink/in/HEARTBEAT"]):
            header = json.loads(message.data)["header"]
            if header["component_id"] == 1:
                times[header["system_id"]].append(message.log_time)
    return {r: (len(t) - 1) / ((max(t) - min(t)) / 1e9) for r, t in times.items() if len(t) > 20}


def test_paper_1_gathers_through_a_lossy_slow_station_link(tmp_path: Path) -> None:
    lossy = FaultSpec("gcs_link", rover=0, loss=0.3, latency_s=0.2)
    path = scenario_file.write(tmp_path / "paper-1-lossy.toml", paper_1(), lossy)
    rc, s, out = run_demo(tmp_path, "paper-1", "--scenario-file", str(path))
    assert rc == 0, out[-4000:]
    assert s["outcome"] == "gathered" and s["root"] == R0
    assert s["connectivity_held"] is True
    assert s["collisions"] == 0
    assert 0.0 < s["max_commanded_speed_m_s"] <= S_M + 1e-6
    assert rover(s, R2)["targets"] == [R1, R0]
    assert rover(s, R3)["targets"] == [R0]
    assert rover(s, R1)["targets"] == [R0]
    states = rover(s, R1)["states"]
    assert states.index("waiting") < states.index("moving")  # R1 waits for R2 first
    for r in (R1, R2, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]
    rates = heartbeat_rate_hz(tmp_path / "run.mcap")
    assert set(rates) == {R0, R1, R2, R3}, rates
    for r, hz in rates.items():
        assert 0.55 <= hz <= 0.85, (r, rates)  # 1 Hz less 30 %: the loss was there


def graph_when_chosen(log: Path) -> tuple[int, nx.Graph[int]]:
    """The leader the station named by itself, and G as recorded at that moment."""
    latest: nx.Graph[int] = nx.Graph()
    with log.open("rb") as f:
        topics = ["/station/topology", "/station/event"]
        for _, channel, message in make_reader(f).iter_messages(topics=topics):
            data = json.loads(message.data)
            if channel.topic == "/station/topology":
                latest = nx.Graph()
                latest.add_nodes_from(data["nodes"])
                latest.add_edges_from((e["a"], e["b"]) for e in data["edges"])
            elif data["kind"] == "leader" and "--on-leader-lost next" in data["detail"]:
                return int(data["rover_id"]), latest
    raise AssertionError("the station named no leader by itself")


def test_the_leader_powered_off_the_station_names_the_next_one(tmp_path: Path) -> None:
    off = FaultSpec("power_off", rover=R0, trigger=R3, after_driven_s=5.0)
    path = scenario_file.write(tmp_path / "paper-1-leader-off.toml", paper_1(), off)
    rc, s, out = run_demo(
        tmp_path, "paper-1", "--scenario-file", str(path), "--on-leader-lost", "next"
    )
    assert rc == 0, out[-4000:]
    assert s["outcome"] == "gathered"
    chosen, g = graph_when_chosen(tmp_path / "run.mcap")
    assert R0 not in g  # chosen once R0 had left G
    # R3 has driven off toward R0, so R2-R3 is at the edge of range: G is R1-R2 (lowest id on
    # the tie: R1) or R1-R2-R3 (R2, two neighbours); either way the rule on the recorded G.
    assert chosen in (R1, R2) and chosen == next_leader(g)
    assert s["root"] == chosen
    assert rover(s, R0)["lost"] and not rover(s, R0)["arrived"]
    # Every other rover gathers at the new leader -- or, its way there now around the trees,
    # is excluded by the mobility-fault rule (no progress for 30 s), which the station says;
    # none is left behind unreachable or lost.
    others = sorted({R1, R2, R3} - {chosen})
    faulty = [r for r in others if rover(s, r)["faulty"]]
    assert len(faulty) <= 1, s["rovers"]
    for r in others:
        row = rover(s, r)
        assert not row["lost"]
        if r in faulty:
            assert "no progress" in row["fault"] and not row["arrived"], row
        else:
            assert row["arrived"] and row["targets"][-1] == chosen, row
    assert R0 in rover(s, R3)["targets"]  # it had set off for R0 before R0 went dark
    assert s["connectivity_held"] is True
    assert s["collisions"] == 0
    # the operator was told: headless event lines name rovers `name#system id`
    assert re.search(rf"! \S*#{R0} leader lost", out), out[-3000:]
    assert re.search(rf"\S*#{chosen} leader \S*#{R0} lost; --on-leader-lost next: .*most", out)
    # The station's choice is a recorded input of the core: a rerun decides the same.
    rerun = subprocess.run(
        [sys.executable, "-m", "gcs_rv.cli", "replay", str(tmp_path / "run.mcap"), "--rerun"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert rerun.returncode == 0 and "identical" in rerun.stdout, rerun.stdout + rerun.stderr
