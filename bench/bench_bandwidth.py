"""Bandwidth: bytes per second per rover on the station link and between companions.

Why this exists: a fleet's telemetry radio has a fixed capacity, so how many rovers one radio
carries is bytes per rover against usable bytes per second. Every figure here is real encoded
MAVLink 2 frames at the rates the programs use, read from their code and configuration:

- autopilot -> station: the simulator's own autopilot (`sitl.autopilot.Autopilot`, its
  `DEFAULT_RATES_HZ` streams and its 1 Hz HEARTBEAT) run for `--seconds`, every frame packed;
- companion -> station: HEARTBEAT (the Link's period), the neighbour list at the profile's
  `neighbour_rate_hz` with `--degree` entries, GCSRV_OBSTACLE_STATE at the sonar's rate
  (`sitl.sensors.SonarConfig`) capped by `obstacles.max_rate_hz`, and every link-state advert
  it floods (`flooding.forward_to_station`), as counted by the flooding simulation below;
- station -> rover: its HEARTBEAT to each of the rover's two peers (autopilot, companion),
  SET_POSITION_TARGET_LOCAL_NED at `StationConfig.control_rate_hz` (a rover that drives; one
  that holds gets its stop at 2 Hz once its first second is past: an upper bound),
  GCSRV_RENDEZVOUS_STATUS to the companion at `status_rate_hz`;
- companion <-> companion: Algorithm 2 (`companion.flooding.Flooder`, the profile's period,
  refresh and age) among `--fleet` companions on a seeded random geometric graph of mean
  degree `--degree`, each round's pages packed into datagrams as `MeshRadio` packs them and
  broadcast once (a unicast peer list multiplies the bytes sent by the number of peers).

UDP/IPv4 headers (28 bytes a datagram) are a separate column: a radio that carries the serial
MAVLink stream (SiK) does not carry them, a Wi-Fi link does (and its own MAC framing on top).
The SiK radio is compared at its defaults: 57600 baud on the serial side (10 bits a byte) and
64 kbit/s on air, shared by both directions (TDM); the air figure is shown ideal, with an
assumed 25 % lost to TDM framing, preambles and hop guard times, and with ECC on (Golay
12/24 doubles every byte). These losses are assumptions stated here, not measurements.

The computed station-link figure is checked against a recorded run: `--mcap FILE` reads the
station's /mavlink/raw/in and /raw/out channels (`--record` makes one first, by running the
paper's Scenario 1 through `gcs-rv demo`) and prints the measured bytes per simulated second
per rover, by message, beside the computed ones for the same profile.

Run: .venv/bin/python bench/bench_bandwidth.py [--fleet 60] [--degree 6] [--record | --mcap F]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from companion.config import Settings, combine, flood_config
from companion.flooding import LINK_STATE_MSG_ID as LINK_STATE_ID
from companion.flooding import Flooder
from companion.radio import MAX_DATAGRAM_BYTES, _drop_known
from gcs_rv.core.profile import PROFILES, Profile
from gcs_rv.link import LinkConfig, PeerCodec
from gcs_rv.link.outbound import Identity, heartbeat, velocity_setpoint
from gcs_rv.protocol import (
    NeighbourEntry,
    ObstacleState,
    RendezvousState,
    RendezvousStatus,
    encode_neighbour_list,
    encode_obstacle_state,
    encode_rendezvous_status,
    load_dialect,
)
from gcs_rv.station.station import StationConfig
from sitl.autopilot import GUIDED, Autopilot
from sitl.kinematics import RoverBody
from sitl.sensors import SonarConfig

D = load_dialect()
UDP_IP_BYTES = 8 + 20
SIK_SERIAL_BYTES_S = 57600 / 10  # 8N1
SIK_AIR_BYTES_S = 64000 / 8  # AIR_SPEED 64, both directions together
SIK_TDM_EFFICIENCY = 0.75  # assumed: framing, preamble, hop guard times
Flow = dict[str, tuple[float, float]]  # message -> (frames/s, MAVLink bytes/s)


@dataclass(frozen=True, slots=True)
class Rates:
    """Everything on the station link for one rover, per second: (frames, bytes) by name."""

    autopilot: Flow
    companion: Flow
    station: Flow

    @staticmethod
    def total(flow: Flow) -> tuple[float, float]:
        return sum(f for f, _ in flow.values()), sum(b for _, b in flow.values())


def add(flow: Flow, name: str, frames_s: float, bytes_s: float) -> None:
    f, b = flow.get(name, (0.0, 0.0))
    flow[name] = (f + frames_s, b + bytes_s)


def frame_name(frame: bytes) -> str:
    msg_id = frame[7] | frame[8] << 8 | frame[9] << 16 if frame[0] == 0xFD else frame[5]
    cls = D.mavlink_map.get(msg_id)
    return str(cls.msgname) if cls is not None else f"id {msg_id}"


def autopilot_flow(seconds: float, send_position: bool = True) -> Flow:
    """The simulator's autopilot, GUIDED and armed, driving: every frame it would send us."""
    ap = Autopilot(7, D)
    ap.mode, ap.armed = GUIDED, True
    if not send_position:
        for name in ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"):
            ap.rates_hz[name] = 0.0
    codec = PeerCodec(D, 7, 1, datagram=True)
    body = RoverBody(0.0, 0.0, 0.3, speed_m_s=0.2)
    flow: Flow = {}
    dt_s = 0.01
    for k in range(round(seconds / dt_s)):
        now = k * dt_s
        msgs = list(ap.telemetry(now, body))
        if k % round(1.0 / dt_s) == 0:  # the engine's 1 Hz heartbeat
            msgs.append(ap.heartbeat())
        for msg in msgs:
            add(flow, msg.get_type(), 1.0 / seconds, len(codec.pack(msg)) / seconds)
        body = RoverBody(body.x_m + 0.002, body.y_m, body.yaw_rad + 0.001, speed_m_s=0.2)
    return flow


