"""What the station hears, turned into the core's inputs (one handler per message type).

Neighbour lists (reassembled from pages), obstacle advice and link-state adverts come from the
companions (component 191); heartbeats, ATTITUDE (yaw: orientation, not position) and VFR_HUD
(ground speed) from the autopilots. Times are the station's clock at receipt: the rovers'
own clocks are not ours. Position messages are never read here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gcs_rv.core.linkstate import LISTENER_ID, LinkStateAdvert, LinkStateDb
from gcs_rv.core.model import Neighbour, ObstacleAdvice, ReportColumns, Telemetry
from gcs_rv.protocol import (
    FieldValueError,
    LinkStateAssembler,
    NeighbourListAssembler,
    decode_obstacle_state,
)
from gcs_rv.station import screening
from gcs_rv.station.recording import CoreFeed
from gcs_rv.station.screening import Drops

COMPANION = 191
AUTOPILOT = 1


@dataclass(slots=True)
class RoverInputs:
    """The latest of what one rover's autopilot and companion said of themselves."""

    yaw_rad: float | None = None
    ground_speed_m_s: float | None = None
    lists: int = 0
    last_list_s: float | None = None
    last_list: ReportColumns | None = None  # as the core got it

    @property
    def neighbours(self) -> dict[int, Neighbour]:
        """The last list's neighbours by id (built when asked: the display asks, not the
        tick)."""
        if self.last_list is None:
            return {}
        return {n.rover_id: n for n in self.last_list.report().neighbours}


class Inbound:
    """Feeds the controller; `handle(msg, now_s)` never raises on bad input.

    `trusted(system_id)` says whether lists sent from that system id may be believed (the
    link says no while two sources claim it); what is dropped is counted in `drops` by reason
    (see screening.py), pages the assembler dropped in `lists.stats` and `adverts.stats`.
    """

    def __init__(
        self,
        feed: CoreFeed,
        max_age_s: float = 30.0,
        trusted: Callable[[int], bool] = lambda system_id: True,
    ) -> None:
        self.controller = feed
        self.trusted = trusted
        self.drops = Drops()
        self.lists = NeighbourListAssembler()
        self.adverts = LinkStateAssembler()
        self.flooded = LinkStateDb(LISTENER_ID, max_age_s=max_age_s, refresh_s=max_age_s / 3)
        self.rovers: dict[int, RoverInputs] = {}
        self._handlers: dict[str, Callable[[Any, float], None]] = {
            "GCSRV_NEIGHBOUR_LIST": self._neighbour_page,
            "GCSRV_OBSTACLE_STATE": self._obstacle,
            "GCSRV_LINK_STATE": self._link_state,
            "ATTITUDE": self._attitude,
            "VFR_HUD": self._vfr_hud,
        }

    def handle(self, msg: Any, now_s: float) -> None:
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            return
        try:
            handler(msg, now_s)
        except (FieldValueError, ValueError):
            self.drops[screening.BAD_PAGE] += 1

    @property
    def dropped(self) -> int:
        return sum(self.drops.values())

    def rover(self, system_id: int) -> RoverInputs:
        got = self.rovers.get(system_id)  # (setdefault would build one for every list)
        if got is None:
            got = self.rovers[system_id] = RoverInputs()
        return got

    def _neighbour_page(self, msg: Any, now_s: float) -> None:
        sender = msg.get_srcSystem()
        if msg.rover_id != sender:
            self.drops[screening.WRONG_SOURCE] += 1
            return
        if not self.trusted(sender):
            self.drops[screening.UNTRUSTED_SOURCE] += 1
            return
        done = self.lists.add_columns(msg, now_s)  # columns: no NeighbourEntry built
        if done is None:
            return
        fault = screening.columns_fault(done)
        if fault is not None:
            self.drops[fault] += 1
            return
        columns = ReportColumns(
            done.rover_id,
            now_s,
            done.system_ids,
            done.bearings_rad,
            done.rssis_dbm,
            done.ranges_m,
            done.qualities,
            done.yaw_rad,
        )
        inputs = self.rover(done.rover_id)
        inputs.lists += 1
        inputs.last_list_s = now_s
        inputs.last_list = columns
        self.controller.add_columns(columns)

    def _obstacle(self, msg: Any, now_s: float) -> None:
        sender = msg.get_srcSystem()
        if msg.rover_id != sender:  # advice steers a rover: only its own companion's
            self.drops[screening.WRONG_SOURCE] += 1
            return
        if not self.trusted(sender):
            self.drops[screening.UNTRUSTED_SOURCE] += 1
            return
        state = decode_obstacle_state(msg)
        self.controller.add_obstacle_advice(
            ObstacleAdvice(state.rover_id, now_s, state.safe, state.safe_bearing_rad)
        )

    def _link_state(self, msg: Any, now_s: float) -> None:
        if not self.trusted(msg.get_srcSystem()):
            self.drops[screening.UNTRUSTED_SOURCE] += 1
            return
        advert = self.adverts.add(msg, now_s)
        if advert is None:
            return
        if any(e.neighbour_id == advert.origin for e in advert.edges):
            self.drops[screening.LISTS_ITSELF] += 1
            return
        edges = tuple((e.neighbour_id, e.weight) for e in advert.edges)
        self.flooded.receive(LinkStateAdvert(advert.origin, advert.seq, advert.age_s, edges), now_s)

    def expire(self, now_s: float) -> None:
        """Drop expired adverts and hand the flooded graph to the topology."""
        self.flooded.expire(now_s)
        self.controller.set_forwarded_edges(now_s, self.flooded.edge_weights())

    def _attitude(self, msg: Any, now_s: float) -> None:
        if msg.get_srcComponent() == AUTOPILOT:
            if not math.isfinite(msg.yaw):
                self.drops[screening.ABSURD_TELEMETRY] += 1
                return
            inputs = self.rover(msg.get_srcSystem())
            inputs.yaw_rad = float(msg.yaw)
            self._telemetry(msg.get_srcSystem(), inputs, now_s)

    def _vfr_hud(self, msg: Any, now_s: float) -> None:
        if msg.get_srcComponent() == AUTOPILOT:
            if not (math.isfinite(msg.groundspeed) and msg.groundspeed >= 0.0):
                self.drops[screening.ABSURD_TELEMETRY] += 1
                return
            inputs = self.rover(msg.get_srcSystem())
            inputs.ground_speed_m_s = float(msg.groundspeed)
            self._telemetry(msg.get_srcSystem(), inputs, now_s)

    def _telemetry(self, system_id: int, inputs: RoverInputs, now_s: float) -> None:
        self.controller.add_telemetry(
            Telemetry(system_id, now_s, inputs.ground_speed_m_s or 0.0, inputs.yaw_rad)
        )
