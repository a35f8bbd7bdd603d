"""One definition, two backends: pick NumPy or CasADi from the arguments' types.

The maths of the models (dynamics, footprints) is written once against the tiny namespace
returned by :func:`ops`, so the same function builds the MPC's symbolic graph and steps the
simulator's ground truth.
"""

from __future__ import annotations

import sys
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np

NP = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    tan=np.tan,
    atan=np.arctan,
    stack=lambda items: np.array([np.asarray(i, dtype=float).reshape(()) for i in items]),
    matrix=lambda rows: np.array(rows, dtype=float),
)


@cache
def _casadi() -> tuple[SimpleNamespace, tuple[type, ...]]:
    """The CasADi namespace and CasADi's symbolic types, made on first use (CasADi is
    imported only where something symbolic is built: loading a scenario needs none)."""
    import casadi as ca

    namespace = SimpleNamespace(
        sin=ca.sin,
        cos=ca.cos,
        tan=ca.tan,
        atan=ca.atan,
        stack=lambda items: ca.vertcat(*items),
        matrix=lambda rows: ca.vertcat(*[ca.horzcat(*r) for r in rows]),
    )
    return namespace, (ca.SX, ca.MX, ca.DM)


def ops(*args: Any) -> SimpleNamespace:
    """Return the CasADi namespace if any argument is symbolic, else the NumPy one."""
    if "casadi" not in sys.modules:  # nothing can be symbolic before CasADi is imported
        return NP
    namespace, symbolic = _casadi()
    return namespace if any(isinstance(a, symbolic) for a in args) else NP
