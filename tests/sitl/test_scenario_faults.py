"""Scenarios from TOML (and the one-line errors of a bad file), and the faults a scenario can
carry: a radio link cut between two rovers, loss and latency on the ground-station link (real
UDP on 127.0.0.1, the real codec)."""

from __future__ import annotations

import asyncio
import contextlib
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gcs_rv.link.endpoint import Endpoint, EndpointKind
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.scenario import ScenarioError, load_toml
from sitl.service import RoverPort, gcs_fault
from sitl.world import Circle, Polygon

D = load_dialect()

GOOD = """
name = "yard"
description = "three rovers in a yard"
leader = 1
sensing_range_m = 40.0
encounter_m = 2.0
max_speed_m_s = 0.2
timeout_s = 600.0

[radio]
near_m = 2.0
near_dbm = -22.0
far_m = 40.0
far_dbm = -80.0

[[rovers]]
system_id = 1
x_m = 0.0
y_m = 0.0

[[rovers]]
system_id = 2
x_m = 20.0
y_m = 0.0
yaw_deg = 180.0
name = "north"

[[rovers]]
system_id = 3
x_m = 10.0
y_m = 10.0

[[obstacles]]
centre = [10.0, -5.0]
radius_m = 0.5
blocks_los = false

[[obstacles]]
vertices = [[30.0, 30.0], [32.0, 30.0], [32.0, 32.0]]

[[faults]]
kind = "link_cut"
rover = 1
other = 2
at_s = 5.0

[[faults]]
kind = "gcs_link"
rover = 3
loss = 0.3
latency_s = 0.2
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_a_toml_scenario_loads_whole(tmp_path: Path) -> None:
    s = load_toml(write(tmp_path, GOOD))
    assert (s.name, s.leader, s.sensing_range_m, s.timeout_s) == ("yard", 1, 40.0, 600.0)
    assert [(r.system_id, r.x_m, r.yaw_deg) for r in s.rovers] == [
        (1, 0.0, 0.0),
        (2, 20.0, 180.0),
        (3, 10.0, 0.0),
    ]
    assert s.rovers[1].name == "north"
    circle, poly = s.obstacles
    assert isinstance(circle, Circle) and not circle.blocks_los
    assert isinstance(poly, Polygon) and poly.blocks_los and len(poly.vertices) == 3
    assert [(f.kind, f.rover, f.other, f.at_s) for f in s.faults] == [
        ("link_cut", 1, 2, 5.0),
        ("gcs_link", 3, 0, None),
    ]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("x_m = 20.0\ny_m = 0.0\nyaw_deg", 'x_m = "far"\ny_m = 0.0\nyaw_deg'), "rovers[1].x_m"),
        (("near_m = 2.0", "near_m = 2.0\nbogus = 1"), "radio.bogus: unknown field"),
        (('kind = "link_cut"', 'kind = "meteor"'), "faults.kind"),
        (("loss = 0.3", "loss = 3.0"), "faults.loss"),
        (("leader = 1", "leader = 9"), "leader: 9"),
        (("max_speed_m_s = 0.2", "max_speed_m_s = 0.2\nspeed = 1"), "speed: unknown field"),
        (("[radio]", "[radiox]"), "radio"),
        (("centre = [10.0, -5.0]\n", ""), "obstacles[0]"),
        (("other = 2", "other = 1"), "faults.other"),
        (("name = ", "name = = "), "not valid TOML"),
    ],
)
def test_a_bad_file_names_the_field(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    old, new = change
    assert old in GOOD
    with pytest.raises(ScenarioError) as err:
        load_toml(write(tmp_path, GOOD.replace(old, new, 1)))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_rv_sitl_says_what_is_wrong_in_one_line_and_exits_2(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("loss = 0.3", 'loss = "lots"'))
    out = subprocess.run(
        [sys.executable, "-m", "sitl.cli", "--scenario-file", str(path), "--describe"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "faults[1].loss" in out.stderr
    assert "Traceback" not in out.stderr


def test_a_link_cut_takes_the_radio_link_down_at_its_time(tmp_path: Path) -> None:
    sim = Simulation(load_toml(write(tmp_path, GOOD)), D, seed=1)
    sim.step(0.05)
    assert sim.link_up(1, 2) and sim.link_up(1, 3) and sim.link_up(2, 3)
    while sim.now_s < 4.9:
        sim.step(0.05)
    assert sim.link_up(1, 2)
    while sim.now_s < 5.1:
        sim.step(0.05)
    assert not sim.link_up(1, 2), "cut at 5 s"
    assert sim.link_up(1, 3) and sim.link_up(2, 3), "only the one link"
    cut = sim.link(1, 2)
    assert cut is not None and cut.rssi_dbm > -80.0  # in range; the fault cut it


def test_the_gcs_link_fault_applies_to_its_rover_only(tmp_path: Path) -> None:
    s = load_toml(write(tmp_path, GOOD))
    assert gcs_fault(s, 1) is None and gcs_fault(s, 2) is None
    f = gcs_fault(s, 3)
    assert f is not None and (f.loss, f.latency_s, f.from_s) == (0.3, 0.2, 0.0)


async def _send_and_count(
    port_fault_rover: int, n: int, tmp_path: Path
) -> tuple[int, int, list[float]]:
    """Rover `port_fault_rover` sends n heartbeats through its RoverPort to a socket of ours;
    (received, dropped by the port, arrival delays in s)."""
    s = load_toml(write(tmp_path, GOOD))
    sim = Simulation(s, D, seed=1)
    loop = asyncio.get_running_loop()
    got: list[float] = []
    expect = [n]
    all_in = asyncio.Event()

    class Sink(asyncio.DatagramProtocol):
        def datagram_received(self, data: bytes, addr: object) -> None:
            got.append(time.monotonic())
            if len(got) >= expect[0]:
                all_in.set()

    sink, _ = await loop.create_datagram_endpoint(Sink, local_addr=("127.0.0.1", 0))
    # The delayed frames arrive in one burst 200 ms on: a default receive buffer (~270 small
    # datagrams) overflows now and then, and the kernel drops what the test then misses.
    sink.get_extra_info("socket").setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    host, port = sink.get_extra_info("sockname")[:2]
    rover = RoverPort(
        sim,
        port_fault_rover,
        Endpoint(EndpointKind.UDP_OUT, host, port),
        gcs_fault(s, port_fault_rover),
        np.random.default_rng(7),
    )
    await rover.open()
    sent_at = time.monotonic()
    try:
        for _ in range(n):  # bounded
            rover.send([D.MAVLink_heartbeat_message(10, 3, 129, 15, 4, 3)])
            await asyncio.sleep(0)
        expect[0] = n - rover.dropped  # the port decides loss as it sends
        if len(got) >= expect[0]:
            all_in.set()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(all_in.wait(), 3.0)
    finally:
        await rover.close()
        sink.close()
    return len(got), rover.dropped, [t - sent_at for t in got]


async def test_loss_and_latency_on_the_ground_station_link(tmp_path: Path) -> None:
    received, dropped, delays = await _send_and_count(3, 400, tmp_path)
    assert received + dropped == 400
    assert 0.22 <= dropped / 400 <= 0.38  # 30 % loss, seeded
    assert min(delays) >= 0.2 - 0.01  # nothing arrives before its 200 ms latency
    clean_received, clean_dropped, clean_delays = await _send_and_count(2, 400, tmp_path)
    assert (clean_received, clean_dropped) == (400, 0)
    assert min(clean_delays) < 0.2
