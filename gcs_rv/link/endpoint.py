"""Endpoint strings as MAVProxy users write them, parsed into typed values.

Why this exists: every program takes its links on the command line (`udpin:0.0.0.0:14550`,
`udpout:10.0.0.2:14550`, `tcp:127.0.0.1:5760`, `/dev/ttyUSB0:57600`); parsing them once, into
frozen values with typed errors, keeps the transports free of string handling.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class EndpointError(ValueError):
    """An endpoint string that cannot be parsed."""


class EndpointKind(enum.Enum):
    UDP_IN = "udpin"  # bind and listen; answer every peer that writes to us
    UDP_OUT = "udpout"  # send to one remote address (and hear its replies)
    TCP = "tcp"  # connect to a TCP server (SITL's 5760)
    TCP_IN = "tcpin"  # listen for TCP clients
    SERIAL = "serial"


@dataclass(frozen=True, slots=True)
class Endpoint:
    """A parsed endpoint; for SERIAL, host is the device path and port the baud rate."""

    kind: EndpointKind
    host: str
    port: int

    @property
    def is_datagram(self) -> bool:
        return self.kind in (EndpointKind.UDP_IN, EndpointKind.UDP_OUT)

    def __str__(self) -> str:
        if self.kind is EndpointKind.SERIAL:
            return f"{self.host}:{self.port}"
        return f"{self.kind.value}:{self.host}:{self.port}"


def _number(text: str, spec: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise EndpointError(f"{spec!r}: {text!r} is not a number") from None


def _port(text: str, spec: str) -> int:
    port = _number(text, spec)
    if not 0 <= port <= 65535:
        raise EndpointError(f"{spec!r}: port {port} out of range")
    return port


def parse_endpoint(spec: str) -> Endpoint:
    """Parse `udpin:H:P`, `udpout:H:P`, `tcp:H:P`, `tcpin:H:P` or `DEVICE[:BAUD]`."""
    text = spec.strip()
    if text.startswith("/"):
        device, _, baud = text.partition(":")
        rate = _number(baud, spec) if baud else 57600
        if rate <= 0:
            raise EndpointError(f"{spec!r}: baud rate must be positive")
        return Endpoint(EndpointKind.SERIAL, device, rate)
    scheme, sep, rest = text.partition(":")
    host, sep2, port = rest.rpartition(":")
    kinds = {k.value: k for k in EndpointKind if k is not EndpointKind.SERIAL}
    if not sep or not sep2 or scheme not in kinds or not host:
        raise EndpointError(
            f"{spec!r}: expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
            "tcpin:HOST:PORT or /dev/DEVICE:BAUD"
        )
    return Endpoint(kinds[scheme], host.strip("[]"), _port(port, spec))
