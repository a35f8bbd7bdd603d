"""muacp: multi-uncertainty aware autonomous cooperative planning (IROS 2024).

A regularized cooperative MPC (RC-MPC) for vehicle platoons with full-shape (OBCA)
collision avoidance, a 2D closed-loop simulator and the paper's lane-change scenarios.
"""

from __future__ import annotations

__version__ = "0.1.0"
