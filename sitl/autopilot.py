"""The simulated autopilot: what an ArduPilot Rover does with the MAVLink it is sent.

Sans-IO: `handle(msg, now_s)` takes a decoded message and returns the replies; `guidance(now_s)`
says where GUIDED steers (heading and speed), `telemetry(now_s, body)` what the streams send.
Checked against ArduPilot's `Rover/GCS_MAVLink_Rover.cpp` and `Rover/mode_guided.cpp`:

- SET_POSITION_TARGET_LOCAL_NED is ignored unless in GUIDED and an EKF origin is set; only frames
  LOCAL_NED (1), LOCAL_OFFSET_NED (7), BODY_NED (8) and BODY_OFFSET_NED (9) are taken. The
  type_mask is read as `Rover/defines.h` defines it: position, velocity and acceleration are
  each ignored when either of their x/y bits is set (z is never looked at); a mask with neither
  acceleration bit set is refused with the STATUSTEXT "Ignoring SET_POSITION_TARGET_LOCAL_NED;
  set ACC_IGNORE in mask". Velocity becomes speed = |(vx, vy)| capped at WP_SPEED and heading =
  atan2(vy, vx), plus the current yaw in the body frames (so the same body-frame vector re-sent
  makes the rover circle, DESIGN sec. 7). With yaw or yaw rate given, vx < 0 means reverse;
  yaw rate selects turn-rate-and-speed. A message giving both yaw and yaw rate, or nothing at
  all, sets no target: the last one stands and its GUID_TIMEOUT clock is not renewed.
- No new target for GUID_TIMEOUT (3 s): "target not received last 3.0 secs, stopping".
- HOLD (4) and every mode but GUIDED stop the rover; a disarmed rover does not move.

Where it departs from ArduPilot: a position target drives straight to the point at WP_SPEED
(ArduPilot plans an S-curve); GUIDED entry and arming are refused while the EKF is not ready
(`ekf_ready_s` after boot) or, for a GPS-less rover, until SET_GPS_GLOBAL_ORIGIN sets the origin
(ArduPilot arms and then fails over to HOLD; we also do that when forced); there are no
parameters, RC input, missions or failsafes other than that one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

from gcs_rv.core.model import wrap_rad
from sitl.kinematics import RoverBody

GUIDED, HOLD, MANUAL, INITIALISING = 15, 4, 0, 16
ROVER_MODES = frozenset({0, 1, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 15})
FRAMES = {1: "local", 7: "local_offset", 8: "body", 9: "body_offset"}
# Rover/defines.h: MAVLINK_SET_POS_TYPE_MASK_{POS,VEL,ACC}_IGNORE are the x and y bits only.
POS_IGNORE, VEL_IGNORE, ACC_IGNORE = 0b11, 0b11000, 0b11000000
YAW_IGNORE, YAW_RATE_IGNORE = 1 << 10, 1 << 11
FORCE_ARM = 21196
EARTH_RADIUS_M = 6_378_137.0

# Default stream rates (Hz), like ArduPilot's SRx_ parameters on a telemetry port.
DEFAULT_RATES_HZ = {
    "SYS_STATUS": 1.0,
    "VFR_HUD": 4.0,
    "ATTITUDE": 4.0,
    "GLOBAL_POSITION_INT": 4.0,
    "LOCAL_POSITION_NED": 4.0,
    "EKF_STATUS_REPORT": 1.0,
}
POSITION_STREAMS = frozenset({"GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"})


@dataclass(frozen=True, slots=True)
class AutopilotConfig:
    wp_speed_m_s: float = 2.0  # WP_SPEED
    guided_timeout_s: float = 3.0  # GUID_TIMEOUT
    ekf_ready_s: float = 0.0  # a cold boot takes ~40 s on a real rover
    has_gps: bool = True  # False: the EKF origin must be set by SET_GPS_GLOBAL_ORIGIN
    send_position: bool = True  # False: rv-sitl --no-position
    home_lat_deg: float = 40.0
    home_lon_deg: float = -86.9
    battery_full_v: float = 12.6
    battery_drain_v_per_h: float = 0.5


@dataclass(slots=True)
class _Target:
    heading_rad: float | None = None
    turn_rate_rad_s: float | None = None
    speed_m_s: float = 0.0
    position: tuple[float, float] | None = None  # NED metres from the EKF origin
    t_s: float = -math.inf


@dataclass(slots=True)
class Autopilot:
    system_id: int
    dialect: ModuleType
    config: AutopilotConfig = field(default_factory=AutopilotConfig)
    boot_s: float = 0.0
    mode: int = HOLD
    armed: bool = False
    origin_set: bool = False
    target: _Target = field(default_factory=_Target)
    rates_hz: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    yaw_rad: float = 0.0  # the AHRS estimate, kept current by the simulation
    position_m: tuple[float, float] = (0.0, 0.0)  # NED from the EKF origin
    _next_s: dict[str, float] = field(default_factory=dict)
    _timed_out: bool = True
    _text_id: int = 0

    def __post_init__(self) -> None:
        self.origin_set = self.config.has_gps
        if not self.config.send_position:
            for name in POSITION_STREAMS:
                self.rates_hz[name] = 0.0

    # -- inbound ----------------------------------------------------------------------------

    def ekf_ready(self, now_s: float) -> bool:
        return self.origin_set and now_s - self.boot_s >= self.config.ekf_ready_s

    def handle(self, msg: Any, now_s: float) -> list[Any]:
        """Replies to one message addressed to us (or broadcast); others are ignored."""
        target = getattr(msg, "target_system", 0)
        if target not in (0, self.system_id):
            return []
        handler = _HANDLERS.get(msg.get_type())
        return handler(self, msg, now_s) if handler else []

    def _command_long(self, msg: Any, now_s: float) -> list[Any]:
        d = self.dialect
        cmd = int(msg.command)
        if cmd == d.MAV_CMD_DO_SET_MODE:
            result, text = self._set_mode(int(msg.param2), now_s)
        elif cmd == d.MAV_CMD_COMPONENT_ARM_DISARM:
            result, text = self._arm(msg.param1 >= 0.5, int(msg.param2) == FORCE_ARM, now_s)
        elif cmd == d.MAV_CMD_SET_MESSAGE_INTERVAL:
            result, text = self._set_interval(int(msg.param1), float(msg.param2)), None
        elif cmd == d.MAV_CMD_REQUEST_MESSAGE:
            result, text = d.MAV_RESULT_ACCEPTED, None
            self._next_s[_name(d, int(msg.param1)) or ""] = now_s
        else:
            result, text = d.MAV_RESULT_UNSUPPORTED, None
        out = [
            d.MAVLink_command_ack_message(
                cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        ]
        if text:
            out[:0] = self._text(text, d.MAV_SEVERITY_WARNING)
        return out

    def _set_mode_msg(self, msg: Any, now_s: float) -> list[Any]:
        _, text = self._set_mode(int(msg.custom_mode), now_s)
        return self._text(text, self.dialect.MAV_SEVERITY_WARNING) if text else []

    def _set_mode(self, mode: int, now_s: float) -> tuple[int, str | None]:
        d = self.dialect
        if mode not in ROVER_MODES:
            return d.MAV_RESULT_FAILED, "Flight mode change failed"
        if mode == GUIDED and not self.ekf_ready(now_s):
            return d.MAV_RESULT_FAILED, "Flight mode change failed: requires position"
        if mode != self.mode:
            self.mode = mode
            self.target = _Target()
        return d.MAV_RESULT_ACCEPTED, None

    def _arm(self, arm: bool, force: bool, now_s: float) -> tuple[int, str | None]:
        d = self.dialect
        if not arm:
            self.armed = False
            return d.MAV_RESULT_ACCEPTED, None
        if not self.ekf_ready(now_s):
            if not force:
                return d.MAV_RESULT_FAILED, "PreArm: EKF not ready"
            self.armed, self.mode = True, HOLD  # armed without a position: EKF failsafe
            return d.MAV_RESULT_ACCEPTED, "EKF failsafe: changed to HOLD"
        self.armed = True
        return d.MAV_RESULT_ACCEPTED, None

    def _set_interval(self, message_id: int, interval_us: float) -> int:
        d = self.dialect
        name = _name(d, message_id)
        if name is None or name not in DEFAULT_RATES_HZ:
            return int(d.MAV_RESULT_FAILED)
        if name in POSITION_STREAMS and not self.config.send_position:
            return int(d.MAV_RESULT_DENIED)
        if interval_us < 0:
            self.rates_hz[name] = 0.0
        elif interval_us == 0:
            self.rates_hz[name] = DEFAULT_RATES_HZ[name]
        else:
            self.rates_hz[name] = 1e6 / interval_us
        return int(d.MAV_RESULT_ACCEPTED)

    def _origin(self, msg: Any, now_s: float) -> list[Any]:
        self.origin_set = True
        return [
            self.dialect.MAVLink_gps_global_origin_message(
                msg.latitude, msg.longitude, msg.altitude
            )
        ]

    def _position_target(self, msg: Any, now_s: float) -> list[Any]:
        if self.mode != GUIDED or not self.origin_set:
            return []
        frame, mask = int(msg.coordinate_frame), int(msg.type_mask)
        if frame not in FRAMES:
            return []
        if not mask & ACC_IGNORE:
            text = "Ignoring SET_POSITION_TARGET_LOCAL_NED; set ACC_IGNORE in mask"
            return self._text(text, self.dialect.MAV_SEVERITY_INFO)
        target = self._parse_target(msg, frame, mask, now_s)
        if target is not None:
            self.target, self._timed_out = target, False
        return []

    def _parse_target(self, msg: Any, frame: int, mask: int, now_s: float) -> _Target | None:
        """The new target, or None where ArduPilot's handler consumes nothing."""
        tgt = _Target(t_s=now_s)
        body = FRAMES[frame].startswith("body")
        rotate = self.yaw_rad if body else 0.0
        if not mask & POS_IGNORE:
            x, y = float(msg.x), float(msg.y)
            ne = (
                x * math.cos(rotate) - y * math.sin(rotate),
                x * math.sin(rotate) + y * math.cos(rotate),
            )
            here = (0.0, 0.0) if frame == 1 else self.position_m
            tgt.position = (here[0] + ne[0], here[1] + ne[1])
            return tgt
        vel = not mask & VEL_IGNORE
        yaw = not mask & YAW_IGNORE
        yaw_rate = not mask & YAW_RATE_IGNORE
        if (yaw and yaw_rate) or not (vel or yaw or yaw_rate):
            return None
        if vel:
            vx, vy = float(msg.vx), float(msg.vy)
            tgt.speed_m_s = min(math.hypot(vx, vy), self.config.wp_speed_m_s)
            tgt.heading_rad = wrap_rad(math.atan2(vy, vx) + rotate)
            if (yaw or yaw_rate) and vx < 0:
                tgt.speed_m_s = -tgt.speed_m_s
        if yaw:
            tgt.heading_rad = wrap_rad(float(msg.yaw) + rotate)
        elif yaw_rate:
            tgt.turn_rate_rad_s, tgt.heading_rad = float(msg.yaw_rate), None
        return tgt

    # -- guidance ---------------------------------------------------------------------------

    def guidance(self, now_s: float) -> tuple[float | None, float, list[Any]]:
        """(heading_rad or None to stop, speed_m_s, STATUSTEXTs) for this instant."""
        tgt = self.target
        if not self.armed or self.mode != GUIDED:
            return None, 0.0, []
        if tgt.position is not None:
            dx, dy = tgt.position[0] - self.position_m[0], tgt.position[1] - self.position_m[1]
            if math.hypot(dx, dy) < 0.5:
                return None, 0.0, []
            return math.atan2(dy, dx), self.config.wp_speed_m_s, []
        if now_s - tgt.t_s > self.config.guided_timeout_s:
            if self._timed_out:
                return None, 0.0, []
            self._timed_out = True
            secs = self.config.guided_timeout_s
            text = f"target not received last {secs:.1f} secs, stopping"
            return None, 0.0, self._text(text, self.dialect.MAV_SEVERITY_WARNING)
        heading: float | None = tgt.heading_rad
        if heading is None and tgt.turn_rate_rad_s is not None:
            heading = wrap_rad(self.yaw_rad + tgt.turn_rate_rad_s)  # one second ahead
        return heading, tgt.speed_m_s, []

    # -- outbound ---------------------------------------------------------------------------

    def _text(self, text: str, severity: int) -> list[Any]:
        """STATUSTEXT; longer than 50 bytes, in chunks sharing an id (MAVLink 2)."""
        data = text.encode()
        if len(data) <= 50:
            return [self.dialect.MAVLink_statustext_message(severity, data)]
        self._text_id = self._text_id % 65535 + 1
        chunks = [data[i : i + 50] for i in range(0, len(data), 50)]
        return [
            self.dialect.MAVLink_statustext_message(severity, chunk, self._text_id, seq)
            for seq, chunk in enumerate(chunks)
        ]

    def telemetry(self, now_s: float, body: RoverBody) -> list[Any]:
        """The stream messages due at `now_s` (HEARTBEAT is sent by the caller at 1 Hz)."""
        out = []
        for name, rate in self.rates_hz.items():
            if rate <= 0:
                continue
            due = self._next_s.get(name, now_s)
            if now_s + 1e-9 < due:
                continue
            self._next_s[name] = max(due + 1.0 / rate, now_s)
            out.append(self._stream(name, now_s, body))
        return out

    def _stream(self, name: str, now_s: float, body: RoverBody) -> Any:
        d, cfg = self.dialect, self.config
        boot_ms = int((now_s - self.boot_s) * 1000) & 0xFFFFFFFF
        vn = body.speed_m_s * math.cos(body.yaw_rad)
        ve = body.speed_m_s * math.sin(body.yaw_rad)
        heading_cdeg = int(math.degrees(body.yaw_rad) % 360.0 * 100)
        if name == "SYS_STATUS":
            volts = cfg.battery_full_v - cfg.battery_drain_v_per_h * (now_s - self.boot_s) / 3600
            pct = max(0, min(100, int(100 * (volts - 10.5) / (cfg.battery_full_v - 10.5))))
            sensors = (
                d.MAV_SYS_STATUS_SENSOR_3D_GYRO
                | d.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                | d.MAV_SYS_STATUS_SENSOR_3D_MAG
                | d.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | d.MAV_SYS_STATUS_AHRS
                | d.MAV_SYS_STATUS_SENSOR_BATTERY
                | (d.MAV_SYS_STATUS_SENSOR_GPS if cfg.has_gps else 0)
            )
            # ArduPilot reports the geofence healthy whenever it is not breached.
            health = sensors | d.MAV_SYS_STATUS_GEOFENCE
            return d.MAVLink_sys_status_message(
                sensors, sensors, health, 100, int(volts * 1000), -1, pct, 0, 0, 0, 0, 0, 0
            )
        if name == "VFR_HUD":
            return d.MAVLink_vfr_hud_message(
                0.0, abs(body.speed_m_s), heading_cdeg // 100, 0, 0.0, 0.0
            )
        if name == "ATTITUDE":
            return d.MAVLink_attitude_message(
                boot_ms, 0.0, 0.0, body.yaw_rad, 0.0, 0.0, body.turn_rate_rad_s
            )
        if name == "EKF_STATUS_REPORT":
            ok = self.ekf_ready(now_s)
            flags = 0x1FF if ok else 0x400  # all solutions good, or EKF_UNINITIALIZED
            return d.MAVLink_ekf_status_report_message(flags, 0.1, 0.1, 0.1, 0.1, 0.0)
        n, e = self.position_m
        if name == "LOCAL_POSITION_NED":
            return d.MAVLink_local_position_ned_message(boot_ms, n, e, 0.0, vn, ve, 0.0)
        lat = cfg.home_lat_deg + math.degrees(n / EARTH_RADIUS_M)
        lon = cfg.home_lon_deg + math.degrees(
            e / (EARTH_RADIUS_M * math.cos(math.radians(cfg.home_lat_deg)))
        )
        return d.MAVLink_global_position_int_message(
            boot_ms,
            int(lat * 1e7),
            int(lon * 1e7),
            0,
            0,
            int(vn * 100),
            int(ve * 100),
            0,
            heading_cdeg,
        )

    def obstacle_distance(
        self, now_s: float, sectors: list[tuple[float, float]], max_m: float
    ) -> Any:
        """OBSTACLE_DISTANCE for the companion: sectors of 10 deg from -90 deg, body frame."""
        d = self.dialect
        cm = [min(int(dist * 100), 65534) for _, dist in sectors][:72]
        cm += [65535] * (72 - len(cm))  # unused
        step = math.degrees(sectors[1][0] - sectors[0][0]) if len(sectors) > 1 else 10.0
        return d.MAVLink_obstacle_distance_message(
            int((now_s - self.boot_s) * 1e6),
            d.MAV_DISTANCE_SENSOR_ULTRASOUND,
            cm,
            0,
            2,
            int(max_m * 100),
            step,
            math.degrees(sectors[0][0]) if sectors else -90.0,
            d.MAV_FRAME_BODY_FRD,
        )

    def heartbeat(self) -> Any:
        d = self.dialect
        base = d.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.mode in (GUIDED, 10, 11, 12):
            base |= d.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= d.MAV_MODE_FLAG_SAFETY_ARMED
        status = d.MAV_STATE_STANDBY if self.mode == HOLD else d.MAV_STATE_ACTIVE
        return d.MAVLink_heartbeat_message(
            d.MAV_TYPE_GROUND_ROVER, d.MAV_AUTOPILOT_ARDUPILOTMEGA, base, self.mode, status, 3
        )


def _name(dialect: ModuleType, message_id: int) -> str | None:
    cls = dialect.mavlink_map.get(message_id)
    return str(cls.msgname) if cls is not None else None


_HANDLERS = {
    "COMMAND_LONG": Autopilot._command_long,
    "SET_MODE": Autopilot._set_mode_msg,
    "SET_GPS_GLOBAL_ORIGIN": Autopilot._origin,
    "SET_POSITION_TARGET_LOCAL_NED": Autopilot._position_target,
}
