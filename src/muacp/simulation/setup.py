"""The perception model and V2V channel a scenario asks for."""

from __future__ import annotations

from muacp.config import Scenario
from muacp.sensing import Channel, Perception, PerfectChannel, PerfectPerception
from muacp.uncertainty.communication import BernoulliChannel
from muacp.uncertainty.perception import LidarPerception, NoisePerception
from muacp.uncertainty.sensor_failures import FailingPerception


def make_perception(scenario: Scenario) -> Perception:
    """Perfect, noisy-box or lidar perception, per ``scenario.perception.model``, failing
    per ``perception.failures`` when it has any (:mod:`muacp.uncertainty.sensor_failures`)."""
    settings = scenario.perception
    model = _model(scenario)
    if settings.failures.active:
        return FailingPerception(model, settings.failures, settings.range, scenario.road)
    return model


def _model(scenario: Scenario) -> Perception:
    settings = scenario.perception
    if settings.model == "noise":
        return NoisePerception(settings, scenario.dt)
    if settings.model == "lidar":
        headings = {v.id: scenario.road.heading(v.lane) for v in scenario.vehicles}
        return LidarPerception(settings, scenario.dt, headings)
    return PerfectPerception()


def make_channel(scenario: Scenario) -> Channel:
    """A perfect channel when ``sigma`` is always 1, else Bernoulli links, eq. (18)."""
    sigma = scenario.communication.sigma
    if all(v >= 1.0 for _, v in sigma.points):
        return PerfectChannel()
    return BernoulliChannel(sigma)
