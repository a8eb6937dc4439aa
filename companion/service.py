"""One rover's companion on one asyncio loop: sweeps in, MAVLink out, Algorithm 2 around.

Why this exists: this is the glue between the pure parts (doa, neighbours, obstacles,
flooding) and the sockets. `Companion.run(stop)` owns every task of one rover in a TaskGroup:

- the ground-station link (component 191 of the rover's system id, HEARTBEAT at 1 Hz by the
  Link): neighbour lists at `neighbour_rate_hz` (or once per sweep), the obstacle state at
  the sonar rate, the link-state adverts it floods; in, the GCSRV_RENDEZVOUS_STATUS that
  tells it its target;
- the autopilot link: ATTITUDE (yaw), OBSTACLE_DISTANCE / DISTANCE_SENSOR (sonar), and the
  servo commands of the `iw` source;
- the scan source's sweeps -> DOA -> neighbour tracker (and the recorder, if any);
- rounds of Algorithm 2 on the mesh radio at `flooding.period_s`, aligned on the companion
  clock (round k at k * period) so that companions sharing a clock run the same round index;
  adverts heard between rounds are passed on at once (after a hold of period / 4, which
  batches a burst into one datagram).

The clock (clock.py) is companion time: wall time x speedup, or, with the simulator, the
simulator's own time, which the sweeps and the autopilot's time stamps tell it.

Links are kept open by `keep_link` (links.py): an endpoint that cannot be opened or that
breaks (a serial device unplugged, a TCP peer gone) is reopened with a backoff. Every
duration is companion time; `speedup` divides the wall time of every sleep.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from companion import config as cfgmod
from companion.clock import Clock
from companion.config import Settings
from companion.core import CompanionCore
from companion.flooding import LINK_STATE_MSG_ID, Flooder
from companion.links import LinkHolder, keep_link
from companion.radio import MeshRadio
from companion.record import SweepRecorder
from companion.sources import SourceContext, SourceFactory
from companion.state import CompanionState
from companion.sweep import Sweep, SweepFormatError, sane
from gcs_rv.link import Endpoint, Identity, Link, LinkConfig, SigningConfig, parse_endpoint
from gcs_rv.protocol import (
    FieldValueError,
    ObstacleState,
    decode_rendezvous_status,
    encode_neighbour_list,
    encode_obstacle_state,
)

log = logging.getLogger("rv-companion")


@dataclass(frozen=True, slots=True)
class Endpoints:
    """Where one companion's links go, resolved from the settings (see cli.py)."""

    gcs: str
    autopilot: str | None
    radio_listen: Endpoint
    radio_peers: tuple[Endpoint, ...]
    signing: SigningConfig | None = None  # MAVLink 2 signing on every link, radio too


