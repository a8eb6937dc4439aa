"""A ground station's side of the wire for sitl tests: the real codec both ways."""

from __future__ import annotations

from typing import Any

from gcs_rv.link.codec import PeerCodec
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation


class Wire:
    """Encode as the station (255/190), decode as the rover, and back: real bytes between."""

    def __init__(self, sim: Simulation) -> None:
        d = load_dialect()
        self.sim = sim
        self.gcs = PeerCodec(d, 255, 190, datagram=True)
        self.rover_side = {r: PeerCodec(d, r, 1, datagram=True) for r in sim.rovers}
        self.received: list[Any] = []

    def send(self, system_id: int, msg: Any) -> list[Any]:
        (decoded,) = self.rover_side[system_id].feed(self.gcs.pack(msg))
        replies = self.sim.deliver(system_id, decoded)
        out = []
        for reply in replies:
            out += self.gcs.feed(self.rover_side[system_id].pack(reply))
        self.received += out
        return out

    def drain(self) -> list[Any]:
        """Everything the rovers queued for the station, through the codec."""
        out = []
        for r, rover in self.sim.rovers.items():
            while rover.to_gcs:
                out += self.gcs.feed(self.rover_side[r].pack(rover.to_gcs.popleft()))
        self.received += out
        return out


def texts(messages: list[Any]) -> list[str]:
    """STATUSTEXT messages as whole texts, chunks (same id) joined in order."""
    out: list[str] = []
    chunks: dict[int, list[str]] = {}
    for m in messages:
        if m.get_type() != "STATUSTEXT":
            continue
        if m.id == 0:
            out.append(m.text)
        else:
            if m.id not in chunks:
                chunks[m.id] = []
                out.append("")
            chunks[m.id].append(m.text)
            out[-1] = "".join(chunks[m.id])
    return out
