"""Names a scenario field or a command-line option chooses from, in a module that imports
nothing, so that building the command line's parser (``muacp --help``) needs neither NumPy
nor CasADi. :mod:`muacp.config` re-exports them."""

from __future__ import annotations

SOLVERS = ("fast", "ipopt", "reference")
"""MPC solvers: the sequential-QP fast path with warm-started IPOPT as its fallback
(:mod:`muacp.planning.sqp`, the default), warm-started IPOPT alone, and plain IPOPT (the
benchmark's reference configuration)."""
