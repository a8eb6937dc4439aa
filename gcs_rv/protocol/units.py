"""SI <-> wire unit conversions, the only place where cdeg, cm, centi-dBm and % appear.

Why this exists: the rest of the code works in SI units (rad, m, s, dBm, a quality in [0, 1]);
the wire uses small integers. Each conversion here checks its input, so a value that cannot be
represented raises `FieldValueError` on the way out, and an absurd received value raises it on
the way in (the link layer counts and drops such messages).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from gcs_rv.protocol.errors import FieldValueError

UINT16_MAX = 0xFFFF
UINT8_MAX = 0xFF
MAX_SYSTEM_ID = 250
_CDEG_PER_RAD = 18000.0 / math.pi
_RAD_PER_CDEG = math.pi / 18000.0


def _finite(name: str, value: float) -> float:
    if not math.isfinite(value):
        raise FieldValueError(f"{name} must be finite, got {value!r}")
    return value


def wrap_bearing_rad(bearing_rad: float) -> float:
    """The same direction in (-pi, pi]."""
    _finite("bearing_rad", bearing_rad)
    wrapped = math.remainder(bearing_rad, math.tau)
    return math.pi if wrapped <= -math.pi else wrapped


def bearing_to_cdeg(bearing_rad: float) -> int:
    """A bearing in rad (any turn) to cdeg in (-18000, 18000]."""
    cdeg = round(wrap_bearing_rad(bearing_rad) * _CDEG_PER_RAD)
    return 18000 if cdeg <= -18000 else min(cdeg, 18000)


def bearing_from_cdeg(cdeg: int) -> float:
    """A received bearing in cdeg to rad in (-pi, pi]; -18000 is accepted as +18000."""
    if not -18000 <= cdeg <= 18000:
        raise FieldValueError(f"bearing {cdeg} cdeg outside [-18000, 18000]")
    return math.pi if abs(cdeg) == 18000 else cdeg * _RAD_PER_CDEG


def distance_to_cm(distance_m: float | None) -> int:
    """A distance in m (None: unknown) to cm; saturates at 65534 cm, unknown is UINT16_MAX."""
    if distance_m is None:
        return UINT16_MAX
    if _finite("distance_m", distance_m) < 0.0:
        raise FieldValueError(f"distance must be >= 0 m, got {distance_m}")
    return min(round(distance_m * 100.0), UINT16_MAX - 1)


def distance_from_cm(cm: int) -> float | None:
    """A received distance in cm to m; UINT16_MAX means unknown (None)."""
    return None if cm == UINT16_MAX else cm / 100.0


def rssi_to_cdbm(rssi_dbm: float) -> int:
    """RSSI in dBm to 0.01 dBm, saturating to the int16 range."""
    return max(-32768, min(32767, round(_finite("rssi_dbm", rssi_dbm) * 100.0)))


def rssi_from_cdbm(cdbm: int) -> float:
    return cdbm / 100.0


# Column forms of the received conversions, for paged lists: one check (min/max) and one
# comprehension per field of a page instead of a call per entry; the same values and the same
# FieldValueError as the scalar forms (a test holds them equal).


def bearings_from_cdeg(cdeg: Sequence[int]) -> tuple[float, ...]:
    if cdeg and not (min(cdeg) >= -18000 and max(cdeg) <= 18000):
        raise FieldValueError(f"bearing outside [-18000, 18000] cdeg in {list(cdeg)}")
    pi, k = math.pi, _RAD_PER_CDEG
    return tuple([pi if c == 18000 or c == -18000 else c * k for c in cdeg])


def rssis_from_cdbm(cdbm: Sequence[int]) -> tuple[float, ...]:
    return tuple([c / 100.0 for c in cdbm])


def distances_from_cm(cm: Sequence[int]) -> tuple[float | None, ...]:
    return tuple([None if c == UINT16_MAX else c / 100.0 for c in cm])


def qualities_from_percent(percent: Sequence[int]) -> tuple[float, ...]:
    if percent and not (min(percent) >= 0 and max(percent) <= 100):
        raise FieldValueError(f"quality outside [0, 100] % in {list(percent)}")
    return tuple([p / 100.0 for p in percent])


def check_system_ids(name: str, system_ids: Sequence[int]) -> tuple[int, ...]:
    """System ids in 1-250, as a tuple."""
    if system_ids and not (min(system_ids) >= 1 and max(system_ids) <= MAX_SYSTEM_ID):
        raise FieldValueError(f"{name} must be in 1-{MAX_SYSTEM_ID}, got {list(system_ids)}")
    return tuple(system_ids)


def quality_to_percent(quality: float) -> int:
    """A quality in [0, 1] to an integer percentage."""
    if not 0.0 <= _finite("quality", quality) <= 1.0:
        raise FieldValueError(f"quality must be in [0, 1], got {quality}")
    return round(quality * 100.0)


def quality_from_percent(percent: int) -> float:
    if not 0 <= percent <= 100:
        raise FieldValueError(f"quality {percent} % outside [0, 100]")
    return percent / 100.0


def time_to_ms(t_s: float) -> int:
    """Sender's monotonic time in s to ms, wrapped to uint32 as on the wire."""
    if _finite("t_s", t_s) < 0.0:
        raise FieldValueError(f"time must be >= 0 s, got {t_s}")
    return round(t_s * 1000.0) % (1 << 32)


def age_to_ds(age_s: float) -> int:
    """An age in s to 0.1 s, saturating at UINT16_MAX."""
    if _finite("age_s", age_s) < 0.0:
        raise FieldValueError(f"age must be >= 0 s, got {age_s}")
    return min(round(age_s * 10.0), UINT16_MAX)


def check_system_id(name: str, system_id: int, *, allow_none: bool = False) -> int:
    """A MAVLink system id in 1-250 (0 too where it means "none")."""
    low = 0 if allow_none else 1
    if not low <= system_id <= MAX_SYSTEM_ID:
        raise FieldValueError(f"{name} must be in {low}-{MAX_SYSTEM_ID}, got {system_id}")
    return system_id


def check_weight(weight: float) -> float:
    """An edge weight: finite and non-negative."""
    if _finite("weight", weight) < 0.0:
        raise FieldValueError(f"weight must be >= 0, got {weight}")
    return weight
