"""Method ``cov``: MUACP's world view through a Kalman filter per target, and the margin
``d_min + k sigma`` from the track covariance."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.config import PlannerSettings
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.factory import make_planners
from muacp.planning.interface import PlannerInput
from muacp.planning.neighbours import covariance_margin, line_std, observe
from muacp.planning.setup import VehicleTask
from muacp.planning.world import PROFILES
from muacp.sensing import Detection
from muacp.simulation.simulator import initial_state
from muacp.uncertainty.settings import TrackingSettings

DT = 0.05


def test_line_std_and_margin_by_hand():
    cov = np.array([[4.0, 0.0], [0.0, 1.0]])
    assert line_std(cov, np.zeros(4), np.array([10.0, 0.0])) == pytest.approx(2.0)
    assert line_std(cov, np.zeros(2), np.array([0.0, -3.0])) == pytest.approx(1.0)
    assert line_std(cov, np.zeros(2), np.array([1.0, 1.0])) == pytest.approx(np.sqrt(2.5))
    assert line_std(cov, np.ones(2), np.ones(2)) == pytest.approx(2.0)  # coincide: largest
    assert covariance_margin(2.0, 0.5, 2.0) == pytest.approx(4.5)
    assert covariance_margin(np.array([0.0, 1.0]), 0.5, 3.0) == pytest.approx([0.5, 3.5])


def test_only_cov_tracks_and_the_paper_methods_are_unchanged():
    assert [p.tracking for p in PROFILES.values()] == [False, False, False, True]
    cov = PROFILES["cov"]
    assert (cov.cooperative, cov.fusion, cov.confidence_margin, cov.motion_regularizer) == (
        True,
        True,
        False,
        True,
    )
    pytest.importorskip("filterpy")
    scenario = make_scenario()
    for method in ("muacp", "tcm", "sem"):
        assert all(p.tracker is None for p in make_planners(scenario, method).values())
    assert all(p.tracker is not None for p in make_planners(scenario, "cov").values())


def test_cov_without_filterpy_is_refused(monkeypatch):
    monkeypatch.setitem(sys.modules, "filterpy", None)  # import filterpy now fails
    with pytest.raises(ValueError, match=r"^method: cov needs filterpy.*muacp\[tracking\]"):
        make_planners(make_scenario(), "cov")


def _task() -> VehicleTask:
    return VehicleTask("k", "FV", "lv", 1, 3.7, 1, 15.0, VehicleGeometry())


def test_margin_is_d_min_plus_k_sigma_on_a_hand_made_track():
    """A track of ``j`` with a hand-made covariance, not seen this step: the filter predicts
    it once (``P' = F P F^T + Q``, by hand) and the margin is ``d_min + k sigma`` with
    ``sigma`` the predicted position std along the line from the ego to ``j``; a box of
    confidence 1 the step after shrinks it towards ``d_min``."""
    pytest.importorskip("filterpy")
    from muacp.uncertainty.tracking import Track, Tracker

    settings = TrackingSettings(margin_k=2.5, accel_std=1.5)
    tracker = Tracker(settings, DT)
    cov = np.array(
        [
            [0.36, 0.05, 0.02, 0.0],
            [0.05, 0.09, 0.0, 0.01],
            [0.02, 0.0, 0.25, 0.0],
            [0, 0.01, 0, 0.04],
        ]
    )
    box = Detection("j", np.array([20.0, 3.7, 0.0, 15.0]), 4.5, 1.8, 0.7, "k")
    tracker.tracks = {"j": Track(np.array([20.0, 3.7, 15.0, 0.0]), cov, box, 0.0)}
    planner = PlannerSettings()
    ego = np.array([0.0, 0.0, 0.0, 15.0])
    lost = PlannerInput(5, ego, np.zeros(2), (), ())
    nbrs = observe(lost, _task(), PROFILES["cov"], planner, 100.0, DT, None, tracker)
    f = np.eye(4)
    f[0, 2] = f[1, 3] = DT
    a = np.array([[DT**4 / 4, DT**3 / 2], [DT**3 / 2, DT**2]]) * 1.5**2
    q = np.zeros((4, 4))
    q[np.ix_([0, 2], [0, 2])] = q[np.ix_([1, 3], [1, 3])] = a
    p_pos = (f @ cov @ f.T + q)[:2, :2]
    where = np.array([20.0 + 15.0 * DT, 3.7])
    u = where / np.linalg.norm(where)
    expected = planner.d_min + 2.5 * np.sqrt(u @ p_pos @ u)
    assert [d.id for d in nbrs.detections] == ["j"]
    assert nbrs.detections[0].state[:2] == pytest.approx(where)
    assert nbrs.margins.shape == (1, planner.horizon)
    assert np.all(nbrs.margins == pytest.approx(expected))
    exact = Detection("j", np.array([21.5, 3.7, 0.0, 15.0]), 4.5, 1.8, 1.0, "k")
    seen = PlannerInput(6, ego, np.zeros(2), (exact,), ())
    after = observe(seen, _task(), PROFILES["cov"], planner, 100.0, DT, None, tracker)
    assert planner.d_min < after.margins[0, 0] < 0.5 * (planner.d_min + expected)


def test_cov_keeps_a_lost_neighbour_with_a_growing_margin():
    """The FV sees the LV, then loses it (no box, no message): MUACP forgets it, ``cov``
    keeps it predicted, with a margin that grows while it is lost."""
    pytest.importorskip("filterpy")
    scenario = make_scenario()
    ego = initial_state(scenario, "fv")
    seen = (Detection("lv", initial_state(scenario, "lv"), 4.5, 1.8, 0.7, "fv"),)
    margins = {}
    for method in ("muacp", "cov"):
        planner = make_planners(scenario, method)["fv"]
        planner.plan(PlannerInput(0, ego, np.zeros(2), seen, ()))
        margins[method] = [
            planner.plan(PlannerInput(k, ego, np.zeros(2), (), ())).margins.get("lv")
            for k in range(1, 4)
        ]
    assert margins["muacp"] == [None, None, None]
    lost = margins["cov"]
    assert all(m is not None for m in lost) and lost[0] < lost[1] < lost[2]
