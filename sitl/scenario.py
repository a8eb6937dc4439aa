"""Scenarios: who is where, what is in the way, how the radio behaves, what goes wrong when.

Built in (`rv-sitl --list-scenarios`): the paper's three field scenarios `paper-1..3`, its
60-robot simulation `sim-60`, and `random` fleets. A scenario can also come from a TOML file
with the same fields (`load_toml`); a bad file gets a `ScenarioError` naming the field.

Geometry of the field scenarios (Sec. 5.3, Fig. 5): R0 (system id 1) is the static leader,
R1-R3 have ids 2-4. R2 is out of R0's range (67 m); a row of trees between R1 and R3 blocks
their line of sight; a bollard stands on R2's way to R1, for the sonar. The
initial graph is R0-R1, R0-R3, R1-R2, R2-R3, as in the paper.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from sitl.kinematics import KinematicsConfig
from sitl.radio import PathLoss
from sitl.sensors import ScanConfig, SonarConfig
from sitl.world import Circle, Obstacle, Polygon

FAULT_KINDS = ("mobility", "power_off", "link_cut", "gcs_link")


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the field."""


@dataclass(frozen=True, slots=True)
class RoverSpec:
    system_id: int
    x_m: float
    y_m: float
    yaw_deg: float = 0.0
    name: str = ""


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """Something that goes wrong: at a time (`at_s`), when the rover is first driven
    (`on_driven`), or `after_driven_s` after rover `trigger` (default: this one) is first
    driven -- so that a fault lands at the same point of a rendezvous whenever the station
    starts it.

    kinds: `mobility` (the rover wanders at random or, with `ignore=true`, ignores commands,
    and still talks), `power_off` (silent everywhere), `link_cut` (the radio link between
    `rover` and `other` is down), `gcs_link` (packet `loss` in [0, 1] and `latency_s` on the
    rover's link to the ground station, both ways, from `at_s` on; `rover` 0 means all).
    """

    kind: str
    rover: int = 0
    at_s: float | None = None
    on_driven: bool = False
    after_driven_s: float | None = None
    trigger: int = 0
    other: int = 0
    loss: float = 0.0
    latency_s: float = 0.0
    ignore: bool = False


