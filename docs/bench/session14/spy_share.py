"""Shares of functions inside one function in a ``py-spy record -f raw`` file (samples whose
stack passes through ``PARENT`` and also through each ``CHILD``):

    py-spy record -r 250 -f raw -o spy.txt -- \
        python docs/bench/session14/platoon_split.py platoon_50 30
    python docs/bench/session14/spy_share.py spy.txt \
        FastMPC.solve FastMPC._linearize FastMPC._solve_qp

(py-spy is not a dependency: ``pip install py-spy``.)
"""

from __future__ import annotations

import sys


def main() -> None:
    path, parent, *children = sys.argv[1:]
    total, inside = 0, dict.fromkeys(children, 0)
    with open(path) as f:
        for line in f:
            stack, _, count = line.rstrip().rpartition(" ")
            names = {frame.split(" (")[0] for frame in stack.split(";")}
            if parent not in names:
                continue
            total += int(count)
            for child in children:
                inside[child] += int(count) * (child in names)
    print(f"{parent}: {total} samples")
    for child, n in inside.items():
        print(f"  {child}: {n / max(total, 1) * 100:.1f} %")


if __name__ == "__main__":
    main()
