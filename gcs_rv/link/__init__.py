"""Asyncio MAVLink transport: endpoints, per-peer codec, vehicle registry, commands.

Why this exists: every program of gcs-rv talks MAVLink to many peers at once; this package
is the one way it does so. The sans-IO parts (codec.py, registry.py, commands.py,
signing.py, endpoint.py, outbound.py) hold the logic and take time as an argument;
transport.py owns the sockets; connection.py joins them on one asyncio loop.
"""

import gcs_rv.protocol  # noqa: F401  (sets MAVLINK20=1 before anything imports pymavlink)
from gcs_rv.link.codec import PeerCodec, PeerCounters
from gcs_rv.link.commands import (
    CommandAck,
    CommandError,
    CommandInFlightError,
    CommandRejectedError,
    CommandRequest,
    CommandTimeoutError,
    CommandTracker,
    MavResult,
)
from gcs_rv.link.conflicts import SourceConflict
from gcs_rv.link.connection import Link, LinkConfig, Received
from gcs_rv.link.endpoint import Endpoint, EndpointError, EndpointKind, parse_endpoint
from gcs_rv.link.modes import UnknownModeError, rover_mode_number, rover_modes
from gcs_rv.link.outbound import Identity, TargetError, VelocityFrame
from gcs_rv.link.registry import (
    LinkQuality,
    RegistryEvent,
    VehicleAppeared,
    VehicleBack,
    VehicleLost,
    VehicleRegistry,
    VehicleState,
)
from gcs_rv.link.signing import SigningConfig, SigningKeyError
from gcs_rv.link.subscription import Subscription
from gcs_rv.link.transport import LinkOpenError

__all__ = [
    "CommandAck",
    "CommandError",
    "CommandInFlightError",
    "CommandRejectedError",
    "CommandRequest",
    "CommandTimeoutError",
    "CommandTracker",
    "Endpoint",
    "EndpointError",
    "EndpointKind",
    "Identity",
    "Link",
    "LinkConfig",
    "LinkOpenError",
    "LinkQuality",
    "MavResult",
    "PeerCodec",
    "PeerCounters",
    "Received",
    "RegistryEvent",
    "SigningConfig",
    "SigningKeyError",
    "SourceConflict",
    "Subscription",
    "TargetError",
    "UnknownModeError",
    "VehicleAppeared",
    "VehicleBack",
    "VehicleLost",
    "VehicleRegistry",
    "VehicleState",
    "VelocityFrame",
    "parse_endpoint",
    "rover_mode_number",
    "rover_modes",
]
