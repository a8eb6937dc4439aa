"""Running `gcs-rv demo --headless` as a user would, for the end-to-end tests."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from tests.ports import sim_base


def ports() -> tuple[int, int]:
    """A free station port (and +1 for truth) and a free simulator base."""
    base = sim_base()
    return base + 950, base  # inside the base's own block: nothing else uses +950, +951


def demo_command(tmp: Path, scenario: str, *extra: str, speedup: float = 20.0) -> list[str]:
    """`gcs-rv demo --headless` on free ports, its summary, log and children's output in tmp."""
    port, base = ports()
    return [
        sys.executable,
        "-m",
        "gcs_rv.cli",
        "demo",
        "--scenario",
        scenario,
        "--headless",
        "--speedup",
        str(speedup),
        "--port",
        str(port),
        "--base-port",
        str(base),
        "--summary-json",
        str(tmp / "summary.json"),
        "--log",
        str(tmp / "run.mcap"),
        "--log-dir",
        str(tmp / "children"),
        *extra,
    ]


def run_demo(
    tmp: Path, scenario: str, *extra: str, speedup: float = 20.0, timeout_s: float = 240.0
) -> tuple[int, dict[str, Any], str]:
    """(exit code, summary, output) of one headless demo run."""
    cmd = demo_command(tmp, scenario, *extra, speedup=speedup)
    summary = tmp / "summary.json"
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
    result = json.loads(summary.read_text()) if summary.exists() else {}
    return out.returncode, result, out.stdout + out.stderr


def rover(summary: dict[str, Any], system_id: int) -> dict[str, Any]:
    row: dict[str, Any] = summary["rovers"][str(system_id)]
    return row


def assert_gathered(
    rc: int, summary: dict[str, Any], out: str, root: int, max_speed_m_s: float
) -> None:
    """What every scenario must show: exit 0, gathered at `root`, the true graph connected
    throughout, no collision, and a fastest command above 0 and at most S_m."""
    assert rc == 0, out[-4000:]
    assert summary["outcome"] == "gathered"
    assert summary["root"] == root
    assert summary["connectivity_held"] is True
    assert summary["collisions"] == 0
    speed = summary["max_commanded_speed_m_s"]
    assert isinstance(speed, float) and 0.0 < speed <= max_speed_m_s + 1e-6
