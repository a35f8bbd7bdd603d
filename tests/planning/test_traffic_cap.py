"""Behind uncontrolled traffic the reference and the MPC's speed bound follow the IDM."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.config import TrafficSettings
from muacp.models.limits import Limits
from muacp.models.prediction import idm_acceleration
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.reference import following_speed
from muacp.sensing import Detection


def test_following_speed_by_hand():
    lim, dt = Limits(), 0.05
    v = following_speed(15.0, 0.0, 15.0, 10.0, 8.0, 21, dt, lim)
    a1 = np.clip(idm_acceleration(15.0, 15.0, 10.0, 8.0, lim), -lim.da_max, lim.da_max)
    assert v[1] == pytest.approx(15.0 + a1 * dt)
    accel = np.diff(v) / dt
    assert np.all(np.abs(np.diff(accel)) <= lim.da_max + 1e-9)  # rate limit of eq. (9)
    assert np.all(accel >= lim.a_min - 1e-9) and v[-1] < 14.0
    free = following_speed(15.0, 0.0, 15.0, 500.0, 15.0, 21, dt, lim)
    assert np.all(free > 14.99)  # a far leader at the same speed costs nothing


def _input(planner_id, ego, others):
    dets = tuple(
        Detection(i, np.array(z, float), 4.5, 1.8, 1.0, planner_id) for i, z in others.items()
    )
    return PlannerInput(0, np.array(ego, float), np.zeros(2), dets, (), 0.0)


def test_planner_slows_behind_traffic_not_behind_its_fleet():
    sc = make_scenario(
        [
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 0.0, "v": 15.0},
        ],
        traffic=TrafficSettings(vehicles=1),
    )
    # no wall-clock deadline: a cold first solve on a loaded machine must not turn the plan
    # into the backup (this test is about the speed bound, not about time)
    sc = replace(sc, solver=replace(sc.solver, deadline=None))
    ego = [20.0, sc.road.lane_centre(0), 0.0, 15.0]
    # 35.5 m bumper gap: more than the closing rows ask (0.3 s * 15 + (15^2 - 8^2) / 8 m)
    ahead = [60.0, sc.road.lane_centre(0), 0.0, 8.0]
    lv = make_planners(sc)["lv"]
    out = lv.plan(_input("lv", ego, {"hw0": ahead}))
    cap = following_speed(
        15.0, 0.0, 15.0, 60.0 - 20.0 - 4.5, 8.0, sc.planner.horizon + 1, sc.dt, sc.limits
    )
    assert out.status.outcome is Outcome.OK
    assert np.all(out.trajectory[1:, 3] <= cap[1:] + 0.05 + 1e-6)  # the bound held
    assert out.trajectory[-1, 3] < 14.0
    fresh = make_planners(replace(sc, traffic=TrafficSettings()))["lv"]
    coop = fresh.plan(_input("lv", ego, {"fv": ahead}))  # same box, but a fleet member
    assert coop.trajectory[-1, 3] > cap[-1] + 0.5
