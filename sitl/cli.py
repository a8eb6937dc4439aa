"""rv-sitl: simulated ArduPilot rovers in a radio and obstacle world, on real MAVLink.

rv-sitl --scenario paper-3 --speedup 10
rv-sitl --scenario random --rovers 20 --seed 4 --gcs udpout:127.0.0.1:14550
rv-sitl --list-scenarios
rv-sitl sweep --rovers 60 --runs 100 --jobs 2     (many fleets in process: sitl/sweep/cli.py)
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from pathlib import Path

from gcs_rv.cliargs import OneLineParser
from gcs_rv.link.endpoint import EndpointError, parse_endpoint
from gcs_rv.link.signing import load_signing
from gcs_rv.link.transport import LinkOpenError
from sitl.autopilot import AutopilotConfig
from sitl.external import parse_vehicles
from sitl.ports import DEFAULT_BASE_PORT, SimPorts
from sitl.scenario import (
    BUILT_IN,
    Scenario,
    ScenarioError,
    built_in,
    load_toml,
    with_leader,
)
from sitl.service import SitlConfig, run


def parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="rv-sitl",
        allow_abbrev=False,
        description="Simulated ArduPilot rovers (GUIDED velocity control, HEARTBEAT, "
        "telemetry) in a world with radio links and obstacles, for gcs-rv and any other "
        "ground station. Each rover is its own MAVLink system id on its own socket.",
        epilog="rv-sitl sweep --help: many seeded random fleets in process, to a CSV and plots.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--scenario", default="paper-1", help=f"built-in scenario: {', '.join(BUILT_IN)}"
    )
    p.add_argument("--scenario-file", type=Path, help="a scenario in TOML (overrides --scenario)")
    p.add_argument(
        "--list-scenarios", action="store_true", help="list the built-in scenarios and exit"
    )
    p.add_argument(
        "--describe",
        action="store_true",
        help="print the scenario (rovers, leader, numbers) as JSON and exit",
    )
    p.add_argument("--rovers", type=int, default=None, help="fleet size for --scenario random")
    p.add_argument(
        "--leader", type=int, default=None, help="system id of the leader instead of the scenario's"
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of every random choice: a run is reproducible"
    )
    p.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="run the world this many times faster than real time",
    )
    p.add_argument(
        "--gcs", default="udpout:127.0.0.1:14550", help="where every rover's autopilot link goes"
    )
    p.add_argument(
        "--truth", default=None, help="send ground truth as JSON datagrams here (udpout:HOST:PORT)"
    )
    p.add_argument(
        "--base-port",
        type=int,
        default=DEFAULT_BASE_PORT,
        help="first of the ports for companions (autopilot links, sensor feeds, the air relay)",
    )
    p.add_argument(
        "--no-position",
        action="store_true",
        help="withhold GLOBAL_POSITION_INT and LOCAL_POSITION_NED",
    )
    p.add_argument(
        "--gps-less", action="store_true", help="rovers need SET_GPS_GLOBAL_ORIGIN before GUIDED"
    )
    p.add_argument("--no-companions", action="store_true", help="open no companion-side sockets")
    p.add_argument(
        "--duration", type=float, default=None, help="stop after this many simulated seconds"
    )
    p.add_argument(
        "--truth-rate",
        type=float,
        default=2.0,
        help="ground-truth frames per simulated second",
    )
    p.add_argument(
        "--vehicles",
        default=None,
        help="real autopilots in place of the built-in kinematics, in scenario order: "
        "ardupilot:tcp:127.0.0.1:5760,ardupilot:tcp:127.0.0.1:5770,...",
    )
    p.add_argument(
        "--signing-key",
        type=Path,
        default=None,
        metavar="FILE",
        help="MAVLink 2 signing on every rover's links: sign with this key, reject unsigned, "
        "wrongly signed and replayed frames",
    )
    return p


def _scenario(args: argparse.Namespace) -> Scenario:
    if args.scenario_file is not None:
        return with_leader(load_toml(args.scenario_file), args.leader)
    scenario = built_in(
        args.scenario, rovers=args.rovers, seed=args.seed if args.scenario == "random" else None
    )
    return with_leader(scenario, args.leader)


def config_from_args(args: argparse.Namespace) -> SitlConfig:
    if args.speedup <= 0:
        raise ValueError("--speedup must be positive")
    if args.truth_rate <= 0:
        raise ValueError("--truth-rate must be positive")
    if args.rovers is not None and not 1 <= args.rovers <= 250:
        raise ValueError("--rovers must be 1-250")
    parse_endpoint(args.gcs)
    if args.vehicles:
        parse_vehicles(args.vehicles)
    if args.truth:
        parse_endpoint(args.truth)
    scenario = _scenario(args)
    autopilot = AutopilotConfig(
        wp_speed_m_s=scenario.kinematics.max_speed_m_s,
        has_gps=not args.gps_less,
        send_position=not args.no_position,
    )
    return SitlConfig(
        scenario=scenario,
        gcs=args.gcs,
        seed=args.seed,
        speedup=args.speedup,
        ports=SimPorts(args.base_port),
        truth=args.truth,
        duration_s=args.duration,
        autopilot=autopilot,
        companions=not args.no_companions,
        vehicles=args.vehicles,
        truth_rate_hz=args.truth_rate,
        signing=None if args.signing_key is None else load_signing(args.signing_key),
    )


def describe(s: Scenario) -> dict[str, object]:
    """What a ground station or a demo needs to know of a scenario."""
    return {
        "name": s.name,
        "description": s.description,
        "rovers": [r.system_id for r in s.rovers],
        "names": {str(r.system_id): r.name for r in s.rovers},
        "leader": s.leader,
        "sensing_range_m": s.sensing_range_m,
        "encounter_m": s.encounter_m,
        "max_speed_m_s": s.max_speed_m_s,
        "with_range": s.with_range,
        "profile": "sim" if s.with_range else "field",
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["sweep"]:
        from sitl.sweep.cli import main as sweep_main

        return sweep_main(argv[1:])
    args = parser().parse_args(argv)
    if args.list_scenarios:
        for name in BUILT_IN:
            s = built_in(name)
            print(f"{name:8s}  {len(s.rovers):3d} rovers  {s.description}")
        return 0
    try:
        cfg = config_from_args(args)
    except (ScenarioError, EndpointError, ValueError) as exc:
        print(f"rv-sitl: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"rv-sitl: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    if args.describe:
        print(json.dumps(describe(cfg.scenario)))
        return 0
    s = cfg.scenario
    print(
        f"rv-sitl: {s.name}: {len(s.rovers)} rovers (ids {min(r.system_id for r in s.rovers)}-"
        f"{max(r.system_id for r in s.rovers)}), leader {s.leader}, to {cfg.gcs}, "
        f"speedup {cfg.speedup:g}, seed {cfg.seed}",
        flush=True,
    )
    try:
        sim = asyncio.run(run(cfg))
    except LinkOpenError as exc:
        print(
            f"rv-sitl: {exc} (is another simulator using these ports? try --base-port)",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        return 130
    hits = sum(r.collisions for r in sim.rovers.values())
    print(f"rv-sitl: stopped at t={sim.now_s:.1f} s simulated, {hits} collisions", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
