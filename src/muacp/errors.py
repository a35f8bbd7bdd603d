"""The error of a bad input, in a module that imports nothing, so that the command line can
catch it without loading the scenario format (and NumPy and CasADi with it).
:mod:`muacp.scenario` re-exports it."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario that cannot be loaded; the message names the bad field."""
