"""rv-companion's settings: one typed tree, from TOML and flags, checked key by key (pure).

Why this exists: every option lives in one place, with its default, its type and the help
text that `--help` shows; the TOML file and the command line fill the same tree (a flag
overrides the file), and a bad value raises `ConfigError` naming the dotted key, which the
CLI prints as one line with exit code 2. `Settings` holds plain values only; `doa_config()`
and friends turn a checked tree into the configs of the pure modules.

Durations are in the companion's time: with `speedup` X, every one of them passes X times
faster in wall time (as rv-sitl --speedup does to the simulated world).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, get_type_hints

from companion.doa import AntennaModel, DoaConfig, Estimator
from companion.flooding import FloodConfig
from companion.neighbours import DetectionConfig
from companion.obstacles import ObstacleConfig
from gcs_rv.core.control import ControlConfig
from gcs_rv.core.encounter import EncounterConfig
from gcs_rv.core.profile import FIELD, SIM


class ConfigError(ValueError):
    """A bad setting; str() is one line that starts with the dotted key."""

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key}: {problem}")
        self.key = key


def _opt(default: Any, help_text: str) -> Any:
    return field(default=default, metadata={"help": help_text})


@dataclass(frozen=True, slots=True)
class SimSettings:
    base_port: int = _opt(15000, "rv-sitl's --base-port (autopilot, sensor feed and air ports)")
    host: str = _opt("127.0.0.1", "host where rv-sitl runs")


@dataclass(frozen=True, slots=True)
class DoaSettings:
    estimator: str = _opt(
        "pattern",
        "DOA estimator: centroid (the paper, eqs. 6-7), peak "
        "(parabolic peak) or pattern (antenna-pattern match)",
    )
    gamma1_db: float = _opt(2.0, "gamma1 of eq. (6): w = 10^(RSSI/gamma1); smaller is sharper")
    half_power_beam_deg: float = _opt(60.0, "the antenna's half-power beam width")
    front_to_back_db: float = _opt(20.0, "the antenna's front-to-back ratio (pattern floor)")
    floor_dbm: float = _opt(
        -95.0,
        "weakest RSSI the adapter reports; a step without a reading "
        "was below it (NaN: unknown, e.g. missed beacons)",
    )
    min_peak_dbm: float = _opt(
        -86.0,
        "a neighbour whose loudest step is below this gets no "
        "bearing, only its level (it cannot be up; saves CPU)",
    )


@dataclass(frozen=True, slots=True)
class DetectionSettings:
    sense_up_dbm: float = _opt(
        -80.0, "a neighbour comes up at or above this filtered RSSI (the paper's RSSI_min)"
    )
    sense_down_dbm: float = _opt(-83.0, "an up neighbour goes down below this filtered RSSI")
    debounce_s: float = _opt(2.0, "held above sense_up this long before it is up")
    stale_s: float = _opt(3.0, "not heard this long: down")
    rssi_tau_s: float = _opt(1.0, "time constant of the RSSI filter (0: no filtering)")
    stability_sweeps: int = _opt(4, "sweeps over which the quality's steadiness is counted")
    encounter_range_m: float = _opt(2.0, "encounter when the range is at most this (epsilon)")
    release_range_m: float = _opt(3.0, "a met neighbour is released beyond this range")
    encounter_rssi_dbm: float = _opt(-22.0, "without a range: encounter at or above this RSSI")
    release_db: float = _opt(6.0, "a met neighbour is released this far below encounter_rssi")


@dataclass(frozen=True, slots=True)
class ObstacleSettings:
    gamma2_m: float = _opt(1.0, "gamma2 of eq. (8)")
    safe_distance_m: float = _opt(1.0, "eq. (10): an obstacle nearer than this is unsafe")
    safe_cone_deg: float = _opt(30.0, "half-width of the cone checked around the target")
    max_rate_hz: float = _opt(10.0, "at most this many GCSRV_OBSTACLE_STATE per second")
    sensor_timeout_s: float = _opt(0.5, "DISTANCE_SENSOR readings older than this are dropped")


@dataclass(frozen=True, slots=True)
class FloodingSettings:
    period_s: float = _opt(1.0, "one round of Algorithm 2")
    refresh_s: float = _opt(5.0, "re-flood an unchanged neighbour list this often")
    max_age_s: float = _opt(15.0, "drop a rover whose list is older than this")
    listen: str = _opt(
        "",
        "where adverts of other companions arrive (udpin:HOST:PORT); "
        "empty: the simulator's air port with source sim, else udpin:0.0.0.0:14600",
    )
    peers: str = _opt(
        "",
        "comma-separated udpout:HOST:PORT to send adverts to (a broadcast "
        "address or a peer list); empty: the simulator's air relay with source "
        "sim, else udpout:255.255.255.255:14600",
    )
    forward_to_station: bool = _opt(True, "send every new advert to the ground station too")
    prune: bool = _opt(
        True,
        "do not pass an advert on over the radio when the rover it came from is a two-way "
        "neighbour of all of ours (each heard it already); false: every new advert, as the "
        "paper's Algorithm 2",
    )


@dataclass(frozen=True, slots=True)
class IwSettings:
    mode: str = _opt(
        "scan",
        "scan: beacons of access points (iw dev IFACE scan); "
        "station: peers of a mesh or ad-hoc network (iw dev IFACE station dump)",
    )
    freq_mhz: int = _opt(0, "scan only this channel frequency (0: all; one channel is faster)")
    sweep_deg: int = _opt(180, "pan sweep: 180 (back and forth) or 360")
    step_deg: int = _opt(10, "pan step")
    settle_s: float = _opt(0.1, "wait this long after moving the servo before reading")
    servo: str = _opt(
        "mavlink:9",
        "pan servo: mavlink:CHANNEL (MAV_CMD_DO_SET_SERVO through "
        "the flight controller), pwm:/sys/class/pwm/pwmchipN/pwmM, or none",
    )
    pwm_min_us: int = _opt(1000, "servo pulse at -pan_range/2")
    pwm_max_us: int = _opt(2000, "servo pulse at +pan_range/2")
    pan_range_deg: float = _opt(180.0, "the pan angle pwm_min_us..pwm_max_us spans")
    max_age_ms: int = _opt(1000, "ignore scan results last seen longer ago than this")
    timeout_s: float = _opt(5.0, "give up on one iw call after this long")


@dataclass(frozen=True, slots=True)
class Settings:
    rover_id: int = _opt(1, "this rover's MAVLink system id (1-250)")
    gcs: str = _opt("udpout:127.0.0.1:14550", "the ground station (udpout:HOST:PORT)")
    autopilot: str = _opt(
        "",
        "the flight controller: /dev/ttyAMA0:921600, udpout:HOST:PORT "
        "or tcp:HOST:PORT; empty: the simulator's with source sim, else none",
    )
    source: str = _opt("sim", "antenna scans: sim, iw:IFACE or replay:FILE.mcap")
    speedup: float = _opt(
        1.0, "run every rate and timeout this many times faster (match rv-sitl --speedup)"
    )
    neighbour_rate_hz: float = _opt(1.0, "neighbour lists per second (0: once per sweep)")
    record: str = _opt("", "record every sweep to this MCAP file")
    log_level: str = _opt("info", "debug, info, warning or error")
    signing_key: str = _opt(
        "",
        "MAVLink 2 signing on every link (station, autopilot, radio): "
        "a key file (32 bytes, 64 hex digits or a passphrase); empty: off",
    )
    profile: str = _opt(
        "",
        "field or sim: the thresholds and rates of the paper's field "
        "experiment or its simulation (as rv-sitl --describe says), under "
        "what the file and the flags set; empty: the defaults (field)",
    )
    sim: SimSettings = field(default_factory=SimSettings)
    doa: DoaSettings = field(default_factory=DoaSettings)
    detection: DetectionSettings = field(default_factory=DetectionSettings)
    obstacles: ObstacleSettings = field(default_factory=ObstacleSettings)
    flooding: FloodingSettings = field(default_factory=FloodingSettings)
    iw: IwSettings = field(default_factory=IwSettings)
    bssids: Mapping[str, int] = field(
        default_factory=dict,
        metadata={"help": "BSSID -> system id of the rover whose access point it is (AA:BB:..=ID)"},
    )


SECTIONS: dict[str, type[Any]] = {
    "sim": SimSettings,
    "doa": DoaSettings,
    "detection": DetectionSettings,
    "obstacles": ObstacleSettings,
    "flooding": FloodingSettings,
    "iw": IwSettings,
}


def scalar_fields(cls: type[Any]) -> dict[str, tuple[type, Any]]:
    """name -> (type, dataclass field) of the plain-valued fields of a settings class."""
    hints = get_type_hints(cls)
    return {
        f.name: (hints[f.name], f) for f in fields(cls) if hints[f.name] in (int, float, str, bool)
    }


def _coerce(key: str, kind: type, value: Any) -> Any:
    if kind is bool:
        if isinstance(value, bool):
            return value
    elif kind is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(value, str):
        return value
    raise ConfigError(key, f"expected {kind.__name__}, got {value!r}")


def _flatten_section(cls: type[Any], data: Any, prefix: str, out: dict[str, Any]) -> None:
    if not isinstance(data, Mapping):
        raise ConfigError(prefix.rstrip("."), "expected a table")
    known = scalar_fields(cls)
    for key, value in data.items():
        if key not in known:
            raise ConfigError(prefix + key, "unknown setting")
        out[prefix + key] = value


def flatten(data: Mapping[str, Any]) -> dict[str, Any]:
    """A parsed TOML document as dotted keys ("doa.gamma1_db"); unknown keys raise."""
    out: dict[str, Any] = {}
    known = scalar_fields(Settings)
    for key, value in data.items():
        if key in SECTIONS:
            _flatten_section(SECTIONS[key], value, f"{key}.", out)
        elif key == "bssids" or key in known:
            out[key] = value
        else:
            raise ConfigError(key, "unknown setting")
    return out


def _bssids(data: Any) -> dict[str, int]:
    if not isinstance(data, Mapping):
        raise ConfigError("bssids", 'expected a table of "AA:BB:CC:DD:EE:FF" = system id')
    out = {}
    for bssid, system_id in data.items():
        key = f"bssids.{bssid}"
        if not _is_mac(bssid):
            raise ConfigError(key, "not a MAC address like 00:11:22:33:44:55")
        if (
            isinstance(system_id, bool)
            or not isinstance(system_id, int)
            or not (1 <= system_id <= 250)
        ):
            raise ConfigError(key, f"system id must be 1-250, got {system_id!r}")
        out[bssid.lower()] = system_id
    return out


def _is_mac(text: str) -> bool:
    parts = text.split(":")
    return len(parts) == 6 and all(
        len(p) == 2 and all(c in "0123456789abcdefABCDEF" for c in p) for p in parts
    )


def load_toml(path: Path) -> dict[str, Any]:
    """A TOML file of settings as dotted keys (see `flatten`)."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError("config", f"cannot read {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("config", f"{path} is not valid TOML: {exc}") from None
    return flatten(data)


def with_overrides(settings: Settings, overrides: Mapping[str, Any]) -> Settings:
    """Settings with dotted keys ("doa.gamma1_db", "rover_id", "bssids") replaced."""
    top: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        section, _, name = key.rpartition(".")
        if section:
            fields_of = scalar_fields(SECTIONS[section]) if section in SECTIONS else {}
            if name not in fields_of:
                raise ConfigError(key, "unknown setting")
            nested.setdefault(section, {})[name] = _coerce(key, fields_of[name][0], value)
        elif key == "bssids":
            top[key] = {**settings.bssids, **_bssids(value)}
        elif key in scalar_fields(Settings):
            top[key] = _coerce(key, scalar_fields(Settings)[key][0], value)
        else:
            raise ConfigError(key, "unknown setting")
    for section, values in nested.items():
        top[section] = replace(getattr(settings, section), **values)
    return replace(settings, **top)


def from_mapping(data: Mapping[str, Any]) -> Settings:
    """Settings from a parsed TOML document, profile applied; not yet checked."""
    return combine(flatten(data), {})


# The numbers of the paper's field experiment and of its simulation (DESIGN sec. 5), as the
# companion's settings; `profile` applies them under whatever the file and the flags say.
# The thresholds come from gcs_rv.core.profile, which the station's configuration uses too.
PROFILES: dict[str, dict[str, Any]] = {
    # A companion lists every rover it senses (within R_m: the RSSI there brings one up);
    # which of them are neighbours (within R_m - epsilon, Sec. 3.2) the station decides.
    # After a merge the paper's Prop. 1 needs only sensing: p(p(u)) is within R_m of u.
    "field": {
        "detection.sense_up_dbm": FIELD.sensing_dbm,
        "detection.sense_down_dbm": FIELD.sensing_dbm - 3.0,
    },
    "sim": {
        "detection.sense_up_dbm": SIM.sensing_dbm,
        "detection.sense_down_dbm": SIM.sensing_dbm - 3.0,
        "neighbour_rate_hz": 10.0,  # the simulation's 10 Hz topology update
        "detection.debounce_s": 0.5,
        "detection.stale_s": 1.5,  # three 0.5 s sweeps
        "detection.rssi_tau_s": 0.5,
        "detection.encounter_range_m": 0.1,
        "detection.release_range_m": 0.15,
        # Adverts are passed on as they come: rounds only originate. Rounds of 1 s (the
        # field's rate): with 60 rovers gathered every advert lists ~59 ranges, one of which
        # has nearly always moved, so each round re-floods almost every origin through every
        # companion (at 0.25 s that was most of the companions' CPU); the station plans from
        # the direct lists at 10 Hz, and the graph the companions flood lags by a round.
        "flooding.period_s": 1.0,
    },
}


def combine(from_file: Mapping[str, Any], from_flags: Mapping[str, Any]) -> Settings:
    """Defaults, then the profile's values, then the file's, then the flags' (not checked)."""
    profile = from_flags.get("profile", from_file.get("profile", ""))
    if profile not in ("", *PROFILES):
        raise ConfigError("profile", f"expected one of {', '.join(PROFILES)}, got {profile!r}")
    merged = {**PROFILES.get(profile, {}), **from_file, **from_flags}
    if "bssids" in from_file and "bssids" in from_flags:
        merged["bssids"] = {**from_file["bssids"], **from_flags["bssids"]}
    return with_overrides(Settings(), merged)


def _positive(key: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(key, f"must be positive, got {value}")


def _non_negative(key: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0):
        raise ConfigError(key, f"must be >= 0, got {value}")


def check(s: Settings) -> Settings:
    """Every value in range, else ConfigError naming the first bad key (endpoints are
    parsed by the CLI, which owns the link layer)."""
    if not 1 <= s.rover_id <= 250:
        raise ConfigError("rover_id", f"must be 1-250, got {s.rover_id}")
    _positive("speedup", s.speedup)
    _non_negative("neighbour_rate_hz", s.neighbour_rate_hz)
    kind, _, arg = s.source.partition(":")
    if not (s.source == "sim" or (kind in ("iw", "replay") and arg)):
        raise ConfigError("source", f"expected sim, iw:IFACE or replay:FILE.mcap, got {s.source!r}")
    if s.log_level not in ("debug", "info", "warning", "error"):
        raise ConfigError(
            "log_level", f"expected debug, info, warning or error, got {s.log_level!r}"
        )
    if not 0 <= s.sim.base_port <= 65535 - 1000:
        raise ConfigError("sim.base_port", f"must leave room for 900 ports, got {s.sim.base_port}")
    _check_doa(s.doa)
    _check_detection(s.detection)
    o = s.obstacles
    for name in ("gamma2_m", "safe_distance_m", "max_rate_hz", "sensor_timeout_s"):
        _positive(f"obstacles.{name}", getattr(o, name))
    if not 0 <= o.safe_cone_deg <= 180:
        raise ConfigError("obstacles.safe_cone_deg", f"must be 0-180, got {o.safe_cone_deg}")
    f = s.flooding
    for name in ("period_s", "refresh_s", "max_age_s"):
        _positive(f"flooding.{name}", getattr(f, name))
    if f.refresh_s >= f.max_age_s:
        raise ConfigError(
            "flooding.refresh_s",
            "must be below flooding.max_age_s, or live rovers would expire between refreshes",
        )
    _check_iw(s.iw)
    return s


def _check_doa(d: DoaSettings) -> None:
    if d.estimator not in tuple(Estimator):
        raise ConfigError(
            "doa.estimator", f"expected one of {', '.join(Estimator)}, got {d.estimator!r}"
        )
    _positive("doa.gamma1_db", d.gamma1_db)
    _positive("doa.half_power_beam_deg", d.half_power_beam_deg)
    _positive("doa.front_to_back_db", d.front_to_back_db)
    if math.isinf(d.floor_dbm):
        raise ConfigError("doa.floor_dbm", "must be finite (or nan for unknown)")
    if not math.isfinite(d.min_peak_dbm):
        raise ConfigError("doa.min_peak_dbm", f"must be finite, got {d.min_peak_dbm}")


def _check_detection(d: DetectionSettings) -> None:
    if d.sense_down_dbm > d.sense_up_dbm:
        raise ConfigError("detection.sense_down_dbm", "must not be above detection.sense_up_dbm")
    for name in ("debounce_s", "stale_s", "rssi_tau_s", "encounter_range_m"):
        _non_negative(f"detection.{name}", getattr(d, name))
    if d.stability_sweeps < 1:
        raise ConfigError("detection.stability_sweeps", "must be at least 1")
    if d.release_range_m < d.encounter_range_m:
        raise ConfigError("detection.release_range_m", "must not be below encounter_range_m")
    _non_negative("detection.release_db", d.release_db)


def _check_iw(w: IwSettings) -> None:
    if w.mode not in ("scan", "station"):
        raise ConfigError("iw.mode", f"expected scan or station, got {w.mode!r}")
    if w.sweep_deg not in (180, 360):
        raise ConfigError("iw.sweep_deg", f"must be 180 or 360, got {w.sweep_deg}")
    if not 0 < w.step_deg <= 90:
        raise ConfigError("iw.step_deg", f"must be 1-90, got {w.step_deg}")
    _non_negative("iw.settle_s", w.settle_s)
    _positive("iw.timeout_s", w.timeout_s)
    _positive("iw.pan_range_deg", w.pan_range_deg)
    if not 500 <= w.pwm_min_us < w.pwm_max_us <= 2500:
        raise ConfigError("iw.pwm_min_us", "need 500 <= pwm_min_us < pwm_max_us <= 2500")
    kind, _, arg = w.servo.partition(":")
    if not (w.servo == "none" or (kind in ("mavlink", "pwm") and arg)):
        raise ConfigError(
            "iw.servo", f"expected mavlink:CHANNEL, pwm:PATH or none, got {w.servo!r}"
        )
    if kind == "mavlink" and not (arg.isdigit() and 1 <= int(arg) <= 32):
        raise ConfigError("iw.servo", f"servo channel must be 1-32, got {arg!r}")


# -- the configs of the pure modules ------------------------------------------------------------


def doa_config(s: Settings) -> DoaConfig:
    d = s.doa
    return DoaConfig(
        estimator=Estimator(d.estimator),
        gamma1_db=d.gamma1_db,
        antenna=AntennaModel(math.radians(d.half_power_beam_deg), d.front_to_back_db),
        floor_dbm=None if math.isnan(d.floor_dbm) else d.floor_dbm,
        min_peak_dbm=d.min_peak_dbm,
    )


def detection_config(s: Settings) -> DetectionConfig:
    d = s.detection
    return DetectionConfig(
        sense_up_dbm=d.sense_up_dbm,
        sense_down_dbm=d.sense_down_dbm,
        debounce_s=d.debounce_s,
        stale_s=d.stale_s,
        rssi_tau_s=d.rssi_tau_s,
        stability_sweeps=d.stability_sweeps,
        encounter=EncounterConfig(
            d.encounter_range_m, d.release_range_m, d.encounter_rssi_dbm, d.release_db
        ),
    )


def obstacle_config(s: Settings) -> ObstacleConfig:
    o = s.obstacles
    control = ControlConfig(
        gamma2_m=o.gamma2_m,
        safe_distance_m=o.safe_distance_m,
        safe_cone_rad=math.radians(o.safe_cone_deg),
    )
    return ObstacleConfig(control, o.max_rate_hz, o.sensor_timeout_s)


def flood_config(s: Settings) -> FloodConfig:
    f = s.flooding
    return FloodConfig(
        period_s=f.period_s, refresh_s=f.refresh_s, max_age_s=f.max_age_s, prune=f.prune
    )
