"""What the station hears, turned into the core's inputs (one handler per message type).

Neighbour lists (reassembled from pages), obstacle advice and link-state adverts come from the
companions (component 191); heartbeats, ATTITUDE (yaw: orientation, not position) and VFR_HUD
(ground speed) from the autopilots. Times are the station's clock at receipt: the rovers'
own clocks are not ours. Position messages are never read here.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.linkstate import LISTENER_ID, LinkStateAdvert, LinkStateDb
from gcs_rv.core.model import Neighbour, ObstacleAdvice, ReportColumns, Telemetry
from gcs_rv.protocol import (
    FieldValueError,
    LinkStateAssembler,
    NeighbourListAssembler,
    decode_obstacle_state,
)
from gcs_rv.protocol.neighbour_list import NeighbourColumns
from gcs_rv.protocol.neighbour_raw import ROVER_ID_AT
from gcs_rv.station import lane, screening
from gcs_rv.station.recording import CoreFeed
from gcs_rv.station.screening import Drops

COMPANION = 191
AUTOPILOT = 1
log = logging.getLogger(__name__)


@dataclass(slots=True)
class RoverInputs:
    """The latest of what one rover's autopilot and companion said of themselves."""

    yaw_rad: float | None = None
    ground_speed_m_s: float | None = None
    lists: int = 0
    last_list_s: float | None = None
    # the last list as the core got it: its columns, or the block and index it came in
    # (made into columns when asked: the display asks, not the tick)
    _last: ReportColumns | tuple[ListBlock, int] | None = None

    @property
    def last_list(self) -> ReportColumns | None:
        got = self._last
        if isinstance(got, tuple) and isinstance(got[0], ListBlock):
            got = self._last = got[0].columns(got[1])
        assert got is None or isinstance(got, ReportColumns)
        return got

    @last_list.setter
    def last_list(self, columns: ReportColumns | None) -> None:
        self._last = columns

    @property
    def neighbours(self) -> dict[int, Neighbour]:
        """The last list's neighbours by id (built when asked: the display asks, not the
        tick)."""
        last = self.last_list
        if last is None:
            return {}
        return {n.rover_id: n for n in last.report().neighbours}


