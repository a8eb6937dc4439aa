"""Vehicle registry: who is on the link, in what mode, and how good its link is (sans-IO).

Why this exists: the station needs one place that knows, per (system id, component id), the
last heartbeat, the Rover mode by name, armed, battery, ground speed and link quality, and
that says when a vehicle appears, falls silent (lost) and comes back. It takes decoded
messages and the time as arguments, so tests drive it with a fake clock; dispatch is a table
keyed by message type. Link quality: packet loss from gaps in the per-sender sequence
numbers, and the message rate, both over the last completed window.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gcs_rv.link.modes import mode_name

VehicleKey = tuple[int, int]  # (system id, component id)
MAV_MODE_FLAG_SAFETY_ARMED = 128


@dataclass(frozen=True, slots=True)
class LinkQuality:
    packet_loss: float  # fraction of frames missing in the last window, 0..1
    message_rate_hz: float


@dataclass(frozen=True, slots=True)
class VehicleState:
    system_id: int
    component_id: int
    mav_type: int
    autopilot: int
    custom_mode: int
    mode: str | None  # Rover mode name ("GUIDED", "HOLD", ...); None if not a Rover
    armed: bool
    last_heartbeat_s: float
    battery_voltage_v: float | None
    battery_remaining: float | None  # 0..1
    ground_speed_m_s: float | None
    link: LinkQuality
    lost: bool
    conflict: bool = False  # two sources claim this (system, component): see conflicts.py


@dataclass(frozen=True, slots=True)
class VehicleAppeared:
    key: VehicleKey
    state: VehicleState


@dataclass(frozen=True, slots=True)
class VehicleLost:
    key: VehicleKey
    silent_s: float


@dataclass(frozen=True, slots=True)
class VehicleBack:
    key: VehicleKey
    state: VehicleState


RegistryEvent = VehicleAppeared | VehicleLost | VehicleBack


class _Track:
    """Mutable per-vehicle state; published as frozen VehicleState snapshots."""

    __slots__ = (
        "armed",
        "autopilot",
        "battery_remaining",
        "battery_v",
        "conflict",
        "custom_mode",
        "last_hb_s",
        "last_seq",
        "lost",
        "mav_type",
        "mode",
        "quality",
        "speed",
        "win_gaps",
        "win_got",
        "win_start_s",
    )

    def __init__(self, now_s: float) -> None:
        self.mav_type = self.autopilot = self.custom_mode = 0
        self.mode: str | None = None
        self.armed = False
        self.last_hb_s = now_s
        self.battery_v: float | None = None
        self.battery_remaining: float | None = None
        self.speed: float | None = None
        self.last_seq = -1
        self.win_start_s = now_s
        self.win_got = self.win_gaps = 0
        self.quality = LinkQuality(0.0, 0.0)
        self.lost = False
        self.conflict = False


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


class VehicleRegistry:
    """Feed it every decoded message with `observe`, and call `check` now and then."""

    def __init__(self, lost_after_s: float = 5.0, quality_window_s: float = 2.0) -> None:
        self.lost_after_s = lost_after_s
        self._window_s = quality_window_s
        self._tracks: dict[VehicleKey, _Track] = {}
        self._handlers: dict[str, Callable[[_Track, Any], None]] = {
            "SYS_STATUS": self._on_sys_status,
            "BATTERY_STATUS": self._on_battery_status,
            "VFR_HUD": self._on_vfr_hud,
        }

    def __contains__(self, key: object) -> bool:
        return key in self._tracks

    def keys(self) -> list[VehicleKey]:
        return list(self._tracks)

    def get(self, key: VehicleKey) -> VehicleState | None:
        track = self._tracks.get(key)
        return None if track is None else self._state(key, track)

    def vehicles(self) -> list[VehicleState]:
        return [self._state(k, t) for k, t in self._tracks.items()]

    def observe(self, msg: Any, now_s: float) -> RegistryEvent | None:
        """Account for one received message; returns the event it causes, if any."""
        header = msg._header
        key = (header.srcSystem, header.srcComponent)
        track = self._tracks.get(key)
        if track is None:
            if msg._type != "HEARTBEAT":
                return None  # only what sends heartbeats is a vehicle
            track = self._tracks[key] = _Track(now_s)
            self._count(track, header.seq, now_s)
            self._on_heartbeat(track, msg, now_s)
            return VehicleAppeared(key, self._state(key, track))
        self._count(track, header.seq, now_s)
        if msg._type == "HEARTBEAT":
            self._on_heartbeat(track, msg, now_s)
            if track.lost:
                track.lost = False
                return VehicleBack(key, self._state(key, track))
            return None
        handler = self._handlers.get(msg._type)
        if handler is not None:
            handler(track, msg)
        return None

    def reads(self, msg_type: str) -> bool:
        """Whether `observe` reads more of this type than its sequence number (a frame of it
        must reach `observe` as a message, never `observe_frame` as bytes)."""
        return msg_type == "HEARTBEAT" or msg_type in self._handlers

    def observe_frame(self, key: VehicleKey, seq: int, now_s: float) -> None:
        """`observe` of a message kept as bytes, of a type that is not a heartbeat and that
        the registry reads nothing of: its sequence number alone is accounted."""
        track = self._tracks.get(key)
        if track is not None:
            self._count(track, seq, now_s)

    def set_conflict(self, key: VehicleKey, conflict: bool) -> None:
        """Flag (or clear) a vehicle that two sources claim (no-op if not a vehicle yet)."""
        track = self._tracks.get(key)
        if track is not None:
            track.conflict = conflict

    def check(self, now_s: float) -> list[RegistryEvent]:
        """Mark vehicles silent for lost_after_s as lost; returns the VehicleLost events."""
        events: list[RegistryEvent] = []
        for key, track in self._tracks.items():
            silent_s = now_s - track.last_hb_s
            if not track.lost and silent_s >= self.lost_after_s:
                track.lost = True
                events.append(VehicleLost(key, silent_s))
        return events

    def _count(self, track: _Track, seq: int, now_s: float) -> None:
        if track.last_seq >= 0:
            gap = (seq - track.last_seq - 1) & 0xFF
            if gap < 128:  # a larger "gap" is a duplicate, a reorder or a restart
                track.win_gaps += gap
        track.last_seq = seq
        track.win_got += 1
        elapsed_s = now_s - track.win_start_s
        if elapsed_s >= self._window_s:
            got, gaps = track.win_got, track.win_gaps
            track.quality = LinkQuality(gaps / (got + gaps), got / elapsed_s)
            track.win_start_s, track.win_got, track.win_gaps = now_s, 0, 0

    @staticmethod
    def _on_heartbeat(track: _Track, msg: Any, now_s: float) -> None:
        track.last_hb_s = now_s
        track.mav_type, track.autopilot = msg.type, msg.autopilot
        track.custom_mode = msg.custom_mode
        track.mode = mode_name(msg.type, msg.autopilot, msg.custom_mode)
        track.armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)

    @staticmethod
    def _on_sys_status(track: _Track, msg: Any) -> None:
        if msg.voltage_battery != 0xFFFF:
            track.battery_v = msg.voltage_battery / 1000.0
        if 0 <= msg.battery_remaining <= 100:
            track.battery_remaining = msg.battery_remaining / 100.0

    @staticmethod
    def _on_battery_status(track: _Track, msg: Any) -> None:
        if 0 <= msg.battery_remaining <= 100:
            track.battery_remaining = msg.battery_remaining / 100.0

    @staticmethod
    def _on_vfr_hud(track: _Track, msg: Any) -> None:
        track.speed = _finite_or_none(msg.groundspeed)

    @staticmethod
    def _state(key: VehicleKey, t: _Track) -> VehicleState:
        return VehicleState(
            system_id=key[0],
            component_id=key[1],
            mav_type=t.mav_type,
            autopilot=t.autopilot,
            custom_mode=t.custom_mode,
            mode=t.mode,
            armed=t.armed,
            last_heartbeat_s=t.last_hb_s,
            battery_voltage_v=t.battery_v,
            battery_remaining=t.battery_remaining,
            ground_speed_m_s=t.speed,
            link=t.quality,
            lost=t.lost,
            conflict=t.conflict,
        )
