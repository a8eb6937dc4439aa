"""Headless runs: wait for the fleet, start, print one progress line a second, finish.

The outcome is `gathered` (every reachable, non-faulty rover met the leader), `timeout` or
`aborted`; every rover is put in HOLD at the end either way.
"""

from __future__ import annotations

import asyncio
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from gcs_rv.labels import rover_label
from gcs_rv.station.station import Phase, Station, StationEvent


@dataclass(frozen=True, slots=True)
class HeadlessConfig:
    start: bool = True
    expect: int | None = None  # start once this many rovers are ready (else: when it settles)
    settle_s: float = 3.0  # simulated seconds without a new rover before starting
    hold_s: float = 10.0  # simulated seconds more, at most, while an edge is coming up
    fleet_timeout_s: float = 60.0  # wall seconds to wait for the fleet (processes start in
    # wall time, whatever the speedup)
    timeout_s: float = 1800.0  # simulated seconds for the whole run
    progress_period_s: float = 1.0  # wall seconds between progress lines
    verbose: bool = False  # every event, not only the noteworthy ones


def progress_line(station: Station) -> str:
    result = station.result
    views = result.views if result else ()
    counts = Counter(v.state.value for v in views)
    arrived = counts.get("arrived", 0) + counts.get("following", 0)
    others = len([v for v in views if v.state.value not in ("root", "faulty", "lost")])
    parts = [f"t={station.now_s():7.1f}s", f"{station.phase.value}", f"gathered {arrived}/{others}"]
    parts += [f"{k} {n}" for k, n in sorted(counts.items()) if k not in ("arrived", "root")]
    g = station.controller.topology.graph
    parts.append(f"edges {g.number_of_edges()}")
    parts.append(f"rebuilds {station.controller.tree_rebuilds}")
    if note := station.status_note():
        parts.append(note)
    return "  ".join(parts)


NOTEWORTHY = frozenset(
    {
        "fault",
        "rover_lost",
        "encounter",
        "retargeted",
        "root_changed",
        "leader_lost",
        "gathered",
        "goal_started",
        "goal_reached",
        "command_refused",
        "phase",
        "hold",
        "leader",
        "recorder",
        "engaged",
        "streams_refused",
        "goal",
        "ekf_origin_set",
        "id_conflict",
        "id_conflict_resolved",
    }
)


def _say_event(
    say: Callable[[str], None], event: StationEvent, verbose: bool, names: dict[int, str]
) -> None:
    if verbose or event.kind in NOTEWORTHY:
        say(f"  {event.t_s:8.1f}s  {'! ' if event.warning else ''}{event.text(names)}")


def connected(station: Station, rovers: list[int]) -> bool:
    """Are all these rovers in the leader's component of G (the tree would span them)?"""
    result = station.result
    return result is not None and all(r in result.tree.members for r in rovers)


@dataclass(slots=True)
class FleetGate:
    """When a headless run starts: once `expect` rovers are ready (or, without `expect`, any),
    G connects them to the leader, and the ready set has stayed so for `settle_s`; and then
    not while an edge among them is coming up (one end senses the other above the neighbour
    threshold and its debounce runs), for at most `hold_s` more. A marginal edge can come up
    seconds after the rest of G, and the tree it makes is the one the run should begin with
    (the paper's field layout has three such edges near R_m - epsilon); an edge that flaps
    for ever holds the start only `hold_s`."""

    expect: int | None
    settle_s: float
    hold_s: float
    seen: list[int] = field(default_factory=list)
    changed_at_s: float = 0.0
    holding: bool = False  # the last call kept it shut only for an edge coming up

    def ready(self, now_s: float, ready: list[int], connected: bool, coming_up: bool) -> bool:
        if ready != self.seen or not connected:
            self.seen, self.changed_at_s = ready, now_s
        enough = len(ready) >= self.expect if self.expect is not None else bool(ready)
        held_s = now_s - self.changed_at_s
        self.holding = False
        if not (enough and connected and held_s >= self.settle_s):
            return False
        self.holding = coming_up and held_s < self.settle_s + self.hold_s
        return not self.holding


def coming_up_among(station: Station, rovers: list[int]) -> list[tuple[int, int]]:
    members = set(rovers)
    pairs = station.controller.topology.coming_up()
    return sorted((a, b) for a, b in pairs if a in members and b in members)


async def wait_for_fleet(
    station: Station, cfg: HeadlessConfig, say: Callable[[str], None] = print
) -> list[int]:
    """The ready rovers once `FleetGate` opens; at the fleet timeout, whatever is ready."""
    deadline = time.monotonic() + cfg.fleet_timeout_s
    gate = FleetGate(cfg.expect, cfg.settle_s, cfg.hold_s, changed_at_s=station.now_s())
    told: set[tuple[int, int]] = set()
    while time.monotonic() < deadline:
        ready = station.ready_rovers()
        pending = coming_up_among(station, ready)
        if gate.ready(station.now_s(), ready, connected(station, ready), bool(pending)):
            return ready
        if gate.holding and (new := [p for p in pending if p not in told]):
            told.update(new)
            names = station.names()
            edges = ", ".join(f"{rover_label(a, names)}-{rover_label(b, names)}" for a, b in new)
            say(f"  {station.now_s():8.1f}s  holding the start: edge {edges} coming up")
        await station.sim_sleep(0.2)
    return gate.seen


async def run_headless(
    station: Station,
    cfg: HeadlessConfig,
    say: Callable[[str], None] = print,
) -> str:
    """Returns the outcome; the caller builds the summary from the station."""
    station.on_event(lambda e: _say_event(say, e, cfg.verbose, station.names()))
    say(f"waiting for the fleet (expect {cfg.expect or 'any'}) ...")
    fleet = await wait_for_fleet(station, cfg, say)
    station.phase = Phase.READY if fleet else Phase.WAITING
    say(f"fleet: {len(fleet)} rovers ready {fleet}")
    if not fleet:
        return "timeout"
    if not cfg.start:
        say("not started (--start not given): watching only")
    else:
        started = await station.start()
        leader = rover_label(station.controller.root, station.names())
        say(f"started {len(started)} rovers in GUIDED, leader {leader}")
    t_end = station.now_s() + cfg.timeout_s
    next_line = time.monotonic()
    while station.now_s() < t_end:
        if station.phase in (Phase.DONE, Phase.ABORTED):
            break
        if time.monotonic() >= next_line:
            say(progress_line(station))
            next_line += cfg.progress_period_s
        await asyncio.sleep(0.05)
    say(progress_line(station))
    if station.phase is Phase.DONE:
        return "gathered"
    if station.phase is Phase.ABORTED:
        return "aborted"
    await station.finish(Phase.DONE)
    return "gathered" if station.record.gathered_s is not None else "timeout"
