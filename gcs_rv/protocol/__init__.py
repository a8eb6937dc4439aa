"""The private MAVLink 2 dialect of gcs-rv and its (en|de)coding helpers (sans-IO).

Why this exists: the wire format of our messages is defined once, in `gcsrv.xml`; this package
generates the pymavlink module from it (dialect.py) and converts between plain dataclasses in
SI units (model.py) and the paged wire messages. MAVLINK20 is set here, before anything of
ours imports pymavlink, so every pymavlink module we touch speaks MAVLink 2.
"""

import os

os.environ["MAVLINK20"] = "1"

from gcs_rv.protocol.dialect import load as load_dialect
from gcs_rv.protocol.errors import (
    DialectGenerationError,
    FieldValueError,
    ProtocolError,
)
from gcs_rv.protocol.link_state import (
    LinkStateAssembler,
    decode_link_state_page,
    encode_link_state,
)
from gcs_rv.protocol.model import (
    LinkStateAdvert,
    LinkStateEdge,
    NeighbourEntry,
    NeighbourList,
    ObstacleState,
    RendezvousState,
    RendezvousStatus,
)
from gcs_rv.protocol.neighbour_list import (
    NeighbourColumns,
    NeighbourListAssembler,
    decode_neighbour_page,
    encode_neighbour_list,
)
from gcs_rv.protocol.paging import AssemblyStats
from gcs_rv.protocol.status import (
    decode_obstacle_state,
    decode_rendezvous_status,
    encode_obstacle_state,
    encode_rendezvous_status,
)
from gcs_rv.protocol.validate import validate

__all__ = [
    "AssemblyStats",
    "DialectGenerationError",
    "FieldValueError",
    "LinkStateAdvert",
    "LinkStateAssembler",
    "LinkStateEdge",
    "NeighbourColumns",
    "NeighbourEntry",
    "NeighbourList",
    "NeighbourListAssembler",
    "ObstacleState",
    "ProtocolError",
    "RendezvousState",
    "RendezvousStatus",
    "decode_link_state_page",
    "decode_neighbour_page",
    "decode_obstacle_state",
    "decode_rendezvous_status",
    "encode_link_state",
    "encode_neighbour_list",
    "encode_obstacle_state",
    "encode_rendezvous_status",
    "load_dialect",
    "validate",
]
