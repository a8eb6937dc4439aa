"""A companion killed mid-run and started again (issue 9): its rover is lost, rejoins the
graph and the tree, and the run gathers with it.

`gcs-rv demo --headless` runs `paper-1`. Once the station has started the fleet, the companion
process of R3 (system id 4, on its way straight to R0) is killed with SIGKILL and at once
started again with the same command line, as a companion computer's service manager would
restart it. The restart takes seconds of wall time, tens of simulated seconds: the station
declares R3 lost, and its autopilot stops (no more setpoints). Then R3's neighbour lists come
back: R3 rejoins G and the tree (the recording's /station/topology and /station/tree hold it
again), drives on to R0 and arrives; R2 and R1 do as the paper says (R2 to R1, then both to
R0).

Why R3: R0 never moves, so R3 still senses it when its companion is back, whatever the
restart costs. (A lost child is not waited for -- it may never come back -- so R2's parent R1
drives on while R2 is silent, and R2, restarted 50 simulated seconds later, can find itself
out of everyone's range: a rover that is lost may stay lost.)
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from tests.e2e.demo import demo_command, rover
from tests.e2e.test_companion_killed import companion_of

R0, R1, R2, R3 = 1, 2, 3, 4
pytestmark = pytest.mark.xdist_group("fleet")


def cmdline(pid: int) -> list[str]:
    return [a.decode() for a in Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0") if a]


def rejoined_after(log: Path, rover_id: int, lost_t_s: float) -> tuple[bool, bool]:
    """(back in G, back in the tree) after `lost_t_s`, from the recording."""
    in_g = in_tree = False
    with log.open("rb") as f:
        topics = ["/station/topology", "/station/tree"]
        for _, channel, message in make_reader(f).iter_messages(topics=topics):
            if message.log_time / 1e9 <= lost_t_s:
                continue
            data = json.loads(message.data)
            if channel.topic == "/station/topology":
                in_g |= rover_id in data["nodes"]
            else:
                in_tree |= any(p["rover"] == rover_id for p in data["parent"])
    return in_g, in_tree


def lost_at_s(log: Path, rover_id: int) -> float:
    with log.open("rb") as f:
        for _, _, message in make_reader(f).iter_messages(topics=["/station/event"]):
            e = json.loads(message.data)
            if e["kind"] == "rover_lost" and e["rover_id"] == rover_id:
                return float(message.log_time) / 1e9
    raise AssertionError(f"rover {rover_id} was never lost")


def test_a_restarted_companion_brings_its_rover_back_into_the_rendezvous(
    tmp_path: Path,
) -> None:
    summary_path = tmp_path / "summary.json"
    cmd = demo_command(tmp_path, "paper-1", "--verbose")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    demo = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    lines: list[str] = []
    restarted: subprocess.Popen[bytes] | None = None
    restarted_log = (tmp_path / "restarted-companion.log").open("wb")
    try:
        assert demo.stdout is not None
        deadline = time.monotonic() + 240.0
        for line in demo.stdout:
            lines.append(line)
            if time.monotonic() > deadline:
                break
            if restarted is None and line.startswith("started "):
                time.sleep(0.5)  # 10 s of simulated time: R3 on its way to R0
                pid = companion_of(demo.pid, R3)
                assert pid is not None, "no companion process for R3"
                again = cmdline(pid)
                os.kill(pid, signal.SIGKILL)
                restarted = subprocess.Popen(
                    again, stdout=restarted_log, stderr=subprocess.STDOUT, env=env
                )
        demo.wait(30)
    finally:
        for proc in (demo, restarted):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        restarted_log.close()
    out = "".join(lines)
    assert restarted is not None, out[-3000:]
    assert demo.returncode == 0, out[-3000:]
    s = json.loads(summary_path.read_text())
    assert s["outcome"] == "gathered" and s["root"] == R0
    r3 = rover(s, R3)
    assert r3["arrived"] and not r3["faulty"] and not r3["lost"], r3
    lost = r3["states"].index("lost")  # it was lost ...
    assert r3["states"][lost + 1 :][-1] == "arrived"  # ... and came back to arrive
    assert r3["targets"] == [R0]
    log = tmp_path / "run.mcap"
    assert rejoined_after(log, R3, lost_at_s(log, R3)) == (True, True)
    r2 = rover(s, R2)["targets"]
    assert r2[0] == R1 and r2[-1] == R0  # R2 to R1 first, then on to R0
    r1 = rover(s, R1)
    # R1 sets off for R0 and ends there (R3, held mid-way while it was lost, can be R1's
    # parent for a while once it clears the trees: a retarget, not a change of outcome)
    assert r1["targets"][0] == R0 and r1["targets"][-1] == R0
    assert r1["states"].index("waiting") < r1["states"].index("moving")
    for r in (R1, R2):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]
    assert s["collisions"] == 0
    assert s["connectivity_held"] is True
    assert any(f"#{R3} rover lost" in ln for ln in lines), out[-3000:]
    assert any(f"#{R3} rover joined" in ln for ln in lines), out[-3000:]
