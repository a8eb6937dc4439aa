"""The station is told when its log loses records or stops: a real Recorder on a disk that
stalls, then on one that fills, watched as the station's loop watches it."""

from __future__ import annotations

import asyncio
import time

from gcs_rv.log import open_recorder
from gcs_rv.log.recorder import RecorderHealth
from gcs_rv.log.watch import health_warning, watch_recorder
from tests.log.test_recorder import FullDisk, SlowDisk

OK = RecorderHealth(10, 0, 0, None, False)
BEHIND = RecorderHealth(10, 5, 50, "queue full: the disk does not keep up", False)
STOPPED = RecorderHealth(10, 9, 0, "OSError: No space left on device", True)


def test_each_turn_for_the_worse_is_said_once() -> None:
    assert health_warning(None, OK) is None and health_warning(OK, OK) is None
    assert health_warning(OK, BEHIND) == BEHIND.text()
    assert health_warning(None, BEHIND) == BEHIND.text()
    assert health_warning(BEHIND, BEHIND) is None  # not every second
    assert health_warning(BEHIND, STOPPED) == STOPPED.text()
    assert health_warning(STOPPED, STOPPED) is None


async def test_a_full_disk_is_said_while_the_run_goes_on() -> None:
    disk = FullDisk(room=30_000)
    rec = open_recorder(disk, metadata={}, attachments={}, flush_period_s=0.02)
    said: list[str] = []
    watcher = asyncio.create_task(watch_recorder(rec, said.append, period_s=0.02))
    try:
        frame = {"t_s": 0.0, "rovers": [{"id": i, "x_m": i, "y_m": 0.0} for i in range(1, 30)]}
        deadline = time.monotonic() + 5.0
        i = 0
        while not said and time.monotonic() < deadline:
            for _ in range(100):
                rec.truth(i * 0.1, frame | {"t_s": i * 0.1})
                i += 1
            await asyncio.sleep(0.01)  # the loop goes on: the watcher runs beside it
        await asyncio.sleep(0.1)
    finally:
        watcher.cancel()
        rec.close()
    assert len(said) == 1, said
    assert said[0].startswith("log writing stopped") and "No space left" in said[0]


async def test_a_stalled_disk_is_said_once_records_are_lost() -> None:
    disk = SlowDisk()
    rec = open_recorder(disk, metadata={}, attachments={}, queue_size=20, flush_period_s=0.02)
    said: list[str] = []
    disk.blocking = True
    watcher = asyncio.create_task(watch_recorder(rec, said.append, period_s=0.02))
    try:
        rec.core_input(0.0, "step", {})
        for _ in range(200):  # up to 2 s
            if disk.blocked:
                break
            await asyncio.sleep(0.01)
        assert disk.blocked  # the writer thread is stuck in a write
        await asyncio.sleep(0.05)
        assert said == []  # nothing lost yet: nothing to say
        for k in range(200):
            rec.core_input(k * 0.01, "step", {})
        await asyncio.sleep(0.1)
        assert len(said) == 1 and said[0].startswith("log behind (disk slow?)"), said
    finally:
        watcher.cancel()
        disk.blocking = False
        disk.release.set()
        rec.close()
