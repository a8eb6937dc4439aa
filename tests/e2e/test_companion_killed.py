"""A companion killed mid-run (issue 6): its rover is lost, the rest still gather.

`gcs-rv demo --headless` runs `paper-1` as separate processes. Once the station has started
the fleet, the companion process of R2 (system id 3, the child R1 waits for) is killed with
SIGKILL, as a crashed companion computer would die. The station stops hearing R2's neighbour
lists, so R2 leaves the graph and is lost; R1 no longer has a child to wait for and drives on to
R0, and R3 arrives as before.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.e2e.demo import demo_command, rover

R0, R1, R2, R3 = 1, 2, 3, 4
pytestmark = pytest.mark.xdist_group("fleet")


def companion_of(parent_pid: int, system_id: int) -> int | None:
    """The pid of the demo's companion child that hosts exactly this rover."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            args = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid != parent_pid or b"companion.cli" not in args:
            continue
        i = args.index(b"--rovers")
        if args[i + 1] == str(system_id).encode():
            return int(entry.name)
    return None


def test_a_killed_companion_loses_its_rover_and_the_rest_gather(tmp_path: Path) -> None:
    summary_path = tmp_path / "summary.json"
    cmd = demo_command(tmp_path, "paper-1", "--verbose")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    demo = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    lines: list[str] = []
    killed_at: float | None = None
    try:
        assert demo.stdout is not None
        deadline = time.monotonic() + 240.0
        for line in demo.stdout:
            lines.append(line)
            if time.monotonic() > deadline:
                break
            if killed_at is None and line.startswith("started "):
                time.sleep(1.0)  # 20 s of simulated time: R1 waits for R2, which is on its way
                pid = companion_of(demo.pid, R2)
                assert pid is not None, "no companion process for R2"
                os.kill(pid, signal.SIGKILL)
                killed_at = time.monotonic()
        demo.wait(30)
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait()
    out = "".join(lines)
    assert killed_at is not None, out[-3000:]
    assert demo.returncode == 0, out[-3000:]
    s = json.loads(summary_path.read_text())
    assert s["outcome"] == "gathered"
    r2 = rover(s, R2)
    assert r2["lost"] and not r2["arrived"]
    assert r2["targets"] == [R1]  # it had set off toward R1 before it was lost
    r1 = rover(s, R1)
    assert r1["targets"] == [R0]
    assert r1["states"].index("waiting") < r1["states"].index("moving")  # waited, then went on
    for r in (R1, R3):
        assert rover(s, r)["arrived"] and not rover(s, r)["faulty"]
    assert s["collisions"] == 0
    # the operator was told, by the simulator's name and the system id
    assert any("R2#3" in ln and "lost" in ln for ln in lines), out[-3000:]
