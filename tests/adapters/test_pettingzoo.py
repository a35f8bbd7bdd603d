"""The PettingZoo ``ParallelEnv``: PettingZoo's own API test, and per-agent rewards against
the gymnasium env's fleet reward and a hand computation from each vehicle's state."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("highway_env")
pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from muacp.adapters.pettingzoo_env import parallel_env  # noqa: E402
from muacp.adapters.platoon_env import MuacpHighwayEnv  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402


def _scenario(steps: int = 6):
    return replace(load_scenario("lane_change_3"), steps=steps)


def test_pettingzoo_parallel_api_test():
    env = parallel_env(config={"scenario": _scenario()})
    parallel_api_test(env, num_cycles=20)
    env.close()


def test_one_agent_per_vehicle_with_its_own_reward():
    sc = _scenario()
    env = parallel_env(config={"scenario": sc})
    obs, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents == [v.id for v in sc.vehicles]
    assert set(obs) == set(infos) == set(env.agents)
    commands = {"lv": (0.0, 0.0), "fv1": (2.0, 0.05), "fv2": (-1.0, 0.0)}
    _, rewards, ended, cut, infos = env.step(env.muacp_action(commands))
    assert not any(ended.values()) and not any(cut.values())
    lim = sc.limits
    for spec, vehicle in zip(sc.vehicles, env.env.controlled_vehicles, strict=True):
        along = vehicle.speed * math.cos(vehicle.heading - sc.road.heading(spec.lane))
        progress = min(max(along, 0.0), lim.v_max) / lim.v_max
        target = sc.target_lane(spec)
        lateral = abs(vehicle.position[1] - sc.road.lane_centre(target))
        heading = abs(math.remainder(vehicle.heading - sc.road.heading(target), 2 * math.pi))
        lane = float(lateral <= 0.5 and heading <= 0.05)
        by_hand = 0.5 * progress + 0.5 * lane - 5.0 * vehicle.crashed - 5.0 * (not vehicle.on_road)
        assert rewards[spec.id] == pytest.approx(by_hand)
        assert infos[spec.id]["rewards"]["progress"] == pytest.approx(progress)
    assert len(set(rewards.values())) > 1  # the agents' own, not one fleet number

    fleet = MuacpHighwayEnv(config={"scenario": sc})  # the same step in the gymnasium env
    fleet.reset(seed=3)
    _, reward, *_ = fleet.step(fleet.muacp_action(commands))
    assert np.mean(list(rewards.values())) == pytest.approx(reward)
    env.close()
    fleet.close()


def test_every_agent_leaves_when_the_episode_is_truncated():
    env = parallel_env(config={"scenario": _scenario(steps=2)})
    env.reset(seed=0)
    still = {a: np.zeros(2) for a in env.agents}
    assert not any(env.step(still)[3].values())
    _, _, ended, cut, _ = env.step(still)
    assert all(cut.values()) and not any(ended.values()) and env.agents == []
    with pytest.raises(ValueError, match="no live agent"):
        env.step(still)
    env.close()
