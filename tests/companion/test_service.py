"""The service's life cycle: clean shutdown on SIGTERM/SIGINT, reconnecting to its links.

The station test stops and restarts a test station on the companion's ground-station
endpoint (UDP and TCP): heartbeats come at 1 Hz of companion time, and lists come again.

The process test runs `rv-companion` (python -m companion.cli) as a child with a test station
listening; the reconnect test runs one companion in-process against a fake flight controller
on TCP that goes away and comes back (as a USB serial device or SITL's TCP port would).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import signal
import socket
import sys
from collections.abc import AsyncIterator
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from companion import cli
from companion import config as cfg
from companion.clock import SpeedupClock
from companion.host import build_companions
from companion.record import SweepRecorder
from companion.service import Companion
from gcs_rv.link import Link, LinkConfig, PeerCodec, Received
from gcs_rv.protocol import NeighbourList, NeighbourListAssembler, load_dialect
from sitl.scenario import paper_1
from tests.companion.live import fleet_settings, free_base_port, until
from tests.companion.synthetic import sweep_of

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
async def test_a_signal_stops_the_process_cleanly_and_finishes_the_recording(
    sig: signal.Signals, tmp_path: Path
) -> None:
    record = tmp_path / "sweeps.mcap"
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None)) as station:
        address = station.local_address
        assert address is not None
        proc = await asyncio.create_subprocess_exec(
            sys.executable,
            "-m",
            "companion.cli",
            "--sim",
            "--rovers",
            "3-4",
            "--base-port",
            str(free_base_port()),
            "--gcs",
            f"udpout:127.0.0.1:{address[1]}",
            "--speedup",
            "10",
            "--record",
            str(record),
            stderr=asyncio.subprocess.PIPE,
        )
        try:
            # a bound on a process's start (imports, the dialect), not a speed: a loaded
            # machine took more than 20 s
            await until(
                lambda: all(station.registry.get((r, 191)) for r in (3, 4)),
                60.0,
                "both companions' heartbeats",
            )
            proc.send_signal(sig)
            async with asyncio.timeout(10.0):
                _, err = await proc.communicate()
        finally:
            if proc.returncode is None:
                proc.kill()
                await proc.wait()
    assert proc.returncode == 0, err.decode()
    assert b"Traceback" not in err
    with record.open("rb") as stream:
        assert make_reader(stream).get_summary() is not None  # finished: it has a summary


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextlib.asynccontextmanager
async def companion_with_autopilot_on(
    port: int, gcs: str | None = None, clock_speedup: float = 5.0
) -> AsyncIterator[Companion]:
    """Rover 1's companion (of paper-1, no simulator running) with its autopilot on TCP."""
    gcs_flag = {} if gcs is None else {"gcs": gcs}
    settings = fleet_settings(
        paper_1(),
        free_base_port(),
        free_tcp_port(),
        5.0,
        {"autopilot": f"tcp:127.0.0.1:{port}", **gcs_flag},
    )[0]
    (companion,) = build_companions([settings], cli.resolve, SpeedupClock(clock_speedup))
    stop = asyncio.Event()
    task = asyncio.create_task(companion.run(stop))
    try:
        yield companion
    finally:
        stop.set()
        await asyncio.wait_for(task, 5.0)


class FakeAutopilot:
    """A flight controller's TCP port: heartbeats and ATTITUDE to whoever connects."""

    def __init__(self, port: int, yaw_rad: float) -> None:
        self.port, self.yaw_rad = port, yaw_rad
        self.dialect = load_dialect()
        self.writers: list[asyncio.StreamWriter] = []
        self.server: asyncio.Server | None = None

    async def _client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.writers.append(writer)
        codec = PeerCodec(self.dialect, 1, 1, datagram=False)
        d = self.dialect
        with contextlib.suppress(ConnectionError):
            while not writer.is_closing():
                writer.write(codec.pack(d.MAVLink_heartbeat_message(10, 3, 0, 4, 4, 3)))
                writer.write(
                    codec.pack(d.MAVLink_attitude_message(0, 0.0, 0.0, self.yaw_rad, 0.0, 0.0, 0.0))
                )
                await writer.drain()
                await asyncio.sleep(0.05)

    async def __aenter__(self) -> FakeAutopilot:
        self.server = await asyncio.start_server(self._client, "127.0.0.1", self.port)
        return self

    async def __aexit__(self, *exc: object) -> None:
        assert self.server is not None
        self.server.close()
        for writer in self.writers:  # the device is gone: its connections with it
            writer.close()
        await self.server.wait_closed()


