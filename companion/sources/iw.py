"""The `iw:IFACE` scan source: a USB Wi-Fi adapter on a pan servo, read with `iw`.

Why this exists: on a real rover (the paper's rig: a Yagi on a pan servo, Sec. 5.2.1) a
sweep is: for each pan angle, point the servo, let it settle, read every neighbour's signal
with `iw`, and note the rover's yaw (ATTITUDE) at the first and last step so the DOA can be
corrected for the rover's own turn. The servo is driven either through the flight controller
(MAV_CMD_DO_SET_SERVO, for a servo on an autopilot output) or a Linux PWM device in sysfs.
`iw` runs through an injected `CommandRunner` and the servo behind `PanServo`, so all of
this is tested with canned output and fakes; what cannot run here is the hardware itself.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncGenerator, Awaitable, Callable, Mapping, Sequence
from pathlib import Path
from typing import Protocol

from companion.config import IwSettings
from companion.sources import SourceContext
from companion.sources.iw_parse import parse_scan, parse_station_dump, readings_by_system
from companion.sweep import Sweep, SweepStep
from gcs_rv.link.commands import CommandRequest

MAV_CMD_DO_SET_SERVO = 183

CommandRunner = Callable[[Sequence[str], float], Awaitable[str]]


class IwError(RuntimeError):
    """`iw` failed or timed out."""


async def run_command(argv: Sequence[str], timeout_s: float) -> str:
    """Run a command without a shell; its stdout, or IwError (exit status, timeout)."""
    proc = await asyncio.create_subprocess_exec(
        *argv, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE
    )
    try:
        async with asyncio.timeout(timeout_s):
            out, err = await proc.communicate()
    except TimeoutError:
        proc.kill()
        await proc.wait()
        raise IwError(f"{' '.join(argv)}: no answer in {timeout_s} s") from None
    if proc.returncode != 0:
        raise IwError(f"{' '.join(argv)}: exit {proc.returncode}: {err.decode(errors='replace')}")
    return out.decode(errors="replace")


class PanServo(Protocol):
    async def point(self, pan_rad: float) -> None: ...


def pulse_us(pan_rad: float, cfg: IwSettings) -> int:
    """The servo pulse for a pan angle: linear over pan_range_deg, clamped to the ends."""
    half = math.radians(cfg.pan_range_deg) / 2.0
    frac = min(max(pan_rad / half, -1.0), 1.0)
    centre = (cfg.pwm_min_us + cfg.pwm_max_us) / 2.0
    return round(centre + frac * (cfg.pwm_max_us - cfg.pwm_min_us) / 2.0)


class MavlinkServo:
    """MAV_CMD_DO_SET_SERVO through the flight controller (a servo on one of its outputs)."""

    def __init__(self, ctx: SourceContext, channel: int, cfg: IwSettings) -> None:
        self.ctx, self.channel, self.cfg = ctx, channel, cfg

    async def point(self, pan_rad: float) -> None:
        params = (float(self.channel), float(pulse_us(pan_rad, self.cfg)), 0.0, 0.0, 0.0, 0.0, 0.0)
        await self.ctx.command(CommandRequest(self.ctx.rover_id, 1, MAV_CMD_DO_SET_SERVO, params))


class SysfsPwmServo:
    """A servo on a Linux PWM channel (/sys/class/pwm/pwmchipN/pwmM, exported and enabled)."""

    def __init__(self, path: Path, cfg: IwSettings, period_ns: int = 20_000_000) -> None:
        self.path, self.cfg, self.period_ns = path, cfg, period_ns

    async def point(self, pan_rad: float) -> None:
        duty_ns = pulse_us(pan_rad, self.cfg) * 1000
        await asyncio.to_thread((self.path / "duty_cycle").write_text, f"{duty_ns}\n")


class NoServo:
    """No servo (a fixed antenna, or one driven by something else)."""

    async def point(self, pan_rad: float) -> None:
        return None


def servo_for(ctx: SourceContext, cfg: IwSettings) -> PanServo:
    kind, _, arg = cfg.servo.partition(":")
    if kind == "mavlink":
        return MavlinkServo(ctx, int(arg), cfg)
    if kind == "pwm":
        return SysfsPwmServo(Path(arg), cfg)
    return NoServo()


def pan_angles(cfg: IwSettings, sweep_index: int) -> list[float]:
    """The pans of one sweep in servo order: 180 deg back and forth, 360 deg round."""
    if cfg.sweep_deg == 180:
        pans = [math.radians(a) for a in range(-90, 91, cfg.step_deg)]
        return pans if sweep_index % 2 == 0 else pans[::-1]
    return [math.radians(a) for a in range(-180, 180, cfg.step_deg)]


def iw_command(iface: str, cfg: IwSettings) -> list[str]:
    if cfg.mode == "station":
        return ["iw", "dev", iface, "station", "dump"]
    cmd = ["iw", "dev", iface, "scan"]
    if cfg.freq_mhz:
        cmd += ["freq", str(cfg.freq_mhz)]
    return [*cmd, "flush"]  # flush: no cached results from before this pan angle


class IwSource:
    """Sweeps read with `iw` while a servo steps the antenna."""

    def __init__(
        self,
        ctx: SourceContext,
        iface: str,
        cfg: IwSettings,
        bssids: Mapping[str, int],
        *,
        runner: CommandRunner = run_command,
        servo: PanServo | None = None,
        sweeps_limit: int | None = None,
    ) -> None:
        self.ctx, self.iface, self.cfg = ctx, iface, cfg
        self.bssids = {k.lower(): v for k, v in bssids.items()}
        self.runner = runner
        self.servo = servo if servo is not None else servo_for(ctx, cfg)
        self.sweeps_limit = sweeps_limit
        self.failed_reads = 0

    async def _read(self) -> dict[int, float]:
        try:
            text = await self.runner(iw_command(self.iface, self.cfg), self.cfg.timeout_s)
        except (IwError, OSError):
            self.failed_reads += 1
            return {}
        parse = parse_station_dump if self.cfg.mode == "station" else parse_scan
        readings = readings_by_system(parse(text), self.bssids, self.cfg.max_age_ms)
        readings.pop(self.ctx.rover_id, None)  # our own access point, if it is in the map
        return readings

    async def _step(self, pan_rad: float) -> SweepStep:
        try:
            await self.servo.point(pan_rad)
        except Exception:  # a servo command that failed: read anyway, count it
            self.failed_reads += 1
        await asyncio.sleep(self.cfg.settle_s / self.ctx.speedup)
        readings = await self._read()
        return SweepStep(self.ctx.clock(), pan_rad, readings)

    async def sweeps(self) -> AsyncGenerator[Sweep, None]:
        index = 0
        while self.sweeps_limit is None or index < self.sweeps_limit:
            t0, yaw0 = self.ctx.clock(), self.ctx.yaw_rad()
            steps = [await self._step(pan) for pan in pan_angles(self.cfg, index)]
            yield Sweep(
                self.ctx.rover_id, t0, self.ctx.clock(), tuple(steps), yaw0, self.ctx.yaw_rad()
            )
            index += 1
