"""gcs-rv: the ground station (run), the one-command demo (demo).

    gcs-rv run --connect udpin:0.0.0.0:14550 --root 1            # the TUI
    gcs-rv run --connect udpin:0.0.0.0:14550 --headless --start   # no TUI, summary at the end
    gcs-rv demo --scenario paper-3                                # simulator + companions + TUI

Exit codes: 0 gathered, 1 not gathered (timeout, aborted, too many faults), 2 bad usage.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from gcs_rv.cliargs import OneLineParser
from gcs_rv.link import Link, LinkConfig
from gcs_rv.link.endpoint import EndpointError, parse_endpoint
from gcs_rv.link.signing import SigningConfig, SigningKeyError, load_signing
from gcs_rv.link.transport import LinkOpenError
from gcs_rv.log import Recorder, open_recorder, run_attachments, run_metadata
from gcs_rv.log import cli as log_cli
from gcs_rv.log.watch import watch_recorder
from gcs_rv.station.collector import tune_collector
from gcs_rv.station.headless import HeadlessConfig, run_headless
from gcs_rv.station.profiles import PROFILES
from gcs_rv.station.recording import NoRecorder
from gcs_rv.station.station import Station, StationConfig
from gcs_rv.station.summary import summary
from gcs_rv.station.truth import TruthState, listen
from gcs_rv.stopping import run_stoppable


class UsageError(ValueError):
    """Bad command-line input: one line on stderr, exit code 2."""


def add_station_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--root", type=int, default=1, help="system id of the leader (the rendezvous point)"
    )
    p.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="field",
        help="thresholds and speeds: the paper's field experiment or its 60-robot simulation",
    )
    p.add_argument("--headless", action="store_true", help="no TUI: progress lines and a summary")
    p.add_argument(
        "--start",
        action="store_true",
        help="start the rendezvous by itself, unasked, once the fleet is ready: the ready "
        f"rovers unchanged for {HeadlessConfig().settle_s:g} simulated s and connected to the "
        f"leader in G, and no edge among them coming up (waited for {HeadlessConfig().hold_s:g} s "
        "more at most)",
    )
    p.add_argument(
        "--expect",
        type=int,
        default=None,
        help="wait for this many ready rovers before starting (default: whatever settles)",
    )
    p.add_argument(
        "--timeout", type=float, default=1800.0, help="give up after this many (simulated) seconds"
    )
    p.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="time scale of a simulator run (rv-sitl --speedup)",
    )
    p.add_argument(
        "--truth",
        default=None,
        help="listen for rv-sitl ground truth here (udpin:HOST:PORT), display and summary only",
    )
    p.add_argument("--summary-json", type=Path, default=None, help="write the run's summary here")
    p.add_argument(
        "--no-faults",
        action="store_true",
        help="do not mark rovers faulty (mobility-fault detection off)",
    )
    add_leader_lost_option(p)
    p.add_argument(
        "--stay",
        action="store_true",
        help="headless: once gathered, keep the fleet (waiting, commanded) until --timeout "
        "instead of finishing (long runs)",
    )
    p.add_argument(
        "--vehicle-clock",
        action="store_true",
        help="take the time from the (simulated) autopilots' own clocks: a simulator that "
        "cannot keep up with --speedup slows the station down with it",
    )
    p.add_argument(
        "--verbose", action="store_true", help="headless: print every event (edges, states)"
    )
    p.add_argument(
        "--no-log",
        action="store_true",
        help="do not record the run (measurements only: a run not recorded did not happen)",
    )
    p.add_argument(
        "--fleet-timeout",
        type=float,
        default=60.0,
        help="headless: wall seconds to wait for the fleet to be ready before giving up",
    )
    p.add_argument(
        "--log",
        type=Path,
        default=None,
        help="record the run to this MCAP file (default: runs/YYYYmmdd-HHMMSS.mcap)",
    )
    add_signing_option(p)


def add_signing_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--signing-key",
        type=Path,
        default=None,
        metavar="FILE",
        help="MAVLink 2 signing: sign every frame with this key (32 bytes, 64 hex digits or a "
        "passphrase) and reject unsigned, wrongly signed and replayed frames",
    )


def signing(args: argparse.Namespace) -> SigningConfig | None:
    path = getattr(args, "signing_key", None)
    return None if path is None else load_signing(path)


def add_leader_lost_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--on-leader-lost",
        choices=("hold", "next"),
        default="hold",
        help="the leader lost mid-run (silent, left G): 'hold' -- every rover waits at zero "
        "velocity in GUIDED, with an event and a status line, until the operator names a new "
        "leader (TUI key l); 'next' -- the station names the next leader itself: the rover with "
        "the most neighbours in the largest connected part of G, lowest system id on a tie",
    )


def parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="gcs-rv",
        allow_abbrev=False,
        description="Ground station for coordinate-free rendezvous of ArduPilot rovers by "
        "hierarchical tracking of the network topology.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        allow_abbrev=False,
        help="run the ground station on a live link",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    run.add_argument(
        "--connect",
        default="udpin:0.0.0.0:14550",
        help="where rovers and companions talk to us (udpin:, udpout:, tcp:, /dev/tty...:baud)",
    )
    add_station_options(run)
    log_cli.register(sub)
    demo = sub.add_parser(
        "demo",
        allow_abbrev=False,
        help="the simulator, companions and the station on loopback",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    demo.add_argument(
        "--scenario", default="paper-3", help="rv-sitl scenario (rv-sitl --list-scenarios)"
    )
    demo.add_argument("--rovers", type=int, default=None, help="fleet size for --scenario random")
    demo.add_argument(
        "--scenario-file",
        type=Path,
        default=None,
        help="rv-sitl scenario in TOML (overrides --scenario; faults such as gcs_link go here)",
    )
    add_leader_lost_option(demo)
    demo.add_argument(
        "--leader",
        type=int,
        default=None,
        help="system id of the leader, instead of the scenario's (e.g. sim-60's second trial)",
    )
    demo.add_argument(
        "--headless",
        action="store_true",
        help="no TUI: start at once, print progress and the summary",
    )
    demo.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="run the world this many times faster than real time",
    )
    demo.add_argument(
        "--seed", type=int, default=0, help="seed of the simulator: a run is reproducible"
    )
    demo.add_argument(
        "--port",
        type=int,
        default=14550,
        help="the station listens here (and ground truth on PORT+1)",
    )
    demo.add_argument(
        "--base-port",
        type=int,
        default=15000,
        help="first of the simulator's ports for the companions",
    )
    demo.add_argument(
        "--no-position", action="store_true", help="the simulator withholds position messages"
    )
    demo.add_argument(
        "--vehicles",
        default=None,
        help="external vehicles for rv-sitl (ardupilot:tcp:HOST:PORT,...)",
    )
    demo.add_argument(
        "--timeout", type=float, default=1800.0, help="give up after this many simulated seconds"
    )
    demo.add_argument(
        "--summary-json", type=Path, default=None, help="write the run's summary here"
    )
    demo.add_argument(
        "--log",
        type=Path,
        default=None,
        help="record the run to this MCAP file (default: runs/YYYYmmdd-HHMMSS.mcap)",
    )
    demo.add_argument(
        "--no-log", action="store_true", help="do not record the run (measurements only)"
    )
    demo.add_argument("--verbose", action="store_true", help="headless: print every event")
    demo.add_argument("--log-dir", default="runs/demo", help="where the children's output goes")
    add_signing_option(demo)
    return p


def station_config(args: argparse.Namespace) -> StationConfig:
    if args.speedup <= 0:
        raise UsageError("--speedup must be positive")
    if not 1 <= args.root <= 250:
        raise UsageError("--root must be a system id 1-250")
    if args.timeout <= 0:
        raise UsageError("--timeout must be positive")
    return StationConfig(
        root=args.root,
        profile=PROFILES[args.profile],
        speedup=args.speedup,
        detect_faults=not args.no_faults,
        vehicle_clock=args.vehicle_clock,
        on_leader_lost=getattr(args, "on_leader_lost", "hold"),
        hold_when_gathered=not getattr(args, "stay", False),
    )


class NullLog(NoRecorder):
    """--no-log: nothing recorded (for measurements only)."""

    def health(self) -> Any:
        return type("Health", (), {"text": lambda self: "not recorded (--no-log)"})()

    def close(self) -> None:
        pass


LOST_AFTER_S = 5.0  # a vehicle silent this long (vehicle time) is lost


def log_path(args: argparse.Namespace) -> Path:
    if args.log is not None:
        return Path(args.log)
    return Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}.mcap"


def link_config(args: argparse.Namespace, cfg: StationConfig) -> LinkConfig:
    """The station's link. Its clock is the wall's, so a rover is lost after LOST_AFTER_S of
    *its* time at any speedup (at 0.5, 5 s of wall silence was 2.5 missed heartbeats, and
    30 % loss marked rovers lost at the moment of start)."""
    return LinkConfig(
        args.connect, max_peers=1024, signing=signing(args), lost_after_s=LOST_AFTER_S / cfg.speedup
    )


async def serve(
    args: argparse.Namespace, scenario: str | None = None, seed: int | None = None
) -> tuple[str, dict[str, Any]]:
    """Run the station on args.connect until done; returns (outcome, summary)."""
    cfg = station_config(args)
    link_cfg = link_config(args, cfg)
    path = log_path(args)
    try:
        await asyncio.to_thread(path.parent.mkdir, parents=True, exist_ok=True)
        rec: Any = (
            NullLog()
            if getattr(args, "no_log", False)
            else open_recorder(
                path, metadata=run_metadata(cfg, scenario, seed), attachments=run_attachments(cfg)
            )
        )
    except OSError as exc:
        raise UsageError(f"cannot record to {path}: {exc.strerror or exc}") from None
    try:
        async with Link.open(link_cfg) as link:
            async with Station(link, cfg, recorder=rec) as station:
                tune_collector()  # start-up is over: freeze its heap, space collections out
                station.emit("log", detail=f"recording to {path}")
                watch = asyncio.create_task(_watch_log(station, rec))
                try:
                    outcome = await _operate(args, station, rec)
                finally:
                    watch.cancel()
            # The station no longer taps the link: its counts are those of the recording.
            result = summary(station, outcome, station.truth, scenario, seed)
            result["log"] = str(path)
            result["log_health"] = rec.health().text()
            return result["outcome"], result  # "partial" when it left rovers behind
    finally:
        await asyncio.to_thread(rec.close)


async def _watch_log(station: Station, rec: Any) -> None:
    """A warning in the event log when the recording loses records or stops (issue 7)."""
    if isinstance(rec, Recorder):
        await watch_recorder(rec, lambda text: station.emit("recorder", detail=text, warning=True))


async def _operate(args: argparse.Namespace, station: Station, rec: Recorder) -> str:
    truth = TruthState() if args.truth else None
    station.truth = truth
    transport = None
    if truth is not None:
        transport = await listen(
            args.truth,
            truth,
            lambda: set(station.controller.faulty),
            lambda: station.controller.started,
            on_frame=lambda frame: rec.truth(station.now_s(), frame),
        )
    try:
        if args.headless:
            hcfg = HeadlessConfig(
                start=args.start,
                expect=args.expect,
                timeout_s=args.timeout,
                verbose=getattr(args, "verbose", False),
                fleet_timeout_s=getattr(args, "fleet_timeout", 60.0),
            )
            return await run_headless(station, hcfg)
        from gcs_rv.tui.app import run_tui

        return await run_tui(station, truth, start=args.start, expect=args.expect)
    finally:
        if transport is not None:
            transport.close()


def finish(outcome: str, result: dict[str, Any], path: Path | None, headless: bool) -> int:
    text = json.dumps(result, indent=2)
    if path is not None:
        path.write_text(text + "\n")
    if headless:
        print(text)
    if outcome == "partial":
        left = ", ".join(str(r) for r in result.get("left_behind", []))
        print(
            f"gcs-rv: gathered without rover(s) {left}: cut off from the tree and no longer "
            "waited for (see their states in the summary)",
            file=sys.stderr,
        )
    return 0 if outcome == "gathered" else 1


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        rc = log_cli.dispatch(args)
        if rc is not None:
            return rc
        if args.command == "run":
            parse_endpoint(args.connect)
            if args.truth:
                parse_endpoint(args.truth)
            station_config(args)
            signing(args)
            outcome, result = run_stoppable(serve(args))
            return finish(outcome, result, args.summary_json, args.headless)
        if args.command == "demo":
            from gcs_rv.demo import DemoError, run_demo

            if args.speedup <= 0 or not 1024 <= args.port <= 65534:
                raise UsageError("--speedup must be positive and --port 1024-65534")
            signing(args)
            try:
                outcome, result = run_demo(args)
            except DemoError as exc:
                print(f"gcs-rv demo: {exc}", file=sys.stderr)
                return 2
            return finish(outcome, result, args.summary_json, args.headless)
    except (UsageError, EndpointError, SigningKeyError) as exc:
        print(f"gcs-rv: {exc}", file=sys.stderr)
        return 2
    except LinkOpenError as exc:
        print(f"gcs-rv: {exc} (is another ground station listening there?)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "gcs-rv: stopped (Ctrl-C or SIGTERM); what was recorded is in the log", file=sys.stderr
        )
        return 1
    return 2


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        raise SystemExit(main())
