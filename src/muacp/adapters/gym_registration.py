"""``muacp-platoon-v0`` in gymnasium's registry as soon as muacp and gymnasium are both
imported, in either order, without importing gymnasium (or highway-env) for it.

Gymnasium 1.0 dropped the ``gymnasium.envs`` entry-point plugins that older versions loaded
at import, and highway-env needs gymnasium >= 1.0, so a package entry point cannot do it.
Instead ``import muacp`` calls :func:`install`: with gymnasium already imported it registers
the env at once; otherwise it leaves a finder on ``sys.meta_path`` that, the first time
gymnasium is imported, registers the env right after gymnasium's own module has run (and
is idle from then on). Registration names the env by its entry point string
(:data:`ENTRY_POINT`); highway-env is imported by ``gym.make`` only. So all of these work::

    import muacp, gymnasium as gym; gym.make("muacp-platoon-v0")
    import gymnasium as gym, muacp; gym.make("muacp-platoon-v0")
    import gymnasium as gym; gym.make("muacp:muacp-platoon-v0")  # imports muacp on the way
"""

from __future__ import annotations

import importlib.util
import logging
import sys
from importlib.abc import MetaPathFinder
from importlib.machinery import ModuleSpec
from types import ModuleType
from typing import Any

ENV_ID = "muacp-platoon-v0"
"""The gymnasium id of :class:`muacp.adapters.platoon_env.MuacpHighwayEnv`."""
ENTRY_POINT = "muacp.adapters.platoon_env:MuacpHighwayEnv"
"""Where gymnasium finds the env class (imported by ``gym.make``)."""

log = logging.getLogger(__name__)


def register(gym: Any) -> None:
    """Register :data:`ENV_ID` with the gymnasium module ``gym`` (once)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=ENTRY_POINT)


class _AfterGymnasium(MetaPathFinder):
    """Finds nothing itself: lends gymnasium's own spec a loader step that registers the
    env once gymnasium's ``__init__`` has run."""

    fired = False

    def find_spec(
        self, fullname: str, path: Any = None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname != "gymnasium" or self.fired:
            return None
        # Once, and not to find itself in the search below. It stays on sys.meta_path:
        # removing it while the import system walks that list could skip the next finder.
        self.fired = True
        spec = importlib.util.find_spec(fullname)
        loader = spec.loader if spec is not None else None
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            run(module)
            try:
                register(module)
            except Exception as exc:  # a gymnasium whose registry moved: say so, go on
                log.warning("could not register %s with gymnasium: %s", ENV_ID, exc)

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def install() -> None:
    """Register :data:`ENV_ID` now if gymnasium is imported, else when it is."""
    gym = sys.modules.get("gymnasium")
    if gym is not None and hasattr(gym, "register"):
        register(gym)
    elif not any(isinstance(f, _AfterGymnasium) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasium())