def neighbour_list_frames(profile: Profile, degree: int, codec: PeerCodec) -> list[bytes]:
    entries = [
        NeighbourEntry(
            10 + k,
            math.radians(-170.0 + 57.0 * k),
            profile.rssi_at(0.3 * profile.sensing_range_m + 0.1 * k),
            0.3 * profile.sensing_range_m + 0.1 * k if profile.with_range else None,
            0.8,
        )
        for k in range(degree)
    ]
    pages = encode_neighbour_list(7, 12.3, entries, list_seq=42, yaw_rad=0.4)
    return [codec.pack(page) for page in pages]


def companion_flow(
    profile: Profile, settings: Settings, degree: int, adverts: tuple[float, float]
) -> Flow:
    """What one companion sends the station each second; `adverts` = (frames/s, bytes/s)."""
    codec = PeerCodec(D, 7, 191, datagram=True)
    period_s = LinkConfig("udpin:0.0.0.0:14550").heartbeat_period_s or math.inf
    flow: Flow = {}
    beat = codec.pack(heartbeat(Identity.companion(7)))
    add(flow, "HEARTBEAT", 1.0 / period_s, len(beat) / period_s)
    rate = settings.neighbour_rate_hz
    for frame in neighbour_list_frames(profile, degree, codec):
        add(flow, "GCSRV_NEIGHBOUR_LIST", rate, rate * len(frame))
    obstacle_hz = min(SonarConfig().rate_hz, settings.obstacles.max_rate_hz)
    state = ObstacleState(7, 12.3, True, 0.2, 2.5, -0.6)
    add(
        flow,
        "GCSRV_OBSTACLE_STATE",
        obstacle_hz,
        obstacle_hz * len(codec.pack(encode_obstacle_state(state))),
    )
    if settings.flooding.forward_to_station:
        add(flow, "GCSRV_LINK_STATE", *adverts)
    return flow


