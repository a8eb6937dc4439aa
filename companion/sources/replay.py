"""The `replay:FILE.mcap` scan source: sweeps recorded earlier with `--record`.

Why this exists: to run the companion, or a new estimator or threshold, on the sweeps of a
real run. The file is read once, in a thread (it is blocking I/O), then the sweeps of this
rover are handed out at the pace they were recorded (log-time gaps divided by the speedup),
each with its yaw and ranges as recorded. The source ends when the recording does.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncGenerator
from pathlib import Path

from companion.record import read_sweeps
from companion.sweep import Sweep


def _load(path: Path, rover_id: int) -> list[tuple[int, Sweep]]:
    with path.open("rb") as stream:
        return list(read_sweeps(stream, rover_id))


class ReplaySource:
    def __init__(self, path: Path, rover_id: int, speedup: float = 1.0) -> None:
        self.path, self.rover_id, self.speedup = path, rover_id, speedup

    async def sweeps(self) -> AsyncGenerator[Sweep, None]:
        recorded = await asyncio.to_thread(_load, self.path, self.rover_id)
        previous_ns: int | None = None
        for log_time_ns, sweep in recorded:
            if previous_ns is not None:
                await asyncio.sleep(max(log_time_ns - previous_ns, 0) / 1e9 / self.speedup)
            previous_ns = log_time_ns
            yield sweep
