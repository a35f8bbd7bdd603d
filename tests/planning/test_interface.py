"""Planner statuses: every outcome written as ``backup:...`` is a backup, and only those."""

from __future__ import annotations

import pytest

from muacp.planning.interface import Outcome, PlanStatus


@pytest.mark.parametrize("outcome", list(Outcome))
def test_backup_flag_matches_the_written_outcome(outcome):
    status = PlanStatus(outcome)
    assert status.backup == str(status).startswith("backup:")
    assert status.solver_failed == (outcome in (Outcome.BACKUP_SOLVER, Outcome.BACKUP_DEADLINE))
