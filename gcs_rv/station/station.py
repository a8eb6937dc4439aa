"""The ground-station loop: what the TUI and headless mode both run.

It owns the rendezvous controller (the pure core) and one `Link`; handlers feed the core what
the rovers say, and a tick task steps the core at `control_rate_hz` and sends each rover in the
plan its body-frame velocity (zero for those that hold, paced: pacing.py), and each companion
its role. The operator's actions (start, pause, resume, abort, leader, goal, mode, arm) are
coroutines here. The station never reads a position for control.

Time: `now_s()` is the station's clock in the simulated time scale (monotonic x speedup), so
every rate and timeout of the core matches a simulator run `speedup` times faster.
"""

from __future__ import annotations

import asyncio
import dataclasses
import enum
import math
import time
from collections import deque
from collections.abc import Callable, Coroutine, Iterable, Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from gcs_rv.core.controller import RendezvousController, StepResult
from gcs_rv.core.leader import RULE, next_leader
from gcs_rv.core.model import Event, EventKind, RoverState, VelocityCommand
from gcs_rv.core.record import Record
from gcs_rv.labels import rover_label
from gcs_rv.link import CommandError, Link, SourceConflict
from gcs_rv.link.registry import VehicleState
from gcs_rv.link.transport import PeerId
from gcs_rv.protocol import RendezvousStatus, encode_rendezvous_status
from gcs_rv.station.clock import VehicleClock
from gcs_rv.station.inputs import AUTOPILOT, COMPANION, Inbound
from gcs_rv.station.pacing import SetpointPacer
from gcs_rv.station.profiles import FIELD, Profile
from gcs_rv.station.recording import CoreFeed, NoRecorder, RunRecorder
from gcs_rv.station.truth import TruthState
from gcs_rv.station.wire_state import wire_state
from gcs_rv.station.wiring import INBOUND, wire_inbound

__all__ = ["INBOUND", "Station", "StationConfig", "StationEvent"]


class Phase(enum.StrEnum):
    WAITING = "waiting for the fleet"
    READY = "ready"
    STARTING = "starting"
    RUNNING = "running"
    PAUSED = "paused"
    GATHERED = "gathered"
    GOAL = "driving to the goal"
    DONE = "done"
    ABORTED = "aborted"


DRIVING = frozenset({Phase.RUNNING, Phase.GATHERED, Phase.GOAL})
ENGAGE_TRIES = 3  # GUIDED + arm attempts per rover and run (each one retried by the link)
ENGAGE_RETRY_S = 5.0  # station seconds between two attempts at the same rover
# What the station reads of each autopilot, asked for when the rover is engaged (ArduPilot
# streams by its SRx_ parameters, which a real rover may have set to nothing): VFR_HUD's
# ground speed for the fault monitor, ATTITUDE for the display.
STREAMS_HZ = {"VFR_HUD": 4.0, "ATTITUDE": 4.0}


@dataclass(frozen=True, slots=True)
class StationConfig:
    root: int = 1
    profile: Profile = FIELD
    control_rate_hz: float = 5.0
    status_rate_hz: float = 1.0
    speedup: float = 1.0
    detect_faults: bool = True
    ekf_origin: tuple[float, float, float] = (40.0, -86.9, 190.0)  # for GPS-less rovers
    hold_when_gathered: bool = True
    vehicle_clock: bool = False  # take time from the simulated autopilots (see clock.py)
    # The leader lost mid-run: "hold" (every rover waits until the operator names a new
    # leader) or "next" (the station names one itself, by gcs_rv.core.leader's rule).
    on_leader_lost: str = "hold"


@dataclass(frozen=True, slots=True)
class StationEvent:
    """A line of the event log: the core's events and the station's own."""

    t_s: float
    kind: str
    rover_id: int | None = None
    other_id: int | None = None
    detail: str = ""
    warning: bool = False

    def text(self, names: Mapping[int, str] | None = None) -> str:
        who = "" if self.rover_id is None else f"{rover_label(self.rover_id, names)} "
        other = "" if self.other_id is None else f"-> {rover_label(self.other_id, names)} "
        return f"{who}{self.kind.replace('_', ' ')} {other}{self.detail}".strip()


TICK_WAIT_PERIODS = 8.0  # a tick waits for station time at most this many wall periods
TICK_EARLY = 0.05  # a tick due within this fraction of a period is taken now


