"""The simulator's ground truth, for display, logs and the summary only (never for control).

rv-sitl sends one JSON datagram per truth frame (positions, headings, powered flags,
collisions, path lengths, radio links up). This listener keeps the latest frame and checks the
paper's Proposition 1 on every frame: the graph of true links among the powered rovers that
the station has not excluded as faulty is connected.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from gcs_rv.link.endpoint import parse_endpoint


@dataclass(slots=True)
class TruthState:
    frame: dict[str, Any] | None = None
    frames: int = 0
    malformed: int = 0
    checked: int = 0
    disconnected_at_s: list[float] = field(default_factory=list)

    @property
    def connectivity_held(self) -> bool | None:
        return None if self.checked == 0 else not self.disconnected_at_s

    def positions(self) -> dict[int, tuple[float, float]]:
        if self.frame is None:
            return {}
        return {int(r["id"]): (float(r["x_m"]), float(r["y_m"])) for r in self.frame["rovers"]}

    def names(self) -> dict[int, str]:
        """The simulator's names of the rovers, by system id."""
        if self.frame is None:
            return {}
        return {int(r["id"]): str(r.get("name") or "") for r in self.frame["rovers"]}

    def rover(self, system_id: int) -> dict[str, Any] | None:
        if self.frame is None:
            return None
        return next((r for r in self.frame["rovers"] if int(r["id"]) == system_id), None)


class TruthListener(asyncio.DatagramProtocol):
    """Receives truth frames; `check` says which rovers count for connectivity right now."""

    def __init__(
        self,
        state: TruthState,
        excluded: Callable[[], set[int]],
        active: Callable[[], bool],
        on_frame: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self.state, self._excluded, self._active = state, excluded, active
        self._on_frame = on_frame

    def datagram_received(self, data: bytes, addr: tuple[str | Any, int]) -> None:
        try:
            frame = json.loads(data)
            rovers = frame["rovers"]
            links = [(int(lk["a"]), int(lk["b"])) for lk in frame["links"]]
            powered = {int(r["id"]) for r in rovers if r["powered"]}
            t_s = float(frame["t_s"])
        except (ValueError, KeyError, TypeError):
            self.state.malformed += 1
            return
        self.state.frame = frame
        self.state.frames += 1
        if self._on_frame is not None:
            self._on_frame(frame)
        if not self._active():
            return
        nodes = powered - self._excluded()
        g: nx.Graph[int] = nx.Graph()
        g.add_nodes_from(nodes)
        g.add_edges_from((a, b) for a, b in links if a in nodes and b in nodes)
        self.state.checked += 1
        if len(nodes) > 1 and not nx.is_connected(g):
            self.state.disconnected_at_s.append(t_s)


async def listen(
    endpoint: str,
    state: TruthState,
    excluded: Callable[[], set[int]],
    active: Callable[[], bool],
    on_frame: Callable[[dict[str, Any]], None] | None = None,
) -> asyncio.DatagramTransport:
    ep = parse_endpoint(endpoint)
    loop = asyncio.get_running_loop()
    transport, _ = await loop.create_datagram_endpoint(
        lambda: TruthListener(state, excluded, active, on_frame), local_addr=(ep.host, ep.port)
    )
    return transport
