"""muacp: multi-uncertainty aware autonomous cooperative planning (IROS 2024).

A regularized cooperative MPC (RC-MPC) for vehicle platoons with full-shape (OBCA)
collision avoidance, a 2D closed-loop simulator and the paper's lane-change scenarios.
"""

from __future__ import annotations

__version__ = "0.1.0"

from muacp.adapters.gym_registration import install as _register_with_gymnasium  # noqa: E402

_register_with_gymnasium()  # gym.make("muacp-platoon-v0") after import muacp; none imported