@dataclass(frozen=True, slots=True)
class RadioSpec:
    near_m: float
    near_dbm: float
    far_m: float
    far_dbm: float
    shadowing_db: float = 0.0
    noise_db: float = 1.0
    los_loss_db: float = 30.0

    @property
    def path_loss(self) -> PathLoss:
        return PathLoss.calibrated(self.near_m, self.near_dbm, self.far_m, self.far_dbm)


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    description: str
    rovers: tuple[RoverSpec, ...]
    leader: int
    sensing_range_m: float  # R_m
    encounter_m: float  # epsilon
    max_speed_m_s: float  # S_m
    radio: RadioSpec
    with_range: bool = False  # range sensors (edge weights = range, Dijkstra tree)
    obstacles: tuple[Obstacle, ...] = ()
    faults: tuple[FaultSpec, ...] = ()
    scan: ScanConfig = field(default_factory=ScanConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    kinematics: KinematicsConfig = field(default_factory=KinematicsConfig)
    topology_rate_hz: float = 1.0
    timeout_s: float = 1800.0

    def __post_init__(self) -> None:
        ids = [r.system_id for r in self.rovers]
        if len(set(ids)) != len(ids):
            raise ScenarioError("rovers: system ids must be unique")
        if any(not 1 <= i <= 250 for i in ids):
            raise ScenarioError("rovers: system ids must be 1-250")
        if self.leader not in ids:
            raise ScenarioError(f"leader: {self.leader} is not one of the rovers")
        if not 0 < self.encounter_m < self.sensing_range_m:
            raise ScenarioError("encounter_m: must be positive and below sensing_range_m")
        for f in self.faults:
            if f.kind not in FAULT_KINDS:
                raise ScenarioError(f"faults.kind: {f.kind!r} is not one of {FAULT_KINDS}")
            if f.rover and f.rover not in ids:
                raise ScenarioError(f"faults.rover: {f.rover} is not one of the rovers")
            if f.trigger and f.trigger not in ids:
                raise ScenarioError(f"faults.trigger: {f.trigger} is not one of the rovers")
            if not 0.0 <= f.loss <= 1.0:
                raise ScenarioError(f"faults.loss: {f.loss} is not in [0, 1]")
            if f.latency_s < 0.0:
                raise ScenarioError(f"faults.latency_s: {f.latency_s} is negative")
            if f.kind == "link_cut" and (not f.rover or not f.other or f.rover == f.other):
                raise ScenarioError("faults.other: a link_cut needs two different rovers")

    def rover(self, system_id: int) -> RoverSpec:
        return next(r for r in self.rovers if r.system_id == system_id)


# -- the paper's field experiment ---------------------------------------------------------------

FIELD_RADIO = RadioSpec(near_m=2.0, near_dbm=-22.0, far_m=40.0, far_dbm=-80.0, noise_db=1.0)
R0, R1, R2, R3 = 1, 2, 3, 4


def _tree_row(a: tuple[float, float], b: tuple[float, float], width_m: float = 0.6) -> Polygon:
    """A row of trees: a thin polygon that blocks line of sight (and motion)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    ox, oy = -dy / n * width_m / 2, dx / n * width_m / 2
    return Polygon(
        (
            (a[0] + ox, a[1] + oy),
            (b[0] + ox, b[1] + oy),
            (b[0] - ox, b[1] - oy),
            (a[0] - ox, a[1] - oy),
        )
    )


def _field(name: str, description: str, faults: tuple[FaultSpec, ...] = ()) -> Scenario:
    return Scenario(
        name=name,
        description=description,
        rovers=(
            RoverSpec(R0, 0.0, 0.0, 0.0, "R0"),
            RoverSpec(R1, 37.0, 0.0, 90.0, "R1"),
            RoverSpec(R2, 67.0, 0.0, 180.0, "R2"),
            RoverSpec(R3, 33.75, 15.0, -90.0, "R3"),
        ),
        leader=R0,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=0.2,
        radio=FIELD_RADIO,
        obstacles=(
            _tree_row((34.0, 5.0), (40.0, 5.0)),
            Circle((52.0, 0.6), 0.4, blocks_los=False),  # a bollard on R2's way to R1
        ),
        faults=faults,
        kinematics=KinematicsConfig(max_speed_m_s=1.0, radius_m=0.3),
        timeout_s=1800.0,
    )


def paper_1() -> Scenario:
    return _field("paper-1", "Sec. 5.4.1: R3 -> R0 directly, R2 -> R1, then R1 and R2 -> R0")


def paper_2() -> Scenario:
    return _field(
        "paper-2",
        "Sec. 5.4.2: R1 has a mobility fault (wanders when driven, still talks); "
        "R2 reaches it and goes on to R0; R1 is excluded",
        (FaultSpec("mobility", rover=R1, on_driven=True),),
    )


def paper_3() -> Scenario:
    return _field(
        "paper-3",
        "Sec. 5.4.3: R1 is powered off while R2 approaches it; R2's parent becomes R3, "
        "which stops and waits for R2; then both go to R0",
        (FaultSpec("power_off", rover=R1, trigger=R2, after_driven_s=10.0),),
    )


# -- the 60-robot simulation and random fleets ---------------------------------------------------

SIM_RADIO = RadioSpec(near_m=0.1, near_dbm=-22.0, far_m=5.0, far_dbm=-80.0, noise_db=0.5)


def _scatter(
    n: int, side_m: float, sensing_m: float, obstacles: tuple[Obstacle, ...], seed: int
) -> tuple[RoverSpec, ...]:
    """n rovers clear of obstacles in a side_m square, grown so that G is connected.

    Each new rover is placed within 0.85 R_m, in line of sight, of a rover already placed
    (chosen at random), at least 0.8 m from every other: a spread-out fleet, connected by
    construction, as the paper's Fig. 8.
    """
    from sitl.world import World

    world = World(obstacles)
    rng = np.random.default_rng(seed)
    pts: list[tuple[float, float]] = []
    while not pts:
        p = (float(rng.uniform(0, side_m)), float(rng.uniform(0, side_m)))
        if not world.collides(p, 0.5):
            pts.append(p)
    for _ in range(200 * n):
        if len(pts) == n:
            break
        ax, ay = pts[int(rng.integers(len(pts)))]
        r, a = float(rng.uniform(0.3, 0.85)) * sensing_m, float(rng.uniform(0, math.tau))
        p = (ax + r * math.cos(a), ay + r * math.sin(a))
        if not (0 <= p[0] <= side_m and 0 <= p[1] <= side_m):
            continue
        if world.collides(p, 0.5) or not world.line_of_sight((ax, ay), p):
            continue
        if all(math.dist(p, q) > 0.8 for q in pts):
            pts.append(p)
    if len(pts) < n:
        raise ScenarioError(f"rovers: could not place {n} rovers in {side_m:.0f} m")
    return tuple(
        RoverSpec(i + 1, x, y, float(rng.uniform(-180, 180)), f"R{i + 1}")
        for i, (x, y) in enumerate(pts)
    )


def sim_60(seed: int = 60, leader: int = 1) -> Scenario:
    obstacles: tuple[Obstacle, ...] = (
        _tree_row((12.0, 10.0), (12.0, 22.0), 0.4),
        _tree_row((30.0, 28.0), (42.0, 28.0), 0.4),
        _tree_row((22.0, 38.0), (28.0, 44.0), 0.4),
        Circle((35.0, 12.0), 1.5),
    )
    rovers = _scatter(60, 50.0, 5.0, obstacles, seed)
    return Scenario(
        name="sim-60",
        description="Sec. 7: 60 rovers on 50 m x 50 m, R_m 5 m, epsilon 0.1 m, S_m 0.5 m/s, "
        "range and bearing sensors, obstacles that block line of sight",
        rovers=rovers,
        leader=leader,
        sensing_range_m=5.0,
        encounter_m=0.1,
        max_speed_m_s=0.5,
        radio=SIM_RADIO,
        with_range=True,
        obstacles=obstacles,
        # Sec. 7 and DESIGN sec. 5: range and bearing sensors, read at the controller's 10 Hz
        # (R_m at -80 dBm; the sensor reports down to -86 dBm, below the companion's -83 dBm
        # at which a neighbour is let go)
        scan=ScanConfig(sweep_s=0.1, floor_dbm=-86.0, bearing_sensor=True, bearing_noise_deg=2.0),
        kinematics=KinematicsConfig(max_speed_m_s=1.0, radius_m=0.05),
        topology_rate_hz=10.0,
        timeout_s=1200.0,
    )


def random_fleet(n: int = 10, seed: int = 1) -> Scenario:
    side = math.sqrt(n) * 3.0
    rng = np.random.default_rng(seed + 1_000_003)
    obstacles = tuple(
        Circle(
            (float(rng.uniform(0, side)), float(rng.uniform(0, side))), float(rng.uniform(0.3, 1.0))
        )
        for _ in range(max(1, n // 8))
    )
    base = sim_60()
    return replace(
        base,
        name="random",
        description=f"{n} rovers placed at random (seed {seed}), connected, with obstacles",
        rovers=_scatter(n, side, 5.0, obstacles, seed),
        leader=1,
        obstacles=obstacles,
    )


BUILT_IN = {
    "paper-1": paper_1,
    "paper-2": paper_2,
    "paper-3": paper_3,
    "sim-60": sim_60,
    "random": random_fleet,
}


def with_leader(scenario: Scenario, leader: int | None) -> Scenario:
    """The scenario with another leader (checked like any scenario), or as it is."""
    return scenario if leader is None else replace(scenario, leader=leader)


def built_in(name: str, rovers: int | None = None, seed: int | None = None) -> Scenario:
    if name not in BUILT_IN:
        raise ScenarioError(f"scenario: {name!r} is not one of {', '.join(BUILT_IN)}")
    if name == "random":
        return random_fleet(rovers or 10, seed if seed is not None else 1)
    if name == "sim-60":
        return sim_60(seed if seed is not None else 60)
    return BUILT_IN[name]()


# -- TOML -------------------------------------------------------------------------------------


_SIMPLE: dict[str, tuple[type, ...]] = {
    "float": (int, float),
    "int": (int,),
    "bool": (bool,),
    "str": (str,),
    "float | None": (int, float, type(None)),
}


def _check_types(cls: type[Any], data: Mapping[str, Any], where: str) -> None:
    for f in fields(cls):
        allowed = _SIMPLE.get(str(f.type))
        if f.name not in data or allowed is None:
            continue
        value = data[f.name]
        if isinstance(value, bool) and bool not in allowed:
            allowed = ()
        if not isinstance(value, allowed):
            raise ScenarioError(f"{where}{f.name}: expected {f.type}, got {value!r}")


def _build(cls: type[Any], data: Mapping[str, Any], where: str) -> Any:
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where.rstrip('.')}: expected a table")
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ScenarioError(f"{where}{unknown[0]}: unknown field")
    _check_types(cls, data, where)
    try:
        return cls(**data)
    except TypeError as exc:
        raise ScenarioError(f"{where.rstrip('.') or cls.__name__}: {exc}") from None


def _obstacle(data: Mapping[str, Any], where: str) -> Obstacle:
    blocks = bool(data.get("blocks_los", True))
    if "vertices" in data:
        return Polygon(tuple((float(x), float(y)) for x, y in data["vertices"]), blocks)
    if "centre" in data and "radius_m" in data:
        cx, cy = data["centre"]
        return Circle((float(cx), float(cy)), float(data["radius_m"]), blocks)
    raise ScenarioError(f"{where}: needs centre and radius_m, or vertices")


def from_mapping(data: Mapping[str, Any]) -> Scenario:
    top = dict(data)
    try:
        rovers = tuple(
            _build(RoverSpec, r, f"rovers[{i}].") for i, r in enumerate(top.pop("rovers"))
        )
        radio = _build(RadioSpec, top.pop("radio"), "radio.")
        obstacles = tuple(
            _obstacle(o, f"obstacles[{i}]") for i, o in enumerate(top.pop("obstacles", []))
        )
        faults = tuple(
            _build(FaultSpec, f, f"faults[{i}].") for i, f in enumerate(top.pop("faults", []))
        )
        nested = {
            "scan": ScanConfig,
            "sonar": SonarConfig,
            "kinematics": KinematicsConfig,
        }
        extra = {k: _build(c, top.pop(k), f"{k}.") for k, c in nested.items() if k in top}
    except KeyError as exc:
        raise ScenarioError(f"{exc.args[0]}: missing") from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(str(exc)) from None
    top.setdefault("description", "")
    scenario_fields = {f.name for f in fields(Scenario)}
    unknown = sorted(set(top) - scenario_fields)
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown field")
    _check_types(Scenario, top, "")
    try:
        return Scenario(
            rovers=rovers, radio=radio, obstacles=obstacles, faults=faults, **extra, **top
        )
    except TypeError as exc:
        raise ScenarioError(str(exc)) from None


def load_toml(path: Path) -> Scenario:
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    return from_mapping(data)
