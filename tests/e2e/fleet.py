"""A simulated fleet the test owns (rv-sitl and one rv-companion per rover, as `gcs-rv demo`
starts them), so that ground stations can come and go against it; and the simulator's ground
truth, kept here and passed on to the station of the moment."""

from __future__ import annotations

import argparse
import contextlib
import json
import socket
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs_rv.demo import Children, companion_commands, sitl_command
from tests.ports import sim_base

TRUTH_OFFSET = 952  # the test's own truth port, in the base's block beside the station's


@dataclass(frozen=True, slots=True)
class Frame:
    wall_s: float  # when it arrived here (time.monotonic)
    t_s: float  # the simulator's time
    speed_m_s: dict[int, float]
    mode: dict[int, int]


@dataclass
class Truth:
    """Every truth frame received, relayed on to `relay_to` (the station's --truth)."""

    sock: socket.socket
    relay_to: tuple[str, int]
    frames: list[Frame] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)
    stop: threading.Event = field(default_factory=threading.Event)

    def run(self, deadline_s: float) -> None:
        self.sock.settimeout(0.2)
        while not self.stop.is_set() and time.monotonic() < deadline_s:
            try:
                data = self.sock.recv(1 << 20)
            except TimeoutError:
                continue
            except OSError:
                return
            with contextlib.suppress(OSError):
                self.sock.sendto(data, self.relay_to)
            frame = json.loads(data)
            rovers = frame["rovers"]
            with self.lock:
                self.frames.append(
                    Frame(
                        time.monotonic(),
                        float(frame["t_s"]),
                        {int(r["id"]): float(r["speed_m_s"]) for r in rovers},
                        {int(r["id"]): int(r["mode"]) for r in rovers},
                    )
                )

    def snapshot(self) -> list[Frame]:
        with self.lock:
            return list(self.frames)

    def latest(self) -> Frame | None:
        with self.lock:
            return self.frames[-1] if self.frames else None

    def wait_until(self, t_s: float, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            last = self.latest()
            if last is not None and last.t_s >= t_s:
                return
            time.sleep(0.05)
        raise AssertionError(f"the simulator did not reach t={t_s:.1f} s")


@dataclass(frozen=True, slots=True)
class FleetPorts:
    station: int  # the station listens here, and for truth on station + 1
    base: int  # rv-sitl's base port

    @property
    def truth(self) -> int:
        return self.base + TRUTH_OFFSET


def fleet_ports() -> FleetPorts:
    base = sim_base(extra=(950, 951, TRUTH_OFFSET))
    return FleetPorts(base + 950, base)


def demo_args(ports: FleetPorts, scenario: str, speedup: float) -> argparse.Namespace:
    """What `gcs-rv demo` would have parsed, for its command builders."""
    return argparse.Namespace(
        scenario=scenario,
        scenario_file=None,
        seed=0,
        speedup=speedup,
        port=ports.station,
        base_port=ports.base,
        rovers=None,
        leader=None,
        no_position=False,
        vehicles=None,
        signing_key=None,
    )


@contextlib.contextmanager
def fleet(
    log_dir: Path, scenario: str, rovers: list[int], speedup: float, deadline_s: float
) -> Iterator[tuple[FleetPorts, Truth]]:
    """rv-sitl (truth at 10 simulated Hz, to us) and the companions, until the block ends."""
    ports = fleet_ports()
    args = demo_args(ports, scenario, speedup)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", ports.truth))
    truth = Truth(sock, ("127.0.0.1", ports.station + 1))
    reader = threading.Thread(target=truth.run, args=(deadline_s,), daemon=True)
    children = Children(log_dir)
    try:
        reader.start()
        children.spawn("rv-sitl", [*sitl_command(args, ports.truth), "--truth-rate", "10"])
        for i, cmd in enumerate(companion_commands(args, rovers, "field")):
            children.spawn(f"rv-companion-{i}", cmd)
        yield ports, truth
    finally:
        children.stop()
        truth.stop.set()
        reader.join(2.0)
        sock.close()


def station_command(
    ports: FleetPorts, speedup: float, log: Path, summary: Path, *extra: str
) -> list[str]:
    """`gcs-rv run` as the demo runs its station (headless, started by itself)."""
    return [
        sys.executable,
        "-m",
        "gcs_rv.cli",
        "run",
        "--connect",
        f"udpin:127.0.0.1:{ports.station}",
        "--truth",
        f"udpin:127.0.0.1:{ports.station + 1}",
        "--headless",
        "--start",
        "--expect",
        "4",
        "--speedup",
        str(speedup),
        "--vehicle-clock",
        "--profile",
        "field",
        "--root",
        "1",
        "--log",
        str(log),
        "--summary-json",
        str(summary),
        *extra,
    ]


def truth_json(frames: list[Frame]) -> list[dict[str, Any]]:
    """For a failure message."""
    return [{"t_s": f.t_s, "speed": f.speed_m_s} for f in frames]
