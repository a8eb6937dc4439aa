"""COMMAND_LONG -> COMMAND_ACK bookkeeping: timeouts, retries, typed results (sans-IO).

Why this exists: a command over a lossy radio needs a deadline, a bounded number of resends
(with `confirmation` counting up, as the MAVLink command protocol asks), patience while the
vehicle reports MAV_RESULT_IN_PROGRESS, and a typed answer. The tracker takes the time as an
argument and returns what to do; the asyncio driver in connection.py sends and sleeps.
Only one command of a kind may be in flight per target, because acks name only the command.
"""

from __future__ import annotations

import enum
import itertools
from dataclasses import dataclass, field


class MavResult(enum.IntEnum):
    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6
    COMMAND_LONG_ONLY = 7
    COMMAND_INT_ONLY = 8
    COMMAND_UNSUPPORTED_MAV_FRAME = 9


@dataclass(frozen=True, slots=True)
class CommandRequest:
    target_system: int
    target_component: int
    command: int
    params: tuple[float, float, float, float, float, float, float] = (0.0,) * 7


@dataclass(frozen=True, slots=True)
class CommandAck:
    """A final answer: result (or result_code for a value this enum does not know)."""

    request: CommandRequest
    result: MavResult | None
    result_code: int
    progress: int
    result_param2: int
    attempts: int
    elapsed_s: float


class CommandError(Exception):
    """Base of the typed command failures."""


class CommandTimeoutError(CommandError):
    def __init__(self, request: CommandRequest, attempts: int) -> None:
        super().__init__(
            f"no COMMAND_ACK for command {request.command} to system "
            f"{request.target_system} after {attempts} attempts"
        )
        self.request, self.attempts = request, attempts


class CommandRejectedError(CommandError):
    def __init__(self, ack: CommandAck) -> None:
        name = ack.result.name if ack.result is not None else str(ack.result_code)
        super().__init__(
            f"command {ack.request.command} to system {ack.request.target_system}: {name}"
        )
        self.ack = ack


class CommandInFlightError(CommandError):
    """The same command to the same target is already awaiting its ack."""


@dataclass(frozen=True, slots=True)
class Resend:
    ticket: int
    request: CommandRequest
    confirmation: int


@dataclass(frozen=True, slots=True)
class Expired:
    ticket: int
    error: CommandTimeoutError


@dataclass(slots=True)
class _Pending:
    request: CommandRequest
    started_s: float
    deadline_s: float
    attempts: int = 1
    in_progress: bool = field(default=False)


class CommandTracker:
    def __init__(
        self, timeout_s: float = 1.0, retries: int = 3, in_progress_timeout_s: float = 5.0
    ) -> None:
        self.timeout_s, self.retries = timeout_s, retries
        self.in_progress_timeout_s = in_progress_timeout_s
        self._pending: dict[int, _Pending] = {}
        self._tickets = itertools.count(1)

    def __len__(self) -> int:
        return len(self._pending)

    def begin(self, request: CommandRequest, now_s: float) -> int:
        """Register a command about to be sent (confirmation 0); returns its ticket."""
        for p in self._pending.values():
            r = p.request
            if (r.target_system, r.target_component, r.command) == (
                request.target_system,
                request.target_component,
                request.command,
            ):
                raise CommandInFlightError(
                    f"command {request.command} to {request.target_system} is already in flight"
                )
        ticket = next(self._tickets)
        self._pending[ticket] = _Pending(request, now_s, now_s + self.timeout_s)
        return ticket

    def cancel(self, ticket: int) -> None:
        self._pending.pop(ticket, None)

    def on_ack(
        self,
        src_system: int,
        src_component: int,
        command: int,
        result: int,
        progress: int,
        result_param2: int,
        now_s: float,
    ) -> tuple[int, CommandAck] | None:
        """Match an ack; returns (ticket, ack) when it ends a command, else None."""
        for ticket, p in self._pending.items():
            r = p.request
            if (
                r.command != command
                or r.target_system != src_system
                or r.target_component not in (0, src_component)
            ):
                continue
            if result == MavResult.IN_PROGRESS:
                p.in_progress = True
                p.deadline_s = now_s + self.in_progress_timeout_s
                return None
            del self._pending[ticket]
            known = result in MavResult._value2member_map_
            return ticket, CommandAck(
                r,
                MavResult(result) if known else None,
                result,
                progress,
                result_param2,
                p.attempts,
                now_s - p.started_s,
            )
        return None

    def due(self, now_s: float) -> list[Resend | Expired]:
        """What to do at `now_s`: resend commands past their deadline, or give up on them."""
        actions: list[Resend | Expired] = []
        for ticket, p in list(self._pending.items()):
            if now_s < p.deadline_s:
                continue
            if p.in_progress or p.attempts > self.retries:
                del self._pending[ticket]
                actions.append(Expired(ticket, CommandTimeoutError(p.request, p.attempts)))
                continue
            actions.append(Resend(ticket, p.request, confirmation=p.attempts))
            p.attempts += 1
            p.deadline_s = now_s + self.timeout_s
        return actions

    def next_deadline_s(self) -> float | None:
        return min((p.deadline_s for p in self._pending.values()), default=None)