def station_flow(config: StationConfig) -> Flow:
    """What the station sends one rover each second (to its autopilot and its companion), as
    to a rover that drives: a setpoint every tick. One that holds gets its stop every tick
    for its first second and then at 1 / HOLD_RESEND_S (2 Hz, gcs_rv/station/pacing.py), so
    the setpoints here are an upper bound."""
    codec = PeerCodec(D, 255, 190, datagram=True)
    period_s = LinkConfig("udpin:0.0.0.0:14550").heartbeat_period_s or math.inf
    flow: Flow = {}
    beat = len(codec.pack(heartbeat(Identity.ground_station())))
    add(flow, "HEARTBEAT", 2.0 / period_s, 2.0 * beat / period_s)  # to both peers
    rate = config.control_rate_hz
    setpoint = len(codec.pack(velocity_setpoint(7, 0.31, -0.12, time_boot_ms=123456)))
    add(flow, "SET_POSITION_TARGET_LOCAL_NED", rate, rate * setpoint)
    status = RendezvousStatus(7, 12.3, RendezvousState.TRACKING, 3, 3, 1, 2)
    size = len(codec.pack(encode_rendezvous_status(status)))
    add(flow, "GCSRV_RENDEZVOUS_STATUS", config.status_rate_hz, config.status_rate_hz * size)
    return flow


# -- Algorithm 2 among companions ---------------------------------------------------------


def geometric_graph(n: int, degree: float, seed: int) -> dict[int, dict[int, float]]:
    """Rovers 1..n in a square sized for the mean degree; neighbour -> distance (unit range)."""
    rng = np.random.default_rng(seed)
    unit = rng.uniform(0.0, 1.0, (n, 2))
    lo, hi = 1.0, 1000.0
    adj: dict[int, dict[int, float]] = {}
    for _ in range(40):
        side = math.sqrt(lo * hi)
        pos = unit * side
        dist = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
        near = (dist <= 1.0) & ~np.eye(n, dtype=bool)
        mean = near.sum() / n
        lo, hi = (side, hi) if mean > degree else (lo, side)
        adj = {
            i + 1: {int(j) + 1: round(float(dist[i, j]), 2) for j in np.nonzero(near[i])[0]}
            for i in range(n)
        }
    return adj


# the paper's field graph (Sec. 5.4): R0-R1, R0-R3, R1-R2, R2-R3, as system ids 1-4
PAPER_GRAPH = {1: {2: 1.0, 4: 1.0}, 2: {1: 1.0, 3: 1.0}, 3: {2: 1.0, 4: 1.0}, 4: {1: 1.0, 3: 1.0}}


def datagrams(frames: Iterable[bytes]) -> list[bytes]:
    """Frames packed back to back into datagrams of at most MAX_DATAGRAM_BYTES (MeshRadio)."""
    out: list[bytes] = []
    current = bytearray()
    for frame in frames:
        if current and len(current) + len(frame) > MAX_DATAGRAM_BYTES:
            out.append(bytes(current))
            current = bytearray()
        current += frame
    if current:
        out.append(bytes(current))
    return out


def prefilter(flooder: Flooder) -> Callable[[int, int, bytes], bool]:
    """The radio's prefilter (MeshRadio, as the companion sets it): copies of held adverts
    are dropped before they are decoded."""
    return lambda msg_id, sender, payload: (
        msg_id == LINK_STATE_ID and flooder.already_held(sender, payload)
    )


@dataclass(frozen=True, slots=True)
class FloodResult:
    adverts_s: float  # GCSRV_LINK_STATE frames each companion sends per second (mean)
    station_adverts_s: float  # and to the station: those and the ones pruned from the radio
    bytes_s: float  # MAVLink bytes each companion broadcasts per second (mean)
    datagrams_s: float
    max_bytes_s: float  # the busiest companion
    converged: bool


