"""One check per dialect message id, for the link layer to drop absurd messages.

Why this exists: the link layer promises that nothing a peer sends reaches the program unless
it makes sense; for our own messages "makes sense" is "the decoder accepts it". The paged
messages get lean checks of the same rules (min/max over the valid slots, no dataclass
built), because they run on every received frame; a test holds them equal to the decoders.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from gcs_rv.protocol import link_state, neighbour_list, neighbour_raw
from gcs_rv.protocol.errors import FieldValueError
from gcs_rv.protocol.status import (
    OBSTACLE_MSG_ID,
    RENDEZVOUS_MSG_ID,
    decode_obstacle_state,
    decode_rendezvous_status,
)

DIALECT_MSG_IDS = range(45000, 45100)


def _check_page(msg: Any, source: int, capacity: int) -> int:
    count = msg.count
    if not (count <= capacity and msg.page < msg.page_count and 1 <= source <= 250):
        raise FieldValueError(
            f"bad page header: page {msg.page} of {msg.page_count}, count {count}, source {source}"
        )
    return int(count)


def _check_ids(ids: list[int]) -> None:
    if ids and not (min(ids) >= 1 and max(ids) <= 250):
        raise FieldValueError(f"system id outside 1-250 in {ids}")


def check_neighbour_page(msg: Any) -> None:
    n = _check_page(msg, msg.rover_id, neighbour_list.PAGE_CAPACITY)
    if n:
        _check_ids(msg.neighbour_id[:n])
        bearings = msg.bearing[:n]
        if not (min(bearings) >= -18000 and max(bearings) <= 18000 and max(msg.quality[:n]) <= 100):
            raise FieldValueError("bearing or quality out of range")


def check_link_state_page(msg: Any) -> None:
    n = _check_page(msg, msg.origin, link_state.PAGE_CAPACITY)
    if n:
        _check_ids(msg.neighbour_id[:n])
        if not all(math.isfinite(w) and w >= 0.0 for w in msg.weight[:n]):
            raise FieldValueError("edge weight not finite and non-negative")


VALIDATORS: dict[int, Callable[[Any], object]] = {
    neighbour_list.MSG_ID: check_neighbour_page,
    OBSTACLE_MSG_ID: decode_obstacle_state,
    link_state.MSG_ID: check_link_state_page,
    RENDEZVOUS_MSG_ID: decode_rendezvous_status,
}


def validate(msg: Any) -> None:
    """Raise FieldValueError if a received dialect message carries an absurd field."""
    check = VALIDATORS.get(msg.get_msgId())
    if check is not None:
        check(msg)


# The same checks on a frame's payload, for the types the link may keep as bytes (its raw
# lane): True where the message's check above would pass.
RAW_VALIDATORS: dict[int, Callable[[neighbour_raw.Payload], bool]] = {
    neighbour_list.MSG_ID: neighbour_raw.check_payload,
}
