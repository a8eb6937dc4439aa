"""SI <-> wire unit conversions, the only place where cdeg, cm, centi-dBm and % appear.

Why this exists: the rest of the code works in SI units (rad, m, s, dBm, a quality in [0, 1]);
the wire uses small integers. Each conversion here checks its input, so a value that cannot be
represented raises `FieldValueError` on the way out, and an absurd received value raises it on
the way in (the link layer counts and drops such messages).
"""

from __future__ import annotations

import math

from gcs_rv.protocol.errors import FieldValueError

UINT16_MAX = 0xFFFF
UINT8_MAX = 0xFF
MAX_SYSTEM_ID = 250
_CDEG_PER_RAD = 18000.0 / math.pi
RAD_PER_CDEG = math.pi / 18000.0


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
    return math.pi if abs(cdeg) == 18000 else cdeg * RAD_PER_CDEG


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
