"""A road and its traffic from a SUMO network: the scenario's ``sumo`` block (SPEC 8).

With ``sumo.net`` (or a ``sumo.sumocfg`` naming one) the road is read from that network
(:mod:`muacp.adapters.sumo_road`): the lanes of edge ``sumo.edge`` and their successors
become the road, in its curvilinear frame. Under ``--sim sumo`` the traffic is SUMO's own
demand from ``sumo.routes`` or the configuration's route files. The block is inert without
a network.
"""

from __future__ import annotations

from dataclasses import dataclass

from muacp.models.checks import in_range, integer, short_repr

MAX_TRACKED = 200
"""Most SUMO cars of one body size that muacp tracks at once [-]."""


@dataclass(frozen=True)
class SumoNetwork:
    """Where the road and the traffic of a SUMO network come from.

    :param net: a SUMO network (``.net.xml``); a relative path is taken from the scenario
        file's folder. None: the one ``sumocfg`` names, or no network
    :param routes: SUMO route files (``.rou.xml``): the demand
    :param sumocfg: a SUMO configuration (``.sumocfg``): its network, route files and
        other settings (muacp's step length and seed override its own)
    :param edge: the edge the fleet starts on; the road is its lanes (lane ``i`` is SUMO
        lane index ``i``, the rightmost first) and their successors
    :param warmup: how long SUMO's demand runs before the fleet is placed, in [0, 3600] [s]
    :param tracked: how many SUMO cars of each body size muacp tracks at once (the nearest
        to the fleet), in [1, 200] [-]
    :param clearance: SUMO cars closer than this to a fleet vehicle's start are removed
        when the fleet is placed, in [0, 200] [m]
    :param range: SUMO cars farther than this from every fleet vehicle are not tracked, in
        [10, 2000] [m]
    """

    net: str | None = None
    routes: tuple[str, ...] = ()
    sumocfg: str | None = None
    edge: str | None = None
    warmup: float = 0.0
    tracked: int = 20
    clearance: float = 15.0
    range: float = 200.0

    def __post_init__(self) -> None:
        for name in ("net", "sumocfg", "edge"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise ValueError(f"{name}: must be a non-empty string, got {short_repr(value)}")
        for k, value in enumerate(self.routes):
            if not isinstance(value, str) or not value.strip():
                raise ValueError(f"routes[{k}]: must be a file name, got {short_repr(value)}")
        if self.routes and self.sumocfg is not None:
            raise ValueError("routes: give routes or sumocfg, not both")
        if not self.active and (self.routes or self.edge is not None):
            which = "routes" if self.routes else "edge"
            raise ValueError(f"{which}: needs a network (sumo.net or sumo.sumocfg)")
        if self.active and self.edge is None:
            raise ValueError("edge: missing; name the edge of the network the fleet starts on")
        in_range("warmup", self.warmup, 0.0, 3600.0, "[s]")
        integer("tracked", self.tracked, 1, MAX_TRACKED)
        in_range("clearance", self.clearance, 0.0, 200.0, "[m]")
        in_range("range", self.range, 10.0, 2000.0, "[m]")

    @property
    def active(self) -> bool:
        """A network is given: the road comes from it."""
        return self.net is not None or self.sumocfg is not None
