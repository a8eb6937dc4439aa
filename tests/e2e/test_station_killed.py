"""The ground station killed with SIGKILL mid-run (issue 9), then started again.

The test owns the fleet (rv-sitl and the companions, as `gcs-rv demo` starts them) so that it
outlives the station, and watches the simulator's ground truth itself (relaying it on to the
station of the moment). A first `gcs-rv run` starts paper-1 and is SIGKILLed while R2 and R3
are driving. From ground truth: every rover stops within its GUIDED timeout (3 s simulated
after the last setpoint: no later than 3 s after the kill, plus the 0.2 s it takes to brake
from S_m; the kill is timed between the last truth frame before it and the first after), still
in GUIDED -- and not before about 3 s, so it is the timeout that stopped it.
The station's MCAP file has no footer; `gcs-rv log check` recovers it to within one second of
the kill (the last truth frame it holds against the simulator's time at the kill). A second
`gcs-rv run` against the same simulator and companions picks the fleet up and finishes the
rendezvous: gathered, everyone at R0, the graph connected throughout.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from tests.e2e.fleet import fleet, station_command

R0, R1, R2, R3 = 1, 2, 3, 4
ROVERS = [R0, R1, R2, R3]
SPEEDUP = 10.0  # the GUIDED timeout (3 s) is then 0.3 s of wall time: a hiccup of the
# station (a log chunk written, a collection) must not stop the fleet before the kill
GUIDED = 15
TIMEOUT_S = 3.0  # GUID_TIMEOUT
BRAKE_S = 0.2 + 0.1  # 0.2 m/s at 1 m/s^2, and a truth frame (10 Hz)
UNDER_WAY_S = 5.0  # simulated seconds of driving before the kill
pytestmark = pytest.mark.xdist_group("fleet")


def gcs(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "gcs_rv.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)


def last_truth_t_s(log: Path) -> float:
    last = -1.0
    with log.open("rb") as f:
        for _, _, message in make_reader(f).iter_messages(topics=["/truth/frame"]):
            last = max(last, float(json.loads(message.data)["t_s"]))
    return last


def test_a_killed_station_stops_the_fleet_by_timeout_and_a_new_one_finishes(
    tmp_path: Path,
) -> None:
    deadline = time.monotonic() + 200.0
    first_log, second_log = tmp_path / "first.mcap", tmp_path / "second.mcap"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    with fleet(tmp_path, "paper-1", ROVERS, SPEEDUP, deadline) as (ports, truth):
        first = subprocess.Popen(
            station_command(ports, SPEEDUP, first_log, tmp_path / "first.json"),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        lines: list[str] = []
        try:
            assert first.stdout is not None
            for line in first.stdout:
                lines.append(line)
                if line.startswith("started ") or time.monotonic() > deadline:
                    break
            assert any(ln.startswith("started 4 rovers") for ln in lines), "".join(lines)
            # Kill once R2 (toward R1) and R3 (toward R0) have driven for UNDER_WAY_S of
            # simulated time and the latest frame still shows both driving: the kill must
            # catch them under way. (A fixed wall-time sleep after they first moved let a
            # quiet machine's run reach a frame with every rover at rest.)
            driving_since: float | None = None
            at_kill = None
            while time.monotonic() < deadline:
                last = truth.latest()
                if last is not None and min(last.speed_m_s[R2], last.speed_m_s[R3]) > 0.15:
                    driving_since = last.t_s if driving_since is None else driving_since
                    if last.t_s - driving_since >= UNDER_WAY_S:
                        at_kill = last
                        break
                time.sleep(0.01)
            first.send_signal(signal.SIGKILL)
            killed_wall_s = time.monotonic()
            first.wait(10)
        finally:
            if first.poll() is None:
                first.kill()
                first.wait()
        assert at_kill is not None
        t_kill = at_kill.t_s  # a lower bound of the simulator's time at the kill
        moving = {r for r, v in at_kill.speed_m_s.items() if v > 0.1}
        assert {R2, R3} <= moving, at_kill  # the kill caught them driving

        truth.wait_until(t_kill + TIMEOUT_S + 3.0, 30.0)
        after = [f for f in truth.snapshot() if f.t_s >= t_kill]
        # the first frame to arrive after the kill was sent after it: an upper bound
        t_kill_hi = next(f.t_s for f in after if f.wall_s > killed_wall_s)
        delays: dict[int, float] = {}
        for r in ROVERS:
            still = [f.t_s for f in after if f.speed_m_s[r] <= 1e-3]
            stopped = next(
                t for t in still if all(f.speed_m_s[r] <= 1e-3 for f in after if f.t_s >= t)
            )
            delays[r] = round(stopped - t_kill, 2)
            assert stopped <= t_kill_hi + TIMEOUT_S + BRAKE_S, (r, stopped - t_kill_hi)
            assert all(f.mode[r] == GUIDED for f in after), r  # the timeout, not a HOLD
            if r in moving:  # it drove on its last setpoint until the timeout
                assert stopped >= t_kill + TIMEOUT_S - 1.0, (r, stopped - t_kill)
        window = t_kill_hi - t_kill
        print(f"stopped (simulated s after the kill, +0 to +{window:.2f}): {delays}")

        # A new station against the same running fleet (started first: the checks below
        # take a few seconds of the machine, not of the rendezvous).
        second_out = tmp_path / "second.out"
        with second_out.open("w") as out_file:
            second = subprocess.Popen(
                station_command(ports, SPEEDUP, second_log, tmp_path / "second.json"),
                stdout=out_file,
                stderr=subprocess.STDOUT,
                env=env,
            )
            try:
                # The recording: cut off, recovered to within a second (wall) of the kill.
                checked = gcs("log", "check", str(first_log))
                assert checked.returncode == 1, checked.stdout + checked.stderr  # truncated
                recovered = first_log.with_name("first.recovered.mcap")
                assert recovered.exists() and "recovered:" in checked.stdout
                assert gcs("log", "check", str(recovered)).returncode == 0  # complete now
                kept = last_truth_t_s(recovered)  # recorded as each frame came
                kept_wall_s = next(f.wall_s for f in truth.snapshot() if f.t_s >= kept)
                assert killed_wall_s - kept_wall_s <= 1.0, (t_kill, kept)
                second.wait(max(deadline - time.monotonic(), 1.0))
            finally:
                if second.poll() is None:
                    second.kill()
                    second.wait()
    out = second_out.read_text()
    assert second.returncode == 0, out[-4000:]
    s = json.loads((tmp_path / "second.json").read_text())
    assert s["outcome"] == "gathered" and s["root"] == R0
    assert s["connectivity_held"] is True and s["collisions"] == 0
    for r in (R1, R2, R3):
        row = s["rovers"][str(r)]
        assert row["arrived"] and not row["faulty"] and not row["lost"], (r, row)
        assert row["targets"][-1] == R0