class Station:
    """Use as `async with Station(link, config) as station: ...`."""

    def __init__(
        self,
        link: Link,
        config: StationConfig,
        clock: Callable[[], float] = time.monotonic,
        recorder: RunRecorder | None = None,
    ) -> None:
        self.link, self.config = link, config
        self._clock = clock
        self._t0 = clock()
        self.recorder: RunRecorder = recorder or NoRecorder()
        self.vehicle_clock = VehicleClock(config.speedup) if config.vehicle_clock else None
        self.controller = RendezvousController(
            config.root, config.profile.core_config(config.detect_faults)
        )
        self.feed = CoreFeed(self.controller, self.recorder)
        self.inbound = Inbound(self.feed, trusted=link.sources.unconflicted)
        self.phase = Phase.WAITING
        self.result: StepResult | None = None
        self.record = Record()
        self.events: deque[StationEvent] = deque(maxlen=5000)
        self.events_total = 0  # ever published (the deque keeps the last 5000)
        self.commanded: dict[int, VelocityCommand] = {}  # the last sent to each rover
        self.pacer = SetpointPacer(1.0 / config.control_rate_hz)
        self._listeners: list[Callable[[StationEvent], None]] = []
        self._removers: list[Callable[[], None]] = []
        self._tasks: list[asyncio.Task[None]] = []
        self._held: set[int] = set()
        # Rovers set to GUIDED and armed in this run; tries at the others (count, last time
        # tried): a rover that was not ready at start (lost for a moment, joined late) is
        # engaged when it is, at most ENGAGE_TRIES times, ENGAGE_RETRY_S apart.
        self._engaged: set[int] = set()
        self._engaging: set[int] = set()
        self._engage_tries: dict[int, tuple[int, float]] = {}
        self.truth: TruthState | None = None  # the simulator's ground truth: display and logs

    # -- life cycle ---------------------------------------------------------------------------

    async def __aenter__(self) -> Station:
        # lists by the raw lane unless a recorder keeps their messages (the link would build
        # them for its tap anyway; and so the recorded run is made as it always was)
        self._removers += wire_inbound(
            self.link,
            self.inbound,
            self.now_s,
            raw=not self.recorder.records,
            vehicle_clock=self.vehicle_clock,
        )
        if self.recorder.records:  # a tap costs every message: the link builds messages for it
            self._removers.append(self.link.add_tap(self._tap))
        self._removers.append(self.link.on_conflict(self._on_conflict))
        self._tasks = [
            asyncio.create_task(self._ticks(), name="station-ticks"),
            asyncio.create_task(self._statuses(), name="station-statuses"),
        ]
        return self

    async def __aexit__(self, *exc: object) -> None:
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        for remove in self._removers:
            remove()

    def _tap(self, direction: str, msg: Any) -> None:
        self.recorder.mavlink(self.now_s(), direction, msg)

    def names(self) -> dict[int, str]:
        """Rovers' names where the simulator's ground truth gives them (display only)."""
        return self.truth.names() if self.truth is not None else {}

    def _on_conflict(self, conflict: SourceConflict) -> None:
        system, component = conflict.key
        self.emit(
            "id_conflict",
            system,
            detail=f"component {component} claimed by {len(conflict.peers)} sources "
            f"{list(conflict.peers)}: its lists are ignored and it is not driven until "
            "one source is trusted",
            warning=True,
        )

    def trust_source(self, system_id: int, peer: PeerId) -> None:
        """The operator resolves an id conflict: `peer` is the real one, for every
        component of `system_id` in conflict; the other sources are refused from now on."""
        for conflict in self.link.sources.conflicts():
            if conflict.key[0] == system_id:
                self.link.trust_source(system_id, conflict.key[1], peer)
        self.emit("id_conflict_resolved", system_id, detail=f"trusting {peer}")

    def now_s(self) -> float:
        """Station time in the simulated time scale."""
        if self.vehicle_clock is not None:
            return self.vehicle_clock.now_s()
        return (self._clock() - self._t0) * self.config.speedup

    async def sim_sleep(self, seconds: float) -> None:
        """Sleep `seconds` of station (simulated) time."""
        await asyncio.sleep(seconds / self.config.speedup)

    def on_event(self, listener: Callable[[StationEvent], None]) -> None:
        self._listeners.append(listener)

    def emit(
        self,
        kind: str,
        rover: int | None = None,
        other: int | None = None,
        detail: str = "",
        warning: bool = False,
    ) -> None:
        self._publish(StationEvent(self.now_s(), kind, rover, other, detail, warning))

    def _publish(self, event: StationEvent) -> None:
        self.events.append(event)
        self.events_total += 1
        if self.recorder.records:  # (NoRecorder is handed nothing: no dict built for it)
            self.recorder.event(event.t_s, dataclasses.asdict(event))
        for listener in self._listeners:
            listener(event)

    # -- the fleet ------------------------------------------------------------------------------

    def autopilots(self) -> dict[int, VehicleState]:
        """Rovers whose autopilot heartbeat we have seen (the only ones we ever command)."""
        return {
            v.system_id: v
            for v in self.link.registry.vehicles()
            if v.component_id == AUTOPILOT and 1 <= v.system_id <= 250
        }

    def autopilot_ids(self) -> set[int]:
        """The system ids of `autopilots()`, with no vehicle state built (every tick asks)."""
        keys = self.link.registry.keys()
        return {s for s, c in keys if c == AUTOPILOT and 1 <= s <= 250}

    def with_lists(self) -> set[int]:
        now = self.now_s()  # (`rovers` takes the lists kept by the raw lane first)
        stale = self.controller.config.topology.stale_s
        return {
            r
            for r, i in self.inbound.rovers.items()
            if i.last_list_s is not None and now - i.last_list_s <= stale
        }

    def ready_rovers(self) -> list[int]:
        """Rovers with a live autopilot and neighbour lists arriving from their companion."""
        aps = self.autopilots()
        return sorted(r for r in self.with_lists() if r in aps and not aps[r].lost)

    # -- the tick -----------------------------------------------------------------------------

    async def _ticks(self) -> None:
        """Step the core every 1 / control_rate_hz of station time. With the vehicle clock (a
        simulation) station time follows the world, so on a machine that lags real time x
        --speedup the ticks, and the commands they send every rover, slow down with it: paced
        by the wall clock they kept their rate whatever the world's pace, and a lagging
        machine spent more per simulated second the further it fell behind (rv-sitl takes
        every command in too). A clock that stands still (no source heard) holds a tick back
        for TICK_WAIT_PERIODS wall periods at most, so the station still ticks."""
        period_s = 1.0 / self.config.control_rate_hz
        wall_period_s = period_s / self.config.speedup
        loop = asyncio.get_running_loop()
        due_s = self.now_s()
        while True:
            self.tick()
            now_s = self.now_s()
            # on schedule; never more than a period ahead of the clock (it may have stood
            # still) and, far behind, the next tick at once rather than a burst of them
            due_s = min(max(due_s + period_s, now_s), now_s + period_s)
            give_up = loop.time() + TICK_WAIT_PERIODS * wall_period_s
            # a quarter period at least between two ticks whatever the clock says, for what
            # the loop receives (a station slower than its ticks does not tick back to back)
            await asyncio.sleep(wall_period_s / 4)
            while (left := due_s - self.now_s()) > TICK_EARLY * period_s:
                wall_left = give_up - loop.time()
                if wall_left <= 0:
                    break
                step = max(left / self.config.speedup, wall_period_s / 4)
                await asyncio.sleep(min(step, wall_left))

    def tick(self) -> StepResult:
        now = self.now_s()
        self.inbound.expire(now)
        result = self.feed.step(now)
        self.result = result
        for event in result.events:
            self._publish(_from_core(event))
        if self.controller.started:
            self.record.note(result)
            self._react(result)
        if self.phase in DRIVING:
            self._engage_late(now)
            self._send(result)
        return result

    def _engage_late(self, now_s: float) -> None:
        """Engage every ready rover the run has not engaged yet (in the background)."""
        # who is not engaged is asked first: once a run is up that is nobody, and then no
        # rover's lists are judged fresh at all (1000 a tick at 1000 rovers)
        engaged, engaging = self._engaged, self._engaging
        waiting = [r for r in self.inbound.rovers if r not in engaged and r not in engaging]
        if not waiting:
            return
        fresh = self.with_lists()
        for rover in sorted(r for r in waiting if r in fresh):  # as `ready_rovers` orders them
            autopilot = self.link.registry.get((rover, AUTOPILOT)) if 1 <= rover <= 250 else None
            if autopilot is None or autopilot.lost:
                continue
            if rover in self.controller.faulty or self.link.conflicted(rover):
                continue
            tries, last_s = self._engage_tries.get(rover, (0, -math.inf))
            if tries >= ENGAGE_TRIES or now_s - last_s < ENGAGE_RETRY_S:
                continue
            self._engaging.add(rover)
            self._spawn(self._engage_late_one(rover))

    def _react(self, result: StepResult) -> None:
        for event in result.events:
            if event.kind is EventKind.FAULT and event.rover_id is not None:
                self._spawn(self._hold([event.rover_id], "faulty"))
            if event.kind is EventKind.LEADER_LOST:
                self._leader_lost(event.rover_id)
        if result.gathered and self.phase is Phase.RUNNING:
            self.phase = Phase.GATHERED
            self.emit(
                "phase", detail=f"gathered at {rover_label(self.controller.root, self.names())}"
            )
            if self.config.hold_when_gathered and self.controller.goal is None:
                self._spawn(self.finish(Phase.DONE))
        if self.phase is Phase.GATHERED and self.controller.goal is not None:
            self.phase = Phase.GOAL

    def _leader_lost(self, lost: int | None) -> None:
        """Every rover already waits (no root, no tree: zero velocity in GUIDED, so that a new
        leader sets them off at once); name the next leader, or tell the operator to."""
        if self.config.on_leader_lost == "next":
            pick = next_leader(self.controller.topology.graph, self.controller.faulty)
            if pick is not None:
                gone = "the leader" if lost is None else rover_label(lost, self.names())
                self.set_leader(pick, why=f"{gone} lost; --on-leader-lost next: {RULE}")
                return
        self.emit(
            "hold",
            lost,
            detail="leader lost: every rover waits (zero velocity) until a new leader is named",
            warning=True,
        )

    def status_note(self) -> str:
        """What the operator must know now, for the status line (empty: nothing)."""
        if self.controller.started and self.controller.root_lost:
            root = rover_label(self.controller.root, self.names())
            return f"LEADER {root} LOST: every rover holds, name a new leader"
        return ""

    def _send(self, result: StepResult) -> None:
        """Each command `sendable` lets through to its rover, as the pacer lets it go (a held
        rover's stop: every tick for a second, then at 2 Hz; gcs_rv/station/pacing.py); a
        rover barred is held, or its id is claimed by two sources (who would it reach? the
        rover stops by itself, Rover's 3 s)."""
        barred = self._held | self.link.sources.conflicted_systems()
        sending = self.pacer.due(
            sendable(result.commands, self._engaged, self.autopilot_ids(), barred), result.t_s
        )
        if not sending:
            return
        self.link.send_velocities([(c.rover_id, c.vx_m_s, c.vy_m_s) for c in sending])
        self.commanded.update({c.rover_id: c for c in sending})
        self.record.note_sent(sending)

    async def _statuses(self) -> None:
        """Each companion hears its rover's role (its target, for eq. 10 at the rover)."""
        period = 1.0 / (self.config.status_rate_hz * self.config.speedup)
        while True:
            await asyncio.sleep(period)
            if self.result is None:
                continue
            tree = self.result.tree
            for v in self.result.views:
                if not self.link.has_route(v.rover_id, COMPANION):
                    continue
                depth = tree.depth(v.rover_id) if v.rover_id in tree.members else None
                status = RendezvousStatus(
                    v.rover_id,
                    self.now_s(),
                    wire_state(v.state),
                    v.target_id,
                    v.parent_id,
                    tree.root,
                    depth,
                )
                self.link.send(encode_rendezvous_status(status), v.rover_id, COMPANION)

    # -- operator actions ---------------------------------------------------------------------

    async def start(self) -> list[int]:
        """GUIDED and arm every ready rover, then run Algorithm 1; returns the rovers started."""
        self.phase = Phase.STARTING
        rovers = self.ready_rovers()
        self.emit("phase", detail=f"starting {len(rovers)} rovers: {rovers}")
        ok = await asyncio.gather(*(self._engage_one(r) for r in rovers))
        started = [r for r, good in zip(rovers, ok, strict=True) if good]
        self.feed.start(self.now_s())
        self.record.started_s = self.now_s()
        self.phase = Phase.RUNNING
        self.emit(
            "phase", detail=f"running, leader {rover_label(self.controller.root, self.names())}"
        )
        return started

    async def _engage_one(self, rover: int, late: bool = False) -> bool:
        """GUIDED and arm one rover and account for it: engaged, or held until tried again."""
        self._engaging.add(rover)
        tries, _ = self._engage_tries.get(rover, (0, -math.inf))
        self._engage_tries[rover] = (tries + 1, self.now_s())
        if tries == 0:
            self._spawn(self._request_streams(rover))
        try:
            ok = await self._engage(rover)
        finally:
            self._engaging.discard(rover)
        if ok:
            self._engaged.add(rover)
            self._held.discard(rover)
            if late:
                self.emit("engaged", rover, detail="was not ready at start: now GUIDED and armed")
        else:
            self._held.add(rover)
        return ok

    async def _request_streams(self, rover: int) -> None:
        """SET_MESSAGE_INTERVAL for STREAMS_HZ, one after the other (their acks carry the
        same command id); a refusal is a warning, not a reason to hold the rover."""
        for name, rate_hz in STREAMS_HZ.items():
            try:
                await self.link.set_message_interval(rover, name, rate_hz)
            except CommandError as exc:
                self.emit(
                    "streams_refused",
                    rover,
                    detail=f"{name} at {rate_hz:g} Hz: {exc}",
                    warning=True,
                )

    async def _engage_late_one(self, rover: int) -> None:
        await self._engage_one(rover, late=True)

    async def _engage(self, rover: int) -> bool:
        try:
            try:
                await self.link.set_mode(rover, "GUIDED")
            except CommandError:
                if not await self.link.set_ekf_origin(rover, *self.config.ekf_origin):
                    raise
                self.emit("ekf_origin_set", rover, detail="GPS-less rover given an origin")
                await self.link.set_mode(rover, "GUIDED")
            await self.link.arm(rover)
        except CommandError as exc:
            self.emit("command_refused", rover, detail=f"GUIDED/arm: {exc}", warning=True)
            return False
        return True

    async def _hold(self, rovers: list[int], why: str) -> None:
        self._held.update(rovers)
        results = await asyncio.gather(
            *(self.link.set_mode(r, "HOLD") for r in rovers), return_exceptions=True
        )
        for r, res in zip(rovers, results, strict=True):
            if isinstance(res, BaseException):
                self.emit("command_refused", r, detail=f"HOLD ({why}): {res}", warning=True)
        self.emit("hold", detail=f"{why}: {rovers}")

    async def pause(self) -> None:
        self.phase = Phase.PAUSED
        self.feed.pause(self.now_s(), True)
        await self._hold(sorted(self.autopilots()), "pause")

    async def resume(self) -> None:
        rovers = [r for r in sorted(self.autopilots()) if r not in self.controller.faulty]
        self._held.difference_update(rovers)
        await asyncio.gather(*(self._engage_one(r) for r in rovers))
        self.feed.pause(self.now_s(), False)
        self.phase = Phase.RUNNING
        self.emit("phase", detail="resumed")

    async def abort(self) -> None:
        await self.finish(Phase.ABORTED)

    async def finish(self, phase: Phase) -> None:
        self.phase = phase
        await self._hold(sorted(self.autopilots()), phase.value)
        self.emit("phase", detail=phase.value)

    def set_leader(self, rover: int, why: str = "new leader") -> None:
        self.feed.set_root(self.now_s(), rover)
        self.emit("leader", rover, detail=why)
        if self.phase in (Phase.GATHERED, Phase.DONE):
            self.phase = Phase.RUNNING

    def set_goal(self, heading_deg: float, distance_m: float) -> None:
        self.feed.set_goal(self.now_s(), math.radians(heading_deg), distance_m)
        self.emit("goal", self.controller.root, detail=f"{heading_deg:.0f} deg, {distance_m} m")

    async def set_mode(self, rovers: list[int], mode: str) -> None:
        for r in rovers:
            try:
                await self.link.set_mode(r, mode)
            except CommandError as exc:
                self.emit("command_refused", r, detail=f"{mode}: {exc}", warning=True)

    async def arm(self, rovers: list[int], arm: bool) -> None:
        for r in rovers:
            try:
                await self.link.arm(r, arm)
            except CommandError as exc:
                self.emit(
                    "command_refused",
                    r,
                    detail=f"{'arm' if arm else 'disarm'}: {exc}",
                    warning=True,
                )

    def _spawn(self, coro: Coroutine[Any, Any, None]) -> None:
        """Run an action in the background, owned by the station (cancelled on exit)."""
        task = asyncio.ensure_future(coro)
        self._tasks.append(task)
        task.add_done_callback(lambda t: self._tasks.remove(t) if t in self._tasks else None)

    @property
    def moving(self) -> bool:
        views = self.result.views if self.result else ()
        return self.phase in DRIVING and any(v.state is RoverState.MOVING for v in views)


def sendable(
    commands: Iterable[VelocityCommand],
    engaged: AbstractSet[int],
    autopilots: AbstractSet[int],
    barred: AbstractSet[int],
) -> list[VelocityCommand]:
    """The commands a station sends: to rovers set to GUIDED and armed in this run, whose
    autopilot it has heard, not barred. (Sets made once a tick, one test a command: 1000
    commands a tick at 1000 rovers; the tick bench sends by it too.)"""
    return [
        c
        for c in commands
        if c.rover_id in engaged and c.rover_id in autopilots and c.rover_id not in barred
    ]


def _from_core(event: Event) -> StationEvent:
    warning = event.kind in (EventKind.FAULT, EventKind.ROVER_LOST, EventKind.LEADER_LOST)
    return StationEvent(
        event.t_s, event.kind.value, event.rover_id, event.other_id, event.detail, warning
    )
