"""Bounded queues from the link to its consumers.

Why this exists: the link decodes in the transport's callback and must never wait for a slow
consumer. Each subscription is a bounded queue: when it is full the oldest item is dropped
and counted, so a stalled consumer loses its own backlog and delays nobody. Registered at
creation (not at first iteration), so nothing sent after `subscribe` returns is missed;
closing it (or leaving its `with` block) unregisters it.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Generic, Self, TypeVar

T = TypeVar("T")


class Subscription(Generic[T]):
    def __init__(self, maxsize: int, on_close: Callable[[Subscription[T]], None]) -> None:
        self._queue: asyncio.Queue[T] = asyncio.Queue(maxsize)
        self._on_close = on_close
        self.dropped = 0

    def put(self, item: T) -> None:
        q = self._queue
        if q.full():
            q.get_nowait()
            self.dropped += 1
        q.put_nowait(item)

    async def get(self, timeout_s: float | None = None) -> T:
        """The next item; raises TimeoutError after timeout_s."""
        async with asyncio.timeout(timeout_s):
            return await self._queue.get()

    def get_nowait(self) -> T | None:
        return None if self._queue.empty() else self._queue.get_nowait()

    def __len__(self) -> int:
        return self._queue.qsize()

    def close(self) -> None:
        self._on_close(self)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __aiter__(self) -> Self:
        return self

    async def __anext__(self) -> T:
        return await self._queue.get()
