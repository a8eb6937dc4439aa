"""SIGTERM stops the station the way Ctrl-C does: its log is finished, not cut off.

Why this exists: `kill`, systemd, a container runtime and `gcs-rv demo`'s own clean-up stop a
program with SIGTERM, whose default is to die on the spot. A station that died so left an
MCAP file without its summary (readable only after `gcs-rv log check` recovers it), and every
record still queued for the writer was lost. `run_stoppable` is `asyncio.run` with a SIGTERM
handler that cancels the main task, as asyncio.run does for SIGINT: the station's `finally`
blocks run (the recorder drains its queue and writes the summary), then KeyboardInterrupt is
raised, so the caller handles both signals in one place.
"""

from __future__ import annotations

import asyncio
import signal
from collections.abc import Coroutine
from typing import Any, TypeVar

T = TypeVar("T")


def run_stoppable(coro: Coroutine[Any, Any, T]) -> T:
    """asyncio.run(coro), stopped cleanly by SIGTERM (KeyboardInterrupt once it has)."""

    async def main() -> T:
        loop = asyncio.get_running_loop()
        task = asyncio.current_task()
        assert task is not None
        terminated = False

        def on_term() -> None:
            nonlocal terminated
            terminated = True
            task.cancel()

        loop.add_signal_handler(signal.SIGTERM, on_term)
        try:
            return await coro
        except asyncio.CancelledError:
            if terminated:
                raise KeyboardInterrupt from None
            raise
        finally:
            loop.remove_signal_handler(signal.SIGTERM)

    return asyncio.run(main())
