"""How the station's inputs hang on the link: one handler per type, or the raw lane for lists.

Why this exists: the station and the tick bench must wire `Inbound` to a link the same way.
Every type of INBOUND goes to `Inbound.handle` as a message, except neighbour-list pages when
the raw lane is asked for (a station whose recorder keeps no messages): they come as payloads
to `Inbound.keeper` (see lane.py), and the vehicle clock, which read each page's time_boot_ms
from its message, reads it from the payload, before the station's time is taken for it.
"""

from __future__ import annotations

from collections.abc import Callable

from gcs_rv.link import Link, Received
from gcs_rv.protocol.neighbour_raw import time_boot_ms
from gcs_rv.station.clock import VehicleClock
from gcs_rv.station.inputs import COMPANION, Inbound

LISTS = "GCSRV_NEIGHBOUR_LIST"
INBOUND = (
    LISTS,
    "GCSRV_OBSTACLE_STATE",
    "GCSRV_LINK_STATE",
    "ATTITUDE",
    "VFR_HUD",
)


def wire_inbound(
    link: Link,
    inbound: Inbound,
    now_s: Callable[[], float],
    *,
    raw: bool,
    vehicle_clock: VehicleClock | None = None,
) -> list[Callable[[], None]]:
    """Hang `inbound` on `link` (lists by the raw lane if `raw`); returns the removers. The
    vehicle clock, if any, observes each list's time before the list is taken."""
    removers = []
    if vehicle_clock is not None and not raw:  # first: the handlers below read the clock

        def observe(item: Received) -> None:
            msg = item.msg
            if msg.get_srcComponent() == COMPANION:
                vehicle_clock.observe(msg.time_boot_ms / 1000.0, msg.get_srcSystem())

        removers.append(link.on(LISTS, observe))
    for name in INBOUND:
        if raw and name == LISTS:
            removers.append(link.on_raw(LISTS, _keeper(inbound, now_s, vehicle_clock)))
        else:
            removers.append(link.on(name, lambda item: inbound.handle(item.msg, now_s())))
    return removers


def _keeper(
    inbound: Inbound, now_s: Callable[[], float], vehicle_clock: VehicleClock | None
) -> Callable[[int, int, bytes | bytearray], None]:
    keep = inbound.keeper(now_s)
    if vehicle_clock is None:
        return keep

    def observe_and_keep(src: int, comp: int, payload: bytes | bytearray) -> None:
        if comp == COMPANION:
            vehicle_clock.observe(time_boot_ms(payload) / 1000.0, src)
        keep(src, comp, payload)

    return observe_and_keep
