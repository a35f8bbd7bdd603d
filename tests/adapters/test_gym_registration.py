"""``gym.make("muacp-platoon-v0")`` after ``import muacp`` in either order, and
``gym.make("muacp:muacp-platoon-v0")`` with nothing imported; ``import muacp`` itself
imports neither gymnasium nor highway-env. Each case in a fresh interpreter (the registry
and the import order are per process)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("highway_env")

MAKE = """
env = gym.make({env_id!r}, config={{"scenario": "lane_change_3"}})
obs, info = env.reset(seed=0)
cls = type(env.unwrapped)
print(json.dumps({{"class": f"{{cls.__module__}}.{{cls.__name__}}", "obs": len(obs)}}))
env.close()
"""


def _run(code: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", "import json\n" + code], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    ("imports", "env_id"),
    [
        ("import muacp\nimport gymnasium as gym", "muacp-platoon-v0"),
        ("import gymnasium as gym\nimport muacp", "muacp-platoon-v0"),
        ("import gymnasium as gym", "muacp:muacp-platoon-v0"),
        ("import muacp.cli\nimport gymnasium as gym", "muacp:muacp-platoon-v0"),
    ],
    ids=["muacp-first", "gymnasium-first", "none", "muacp-first-prefixed"],
)
def test_gym_make_finds_the_env(imports, env_id):
    made = _run(imports + MAKE.format(env_id=env_id))
    assert made == {"class": "muacp.adapters.platoon_env.MuacpHighwayEnv", "obs": 3}


def test_import_muacp_imports_neither_gymnasium_nor_highway_env():
    seen = _run(
        "import sys, muacp\n"
        "print(json.dumps({m: m in sys.modules for m in ('gymnasium', 'highway_env')}))"
    )
    assert seen == {"gymnasium": False, "highway_env": False}


def test_registering_twice_is_one_entry():
    """The adapter's own registration and ``import muacp``'s agree (one id, one entry
    point), in either order."""
    got = _run(
        "import gymnasium as gym, muacp\n"
        "import muacp.adapters.platoon_env as pe\n"
        "pe.register_env()\n"
        "spec = gym.spec('muacp-platoon-v0')\n"
        "print(json.dumps([spec.entry_point, sum(k == 'muacp-platoon-v0' for k in gym.registry)]))"
    )
    assert got == ["muacp.adapters.platoon_env:MuacpHighwayEnv", 1]
