"""The station says so when its log falls behind or stops: the recorder's health, watched.

Why this exists: the recorder never holds up the run (a slow disk drops records, a full one
stops the writing), so nothing would tell the operator until the summary at the end. The
station's loop runs `watch_recorder` beside the rendezvous; it reads `Recorder.health()` once a
second of wall time and hands a warning to `say` (the station's event log) when the log goes
from good to losing records, and again when the writing stops -- once each, not every second.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from gcs_rv.log.recorder import Recorder, RecorderHealth


def health_warning(before: RecorderHealth | None, now: RecorderHealth) -> str | None:
    """What to tell the operator, if anything, as the health goes from `before` to `now`."""
    if now.ok:
        return None
    if before is None or before.ok or (now.failed and not before.failed):
        return now.text()
    return None


async def watch_recorder(
    recorder: Recorder, say: Callable[[str], None], period_s: float = 1.0
) -> None:
    """Until cancelled: `say(text)` each time `health_warning` has something to say."""
    before: RecorderHealth | None = None
    while True:
        now = recorder.health()
        if (text := health_warning(before, now)) is not None:
            say(text)
        before = now
        await asyncio.sleep(period_s)


__all__ = ["health_warning", "watch_recorder"]