def flood(
    settings: Settings,
    adj: dict[int, dict[int, float]],
    seconds: float,
    prefiltered: bool = True,
) -> FloodResult:
    """Every companion's Flooder over a static graph, rounds and forwarding as the service
    runs them; counts what each one broadcasts (and what it sends the station only: adverts
    pruned from the radio) after a warm-up of two refreshes."""
    cfg = flood_config(settings)
    n = len(adj)
    with_range = settings.profile == "sim"
    flooders = {r: Flooder(r, cfg) for r in adj}
    tx = {r: PeerCodec(D, r, 191, datagram=True) for r in adj}
    rx = {r: PeerCodec(D, 0, 0, datagram=True) for r in adj}
    hold_s = cfg.period_s / 4.0
    warm_s = 2.0 * cfg.refresh_s
    step_s = hold_s
    sent: Counter[int] = Counter()
    frames_sent: Counter[int] = Counter()
    station_only: Counter[int] = Counter()
    grams: Counter[int] = Counter()
    pending: dict[int, bool] = defaultdict(bool)
    steps = round((warm_s + seconds) / step_s)
    for k in range(steps):
        now = k * step_s
        counting = now >= warm_s
        out: dict[int, list[Any]] = {}
        for r, f in flooders.items():
            pages: list[Any] = []
            if k % 4 == 0:
                neighbours = {b: (d if with_range else 1.0) for b, d in adj[r].items()}
                pages += f.round(neighbours, now, k // 4)
            if pending[r]:
                pending[r] = False
                pages += f.flush(now)
            if pages:
                out[r] = pages
            if counting:
                station_only[r] += len(f.take_station_only())
            else:
                f.take_station_only()
        for r, pages in out.items():
            packed = datagrams(tx[r].pack(p) for p in pages)
            if counting:
                sent[r] += sum(map(len, packed))
                frames_sent[r] += len(pages)
                grams[r] += len(packed)
            for b in adj[r]:
                known = prefilter(flooders[b])
                for gram in packed:
                    for msg in rx[b].feed(_drop_known(gram, known) if prefiltered else gram):
                        if flooders[b].receive(msg, r, now):
                            pending[b] = True
    nodes = set(adj)
    converged = all(f.nodes == nodes for f in flooders.values())
    return FloodResult(
        adverts_s=sum(frames_sent.values()) / n / seconds,
        station_adverts_s=(sum(frames_sent.values()) + sum(station_only.values())) / n / seconds,
        bytes_s=sum(sent.values()) / n / seconds,
        datagrams_s=sum(grams.values()) / n / seconds,
        max_bytes_s=max(sent.values(), default=0) / seconds,
        converged=converged,
    )


# -- a recorded run -----------------------------------------------------------------------


def measured(path: Path) -> tuple[dict[str, Flow], int, float, float]:
    """Bytes per simulated second per rover on /mavlink/raw/in and /out, by message.

    Two clocks: the station's log time (its simulated time, wall x speedup) and the
    simulator's own, from the autopilots' ATTITUDE.time_boot_ms; a loaded machine runs the
    simulator behind the speedup asked for, and then only the second counts its streams right.
    Rates are per simulator second; the spans of both are returned."""
    from mcap.reader import make_reader

    by: dict[str, Counter[str]] = {"in": Counter(), "out": Counter()}
    counts: dict[str, Counter[str]] = {"in": Counter(), "out": Counter()}
    boot_ms: dict[int, list[int]] = defaultdict(list)
    setpoint_ns: list[int] = []
    systems: set[int] = set()
    first, last = math.inf, -math.inf
    mav = D.MAVLink(None)
    with path.open("rb") as f:
        reader = make_reader(f)
        topics = ["/mavlink/raw/in", "/mavlink/raw/out"]
        for _schema, channel, message in reader.iter_messages(topics=topics):
            direction = channel.topic.rsplit("/", 1)[-1]
            data = bytes(message.data)
            name = frame_name(data)
            by[direction][name] += len(data)
            counts[direction][name] += 1
            if direction == "in" and data[0] == 0xFD:
                systems.add(data[5])
                if name == "ATTITUDE":
                    msg = mav.decode(bytearray(data))
                    boot_ms[data[5]].append(int(msg.time_boot_ms))
            if name == "SET_POSITION_TARGET_LOCAL_NED":
                setpoint_ns.append(message.log_time)
            first, last = min(first, message.log_time), max(last, message.log_time)
    if len(setpoint_ns) > 1:
        driving_s = (max(setpoint_ns) - min(setpoint_ns)) / 1e9
        print(
            f"  setpoints while the station drove ({driving_s:.1f} s of station time): "
            f"{len(setpoint_ns) / driving_s / max(len(systems), 1):.2f} a second per rover"
        )
    station_s = (last - first) / 1e9
    spans = [(max(v) - min(v)) / 1000.0 for v in boot_ms.values() if len(v) > 1]
    sim_s = sum(spans) / len(spans) if spans else station_s
    rovers = len(systems) or 1
    flows: dict[str, Flow] = {}
    for direction in ("in", "out"):
        flows[direction] = {
            name: (counts[direction][name] / sim_s / rovers, b / sim_s / rovers)
            for name, b in by[direction].items()
        }
    return flows, rovers, station_s, sim_s


def record(path: Path) -> None:
    cmd = [
        str(Path(sys.executable).with_name("gcs-rv")),
        "demo",
        "--scenario",
        "paper-1",
        "--headless",
        "--speedup",
        "20",
        "--timeout",
        "120",
        "--log",
        str(path),
    ]
    print("recording:", " ".join(cmd[1:]))
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)


