"""Endpoint strings as MAVProxy users write them."""

from __future__ import annotations

import pytest

from gcs_rv.link import Endpoint, EndpointError, EndpointKind, parse_endpoint


@pytest.mark.parametrize(
    ("spec", "want"),
    [
        ("udpin:0.0.0.0:14550", Endpoint(EndpointKind.UDP_IN, "0.0.0.0", 14550)),
        ("udpout:10.0.0.2:14551", Endpoint(EndpointKind.UDP_OUT, "10.0.0.2", 14551)),
        ("tcp:127.0.0.1:5760", Endpoint(EndpointKind.TCP, "127.0.0.1", 5760)),
        ("tcpin:0.0.0.0:5760", Endpoint(EndpointKind.TCP_IN, "0.0.0.0", 5760)),
        ("/dev/ttyUSB0:57600", Endpoint(EndpointKind.SERIAL, "/dev/ttyUSB0", 57600)),
        ("/dev/ttyACM0", Endpoint(EndpointKind.SERIAL, "/dev/ttyACM0", 57600)),
        ("udpin:[::1]:14550", Endpoint(EndpointKind.UDP_IN, "::1", 14550)),
    ],
)
def test_parses(spec: str, want: Endpoint) -> None:
    assert parse_endpoint(spec) == want
    assert parse_endpoint(str(want)) == want


@pytest.mark.parametrize(
    "spec", ["udp:1.2.3.4:5", "udpin:14550", "tcp:host:port", "tcp:h:70000", "", "udpout::5"]
)
def test_rejects(spec: str) -> None:
    with pytest.raises(EndpointError):
        parse_endpoint(spec)
