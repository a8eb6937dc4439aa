"""Per-BSSID signal levels from the text `iw` prints (pure).

Why this exists: on a real rover the RSSI of each neighbour comes from Linux's `iw`, whose
output is for humans and changes between versions. Two formats are read:

- `iw dev IFACE scan` (access points' beacons, the paper's set-up: every rover runs an AP):
  a block per `BSS aa:bb:cc:dd:ee:ff(on wlan1)` header, with `signal: -43.00 dBm` and
  `last seen: 12 ms ago` (newer iw also prints `last seen: 1050.236s [boottime]`, an absolute
  time, which is not an age and is skipped);
- `iw dev IFACE station dump` (peers of a mesh or ad-hoc network): a block per
  `Station aa:bb:cc:dd:ee:ff (on mesh0)` header, with `signal:  -49 [-51, -53] dBm` (the
  combined level, then per chain) and `inactive time: 304 ms`; `signal avg:` is not used, a
  per-step reading must be the latest.

Anything else is skipped line by line: unknown keys, nested capability lines, a signal line
before any header, a header without a valid MAC, values that are not numbers or not finite.
A BSSID seen twice keeps its freshest reading (then the stronger one). MACs are lower case.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

_MAC = r"([0-9A-Fa-f]{2}(?::[0-9A-Fa-f]{2}){5})"
_SCAN_HEADER = re.compile(rf"^BSS\s+{_MAC}(?![:0-9A-Fa-f])")
_STATION_HEADER = re.compile(rf"^Station\s+{_MAC}(?![:0-9A-Fa-f])")
_NUMBER = r"([-+]?(?:\d+(?:\.\d+)?|inf|nan))"
_SIGNAL = re.compile(rf"^signal:\s*{_NUMBER}(?:\s*\[[^\]]*\])?\s*dBm\s*$")
_LAST_SEEN_MS = re.compile(rf"^last seen:\s*{_NUMBER}\s*ms ago\s*$")
_INACTIVE_MS = re.compile(rf"^inactive time:\s*{_NUMBER}\s*ms\s*$")
_SSID = re.compile(r"^SSID:\s?(.*)$")

# The levels a Wi-Fi adapter can report: from -120 dBm up to, not including, 0 dBm (some
# drivers print 0.00 for "unknown"); outside them the line is junk.
MIN_DBM, MAX_DBM = -120.0, 0.0


@dataclass(frozen=True, slots=True)
class IwReading:
    bssid: str
    signal_dbm: float
    age_ms: float | None  # since the last frame heard (None: iw did not say)
    ssid: str | None = None


@dataclass(slots=True)
class _Block:
    bssid: str
    signal_dbm: float | None = None
    age_ms: float | None = None
    ssid: str | None = None


def _level(text: str) -> float | None:
    value = float(text)
    return value if math.isfinite(value) and MIN_DBM <= value < MAX_DBM else None


def _keep(out: dict[str, IwReading], block: _Block | None) -> None:
    if block is None or block.signal_dbm is None:
        return
    new = IwReading(block.bssid, block.signal_dbm, block.age_ms, block.ssid)
    old = out.get(block.bssid)
    if old is None or _better(new, old):
        out[block.bssid] = new


def _better(new: IwReading, old: IwReading) -> bool:
    new_age = math.inf if new.age_ms is None else new.age_ms
    old_age = math.inf if old.age_ms is None else old.age_ms
    if new_age != old_age:
        return new_age < old_age
    return new.signal_dbm > old.signal_dbm


def _parse(text: str, header: re.Pattern[str], age: re.Pattern[str]) -> dict[str, IwReading]:
    out: dict[str, IwReading] = {}
    block: _Block | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if not raw[:1].isspace():
            _keep(out, block)
            match = header.match(line)
            block = _Block(match.group(1).lower()) if match else None
            continue
        if block is None or raw.startswith(("\t\t", "        ")):
            continue  # no header yet, or a nested (sub-field) line
        if m := _SIGNAL.match(line):
            level = _level(m.group(1))
            if level is not None:  # a junk line does not erase a good one
                block.signal_dbm = level
        elif m := age.match(line):
            value = float(m.group(1))
            block.age_ms = value if value >= 0 else None
        elif (m := _SSID.match(line)) and block.ssid is None:
            block.ssid = m.group(1)
    _keep(out, block)
    return out


def parse_scan(text: str) -> dict[str, IwReading]:
    """`iw dev IFACE scan` (or `scan dump`) output -> the reading of every BSS."""
    return _parse(text, _SCAN_HEADER, _LAST_SEEN_MS)


def parse_station_dump(text: str) -> dict[str, IwReading]:
    """`iw dev IFACE station dump` output -> the reading of every station."""
    return _parse(text, _STATION_HEADER, _INACTIVE_MS)


def readings_by_system(
    readings: dict[str, IwReading], bssids: dict[str, int], max_age_ms: float | None = None
) -> dict[int, float]:
    """Signal per system id, through the configured BSSID map; unknown BSSIDs and readings
    older than `max_age_ms` are left out (a cached scan result is not a reading at this pan
    angle). Two BSSIDs of one rover: the stronger counts."""
    out: dict[int, float] = {}
    for bssid, reading in readings.items():
        system_id = bssids.get(bssid)
        if system_id is None:
            continue
        if max_age_ms is not None and reading.age_ms is not None and reading.age_ms > max_age_ms:
            continue
        if system_id not in out or reading.signal_dbm > out[system_id]:
            out[system_id] = reading.signal_dbm
    return out