# -- printing -----------------------------------------------------------------------------


def table(title: str, flow: Flow, datagram_per_frame: bool = True) -> tuple[float, float]:
    print(f"  {title}")
    for name, (f, b) in sorted(flow.items(), key=lambda kv: -kv[1][1]):
        print(f"    {name:30s} {f:7.2f} frames/s {b:9.1f} B/s")
    frames, mav = Rates.total(flow)
    ip = frames * UDP_IP_BYTES if datagram_per_frame else 0.0
    print(f"    {'total':30s} {frames:7.2f} frames/s {mav:9.1f} B/s  (+ UDP/IP {ip:7.1f} B/s)")
    return mav, ip


def radio_lines(up_b_s: float, down_b_s: float, label: str) -> None:
    both = up_b_s + down_b_s
    print(f"  one SiK radio at its defaults ({label}: {up_b_s:.0f} B/s up, {down_b_s:.0f} down):")
    cases = (
        ("serial side, 57600 baud 8N1, per direction", SIK_SERIAL_BYTES_S, max(up_b_s, down_b_s)),
        ("air 64 kbit/s ideal, both directions", SIK_AIR_BYTES_S, both),
        (
            f"air with {1 - SIK_TDM_EFFICIENCY:.0%} TDM/framing loss (assumed)",
            SIK_AIR_BYTES_S * SIK_TDM_EFFICIENCY,
            both,
        ),
        ("  and ECC on (Golay 12/24: half)", SIK_AIR_BYTES_S * SIK_TDM_EFFICIENCY / 2, both),
    )
    for what, capacity, need in cases:
        print(f"    {what:48s} {capacity:6.0f} B/s -> {capacity / need:5.1f} rovers")


def station_link(name: str, rates: Rates) -> None:
    print(" station link, per rover (MAVLink 2 frame bytes):")
    ap, ap_ip = table("autopilot -> station", rates.autopilot)
    cc, cc_ip = table("companion -> station", rates.companion)
    st, st_ip = table("station -> rover (autopilot + companion)", rates.station)
    up = ap + cc
    print(
        f"  up {up:.0f} B/s (+{ap_ip + cc_ip:.0f} UDP/IP), down {st:.0f} B/s "
        f"(+{st_ip:.0f} UDP/IP) per rover"
    )
    radio_lines(ap, st, "autopilot traffic only, what a telemetry radio carries")
    bare_ap = Rates.total(autopilot_flow(60.0, send_position=False))[1]
    radio_lines(bare_ap, st, "the same without the position streams (display only)")
    radio_lines(up, st, "everything, were the companions on it too")


def rates_for(name: str, degree: int, fl: FloodResult) -> Rates:
    profile = PROFILES[name]
    settings = combine({}, {"profile": name})
    # the pages a companion floods go to the station too (one frame a datagram there)
    per_frame = fl.bytes_s / fl.adverts_s if fl.adverts_s else 0.0
    return Rates(
        autopilot_flow(60.0),
        companion_flow(
            profile, settings, degree, (fl.station_adverts_s, fl.station_adverts_s * per_frame)
        ),
        station_flow(StationConfig(profile=profile)),
    )


def flood_line(label: str, fl: FloodResult) -> None:
    print(
        f"  {label}: {fl.bytes_s:.0f} B/s per companion (+{fl.datagrams_s * UDP_IP_BYTES:.0f} "
        f"UDP/IP; {fl.adverts_s:.1f} adverts/s in {fl.datagrams_s:.1f} datagrams/s; busiest "
        f"{fl.max_bytes_s:.0f} B/s; {'every graph complete' if fl.converged else 'NOT CONVERGED'})"
    )


