"""The platoon as a PettingZoo ``ParallelEnv``: one agent per fleet vehicle (extras
``muacp[highway]`` and ``pettingzoo``).

It wraps :class:`muacp.adapters.platoon_env.MuacpHighwayEnv` (same config keys, same road,
traffic and dynamics). Agents are the scenario's vehicle ids, leaders included; each acts
with its own normalized ``[acceleration, steering]`` in [-1, 1] (the gymnasium env's action
of that vehicle; :meth:`PlatoonParallelEnv.muacp_action` makes them from muacp commands
``[a, delta]``) and observes its own row of the ``MultiAgentObservation``. Its reward is its
own: ``sum_k w_k term_k`` over the terms of the gymnasium env (progress, target lane,
collision, off road), of that vehicle alone (:meth:`MuacpHighwayEnv.vehicle_rewards`); the
fleet mean of the agents' rewards is the gymnasium env's reward. The episode ends for every
agent at once, as the gymnasium env's does (a fleet vehicle crashed or left the road:
terminated; the scenario's steps done: truncated); ``info[agent]["rewards"]`` has its terms.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from muacp.adapters.platoon_env import MuacpHighwayEnv


class PlatoonParallelEnv(ParallelEnv):
    """One muacp scenario in highway-env, one agent per fleet vehicle (module docstring).

    :param config: the config of :class:`MuacpHighwayEnv` (``scenario``, ``start``,
        ``steering``, ``reward_weights``, highway-env keys)
    :param render_mode: ``rgb_array`` or None
    """

    metadata = {"name": "muacp_platoon_v0", "render_modes": ["rgb_array"]}

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        self.env = MuacpHighwayEnv(config=config, render_mode=render_mode)
        self.render_mode = render_mode
        self.possible_agents = [v.id for v in self.env.scenario.vehicles]
        self.agents: list[str] = []
        self._observation_spaces = dict(
            zip(self.possible_agents, self.env.observation_space, strict=True)
        )
        self._action_spaces = dict(zip(self.possible_agents, self.env.action_space, strict=True))

    def observation_space(self, agent: str) -> Any:
        """The agent's own observation space (one row of the ``MultiAgentObservation``)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> Any:
        """The agent's own action space: normalized ``[acceleration, steering]``."""
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        obs, _ = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return self._by_agent(obs), {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One step of every agent; an agent without an action keeps still (zeros).

        :raises ValueError: an action for an agent that is not live
        """
        unknown = set(actions) - set(self.agents)
        if unknown:
            raise ValueError(f"actions: no live agent {', '.join(sorted(unknown))}")
        joint = tuple(
            np.asarray(actions.get(a, np.zeros(2)), dtype=float) for a in self.possible_agents
        )
        obs, _, terminated, truncated, _ = self.env.step(joint)
        weights = self.env.config["reward_weights"]
        terms = self.env.vehicle_rewards()
        rewards = {a: float(sum(weights[k] * v for k, v in terms[a].items())) for a in self.agents}
        infos = {a: {"rewards": terms[a]} for a in self.agents}
        ended = {a: bool(terminated) for a in self.agents}
        cut = {a: bool(truncated) and not terminated for a in self.agents}
        observations = self._by_agent(obs)
        if terminated or truncated:
            self.agents = []
        return observations, rewards, ended, cut, infos

    def muacp_action(self, commands: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """The agents' actions for muacp commands ``[a, delta]`` by vehicle id
        (:meth:`MuacpHighwayEnv.muacp_action`)."""
        joint = self.env.muacp_action(commands)
        return dict(zip(self.possible_agents, joint, strict=True))

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def _by_agent(self, obs: Any) -> dict[str, Any]:
        return {a: obs[k] for k, a in enumerate(self.possible_agents) if a in self.agents}


def parallel_env(config: dict | None = None, render_mode: str | None = None) -> PlatoonParallelEnv:
    """PettingZoo's conventional factory of :class:`PlatoonParallelEnv`."""
    return PlatoonParallelEnv(config, render_mode)
