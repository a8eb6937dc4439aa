"""Hostile input for the security tests: wire frames that pass (or nearly pass) the codec.

`raw_page` builds a GCSRV_NEIGHBOUR_LIST page field by field, bypassing the encoder's checks,
so a test can send what a buggy or hostile companion could: a rover listing itself, system
id 0 or 255, an RSSI of +100 dBm, a page count that lies. `Bench` is the station's decode
path with no socket: a real Link's transport callback (per-peer codec, registry, source
checks, dispatch) and a real Station's inputs and tick, on a fake clock.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from gcs_rv import protocol as p
from gcs_rv.link import Link, LinkConfig, PeerCodec
from gcs_rv.link.transport import Transport
from gcs_rv.station.recording import NullRecorder
from gcs_rv.station.station import Station, StationConfig

COMPANION = 191
UP_RSSI_CDBM = -5000  # -50 dBm: well above the field profile's neighbour threshold


def dialect() -> Any:
    return p.load_dialect()


def raw_page(
    rover_id: int,
    neighbours: Sequence[tuple[int, int, int]],  # (system id, bearing cdeg, rssi cdBm)
    *,
    list_seq: int = 0,
    page: int = 0,
    page_count: int = 1,
    t_ms: int = 0,
    count: int | None = None,
) -> Any:
    """One neighbour-list page exactly as given (up to 30 entries), no check applied."""
    pad = 30 - len(neighbours)
    return dialect().MAVLink_gcsrv_neighbour_list_message(
        time_boot_ms=t_ms,
        list_seq=list_seq,
        rover_id=rover_id,
        page=page,
        page_count=page_count,
        count=len(neighbours) if count is None else count,
        neighbour_id=[n[0] for n in neighbours] + [0] * pad,
        bearing=[n[1] for n in neighbours] + [0] * pad,
        rssi=[n[2] for n in neighbours] + [0] * pad,
        distance=[0xFFFF] * 30,
        quality=[90] * len(neighbours) + [0] * pad,
        yaw=0x7FFF,
    )


def sender(system_id: int, component_id: int = COMPANION) -> PeerCodec:
    return PeerCodec(dialect(), system_id, component_id, datagram=True)


class CoreInputs(NullRecorder):
    """What reached the core, as the station records it: (kind, payload) in order."""

    def __init__(self) -> None:
        self.seen: list[tuple[str, dict[str, Any]]] = []

    def core_input(self, t_s: float, kind: str, payload: dict[str, Any]) -> None:
        self.seen.append((kind, payload))

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [p for k, p in self.seen if k == kind]


class Bench:
    """A real `Link` whose transport callback is fed by hand (no socket) and a real
    `Station` on it, on a fake clock; use inside a running loop: `async with bench:`."""

    def __init__(self, config: StationConfig | None = None) -> None:
        self.t_s = 0.0
        self.link = Link(LinkConfig("udpin:127.0.0.1:0"), lambda: self.t_s, time.time)
        self.link._transport = Transport(datagram=True, write_limit_bytes=1 << 16)
        self.inputs = CoreInputs()
        self.station = Station(
            self.link, config or StationConfig(), clock=lambda: self.t_s, recorder=self.inputs
        )

    async def __aenter__(self) -> Bench:
        await self.station.__aenter__()  # the station's handlers on the link
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.station.__aexit__(*exc)

    def datagram(self, peer: object, data: bytes) -> None:
        self.link.on_data(peer, data)

    def step(self) -> None:
        self.station.tick()

    def edges(self) -> set[tuple[int, int]]:
        graph = self.station.controller.topology.graph
        return {(min(a, b), max(a, b)) for a, b in graph.edges}

    def rejected_by_reason(self) -> dict[str, int]:
        total: dict[str, int] = {}
        for counters in self.link.peer_counters().values():
            for reason, n in counters.rejected_by_reason().items():
                total[reason] = total.get(reason, 0) + n
        return total


def raw_advert(origin: int, edges: Sequence[tuple[int, float]], *, seq: int = 1) -> Any:
    """One link-state page exactly as given (up to 49 edges), no check applied."""
    pad = 49 - len(edges)
    return dialect().MAVLink_gcsrv_link_state_message(
        seq=seq,
        age=0,
        origin=origin,
        page=0,
        page_count=1,
        count=len(edges),
        neighbour_id=[e[0] for e in edges] + [0] * pad,
        weight=[e[1] for e in edges] + [0.0] * pad,
    )
