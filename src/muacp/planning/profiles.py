"""The planning methods by name, and which uncertainty-aware parts each one uses.

A module of plain data (it imports nothing), so that the command line can offer the method
names without importing the planner; :mod:`muacp.planning.world` says what each part does.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MethodProfile:
    """Which uncertainty-aware parts a method uses.

    :param name: the method's name
    :param cooperative: uses V2V messages (neighbours' plans, the LV's plan)
    :param fusion: max-score late fusion of received detections and self-reports
    :param confidence_margin: margins ``d_min + (1 - rho) d_max``, else ``d_min``
    :param motion_regularizer: the rain regularizer ``alpha_t ||z_hat - z||^2``
    :param tracking: a Kalman filter per target between the world view and planning, and
        the margin ``d_min + k sigma`` from its covariance (instead of eq. 21)
    """

    name: str
    cooperative: bool
    fusion: bool
    confidence_margin: bool
    motion_regularizer: bool
    tracking: bool = False


PROFILES = {
    "muacp": MethodProfile("muacp", True, True, True, True),
    "tcm": MethodProfile("tcm", True, False, False, False),
    "sem": MethodProfile("sem", False, False, False, False),
    "cov": MethodProfile("cov", True, True, False, True, tracking=True),
}
"""The methods ``--method`` takes."""