async def test_the_autopilot_link_is_reopened_when_it_comes_back() -> None:
    port = free_tcp_port()
    async with companion_with_autopilot_on(port) as companion:
        await asyncio.sleep(0.3)  # nobody there yet: it keeps retrying
        assert companion.autopilot.link is None and companion.autopilot.opened == 0
        for attempt, yaw in enumerate((0.5, -1.0), start=1):
            await reconnect(companion, port, attempt, yaw)


async def reconnect(companion: Companion, port: int, attempt: int, yaw: float) -> None:
    async with FakeAutopilot(port, yaw):
        await until(lambda: companion.autopilot.opened == attempt, 10.0, "connected")
        await until(lambda: companion.state().autopilot_heard, 5.0, "heartbeats")
        await until(lambda: companion.yaw_rad == pytest.approx(yaw), 5.0, "the yaw")
    await until(lambda: companion.autopilot.link is None, 5.0, "the loss noticed")


class Station:
    """A test station on a fixed port: rover 1's companion heartbeats (with the companion's
    clock when each arrived) and the neighbour lists it receives."""

    def __init__(self, companion: Companion) -> None:
        self.companion = companion
        self.heartbeats_s: list[float] = []
        self.lists = NeighbourListAssembler()
        self.latest: NeighbourList | None = None

    def on_heartbeat(self, r: Received) -> None:
        if (r.msg.get_srcSystem(), r.msg.get_srcComponent()) == (1, 191):
            self.heartbeats_s.append(self.companion.clock())

    def on_list(self, r: Received) -> None:
        self.latest = self.lists.add(r.msg, r.t_s) or self.latest

    @contextlib.asynccontextmanager
    async def listening(self, endpoint: str) -> AsyncIterator[None]:
        async with Link.open(LinkConfig(endpoint, heartbeat_period_s=None)) as link:
            link.on("HEARTBEAT", self.on_heartbeat)
            link.on("GCSRV_NEIGHBOUR_LIST", self.on_list)
            yield


async def keep_sweeping(companion: Companion) -> None:
    while True:
        companion.on_sweep(sweep_of({2: 40.0, 3: -20.0}, level_dbm=-70.0))
        await asyncio.sleep(0.1)  # 0.5 s of companion time at 5x


async def a_station_hears(companion: Companion, endpoint: str, attempt: int) -> None:
    """A new station (handlers of its own: an old link's must not count) gets the lists and
    heartbeats at 1 Hz of companion time."""
    station = Station(companion)
    async with station.listening(endpoint):
        await until(
            lambda: (
                station.latest is not None
                and {e.system_id for e in station.latest.neighbours} == {2, 3}
            ),
            15.0,
            f"a neighbour list (station up {attempt})",
        )
        await until(lambda: len(station.heartbeats_s) >= 6, 15.0, "heartbeats")
        gaps = np.diff(station.heartbeats_s)  # companion seconds
        assert 0.7 < float(np.median(gaps)) < 1.3, gaps


