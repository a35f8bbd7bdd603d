"""CPU time of one plausibility test of a V2V message (``world.implausible``), the test
every receiver runs on every message it gets (``platoon_50``: 49 a call):

    python docs/bench/session14/implausible.py
    PYTHONPATH=<older tree>/src python docs/bench/session14/implausible.py   # to compare

Prints the best of five repeats of 20000 tests [us a test].
"""

from __future__ import annotations

import timeit

import numpy as np

from muacp.models.limits import Limits
from muacp.planning.world import implausible
from muacp.sensing import Message


def main() -> None:
    limits = Limits()
    plan = np.zeros((31, 4))
    last = Message("a", 9, np.array([10.0, 1.0, 0.0, 15.0]), plan, ())
    msg = Message("a", 10, np.array([11.5, 1.0, 0.0, 15.0]), plan, ())
    assert implausible(msg, last, limits, 0.05) is None
    n = 20000
    best = min(timeit.repeat(lambda: implausible(msg, last, limits, 0.05), number=n, repeat=5))
    print(f"implausible: {best / n * 1e6:.2f} us a test")


if __name__ == "__main__":
    main()
