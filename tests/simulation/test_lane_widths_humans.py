"""Human drivers on a road of 3.0, 3.5, 4.0 and 3.25 m lanes: placed on, and changing lanes
onto, the centres computed by hand (1.5, 4.75, 8.5, 12.125 m)."""

from __future__ import annotations

import numpy as np
from tests.helpers import make_scenario

from muacp.config import TrafficSettings
from muacp.models.road import Road
from muacp.planning.interface import Planner, PlannerOutput
from muacp.simulation.humans import place_humans
from muacp.simulation.simulator import Simulator

ROAD = Road(lanes=4, lane_widths=(3.0, 3.5, 4.0, 3.25))
CENTRES = [1.5, 3.0 + 1.75, 6.5 + 2.0, 10.5 + 1.625]  # by hand [m]


class Cruise(Planner):
    """Keeps the lane at constant speed."""

    method = "cruise"

    def _plan(self, inp):
        u = np.zeros(2)
        return PlannerOutput(u, np.repeat(inp.ego[None], 2, axis=0), u[None])


def test_humans_are_placed_on_the_lane_centres():
    sc = make_scenario(
        traffic=TrafficSettings(density=20.0, extent=(100.0, 150.0)),
        road=ROAD,
    )
    fleet = {"lv": np.array([20.0, 1.5, 0.0, 15.0]), "fv": np.array([10.0, 4.75, 0.0, 15.0])}
    starts, _ = place_humans(sc, fleet, np.random.default_rng(1))
    ys = {round(float(s.state[1]), 9) for s in starts}
    assert ys and ys <= {round(c, 9) for c in CENTRES}
    assert len(ys) == 4  # every lane has some


def test_mobil_overtakes_onto_the_centre_of_a_lane_of_its_own_width():
    humans = [
        {"id": "slow", "role": "HV", "lane": 2, "x": 40.0, "v": 10.0, "speed": 10.0},
        {"id": "fast", "role": "HV", "lane": 2, "x": 0.0, "v": 20.0, "speed": 25.0},
    ]
    fleet = [
        {"id": "lv", "role": "LV", "lane": 0, "x": 400.0, "v": 15.0},
        {"id": "fv", "role": "FV", "lane": 0, "x": 380.0, "v": 15.0},
    ]
    sc = make_scenario(fleet + humans, road=ROAD)
    ep = Simulator(sc).run({v.id: Cruise() for v in sc.vehicles}, "cruise", steps=200)
    states = ep.traffic_states()
    fast = states[:, ep.traffic_ids.index("fast")]
    slow = states[:, ep.traffic_ids.index("slow")]
    assert fast[0, 1] == CENTRES[2]
    end = min(CENTRES[1], CENTRES[3], key=lambda c: abs(fast[-1, 1] - c))
    assert abs(fast[-1, 1] - end) < 0.01  # on the centre of lane 1 or 3, by hand
    assert np.all(fast[:, 1] > 0.9) and np.all(fast[:, 1] < ROAD.width - 0.9)
    assert fast[-1, 0] > slow[-1, 0]  # past the slow car