class Inbound:
    """Feeds the controller; `handle(msg, now_s)` never raises on bad input.

    `trusted(system_id)` says whether lists sent from that system id may be believed (the
    link says no while two sources claim it); what is dropped is counted in `drops` by reason
    (see screening.py), pages the assembler dropped in `lists.stats` and `adverts.stats`.

    Pages handed over as bytes (`keeper`, the link's raw lane; see lane.py) are taken in bulk
    at the next `drain`: `expire` (the tick's first call) and every read of `drops`,
    `rovers` and `lists` drain first, so what they say, and what the core has been given,
    is what the per-page way would have made of the same pages.
    """

    def __init__(
        self,
        feed: CoreFeed,
        max_age_s: float = 30.0,
        trusted: Callable[[int], bool] = lambda system_id: True,
    ) -> None:
        self.controller = feed
        self.trusted = trusted
        self.counted_drops = Drops()
        self.assembler = NeighbourListAssembler()
        self._kept: list[lane.Kept] = []
        self.lane_errors = 0
        self.adverts = LinkStateAssembler()
        self.flooded = LinkStateDb(LISTENER_ID, max_age_s=max_age_s, refresh_s=max_age_s / 3)
        self._rovers: dict[int, RoverInputs] = {}
        self._handlers: dict[str, Callable[[Any, float], None]] = {
            "GCSRV_NEIGHBOUR_LIST": self._neighbour_page,
            "GCSRV_OBSTACLE_STATE": self._obstacle,
            "GCSRV_LINK_STATE": self._link_state,
            "ATTITUDE": self._attitude,
            "VFR_HUD": self._vfr_hud,
        }

    @property
    def drops(self) -> Drops:
        self.drain()
        return self.counted_drops

    @property
    def lists(self) -> NeighbourListAssembler:
        self.drain()
        return self.assembler

    @property
    def rovers(self) -> dict[int, RoverInputs]:
        self.drain()
        return self._rovers

    def keeper(self, now_s: Callable[[], float]) -> Callable[[int, int, bytes | bytearray], None]:
        """The raw lane's taker of GCSRV_NEIGHBOUR_LIST pages as payloads (checked by the link
        as the message would be): what `_neighbour_page` checks at once (the source, its
        trust, the station's time `now_s()`) is checked here, the rest at the next `drain`.
        One closure, called by the link for every list (~1000 a tick)."""
        drops = self.counted_drops

        def keep(src: int, comp: int, payload: bytes | bytearray) -> None:
            t_s = now_s()  # for every page, kept or not: a vehicle clock reads as it is asked
            rover_id = payload[ROVER_ID_AT] if len(payload) > ROVER_ID_AT else 0
            if rover_id != src:
                drops[screening.WRONG_SOURCE] += 1
            elif not self.trusted(src):
                drops[screening.UNTRUSTED_SOURCE] += 1
            else:
                self._kept.append((payload, t_s))

        return keep

    def drain(self) -> None:
        """Take the pages kept since the last drain (see lane.py)."""
        if self._kept:
            kept, self._kept = self._kept, []
            try:
                lane.drain(self, kept)
            except Exception:  # a bug, not bad input: counted and logged, as the link
                self.lane_errors += 1  # counts a failing handler, and the tick goes on
                log.exception("taking %d kept neighbour-list pages failed", len(kept))

    def take_list(self, done: NeighbourColumns, now_s: float) -> None:
        """A complete list, screened, to the core and the rover's inputs."""
        fault = screening.columns_fault(done)
        if fault is not None:
            self.counted_drops[fault] += 1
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

    def take_block(self, block: ListBlock) -> None:
        """Screened one-page lists, to the core as one block and to the rovers' inputs."""
        rovers = self._rovers
        for j, (rover_id, t_s) in enumerate(
            zip(block.rover_ids.tolist(), block.t_s.tolist(), strict=True)
        ):
            inputs = rovers.get(rover_id)  # (`rover`, inline: once per list)
            if inputs is None:
                inputs = rovers[rover_id] = RoverInputs()
            inputs.lists += 1
            inputs.last_list_s = t_s
            inputs._last = (block, j)
        self.controller.add_block(block)

    def handle(self, msg: Any, now_s: float) -> None:
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            return
        try:
            handler(msg, now_s)
        except (FieldValueError, ValueError):
            self.counted_drops[screening.BAD_PAGE] += 1

    @property
    def dropped(self) -> int:
        return sum(self.drops.values())

    def rover(self, system_id: int) -> RoverInputs:
        got = self._rovers.get(system_id)  # (setdefault would build one for every list)
        if got is None:
            got = self._rovers[system_id] = RoverInputs()
        return got

    def _neighbour_page(self, msg: Any, now_s: float) -> None:
        sender = msg.get_srcSystem()
        if msg.rover_id != sender:
            self.counted_drops[screening.WRONG_SOURCE] += 1
            return
        if not self.trusted(sender):
            self.counted_drops[screening.UNTRUSTED_SOURCE] += 1
            return
        done = self.assembler.add_columns(msg, now_s)  # columns: no NeighbourEntry built
        if done is not None:
            self.take_list(done, now_s)

    def _obstacle(self, msg: Any, now_s: float) -> None:
        sender = msg.get_srcSystem()
        if msg.rover_id != sender:  # advice steers a rover: only its own companion's
            self.counted_drops[screening.WRONG_SOURCE] += 1
            return
        if not self.trusted(sender):
            self.counted_drops[screening.UNTRUSTED_SOURCE] += 1
            return
        state = decode_obstacle_state(msg)
        self.controller.add_obstacle_advice(
            ObstacleAdvice(state.rover_id, now_s, state.safe, state.safe_bearing_rad)
        )

    def _link_state(self, msg: Any, now_s: float) -> None:
        if not self.trusted(msg.get_srcSystem()):
            self.counted_drops[screening.UNTRUSTED_SOURCE] += 1
            return
        advert = self.adverts.add(msg, now_s)
        if advert is None:
            return
        if any(e.neighbour_id == advert.origin for e in advert.edges):
            self.counted_drops[screening.LISTS_ITSELF] += 1
            return
        edges = tuple((e.neighbour_id, e.weight) for e in advert.edges)
        self.flooded.receive(LinkStateAdvert(advert.origin, advert.seq, advert.age_s, edges), now_s)

    def expire(self, now_s: float) -> None:
        """Take the kept pages, drop expired adverts and hand the flooded graph to the
        topology (the tick's first call: the core steps on what arrived before it)."""
        self.drain()
        self.flooded.expire(now_s)
        self.controller.set_forwarded_edges(now_s, self.flooded.edge_weights())

    def _attitude(self, msg: Any, now_s: float) -> None:
        if msg.get_srcComponent() == AUTOPILOT:
            if not math.isfinite(msg.yaw):
                self.counted_drops[screening.ABSURD_TELEMETRY] += 1
                return
            inputs = self.rover(msg.get_srcSystem())
            inputs.yaw_rad = float(msg.yaw)
            self._telemetry(msg.get_srcSystem(), inputs, now_s)

    def _vfr_hud(self, msg: Any, now_s: float) -> None:
        if msg.get_srcComponent() == AUTOPILOT:
            if not (math.isfinite(msg.groundspeed) and msg.groundspeed >= 0.0):
                self.counted_drops[screening.ABSURD_TELEMETRY] += 1
                return
            inputs = self.rover(msg.get_srcSystem())
            inputs.ground_speed_m_s = float(msg.groundspeed)
            self._telemetry(msg.get_srcSystem(), inputs, now_s)

    def _telemetry(self, system_id: int, inputs: RoverInputs, now_s: float) -> None:
        self.controller.add_telemetry(
            Telemetry(system_id, now_s, inputs.ground_speed_m_s or 0.0, inputs.yaw_rad)
        )
