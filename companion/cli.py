"""rv-companion: the rover-side service, as a command line.

    rv-companion --config /etc/rv-companion.toml
    rv-companion --sim --rover-id 2 --gcs udpout:127.0.0.1:14550 --speedup 10
    rv-companion --sim --rovers 1-60 --base-port 15000 --gcs udpout:127.0.0.1:14550

Every setting of companion/config.py is also a flag (`--doa-gamma1-db 2`, `--flooding-period-s
0.5`, ...); a flag overrides the file. A bad value is one line on stderr naming the key, exit
code 2. `--rovers` hosts several simulated companions in this one process (same code, own
sockets). The endpoints are resolved here, where the link layer is: with `source = "sim"` the
autopilot link, the sensor feed and the air radio are rv-sitl's ports for each rover id.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import socket
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from companion import config as cfg
from companion.config import ConfigError, Settings
from companion.host import serve
from companion.service import Endpoints
from companion.sources import SourceContext, SourceFactory
from companion.sources.iw import IwSource
from companion.sources.replay import ReplaySource
from companion.sources.sim import SimFeedSource, sim_endpoints
from gcs_rv.cliargs import OneLineParser
from gcs_rv.link import Endpoint, EndpointError, EndpointKind, parse_endpoint
from gcs_rv.link.signing import SigningKeyError, load_signing

REAL_RADIO_LISTEN = "udpin:0.0.0.0:14600"
REAL_RADIO_PEERS = "udpout:255.255.255.255:14600"


def _flag(section: str | None, name: str) -> str:
    return "--" + (f"{section}-{name}" if section else name).replace("_", "-")


def _add(p: argparse.ArgumentParser | Any, section: str | None, cls: type[Any]) -> None:
    defaults = cls()
    for name, (kind, field) in cfg.scalar_fields(cls).items():
        dest = f"{section}.{name}" if section else name
        text = f"{field.metadata['help']} (default: {getattr(defaults, name)!r})"
        if kind is bool:
            p.add_argument(
                _flag(section, name),
                dest=dest,
                default=argparse.SUPPRESS,
                action=argparse.BooleanOptionalAction,
                help=text,
            )
        else:
            p.add_argument(
                _flag(section, name),
                dest=dest,
                type=kind,
                default=argparse.SUPPRESS,
                metavar=kind.__name__.upper(),
                help=text,
            )


def parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="rv-companion",
        description="The rover's companion-computer service: sweeps a directional antenna, "
        "estimates each neighbour's bearing (DOA), tracks neighbours with hysteresis, reads "
        "the sonar for the safe direction (eqs. 8-10), streams neighbour lists and obstacle "
        "states to the ground station as MAVLink component 191, and floods link-state "
        "adverts with the other companions (Algorithm 2).",
    )
    p.add_argument("--config", type=Path, help="a TOML file of settings (see docs/)")
    p.add_argument("--sim", action="store_true", help="same as --source sim")
    p.add_argument(
        "--rovers",
        help="host one simulated companion per id in this process, "
        "e.g. 1-60 or 1,3,5-7 (needs source sim)",
    )
    p.add_argument(
        "--base-port",
        dest="sim.base_port",
        type=int,
        default=argparse.SUPPRESS,
        metavar="PORT",
        help="same as --sim-base-port",
    )
    p.add_argument(
        "--bssid",
        action="append",
        default=[],
        metavar="MAC=ID",
        help="the access point MAC of rover ID (repeat); adds to [bssids]",
    )
    _add(p, None, Settings)
    for section, cls in cfg.SECTIONS.items():
        _add(p.add_argument_group(f"[{section}]"), section, cls)
    return p


def _bssid_flags(values: list[str]) -> dict[str, int]:
    out = {}
    for item in values:
        mac, sep, system_id = item.partition("=")
        if not sep or not system_id.strip().isdigit():
            raise ConfigError("bssids", f"expected MAC=ID, got {item!r}")
        out[mac.strip()] = int(system_id)
    return out


def rover_ids(spec: str) -> list[int]:
    ids: list[int] = []
    for part in spec.split(","):
        first, sep, last = part.strip().partition("-")
        if not first.isdigit() or (sep and not last.isdigit()):
            raise ConfigError("rovers", f"expected ids like 1-60 or 1,3,5-7, got {spec!r}")
        lo, hi = int(first), int(last) if sep else int(first)
        if not 1 <= lo <= hi <= 250:
            raise ConfigError("rovers", f"ids must be 1-250 and ascending, got {part!r}")
        ids += [i for i in range(lo, hi + 1) if i not in ids]
    return ids


def settings_from_args(args: argparse.Namespace) -> list[Settings]:
    """The checked settings of every companion to host (one unless --rovers)."""
    from_file = cfg.load_toml(args.config) if args.config else {}
    flags = {k: v for k, v in vars(args).items() if k not in ("config", "sim", "rovers", "bssid")}
    if args.sim:
        flags["source"] = "sim"
    if args.bssid:
        flags["bssids"] = _bssid_flags(args.bssid)
    settings = cfg.check(cfg.combine(from_file, flags))
    if args.rovers is None:
        return [settings]
    if settings.source != "sim":
        raise ConfigError("rovers", "hosting several companions needs source sim")
    return [cfg.check(replace(settings, rover_id=i)) for i in rover_ids(args.rovers)]


def _endpoint(key: str, text: str, kinds: tuple[EndpointKind, ...] | None = None) -> Endpoint:
    try:
        ep = parse_endpoint(text)
    except EndpointError as exc:
        raise ConfigError(key, str(exc)) from None
    if kinds is not None and ep.kind not in kinds:
        raise ConfigError(key, f"{text!r} must be {' or '.join(k.value for k in kinds)}")
    return ep


def resolve(settings: Settings) -> tuple[Endpoints, SourceFactory]:
    """Where the links of one companion go, and its scan source."""
    s = settings
    sim = sim_endpoints(s.rover_id, s.sim.base_port, s.sim.host) if s.source == "sim" else None
    _endpoint("gcs", s.gcs)
    autopilot = s.autopilot or (sim.autopilot if sim else None)
    if autopilot is not None:
        _endpoint("autopilot", autopilot)
    listen = _endpoint(
        "flooding.listen",
        s.flooding.listen or (sim.air_listen if sim else REAL_RADIO_LISTEN),
        (EndpointKind.UDP_IN,),
    )
    peers_text = s.flooding.peers or (sim.air_send if sim else REAL_RADIO_PEERS)
    peers = tuple(
        _endpoint("flooding.peers", part.strip(), (EndpointKind.UDP_OUT,))
        for part in peers_text.split(",")
        if part.strip()
    )
    signing = None
    if s.signing_key:
        try:
            signing = load_signing(Path(s.signing_key))
        except SigningKeyError as exc:
            raise ConfigError("signing_key", str(exc)) from None
    endpoints = Endpoints(s.gcs, autopilot, listen, peers, signing)
    kind, _, arg = s.source.partition(":")
    source: SourceFactory
    if sim is not None:
        feed_host, feed_port = sim.feed_host, sim.feed_port
        source = lambda ctx: SimFeedSource(ctx.rover_id, feed_host, feed_port)  # noqa: E731
    elif kind == "iw":
        if not s.bssids:
            raise ConfigError("bssids", "source iw needs the BSSID of each rover's access point")
        source = lambda ctx: IwSource(ctx, arg, s.iw, s.bssids)  # noqa: E731
    else:
        path = Path(arg)
        if not path.is_file():
            raise ConfigError("source", f"no such recording: {path}")

        def source(ctx: SourceContext) -> ReplaySource:
            return ReplaySource(path, ctx.rover_id, ctx.speedup)

    return endpoints, source


def check_free(key: str, ep: Endpoint) -> None:
    """Bind a listening UDP endpoint once, so that a port in use is a one-line error at
    start rather than a link retried for ever (it is closed again at once)."""
    if ep.kind is not EndpointKind.UDP_IN:
        return
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind((ep.host, ep.port))
        except OSError as exc:
            raise ConfigError(key, f"cannot listen on {ep}: {exc.strerror or exc}") from None


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        fleet = settings_from_args(args)
        for settings in fleet:
            endpoints, _ = resolve(settings)
            check_free("flooding.listen", endpoints.radio_listen)
            check_free("gcs", parse_endpoint(endpoints.gcs))
    except ConfigError as exc:
        print(f"rv-companion: {exc}", file=sys.stderr)
        return 2
    first = fleet[0]
    logging.basicConfig(
        level=first.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s"
    )
    ids = [s.rover_id for s in fleet]
    logging.getLogger("rv-companion").info(
        "%d companion(s) (ids %s), source %s, to %s, speedup %g",
        len(fleet),
        f"{ids[0]}-{ids[-1]}" if len(ids) > 1 else ids[0],
        first.source,
        first.gcs,
        first.speedup,
    )
    try:
        asyncio.run(serve(fleet, resolve))
    except KeyboardInterrupt:
        return 130
    except OSError as exc:
        print(f"rv-companion: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
