"""The station side of an in-process run: the rendezvous core, fed what a station hears.

The controller is built from the station's profile (`core_config`, as `gcs-rv run` builds
it). It is handed only what the station's own inbound handlers would give it: neighbour
reports and obstacle advice from the companions, and from each autopilot's stream ATTITUDE
(yaw: orientation) and VFR_HUD (ground speed), by a dispatch table that has no entry for any
position message. Its commands go out as the MAVLink the station sends: COMMAND_LONG for
GUIDED and arming, SET_POSITION_TARGET_LOCAL_NED (velocity only, body frame) for motion, and
HOLD for a rover found faulty; the caller delivers them to the autopilots.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from gcs_rv.core.controller import RendezvousConfig, RendezvousController, StepResult
from gcs_rv.core.model import EventKind, RoverState, Telemetry
from gcs_rv.core.record import Record
from gcs_rv.link import outbound
from sitl.inprocess.companions import Outbox

Send = Callable[[int, Any], list[Any]]  # (system id, message) -> the autopilot's replies


@dataclass(slots=True)
class _Own:
    yaw_rad: float | None = None
    ground_speed_m_s: float = 0.0


class InProcessStation:
    def __init__(self, root: int, config: RendezvousConfig, send: Send) -> None:
        self.controller = RendezvousController(root, config)
        self.send = send
        self.record = Record()
        self.result: StepResult | None = None
        self.held: set[int] = set()
        self.inputs: Counter[str] = Counter()  # what the core was handed, by type
        self._own: dict[int, _Own] = {}
        self._handlers: dict[str, Callable[[int, Any, float], None]] = {
            "ATTITUDE": self._attitude,
            "VFR_HUD": self._vfr_hud,
        }

    # -- what the station hears ----------------------------------------------------------------

    def hear_autopilot(self, system_id: int, msgs: Iterable[Any], now_s: float) -> None:
        for msg in msgs:
            handler = self._handlers.get(msg.get_type())
            if handler is not None:
                handler(system_id, msg, now_s)

    def hear_companions(self, outbox: Outbox) -> None:
        for report in outbox.reports:
            self.inputs["NeighbourReport"] += 1
            self.controller.add_report(report)
        for advice in outbox.advice:
            self.inputs["ObstacleAdvice"] += 1
            self.controller.add_obstacle_advice(advice)

    def _attitude(self, system_id: int, msg: Any, now_s: float) -> None:
        own = self._own.setdefault(system_id, _Own())
        own.yaw_rad = float(msg.yaw)
        self._telemetry(system_id, own, now_s)

    def _vfr_hud(self, system_id: int, msg: Any, now_s: float) -> None:
        own = self._own.setdefault(system_id, _Own())
        own.ground_speed_m_s = float(msg.groundspeed)
        self._telemetry(system_id, own, now_s)

    def _telemetry(self, system_id: int, own: _Own, now_s: float) -> None:
        self.inputs["Telemetry"] += 1
        self.controller.add_telemetry(
            Telemetry(system_id, now_s, own.ground_speed_m_s, own.yaw_rad)
        )

    # -- what it does ----------------------------------------------------------------------------

    def engage(self, rovers: Iterable[int]) -> list[int]:
        """GUIDED and arm each rover (COMMAND_LONG, checking the acks); start Algorithm 1."""
        started = []
        for rover in rovers:
            ok = all(
                self._accepted(self.send(rover, outbound.command_long(request, 0)))
                for request in (
                    outbound.set_mode_request(rover, "GUIDED"),
                    outbound.arm_request(rover, True),
                )
            )
            if ok:
                started.append(rover)
            else:
                self.held.add(rover)
        self.controller.start()
        return started

    @staticmethod
    def _accepted(replies: list[Any]) -> bool:
        acks = [m for m in replies if m.get_type() == "COMMAND_ACK"]
        return bool(acks) and all(int(a.result) == 0 for a in acks)  # MAV_RESULT_ACCEPTED

    def tick(self, now_s: float) -> StepResult:
        result = self.controller.step(now_s)
        self.result = result
        if self.controller.started:
            self.record.note(result)
        for event in result.events:
            if event.kind is EventKind.FAULT and event.rover_id is not None:
                self.held.add(event.rover_id)
                self.send(event.rover_id, _hold(event.rover_id))
        t_ms = int(now_s * 1000)
        for cmd in result.commands:
            self.record.max_speed_m_s = max(self.record.max_speed_m_s, cmd.speed_m_s)
            if cmd.rover_id in self.held:
                continue
            msg = outbound.velocity_setpoint(
                cmd.rover_id, cmd.vx_m_s, cmd.vy_m_s, time_boot_ms=t_ms
            )
            self.send(cmd.rover_id, msg)
        return result

    def targets(self) -> dict[int, int | None]:
        """Each rover's target, as its GCSRV_RENDEZVOUS_STATUS tells its companion."""
        views = self.result.views if self.result is not None else ()
        return {v.rover_id: v.target_id for v in views}

    def excluded(self) -> set[int]:
        """Rovers the station no longer counts: faulty, or lost (silent)."""
        views = self.result.views if self.result is not None else ()
        lost = {v.rover_id for v in views if v.state is RoverState.LOST}
        return set(self.controller.faulty) | lost

    def finish(self) -> None:
        for rover in sorted(self._own):
            self.send(rover, _hold(rover))


def _hold(rover: int) -> Any:
    return outbound.command_long(outbound.set_mode_request(rover, "HOLD"), 0)
