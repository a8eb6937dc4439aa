"""The command tracker on a fake clock: ack, progress, resend, give up, typed results."""

from __future__ import annotations

import pytest

from gcs_rv.link import CommandInFlightError, CommandRequest, CommandTracker, MavResult
from gcs_rv.link.commands import Expired, Resend
from gcs_rv.link.outbound import TargetError, arm_request, set_mode_request, velocity_setpoint

REQ = CommandRequest(3, 1, 400, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))


def test_an_ack_ends_the_command_with_a_typed_result() -> None:
    t = CommandTracker(timeout_s=1.0, retries=2)
    ticket = t.begin(REQ, 0.0)
    assert t.on_ack(4, 1, 400, 0, 0, 0, 0.1) is None  # another system
    assert t.on_ack(3, 1, 176, 0, 0, 0, 0.1) is None  # another command
    done = t.on_ack(3, 1, 400, MavResult.DENIED, 0, 0, 0.25)
    assert done is not None
    assert done[0] == ticket
    assert (done[1].result, done[1].attempts, done[1].elapsed_s) == (MavResult.DENIED, 1, 0.25)
    assert len(t) == 0


def test_resends_count_confirmation_up_then_give_up() -> None:
    t = CommandTracker(timeout_s=1.0, retries=2)
    ticket = t.begin(REQ, 0.0)
    assert t.due(0.99) == []
    assert t.due(1.0) == [Resend(ticket, REQ, 1)]
    assert t.due(2.0) == [Resend(ticket, REQ, 2)]
    (expired,) = t.due(3.0)
    assert isinstance(expired, Expired)
    assert expired.error.attempts == 3
    assert t.next_deadline_s() is None


def test_in_progress_extends_the_deadline_without_resending() -> None:
    t = CommandTracker(timeout_s=1.0, retries=3, in_progress_timeout_s=5.0)
    t.begin(REQ, 0.0)
    assert t.on_ack(3, 1, 400, MavResult.IN_PROGRESS, 50, 0, 0.5) is None
    assert t.due(4.0) == []
    assert t.next_deadline_s() == 5.5
    done = t.on_ack(3, 1, 400, 0, 100, 0, 5.0)
    assert done is not None
    assert done[1].result is MavResult.ACCEPTED


def test_one_command_of_a_kind_per_target_and_unknown_results_kept() -> None:
    t = CommandTracker()
    t.begin(REQ, 0.0)
    with pytest.raises(CommandInFlightError):
        t.begin(REQ, 0.1)
    t.begin(CommandRequest(4, 1, 400), 0.1)
    done = t.on_ack(3, 1, 400, 77, 0, 0, 0.2)
    assert done is not None
    assert (done[1].result, done[1].result_code) == (None, 77)


def test_outbound_builders_check_their_rules() -> None:
    assert set_mode_request(3, "GUIDED").params[:2] == (1.0, 15.0)
    assert arm_request(3, True, force=True).params[:2] == (1.0, 21196.0)
    sp = velocity_setpoint(3, 0.5, -0.2)
    assert (sp.target_system, sp.coordinate_frame, sp.type_mask) == (3, 8, 3559)
    assert (sp.vx, sp.vy) == (0.5, -0.2)
    with pytest.raises(TargetError):
        velocity_setpoint(0, 0.5, 0.0)
    with pytest.raises(ValueError, match="Rover has no mode"):
        set_mode_request(3, "LAND")
