"""Episode figures with matplotlib (Agg backend, files only).

* :func:`plot_trajectories`: the road with its lanes and solid centre line, every vehicle's
  path and its rectangle at regular intervals, fading in with time (paper Fig. 3 / 5a);
* :func:`plot_profiles`: acceleration, steering, speed and heading over time per vehicle
  (paper Fig. 4 / 5b-c).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from muacp.models.footprint import corners  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.planning.frames import wrap_angle  # noqa: E402
from muacp.simulation.simulator import Episode  # noqa: E402


def _colours(n: int) -> list:
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]


def draw_road(ax: plt.Axes, road: Road, x_min: float, x_max: float) -> None:
    """Road surface, dashed lane lines, solid edges and the solid centre line."""
    ax.add_patch(plt.Rectangle((x_min, 0.0), x_max - x_min, road.width, color="0.88", zorder=0))
    for i in range(1, road.lanes):
        y = i * road.lane_width
        if road.centre_line is not None and np.isclose(y, road.centre_line):
            ax.plot([x_min, x_max], [y, y], color="goldenrod", lw=2.0, zorder=1)
        else:
            ax.plot([x_min, x_max], [y, y], color="white", lw=1.2, ls=(0, (6, 6)), zorder=1)
    for y in (0.0, road.width):
        ax.plot([x_min, x_max], [y, y], color="0.3", lw=1.5, zorder=1)


def plot_trajectories(episode: Episode, path: Path, every: int = 10) -> None:
    """Write the trajectories figure to ``path``.

    :param every: steps between drawn rectangles
    """
    sc = episode.scenario
    states = episode.states()
    x_min, x_max = states[..., 0].min() - 5.0, states[..., 0].max() + 5.0
    width = float(np.clip((x_max - x_min) / 8.0, 8.0, 18.0))
    fig, ax = plt.subplots(figsize=(width, 2.0 + 0.45 * sc.road.lanes))
    draw_road(ax, sc.road, x_min, x_max)
    colours = _colours(len(sc.vehicles))
    steps = np.arange(0, len(states), every)
    if steps[-1] != len(states) - 1:
        steps = np.append(steps, len(states) - 1)
    for k, spec in enumerate(sc.vehicles):
        c = colours[k]
        ax.plot(
            states[:, k, 0],
            states[:, k, 1],
            color=c,
            lw=1.2,
            zorder=2,
            label=f"{spec.id} ({spec.role})",
        )
        for n, t in enumerate(steps):
            alpha = 0.2 + 0.7 * n / max(len(steps) - 1, 1)
            pts = corners(*states[t, k, :3], spec.geometry.length, spec.geometry.width)
            ax.add_patch(
                PolygonPatch(
                    pts, closed=True, facecolor=c, edgecolor="k", lw=0.4, alpha=alpha, zorder=3
                )
            )
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(-0.5, sc.road.width + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{sc.name} [{episode.method}]: rectangles every {every * sc.dt:.2f} s")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def plot_profiles(episode: Episode, path: Path) -> None:
    """Write acceleration, steering, speed and heading profiles to ``path``."""
    sc = episode.scenario
    states = episode.states()
    controls = episode.controls()
    t_u = np.arange(len(controls)) * sc.dt
    t_z = np.arange(len(states)) * sc.dt
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    colours = _colours(len(sc.vehicles))
    lim = sc.limits
    for k, spec in enumerate(sc.vehicles):
        c, label = colours[k], spec.id
        heading = wrap_angle(states[:, k, 2] - sc.road.heading(spec.lane))
        axes[0, 0].plot(t_u, controls[:, k, 0], color=c, label=label)
        axes[0, 1].plot(t_u, controls[:, k, 1], color=c, label=label)
        axes[1, 0].plot(t_z, states[:, k, 3], color=c, label=label)
        axes[1, 1].plot(t_z, heading, color=c, label=label)
    for ax, bound in (
        (axes[0, 0], (lim.a_min, lim.a_max)),
        (axes[0, 1], (-lim.delta_max, lim.delta_max)),
    ):
        for b in bound:
            ax.axhline(b, color="0.5", ls=":", lw=0.8)
    titles = [
        ("acceleration a [m/s$^2$]", "steering angle $\\delta$ [rad]"),
        ("speed v [m/s]", "heading $\\phi$ rel. to lane [rad]"),
    ]
    for i in range(2):
        for j in range(2):
            axes[i, j].set_ylabel(titles[i][j])
            axes[i, j].grid(alpha=0.3)
        axes[1, i].set_xlabel("time [s]")
    axes[0, 1].legend(fontsize=8, ncol=2)
    fig.suptitle(f"{sc.name} [{episode.method}]: state and control profiles")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
