"""One check per dialect message id, for the link layer to drop absurd messages.

Why this exists: the link layer promises that nothing a peer sends reaches the program unless
it makes sense; for our own messages "makes sense" is exactly "the decoder accepts it", so the
decoders double as validators and the table below is the only list of them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gcs_rv.protocol.link_state import MSG_ID as LINK_STATE_MSG_ID
from gcs_rv.protocol.link_state import decode_link_state_page
from gcs_rv.protocol.neighbour_list import MSG_ID as NEIGHBOUR_LIST_MSG_ID
from gcs_rv.protocol.neighbour_list import decode_neighbour_page
from gcs_rv.protocol.status import (
    OBSTACLE_MSG_ID,
    RENDEZVOUS_MSG_ID,
    decode_obstacle_state,
    decode_rendezvous_status,
)

DIALECT_MSG_IDS = range(45000, 45100)

VALIDATORS: dict[int, Callable[[Any], object]] = {
    NEIGHBOUR_LIST_MSG_ID: decode_neighbour_page,
    OBSTACLE_MSG_ID: decode_obstacle_state,
    LINK_STATE_MSG_ID: decode_link_state_page,
    RENDEZVOUS_MSG_ID: decode_rendezvous_status,
}


def validate(msg: Any) -> None:
    """Raise FieldValueError if a received dialect message carries an absurd field."""
    check = VALIDATORS.get(msg.get_msgId())
    if check is not None:
        check(msg)
