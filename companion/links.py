"""Keeping a MAVLink link open: reopen when it cannot be opened or when it breaks.

Why this exists: a companion runs for hours beside hardware that comes and goes: the flight
controller's USB serial device disappears when it reboots, a TCP endpoint refuses until
its server is up, the ground station restarts. `keep_link` owns one `Link` at a time: it opens
it, installs the handlers, publishes it in a `LinkHolder` (None while down, so senders skip
rather than wait), watches it, and on failure closes it and tries again after a backoff
(0.5 s doubling to 5 s, wall time: hardware does not speed up). A UDP endpoint has no
connection to lose; it is reopened only if it could not be bound. That the peer is silent is
a different matter, shown in the companion's state (`LinkHolder.heard`).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from gcs_rv.link import Link, LinkConfig, LinkOpenError

log = logging.getLogger("rv-companion")

FIRST_BACKOFF_S = 0.5
MAX_BACKOFF_S = 5.0


class LinkHolder:
    """The current link of one endpoint, or None while it is down."""

    def __init__(self) -> None:
        self.link: Link | None = None
        self.opened = 0  # how many times it was (re)opened

    def heard(self, system_id: int) -> bool:
        """Has a vehicle of this system id sent a heartbeat recently on the current link?"""
        link = self.link
        if link is None:
            return False
        state = link.registry.get((system_id, 1))
        return state is not None and not state.lost


def _broken(link: Link) -> bool:
    """A stream or serial link whose only peer went away (the device or server is gone)."""
    return not link.endpoint.is_datagram and not link.peers()


async def keep_link(
    config: LinkConfig,
    holder: LinkHolder,
    install: Callable[[Link], None],
    speedup: float = 1.0,
    *,
    poll_s: float = 0.25,
) -> None:
    """Keep `config`'s link open until cancelled; see the module docstring."""
    backoff = FIRST_BACKOFF_S
    while True:
        try:
            async with Link.open(config) as link:
                install(link)
                holder.link = link
                holder.opened += 1
                backoff = FIRST_BACKOFF_S
                # polls plain state: the link has no event for its last peer going away
                while not _broken(link):  # noqa: ASYNC110
                    await asyncio.sleep(poll_s / speedup)
                log.warning("%s: link lost; reopening", config.endpoint)
        except (LinkOpenError, OSError) as exc:
            log.warning("%s: %s; retrying in %.1f s", config.endpoint, exc, backoff)
        finally:
            holder.link = None
        await asyncio.sleep(backoff)
        backoff = min(backoff * 2, MAX_BACKOFF_S)
