"""One figure of every margins setting measured: success rate against navigation time.

Reads the ``margins.csv`` of each setting kept under ``docs/data/margins/`` (written by
``muacp experiment margins --sigma S --tau T``; the ``sigma = 0.3`` ones, run on an earlier
planner at N = 20, at the top level and in ``tau0/``) and draws, per V2V probability
``sigma`` (columns) and perception-error correlation time ``tau`` (rows), every arm's
success rate (95 % Wilson bars) against its mean navigation time, one curve per method
through its margins (labels: MUACP ``d_max``, TCM ``d_min`` [m]). The collision rate is not
drawn: it is 0 for every arm of every setting measured (the tables in
docs/results/margins.md say so with their intervals); a setting with a collision is named in
the panel's title. Settings not yet run are left empty.

usage: python benchmarks/margins_all_settings.py [OUT.png]
       (default docs/data/margins/all_settings.png)
"""

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parents[1] / "docs" / "data" / "margins"
SETTINGS = {  # (sigma, tau) -> the folder holding its margins.csv
    (0.1, 1): HERE / "sigma0.1_tau1",
    (0.1, 0): HERE / "sigma0.1_tau0",
    (0.3, 1): HERE,
    (0.3, 0): HERE / "tau0",
    (1.0, 1): HERE / "sigma1_tau1",
    (1.0, 0): HERE / "sigma1_tau0",
}
NOTES = {0.3: " (N = 20, earlier planner)"}  # settings run on older code, at the old horizon
COLOURS = {"muacp": "tab:blue", "tcm": "tab:orange", "sem": "tab:green", "cov": "tab:red"}


def load(path: Path) -> list[dict]:
    """The arms of one margins.csv, the fields this figure uses as numbers."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for key in ("success_rate", "success_ci_low", "success_ci_high", "collisions"):
            r[key] = float(r[key])
        r["navigation_time"] = float(r["navigation_time"]) if r["navigation_time"] else None
    return rows


def main(out: Path) -> None:
    sigmas = sorted({s for s, _ in SETTINGS})
    fig, axes = plt.subplots(2, len(sigmas), figsize=(4.2 * len(sigmas), 7), sharey=True)
    for (sigma, tau), folder in SETTINGS.items():
        ax = axes[1 - tau, sigmas.index(sigma)]
        title = f"sigma {sigma:g}, tau {tau} s{NOTES.get(sigma, '')}"
        ax.set_title(title)
        ax.grid(alpha=0.3)
        path = folder / "margins.csv"
        if not path.is_file():
            ax.text(0.5, 0.5, "not yet run", ha="center", transform=ax.transAxes)
            continue
        rows = [r for r in load(path) if r["navigation_time"] is not None]
        collisions = sum(r["collisions"] for r in rows)
        if collisions:
            ax.set_title(f"{title}: {collisions:g} collisions")
        for family, colour in COLOURS.items():
            arms = [r for r in rows if r["family"] == family]
            arms.sort(key=lambda r: float(r["margin"]) if r["margin"] else -1.0)
            if not arms:
                continue
            x = [r["navigation_time"] for r in arms]
            y = [r["success_rate"] for r in arms]
            bars = [
                [r["success_rate"] - r["success_ci_low"] for r in arms],
                [r["success_ci_high"] - r["success_rate"] for r in arms],
            ]
            ax.errorbar(
                x, y, yerr=bars, color=colour, marker="o", ms=4, capsize=3, label=family.upper()
            )
            if family in ("muacp", "tcm"):
                for r, xi, yi in zip(arms, x, y, strict=True):
                    ax.annotate(
                        f"{float(r['margin']):g}",
                        (xi, yi),
                        textcoords="offset points",
                        xytext=(4, 4),
                        fontsize=7,
                        color=colour,
                    )
    for ax in axes[1]:
        ax.set_xlabel("navigation time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("success rate")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    fig.suptitle(
        "Margins, every setting: success vs navigation time "
        "(labels: MUACP d_max, TCM d_min [m]; bars: 95 % Wilson; 102 runs an arm)"
    )
    fig.tight_layout()
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "all_settings.png")
