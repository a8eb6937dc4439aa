"""Which of a tick's setpoints the station sends: every drive, and a held rover's stop paced.

Why this exists: a rover holds still for most of a hierarchical rendezvous (a parent waits for
its children, a rover that merged waits beside its target), and a stop sent every tick to each
of them was about half of the station's setpoints -- half its sending at 1000 rovers, and half
the setpoint bytes on a telemetry radio. ArduPilot Rover keeps a GUIDED velocity target for
3 s and then stops by itself, and DESIGN.md (sec. 3) resends setpoints at 2 Hz at least. So a
stop (zero velocity) goes out every tick for its first `burst_s`, which brings it through a
lossy link (ten tries at 10 Hz), and then once every `resend_s`. A setpoint that moves the
rover goes every tick, whatever it is: a body-frame heading is re-applied by every message
(DESIGN.md sec. 7), so the same vector sent less often would not drive the rover the same way.

A stop begins a new run (sent every tick again) when the rover was sent a drive since its
last stop, or sent nothing for longer than `resend_s` and a tick (barred, held, not engaged).
Each rover's burst runs a few ticks longer by its id (rover id modulo the ticks in
`resend_s`), so that rovers told to hold at the same tick -- every parent, at the start --
are resent at different ticks: a fifth of them each tick at 10 Hz, not all of them every
fifth tick (on the radio, and in the tick's time).
"""

from __future__ import annotations

from collections.abc import Iterable

from gcs_rv.core.model import VelocityCommand

HOLD_BURST_S = 1.0  # a stop goes out every tick for this long
HOLD_RESEND_S = 0.5  # then once this often (DESIGN.md: setpoints at 2 Hz at least)


class SetpointPacer:
    """`due(commands, now_s)`: the commands to send now, in their order. `period_s` is the
    station's tick period; a resend comes due half a tick early, so that ticks a little late
    or early still resend a stop at least every `resend_s` (0.5 s at 10 Hz: every fifth
    tick)."""

    def __init__(
        self, period_s: float, burst_s: float = HOLD_BURST_S, resend_s: float = HOLD_RESEND_S
    ) -> None:
        if not (period_s > 0.0 and burst_s >= 0.0 and resend_s > 0.0):
            raise ValueError(f"not a pace: period {period_s} s, burst {burst_s} s, {resend_s} s")
        self.burst_s = burst_s
        self._period_s = period_s
        self._phases = max(round(resend_s / period_s), 1)  # the ticks a resend is spread over
        self._due_s = resend_s - period_s / 2.0  # since the last stop sent
        self._gap_s = resend_s + period_s  # nothing sent this long: a new run
        self._runs: dict[int, list[float]] = {}  # rover -> [its burst ends, last stop sent], s
        self.paced = 0  # stops not sent, ever

    def due(self, commands: Iterable[VelocityCommand], now_s: float) -> list[VelocityCommand]:
        out: list[VelocityCommand] = []
        runs, due_s, gap_s = self._runs, self._due_s, self._gap_s
        held = 0
        for cmd in commands:
            rover = cmd.rover_id
            if cmd.vx_m_s or cmd.vy_m_s:  # a drive (or NaN, which the link refuses)
                runs.pop(rover, None)  # its next stop begins a new run
                out.append(cmd)
                continue
            run = runs.get(rover)
            if run is None or now_s - run[1] > gap_s:
                runs[rover] = [now_s + self._burst_of(rover), now_s]
            elif now_s < run[0] or now_s - run[1] >= due_s:
                run[1] = now_s
            else:
                held += 1
                continue
            out.append(cmd)
        self.paced += held
        return out

    def _burst_of(self, rover: int) -> float:
        """How long this rover's stop goes out every tick: `burst_s` and its phase."""
        return self.burst_s + (rover % self._phases) * self._period_s
