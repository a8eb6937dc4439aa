"""Port bases for tests that run a simulator and companions on loopback.

A simulator's ports are laid out from a base (sitl.ports.SimPorts: base+1.., base+299..,
base+300.., base+600..); tests on two xdist workers, and the kernel's own ephemeral ports
(32768-60999 on Linux), must not collide with them. Bases here lie in 20000-31999, split by
worker, and each candidate is checked free (bound and released) before it is handed out.
"""

from __future__ import annotations

import os
import random
import socket

LOW, HIGH, WIDTH = 20000, 32000, 1000


def _free(port: int) -> bool:
    for kind in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                return False
    return True


def sim_base(rovers: int = 4, extra: tuple[int, ...] = ()) -> int:
    """A base whose simulator and companion ports (for rover ids 1..rovers, and base + each
    of `extra`) are all free."""
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)
    slots = (HIGH - LOW) // WIDTH
    mine = [LOW + WIDTH * k for k in range(slots) if k % 2 == worker % 2]
    random.shuffle(mine)
    for base in mine:
        ports = [base + 299, *extra] + [
            base + off + r for r in range(1, rovers + 1) for off in (0, 300, 600)
        ]
        if all(_free(p) for p in ports):
            return base
    raise RuntimeError("no free port base for a simulator")
