"""A real client: MAVProxy switches a simulated rover to GUIDED and arms it.

MAVProxy (PyPI) runs as its own process against one rv-sitl fleet over loopback UDP; its
commands go in on stdin once it has seen the rover; what it prints of the rover's heartbeats
("Mode GUIDED", "ARMED") shows the rover reports both.
"""

from __future__ import annotations

import asyncio
import os
import shutil
import sys
from pathlib import Path

from sitl.engine import Simulation
from sitl.scenario import paper_1
from sitl.service import SitlConfig, run
from tests.link.live import until
from tests.ports import sim_base

MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))
GCS_OFFSET = 950  # MAVProxy's port, in a block of tests/ports.py (outside the kernel's ephemeral
# range, so no rover's own udpout socket can be handed it between the check and MAVProxy's bind)


async def test_mavproxy_guides_and_arms_a_simulated_rover(tmp_path: Path) -> None:
    # MAVProxy is in the dev extra (pyproject.toml), which `make test` installs: missing, this
    # test fails rather than skips, so a CI run cannot pass without it.
    assert MAVPROXY is not None, "mavproxy.py is not beside this Python: pip install -e '.[dev]'"
    port = sim_base(rovers=0, extra=(GCS_OFFSET,)) + GCS_OFFSET
    stop = asyncio.Event()
    sims: list[Simulation] = []

    def keep(sim: Simulation) -> None:
        if not sims:
            sims.append(sim)

    cfg = SitlConfig(paper_1(), gcs=f"udpout:127.0.0.1:{port}", companions=False, speedup=1.0)
    sitl = asyncio.create_task(run(cfg, stop, on_tick=keep))
    proc = await asyncio.create_subprocess_exec(
        MAVPROXY,
        f"--master=udpin:127.0.0.1:{port}",
        "--target-system=2",
        f"--state-basedir={tmp_path}",
        "--logfile=run.tlog",
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        stdin=asyncio.subprocess.PIPE,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
        cwd=tmp_path,
    )
    assert proc.stdin is not None and proc.stdout is not None
    try:
        seen = b""
        async with asyncio.timeout(20):
            while b"Detected vehicle 2:1" not in seen:
                seen += await proc.stdout.readline()
        for line in (b"mode GUIDED\n", b"arm throttle\n"):
            await asyncio.sleep(1.0)
            proc.stdin.write(line)
            await proc.stdin.drain()
        rover = sims[0].rovers[2].autopilot
        await until(lambda: rover.mode == 15 and rover.armed, 10.0)
        async with asyncio.timeout(10):  # MAVProxy prints what the rover's heartbeats say
            while b"Mode GUIDED" not in seen or b"ARMED" not in seen:
                seen += await proc.stdout.readline()
    finally:
        proc.kill()  # MAVProxy ignores SIGTERM while its threads run; its tlog is flushed
        await proc.wait()
        stop.set()
        await sitl
    others = [r.autopilot.mode for i, r in sims[0].rovers.items() if i != 2]
    assert others == [4, 4, 4]  # only the target was touched
    # MAVProxy prints these from the rover's own heartbeats (mode and armed flag changed).
    assert b"Mode GUIDED" in seen and b"ARMED" in seen
    assert b"fence breach" not in seen  # SYS_STATUS health bits as ArduPilot sets them
