"""Compare two regress.sh output folders: result.json without timing fields."""

import json
import pathlib
import sys

a, b = map(pathlib.Path, sys.argv[1:3])


def strip(o):
    if isinstance(o, dict):
        return {
            k: strip(v)
            for k, v in o.items()
            if not any(t in k for t in ("time_s", "_ms", "timing", "wall", "cpu"))
        }
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o


same = 0
names = sorted(p.name for p in a.iterdir())
for n in names:
    ra = strip(json.loads((a / n / "result.json").read_text()))
    rb = strip(json.loads((b / n / "result.json").read_text()))
    if ra == rb:
        same += 1
    else:
        diff = [k for k in ra if ra.get(k) != rb.get(k)]
        print("DIFF", n, diff[:8])
print(f"{same} of {len(names)} identical")