def complete_graph(n: int, range_m: float) -> dict[int, dict[int, float]]:
    return {a: {b: range_m for b in range(1, n + 1) if b != a} for a in range(1, n + 1)}


def cross_check(path: Path, degree: int, seconds: float) -> None:
    flows, rovers, station_s, sim_s = measured(path)
    graph = PAPER_GRAPH if rovers == 4 else geometric_graph(rovers, 2.0, 1)
    fl = flood(combine({}, {"profile": "field"}), graph, seconds)
    rates = rates_for("field", degree, fl)
    print(
        f"== recorded run {path}: {rovers} rovers, {sim_s:.1f} s of simulator time "
        f"({station_s:.1f} s of station time); per rover per simulator second, measured "
        f"beside computed (field profile, Algorithm 2 on the paper's graph), B/s"
    )
    up = dict(rates.autopilot)
    for n, v in rates.companion.items():
        add(up, n, *v)
    out = dict(rates.station)
    f, b = out["HEARTBEAT"]  # the recorder taps a broadcast once, not once per peer
    out["HEARTBEAT"] = (f / 2.0 / rovers, b / 2.0 / rovers)
    for direction, computed_flow in (("in", up), ("out", out)):
        got = flows[direction]
        print(f"  /mavlink/raw/{direction}")
        names = sorted(set(got) | set(computed_flow), key=lambda n: -got.get(n, (0, 0))[1])
        for name in names:
            m = got.get(name, (0.0, 0.0))[1]
            c = computed_flow.get(name, (0.0, 0.0))[1]
            ratio = f"{m / c:5.2f}" if c else "    -"
            print(f"    {name:30s} measured {m:8.1f}   computed {c:8.1f}   ratio {ratio}")
        total_m = sum(b for _, b in got.values())
        total_c = sum(b for _, b in computed_flow.values())
        print(
            f"    {'total':30s} measured {total_m:8.1f}   computed {total_c:8.1f}   "
            f"ratio {total_m / total_c:5.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fleet", type=int, default=60, help="companions in the flooding run")
    parser.add_argument("--degree", type=int, default=6)
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated, after warm-up")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mcap", type=Path, help="a recorded run to measure (field profile)")
    parser.add_argument("--record", action="store_true", help="record paper-1 first")
    args = parser.parse_args()
    graph = geometric_graph(args.fleet, args.degree, args.seed)
    degree = sum(map(len, graph.values())) / len(graph)
    for name in ("field", "sim"):
        settings = combine({}, {"profile": name})
        fl = flood(settings, graph, args.seconds)
        f = settings.flooding
        print(
            f"== profile {name}: neighbour lists at {settings.neighbour_rate_hz:g} Hz, "
            f"station control at {StationConfig().control_rate_hz:g} Hz, Algorithm 2 rounds "
            f"every {f.period_s:g} s (refresh {f.refresh_s:g} s), degree {args.degree}"
        )
        station_link(name, rates_for(name, args.degree, fl))
        print(
            f" companion <-> companion (Algorithm 2, {args.fleet} companions, mean degree "
            f"{degree:.1f}, broadcast):"
        )
        flood_line("as the code runs (self-pruned)", fl)
        plain = combine({}, {"profile": name, "flooding.prune": False})
        flood_line(
            "  the paper's Algorithm 2 (every new advert passed on)", flood(plain, graph, 5.0)
        )
        gathered = complete_graph(args.fleet, 1.5)
        flood_line(
            f"gathered ({args.fleet} rovers 1.5 m apart, all neighbours), self-pruned",
            flood(settings, gathered, 5.0),
        )
        flood_line("  the paper's Algorithm 2", flood(plain, gathered, 5.0))
        if name == "sim":
            bare = flood(settings, graph, 5.0, prefiltered=False)
            flood_line("without the radio's prefilter (copies decoded), 5 s", bare)
        print()
    path = args.mcap
    if args.record:
        path = Path(tempfile.mkdtemp()) / "paper-1.mcap"
        record(path)
    if path is not None:
        cross_check(path, args.degree, args.seconds)


if __name__ == "__main__":
    main()
