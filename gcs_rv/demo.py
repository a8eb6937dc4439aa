"""gcs-rv demo: the simulator, the companions and the station, on loopback, in one command.

rv-sitl and the companions run as child processes (for a large fleet one companion process
hosts several rovers, each with its own sockets); the station runs here, in the TUI or
headless. Children write their output to files beside the log, are told to stop on exit or
Ctrl-C, killed if they do not, and die with us if we are killed (PR_SET_PDEATHSIG): no orphans.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

ROVERS_PER_PROCESS = 16


class DemoError(RuntimeError):
    """The demo could not be set up (one line for the user)."""


def _die_with_parent() -> None:  # runs in the child between fork and exec
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def describe(args: argparse.Namespace) -> dict[str, Any]:
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli",
        "--scenario",
        args.scenario,
        "--seed",
        str(args.seed),
        "--describe",
    ]
    cmd += _scenario_file(args)
    if args.rovers is not None:
        cmd += ["--rovers", str(args.rovers)]
    if getattr(args, "leader", None) is not None:
        cmd += ["--leader", str(args.leader)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)
    if out.returncode != 0:
        raise DemoError(
            out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "rv-sitl failed"
        )
    result: dict[str, Any] = json.loads(out.stdout)
    return result


def _scenario_file(args: argparse.Namespace) -> list[str]:
    path = getattr(args, "scenario_file", None)
    return [] if path is None else ["--scenario-file", str(path)]


def sitl_command(args: argparse.Namespace, truth_port: int) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli",
        "--scenario",
        args.scenario,
        "--seed",
        str(args.seed),
        "--speedup",
        str(args.speedup),
        "--gcs",
        f"udpout:127.0.0.1:{args.port}",
        "--truth",
        f"udpout:127.0.0.1:{truth_port}",
        "--base-port",
        str(args.base_port),
        *_scenario_file(args),
    ]
    if args.rovers is not None:
        cmd += ["--rovers", str(args.rovers)]
    if getattr(args, "leader", None) is not None:
        cmd += ["--leader", str(args.leader)]
    if args.no_position:
        cmd.append("--no-position")
    if args.vehicles:
        cmd += ["--vehicles", args.vehicles]
    return cmd + _signing(args)


def _signing(args: argparse.Namespace) -> list[str]:
    key = getattr(args, "signing_key", None)
    return [] if key is None else ["--signing-key", str(key)]


def companion_commands(
    args: argparse.Namespace, rovers: list[int], profile: str
) -> list[list[str]]:
    groups = [rovers[i : i + ROVERS_PER_PROCESS] for i in range(0, len(rovers), ROVERS_PER_PROCESS)]
    large = len(rovers) > 8
    if not large:
        groups = [[r] for r in rovers]  # a small fleet: one process per rover, as on real rovers
    # Every simulated companion has its own link to the station, which hears each rover's
    # list directly: forwarding every advert too costs the station N^2 pages a round (3,600 a
    # round for sim-60, all duplicates), so a large fleet does not; a small one keeps the path.
    forward = ["--no-flooding-forward-to-station"] if large else []
    return [
        [
            sys.executable,
            "-m",
            "companion.cli",
            "--sim",
            "--rovers",
            ",".join(map(str, g)),
            "--base-port",
            str(args.base_port),
            "--gcs",
            f"udpout:127.0.0.1:{args.port}",
            "--speedup",
            str(args.speedup),
            "--profile",
            profile,
            *forward,
            *_signing(args),
        ]
        for g in groups
    ]


class Children:
    """Child processes owned by the demo; `stop()` ends them all, whatever happens."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[tuple[str, subprocess.Popen[bytes], IO[bytes]]] = []

    def spawn(self, name: str, cmd: list[str]) -> None:
        out = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed in stop()
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.Popen(
            cmd, stdout=out, stderr=subprocess.STDOUT, env=env, preexec_fn=_die_with_parent
        )
        self.procs.append((name, proc, out))

    def dead(self) -> list[str]:
        return [
            f"{name} (exit {p.returncode})" for name, p, _ in self.procs if p.poll() is not None
        ]

    def stop(self, grace_s: float = 3.0) -> None:
        for _, proc, _ in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        for _, proc, out in self.procs:
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(max(deadline - time.monotonic(), 0.01))
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            out.close()


@contextlib.contextmanager
def fleet(args: argparse.Namespace, scenario: dict[str, Any], log_dir: Path) -> Iterator[Children]:
    children = Children(log_dir)
    try:
        children.spawn("rv-sitl", sitl_command(args, args.port + 1))
        for i, cmd in enumerate(companion_commands(args, scenario["rovers"], scenario["profile"])):
            children.spawn(f"rv-companion-{i}", cmd)
        yield children
    finally:
        children.stop()


def station_args(args: argparse.Namespace, scenario: dict[str, Any]) -> argparse.Namespace:
    """The `gcs-rv run` options the demo gives its station."""
    return argparse.Namespace(
        connect=f"udpin:127.0.0.1:{args.port}",
        truth=f"udpin:127.0.0.1:{args.port + 1}",
        root=scenario["leader"],
        profile=scenario["profile"],
        headless=args.headless,
        start=args.headless,
        expect=len(scenario["rovers"]),
        timeout=args.timeout,
        speedup=args.speedup,
        summary_json=args.summary_json,
        no_faults=False,
        vehicle_clock=True,
        on_leader_lost=getattr(args, "on_leader_lost", "hold"),
        verbose=args.verbose,
        no_log=args.no_log,
        log=getattr(args, "log", None),
        signing_key=getattr(args, "signing_key", None),
    )


def run_demo(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    """Start the children, run the station until done, stop the children; (outcome, summary)."""
    from gcs_rv.cli import serve
    from gcs_rv.stopping import run_stoppable

    scenario = describe(args)
    log_dir = Path(args.log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    with fleet(args, scenario, log_dir) as children:
        time.sleep(0.5)
        if children.dead():
            raise DemoError(f"did not start: {', '.join(children.dead())}; see {log_dir}")
        return run_stoppable(serve(station_args(args, scenario), scenario["name"], args.seed))