@pytest.mark.parametrize(("station_ep", "gcs"), [("udpin", "udpout"), ("tcpin", "tcp")])
async def test_heartbeats_at_1_hz_and_lists_reach_a_station_that_went_away_and_came_back(
    station_ep: str, gcs: str
) -> None:
    port = free_tcp_port()
    async with companion_with_autopilot_on(free_tcp_port(), f"{gcs}:127.0.0.1:{port}") as c:
        sweeping = asyncio.create_task(keep_sweeping(c))
        try:
            for attempt in (1, 2):
                await a_station_hears(c, f"{station_ep}:127.0.0.1:{port}", attempt)
                assert c.gcs.opened == (1 if gcs == "udpout" else attempt)
                await asyncio.sleep(0.5)  # the station is gone: the companion sends on
        finally:
            sweeping.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await sweeping


async def test_sweeps_go_through_doa_and_the_tracker_into_the_state() -> None:
    async with companion_with_autopilot_on(free_tcp_port()) as companion:
        for _ in range(4):
            companion.on_sweep(sweep_of({2: 40.0, 3: -20.0}, level_dbm=-70.0))
            await asyncio.sleep(0.15)  # 0.75 s of companion time at 5x
        state = companion.state()
        assert state.sweeps == 4 and state.up == {2, 3}
        (two,) = [v for v in state.neighbours if v.system_id == 2]
        assert math.degrees(two.bearing_rad) == pytest.approx(40.0, abs=0.5)
        assert state.graph_nodes == {1} and state.flood_round > 0


async def test_a_recording_replays_through_the_whole_companion(tmp_path: Path) -> None:
    path = tmp_path / "field.mcap"
    with path.open("wb") as stream:
        recorder = SweepRecorder(stream)
        recorder.start()
        for i in range(6):
            recorder.add(sweep_of({2: 40.0, 3: -20.0}, level_dbm=-70.0), i * 500_000_000)
        recorder.finish()
    settings = cfg.check(
        cfg.combine(
            {},
            {
                "rover_id": 1,
                "source": f"replay:{path}",
                "speedup": 10.0,
                "gcs": f"udpout:127.0.0.1:{free_tcp_port()}",
                "flooding.listen": "udpin:127.0.0.1:0",
                "flooding.peers": "udpout:127.0.0.1:9",
                "detection.debounce_s": 1.0,
            },
        )
    )
    (companion,) = build_companions([settings], cli.resolve, SpeedupClock(10.0))
    assert companion.endpoints.autopilot is None  # replayed offline: no flight controller
    stop = asyncio.Event()
    task = asyncio.create_task(companion.run(stop))
    try:
        await until(lambda: companion.sweeps == 6, 5.0, "the six recorded sweeps")
        assert companion.state().up == {2, 3}
    finally:
        stop.set()
        await asyncio.wait_for(task, 5.0)


@pytest.mark.parametrize("world_pace", [1.0, 0.25])
async def test_lists_come_at_their_rate_of_companion_time_when_the_world_lags(
    world_pace: float,
) -> None:
    """At --speedup 5 with a world that keeps up (the clock at 5x) or runs at a quarter of
    that (a loaded machine: the clock follows the simulator), the lists come at
    neighbour_rate_hz of companion time; paced by the wall clock they came 4x too often in
    the lagging world, and cost a lagging machine more per simulated second."""
    port = free_tcp_port()
    gcs = f"udpout:127.0.0.1:{free_tcp_port()}"  # nobody listens: UDP sends all the same
    async with companion_with_autopilot_on(port, gcs, clock_speedup=5.0 * world_pace) as c:
        sweeping = asyncio.create_task(keep_sweeping(c))
        try:
            await until(lambda: c.lists_sent > 0, 10.0, "a first list")
            sent0, t0 = c.lists_sent, c.clock()
            await asyncio.sleep(2.0)
            rate_hz = (c.lists_sent - sent0) / (c.clock() - t0)
        finally:
            sweeping.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await sweeping
    # not above the rate (4x at a quarter pace when paced by the wall clock); below it only
    # by what a loaded machine's late sleeps cost
    assert 0.4 * c.settings.neighbour_rate_hz <= rate_hz <= 1.3 * c.settings.neighbour_rate_hz