class Companion:
    def __init__(
        self,
        settings: Settings,
        endpoints: Endpoints,
        source: SourceFactory,
        *,
        clock: Clock,
        recorder: SweepRecorder | None = None,
    ) -> None:
        self.settings = settings
        self.rover_id = settings.rover_id
        self.endpoints = endpoints
        self.clock = clock
        self.speedup = settings.speedup
        self.recorder = recorder
        self.core = CompanionCore(
            self.rover_id,
            cfgmod.doa_config(settings),
            cfgmod.detection_config(settings),
            cfgmod.obstacle_config(settings),
        )
        self.tracker = self.core.tracker
        self.flooder = Flooder(self.rover_id, cfgmod.flood_config(settings))
        self.gcs = LinkHolder()
        self.autopilot = LinkHolder()
        self.radio: MeshRadio | None = None
        self._source = source(
            SourceContext(self.rover_id, clock, self.speedup, lambda: self.yaw_rad, self.command)
        )
        self._list_seq = 0
        self._forward = asyncio.Event()
        self.sweeps = self.lists_sent = self.obstacle_states_sent = self.lists_unsendable = 0
        self.readings_dropped = 0  # readings of a sweep no estimator can use (see sane())
        self._last_sweep_wall_s: float | None = None  # the scanner's heartbeat, in wall time
        self._scanner_silent = False

    @property
    def yaw_rad(self) -> float | None:
        return self.core.yaw_rad

    @property
    def target_id(self) -> int | None:
        return self.core.target_id

    @property
    def obstacle(self) -> ObstacleState | None:
        return self.core.obstacle

    # -- the tasks ----------------------------------------------------------------------------

    async def run(self, stop: asyncio.Event) -> None:
        """Run until `stop` is set (or the task is cancelled); closes everything it opened."""
        async with asyncio.TaskGroup() as tg:
            tasks = [
                tg.create_task(
                    keep_link(
                        self._link_config(self.endpoints.gcs),
                        self.gcs,
                        self._on_gcs_open,
                        self.speedup,
                    )
                ),
                tg.create_task(self._scans()),
                tg.create_task(self._rounds()),
                tg.create_task(self._forwarding()),
                tg.create_task(self._radio()),
            ]
            if self.endpoints.autopilot is not None:
                tasks.append(
                    tg.create_task(
                        keep_link(
                            self._link_config(self.endpoints.autopilot),
                            self.autopilot,
                            self._on_autopilot_open,
                            self.speedup,
                        )
                    )
                )
            if self.settings.neighbour_rate_hz > 0:
                tasks.append(tg.create_task(self._lists(1.0 / self.settings.neighbour_rate_hz)))
            await stop.wait()
            for task in tasks:
                task.cancel()

    def _link_config(self, endpoint: str) -> LinkConfig:
        return LinkConfig(
            endpoint,
            identity=Identity.companion(self.rover_id),
            signing=self.endpoints.signing,
            heartbeat_period_s=1.0 / self.speedup,
            lost_after_s=5.0 / self.speedup,
            command_timeout_s=1.0 / self.speedup,
        )

    async def _sleep(self, companion_s: float) -> None:
        await asyncio.sleep(max(companion_s, 0.0) / self.speedup)

    async def _scans(self) -> None:
        while True:
            try:
                async with contextlib.aclosing(self._source.sweeps()) as sweeps:
                    async for sweep in sweeps:
                        self.on_sweep(sweep)
                return  # a finite source (a replay) ended
            except SweepFormatError as exc:
                log.error("rover %d: scan source: %s; no more sweeps", self.rover_id, exc)
                return
            except OSError as exc:
                log.warning("rover %d: scan source: %s; retrying", self.rover_id, exc)
                await self._sleep(1.0)

    async def _lists(self, period_s: float) -> None:
        """A neighbour list every `period_s` of companion time. With the simulator the clock
        follows the world, so when the machine lags the lists slow down with it: paced by the
        wall clock, they kept their nominal rate whatever the world's pace, and a lagging
        machine spent ever more on lists per simulated second (at the station too) the
        further it fell behind."""
        due_s = self.clock() + period_s
        while True:
            while (left := due_s - self.clock()) > 0:
                await self._sleep(max(left, 0.25 * period_s))
            now_s = self.clock()
            due_s = due_s + period_s if due_s + period_s > now_s else now_s + period_s
            self.tracker.expire(now_s)
            self.send_neighbour_list()

    async def _rounds(self) -> None:
        period = self.flooder.config.period_s
        while True:
            index = math.floor(self.clock() / period) + 1
            # the clock may wait for a simulator that lags: sleep until it really is time
            while (left := index * period - self.clock()) > 0:
                await self._sleep(max(left, 0.02 * period))
            self.flood_round(index)

    async def _radio(self) -> None:
        ep = self.endpoints
        while True:
            radio = MeshRadio(
                self.rover_id,
                191,
                ep.radio_listen,
                list(ep.radio_peers),
                self._on_radio_message,
                prefilter=self._known_copy,
                signing=ep.signing,
            )
            try:
                await radio.open()
            except OSError as exc:
                log.warning("rover %d: radio %s: %s; retrying", self.rover_id, ep.radio_listen, exc)
                await self._sleep(2.0)
                continue
            self.radio = radio
            try:
                await asyncio.Event().wait()  # until cancelled
            finally:
                self.radio = None
                radio.close()

    # -- what happens (called from the tasks and the links' handlers) -------------------------

    def on_sweep(self, sweep: Sweep) -> None:
        sweep, dropped = sane(sweep)
        self.readings_dropped += dropped
        if not sweep.steps:
            return
        self.clock.observe(sweep.t_end_s)
        now = self.clock()
        self.sweeps += 1
        self._last_sweep_wall_s = time.monotonic()
        if self._scanner_silent:
            self._scanner_silent = False
            log.info("rover %d: sweeps again", self.rover_id)
        self.core.on_sweep(sweep, now)
        if self.recorder is not None:
            self.recorder.add(sweep, round(now * 1e9))
        if self.settings.neighbour_rate_hz == 0:
            self.send_neighbour_list()

    def scanner_silent(self) -> bool:
        """No sweep for the detection's stale time (in wall time, whatever the simulated
        clock says: a clock that follows the sweeps stops with them)."""
        if self._last_sweep_wall_s is None:
            return True
        timeout = self.settings.detection.stale_s / self.speedup
        return time.monotonic() - self._last_sweep_wall_s > timeout

    def send_neighbour_list(self) -> None:
        link = self.gcs.link
        if link is None or self.sweeps == 0:
            return  # nothing sensed yet: an empty list would claim there is nobody
        if self.scanner_silent():
            # The antenna (or the rover) is dead: say nothing rather than "nobody is around";
            # the station declares the rover lost when its lists stop.
            if not self._scanner_silent:
                self._scanner_silent = True
                log.warning(
                    "rover %d: no sweeps: no neighbour lists until they resume", self.rover_id
                )
            return
        try:
            pages = encode_neighbour_list(
                self.rover_id,
                self.tracker.t_s,
                self.tracker.entries(),
                list_seq=self._list_seq,
                yaw_rad=self.tracker.yaw_rad,
            )
        except FieldValueError as exc:  # a value no list can carry: say nothing, not die
            self.lists_unsendable += 1
            log.error("rover %d: neighbour list not sent: %s", self.rover_id, exc)
            return
        self._list_seq += 1
        for page in pages:
            link.send(page)
        self.lists_sent += 1

    async def _forwarding(self) -> None:
        """Pass on what arrived between rounds, after a short hold that batches a burst."""
        hold_s = self.flooder.config.period_s / 4.0
        while True:
            await self._forward.wait()
            await self._sleep(hold_s)
            self._forward.clear()
            self._send_adverts(self.flooder.flush(self.clock()))

    def flood_round(self, index: int) -> None:
        now = self.clock()
        self.tracker.expire(now)
        self._send_adverts(self.flooder.round(self.tracker.edge_weights(), now, index))

    def _send_adverts(self, pages: list[Any]) -> None:
        """Radio pages to the other companions; those and the pruned ones to the station."""
        if pages and self.radio is not None:
            self.radio.send(pages)
        link = self.gcs.link
        if self.settings.flooding.forward_to_station:
            pages = pages + self.flooder.take_station_only()
            if link is not None:
                for page in pages:
                    link.send(page)

    def _known_copy(self, msg_id: int, sender: int, payload: bytes) -> bool:
        return msg_id == LINK_STATE_MSG_ID and self.flooder.already_held(sender, payload)

    def _on_radio_message(self, msg: Any) -> None:
        if msg.get_type() == "GCSRV_LINK_STATE" and self.flooder.receive(
            msg, msg.get_srcSystem(), self.clock()
        ):
            self._forward.set()

    def _on_gcs_open(self, link: Link) -> None:
        link.on("GCSRV_RENDEZVOUS_STATUS", lambda r: self._on_status(r.msg))

    def _on_status(self, msg: Any) -> None:
        try:
            status = decode_rendezvous_status(msg)
        except FieldValueError:
            return
        if status.rover_id == self.rover_id:
            self.core.target_id = status.target_id

    def _on_autopilot_open(self, link: Link) -> None:
        link.on("ATTITUDE", lambda r: self._from_autopilot(r.msg, self._on_attitude))
        link.on("OBSTACLE_DISTANCE", lambda r: self._from_autopilot(r.msg, self._on_proximity))
        link.on("DISTANCE_SENSOR", lambda r: self._from_autopilot(r.msg, self._on_range))

    def _from_autopilot(self, msg: Any, handle: Callable[[Any], None]) -> None:
        if msg.get_srcSystem() == self.rover_id:  # our own flight controller only
            handle(msg)

    def _on_attitude(self, msg: Any) -> None:
        self.clock.observe(msg.time_boot_ms / 1000.0)
        self.core.on_yaw(msg.yaw)

    def _on_proximity(self, msg: Any) -> None:
        self.clock.observe(msg.time_usec / 1e6)
        self._publish_obstacle(self.core.on_obstacle_distance(msg, self.clock()))

    def _on_range(self, msg: Any) -> None:
        self._publish_obstacle(self.core.on_distance_sensor(msg, self.clock()))

    def _publish_obstacle(self, state: ObstacleState | None) -> None:
        link = self.gcs.link
        if state is not None and link is not None:
            link.send(encode_obstacle_state(state))
            self.obstacle_states_sent += 1

    async def command(self, request: Any) -> Any:
        """COMMAND_LONG to the flight controller, awaiting its ack (for the servo)."""
        link = self.autopilot.link
        if link is None:
            raise ConnectionError("no link to the flight controller")
        return await link.command(request)

    def state(self) -> CompanionState:
        return CompanionState(
            rover_id=self.rover_id,
            t_s=self.clock(),
            sweeps=self.sweeps,
            lists_sent=self.lists_sent,
            yaw_rad=self.yaw_rad,
            neighbours=self.tracker.views(),
            encountered=self.tracker.encountered,
            target_id=self.target_id,
            obstacle=self.obstacle,
            graph_nodes=self.flooder.nodes,
            graph_edges=self.flooder.edges,
            flood_round=self.flooder.round_index,
            own_changed_round=self.flooder.own_changed_round,
            graph_changed_round=self.flooder.graph_changed_round,
            gcs_open=self.gcs.link is not None,
            autopilot_heard=self.autopilot.heard(self.rover_id),
        )


def endpoint_list(text: str) -> tuple[Endpoint, ...]:
    return tuple(parse_endpoint(part) for part in text.split(",") if part.strip())
