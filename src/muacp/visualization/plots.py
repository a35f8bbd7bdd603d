"""Episode figures with matplotlib (Agg backend, files only).

* :func:`plot_trajectories`: the road with its lanes and solid centre line, every vehicle's
  path and its rectangle at regular intervals, fading in with time (paper Fig. 3 / 5a), a
  long run in panels one under the other; a curved road is drawn in the world frame;
* :func:`plot_profiles`: acceleration, steering, speed and heading over time per vehicle
  (paper Fig. 4 / 5b-c);
* :func:`plot_detections`: what one vehicle perceives, with the margins its planner used
  (paper Fig. 2c/2d, eq. 21);
* :func:`plot_comparison`: episodes of one scenario overlaid (paper Fig. 6).

The experiments' figures (:func:`plot_margin_tradeoff`, :func:`plot_collision_split`) are
drawn by :mod:`muacp.visualization.experiment_plots` and can be imported from here too.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from muacp.models.footprint import corners  # noqa: E402
from muacp.models.frames import wrap_angle  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.sensing import Detection  # noqa: E402
from muacp.simulation.simulator import Episode  # noqa: E402
from muacp.visualization.experiment_plots import HUMAN_KIND_LABELS as HUMAN_KIND_LABELS
from muacp.visualization.experiment_plots import plot_collision_split as plot_collision_split
from muacp.visualization.experiment_plots import plot_margin_tradeoff as plot_margin_tradeoff
from muacp.visualization.palette import colours as _colours  # noqa: E402


def draw_road(ax: plt.Axes, road: Road, x_min: float, x_max: float) -> None:
    """Road surface, dashed lane lines, solid edges and the solid centre line."""
    ax.add_patch(plt.Rectangle((x_min, 0.0), x_max - x_min, road.width, color="0.88", zorder=0))
    for y in road.lane_edges()[1:-1]:
        if road.centre_line is not None and np.isclose(y, road.centre_line):
            ax.plot([x_min, x_max], [y, y], color="goldenrod", lw=2.0, zorder=1)
        else:
            ax.plot([x_min, x_max], [y, y], color="white", lw=1.2, ls=(0, (6, 6)), zorder=1)
    for y in (0.0, road.width):
        ax.plot([x_min, x_max], [y, y], color="0.3", lw=1.5, zorder=1)
    for lane, x_low, x_high in road.closed_spans():  # no road before a start, past an end
        lo, hi = max(x_low, x_min), min(x_high, x_max)
        if hi > lo:
            y0, width = road.edge(lane), road.width_of(lane)
            ax.add_patch(plt.Rectangle((lo, y0), hi - lo, width, fc="0.35", hatch="//", zorder=1))


def draw_curved_road(ax: plt.Axes, road: Road, s_min: float, s_max: float) -> None:
    """A curved road in the world: its surface, dashed lane lines, solid edges and centre
    line, each an offset of the reference line sampled every metre."""
    s = np.linspace(s_min, s_max, max(2, int(s_max - s_min) + 1))

    def edge(d: float) -> np.ndarray:
        return road.to_world(np.column_stack([s, np.full_like(s, d), np.zeros_like(s)]))[:, :2]

    outline = np.vstack([edge(0.0), edge(road.width)[::-1]])
    ax.add_patch(PolygonPatch(outline, closed=True, color="0.88", zorder=0))
    for y in road.lane_edges()[1:-1]:
        line = edge(y)
        if road.centre_line is not None and np.isclose(y, road.centre_line):
            ax.plot(*line.T, color="goldenrod", lw=2.0, zorder=1)
        else:
            ax.plot(*line.T, color="white", lw=1.2, ls=(0, (6, 6)), zorder=1)
    for y in (0.0, road.width):
        ax.plot(*edge(y).T, color="0.3", lw=1.5, zorder=1)
    for lane, x_low, x_high in road.closed_spans():  # no road before a start, past an end
        part = s[(s >= x_low) & (s <= x_high)]
        if len(part) > 1:
            lo, hi = road.edge(lane), road.edge(lane + 1)
            inner = np.column_stack([part, np.full_like(part, lo), np.zeros_like(part)])
            outer = np.column_stack([part[::-1], np.full_like(part, hi), np.zeros_like(part)])
            box = road.to_world(np.vstack([inner, outer]))[:, :2]
            ax.add_patch(PolygonPatch(box, closed=True, fc="0.35", hatch="//", zorder=1))


def draw_traffic(
    ax: plt.Axes, episode: Episode, poses: np.ndarray, inside: np.ndarray, steps: np.ndarray
) -> None:
    """The plant's traffic in grey: dotted paths of ``poses`` ``(T+1, M, >=3)`` (drawing
    frame) where ``inside`` ``(T+1, M)``, and rectangles at ``steps`` fading in with time."""
    for m, tid in enumerate(episode.traffic_ids):
        g = episode.traffic_geometry[tid]
        xy = np.where(inside[:, m, None], poses[:, m, :2], np.nan)
        ax.plot(*xy.T, color="0.45", lw=0.8, ls=":", zorder=2, label="traffic" if m == 0 else None)
        for n, t in enumerate(steps):
            if inside[t, m]:
                alpha = 0.15 + 0.5 * n / max(len(steps) - 1, 1)
                pts = corners(*poses[t, m, :3], g.length, g.width)
                ax.add_patch(
                    PolygonPatch(pts, closed=True, fc="0.5", ec="k", lw=0.3, alpha=alpha, zorder=3)
                )


def plot_world_trajectories(episode: Episode, path: Path, every: int = 10) -> None:
    """The trajectories figure of a curved road, drawn in the world frame (the footprints
    are the ones the ground-truth checks measure)."""
    sc = episode.scenario
    road = sc.road
    states = episode.states()
    s_min, s_max = states[..., 0].min() - 5.0, states[..., 0].max() + 5.0
    world = road.to_world(states)
    traffic = episode.traffic_states()
    traffic_world = road.to_world(traffic) if traffic.size else traffic
    span = np.ptp(world[..., :2].reshape(-1, 2), axis=0) + 2 * road.width
    aspect = float(np.clip(span[1] / max(span[0], 1e-6), 0.25, 2.0))
    fig, ax = plt.subplots(figsize=(11.0, 2.0 + 9.0 * aspect))
    draw_curved_road(ax, road, s_min, s_max)
    colours = _colours(len(sc.vehicles))
    steps = np.arange(0, len(states), every)
    if steps[-1] != len(states) - 1:
        steps = np.append(steps, len(states) - 1)
    for k, spec in enumerate(sc.vehicles):
        c = colours[k]
        ax.plot(*world[:, k, :2].T, color=c, lw=1.2, zorder=2, label=f"{spec.id} ({spec.role})")
        for n, t in enumerate(steps):
            alpha = 0.2 + 0.7 * n / max(len(steps) - 1, 1)
            pts = corners(*world[t, k, :3], spec.geometry.length, spec.geometry.width)
            ax.add_patch(
                PolygonPatch(pts, closed=True, fc=c, ec="k", lw=0.4, alpha=alpha, zorder=3)
            )
    if traffic.size:
        inside = (traffic[..., 0] >= s_min) & (traffic[..., 0] <= s_max)
        draw_traffic(ax, episode, traffic_world, inside, steps)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(
        f"{sc.name} [{episode.method}, {episode.plant}]: rectangles every {every * sc.dt:.2f} s"
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


PANEL_LENGTH = 150.0
"""Longest stretch of road one panel of the trajectories figure shows [m]: a longer run is
drawn in panels one under the other, so that its lanes stay readable at an equal aspect."""
MAX_PANELS = 6
"""Most panels of the trajectories figure (longer panels beyond that)."""


def road_panels(
    x_min: float, x_max: float, length: float = PANEL_LENGTH, most: int = MAX_PANELS
) -> list[tuple[float, float]]:
    """The stretches ``[lo, hi]`` [m] the trajectories figure draws, one per panel: the
    fewest of equal length at most ``length`` (at most ``most`` of them) covering
    ``[x_min, x_max]``."""
    n = min(most, max(1, int(np.ceil((x_max - x_min) / length - 1e-9))))
    edges = np.linspace(x_min, x_max, n + 1)
    return [(float(lo), float(hi)) for lo, hi in zip(edges[:-1], edges[1:], strict=True)]


def plot_trajectories(episode: Episode, path: Path, every: int = 10) -> None:
    """Write the trajectories figure to ``path``: the whole run, in panels of at most
    :data:`PANEL_LENGTH` of road one under the other (:func:`road_panels`); a curved road's
    in the world frame (:func:`plot_world_trajectories`).

    :param every: steps between drawn rectangles
    """
    sc = episode.scenario
    if sc.road.curved:
        plot_world_trajectories(episode, path, every)
        return
    states = episode.states()
    x_min, x_max = states[..., 0].min() - 5.0, states[..., 0].max() + 5.0
    panels = road_panels(x_min, x_max)
    width = float(np.clip((panels[0][1] - panels[0][0]) / 8.0, 8.0, 18.0))
    span = panels[0][1] - panels[0][0]  # each panel's road at its equal aspect, + labels
    height = len(panels) * (0.85 * width * (sc.road.width + 1.0) / span + 0.8) + 0.4
    fig, axes = plt.subplots(len(panels), 1, figsize=(width, height), squeeze=False)
    steps = np.arange(0, len(states), every)
    if steps[-1] != len(states) - 1:
        steps = np.append(steps, len(states) - 1)
    for ax, (lo, hi) in zip(axes[:, 0], panels, strict=True):
        _draw_trajectories(ax, episode, steps, lo, hi)
    axes[-1, 0].set_xlabel("x [m]")
    axes[0, 0].set_title(
        f"{sc.name} [{episode.method}, {episode.plant}]: rectangles every {every * sc.dt:.2f} s"
    )
    axes[0, 0].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def _draw_trajectories(
    ax: plt.Axes, episode: Episode, steps: np.ndarray, x_min: float, x_max: float
) -> None:
    """One panel of :func:`plot_trajectories`: the road from ``x_min`` to ``x_max`` [m]
    with every path and the rectangles at ``steps``."""
    sc = episode.scenario
    states = episode.states()
    draw_road(ax, sc.road, x_min, x_max)
    colours = _colours(len(sc.vehicles))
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
    traffic = episode.traffic_states()
    if traffic.size:
        inside = (traffic[..., 0] >= x_min) & (traffic[..., 0] <= x_max)
        draw_traffic(ax, episode, traffic, inside, steps)
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(-0.5, sc.road.width + 0.5)
    ax.set_aspect("equal")
    ax.set_ylabel("y [m]")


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


def _draw_truth(ax: plt.Axes, episode: Episode, t: int, k_obs: int) -> None:
    """Ground-truth rectangles of the fleet at step ``t``, the observer's the most opaque."""
    sc = episode.scenario
    states = episode.states()
    colours = _colours(len(sc.vehicles))
    for k, spec in enumerate(sc.vehicles):
        pts = corners(*states[t, k, :3], spec.geometry.length, spec.geometry.width)
        ax.add_patch(
            PolygonPatch(
                pts,
                closed=True,
                facecolor=colours[k],
                edgecolor="k",
                lw=0.6,
                alpha=0.8 if k == k_obs else 0.45,
                zorder=3,
            )
        )
        ax.text(
            states[t, k, 0],
            states[t, k, 1],
            spec.id,
            fontsize=6,
            ha="center",
            va="center",
            zorder=6,
        )


def _draw_detection(ax: plt.Axes, det: Detection, margin: float | None, link: str) -> None:
    """A detected box (dashed), its margin ellipse (semi-axes the half sizes grown by
    ``margin`` [m]; none when the planner recorded no margin against it) and its label."""
    z = det.state
    if margin is not None:
        ax.add_patch(
            Ellipse(
                (z[0], z[1]),
                det.length + 2 * margin,
                det.width + 2 * margin,
                angle=np.degrees(z[2]),
                facecolor="hotpink",
                alpha=0.25,
                edgecolor="hotpink",
                zorder=2,
            )
        )
    pts = corners(z[0], z[1], z[2], det.length, det.width)
    ax.add_patch(
        PolygonPatch(
            pts, closed=True, fill=False, edgecolor="darkorange", lw=1.2, ls="--", zorder=4
        )
    )
    ax.text(
        z[0],
        z[1] + det.width / 2 + (margin or 0.0) + 0.3,
        f"rho={det.confidence:.2f}, {link}",
        fontsize=6,
        ha="center",
        zorder=6,
    )


def _detections_legend(ax: plt.Axes) -> None:
    handles = [
        plt.Rectangle((0, 0), 1, 1, facecolor="0.5", alpha=0.6, label="ground truth"),
        plt.Rectangle(
            (0, 0), 1, 1, fill=False, edgecolor="darkorange", ls="--", label="detected box"
        ),
        Ellipse((0, 0), 1, 1, facecolor="hotpink", alpha=0.25, label="margin ellipse"),
    ]
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False
    )


def plot_detections(
    episode: Episode, path: Path, observer: str | None = None, snapshots: int = 4
) -> None:
    """Write what one vehicle perceives next to the ground truth (paper Fig. 2c/2d).

    At ``snapshots`` times: ground-truth rectangles (filled), the observer's detected boxes
    (dashed) and their uncertainty ellipses, whose semi-axes are the box half sizes grown by
    the margin ``d_kj,t`` the observer's planner used against that neighbour (eq. 21 /
    newmargin, ``PlannerOutput.margins``).

    :param observer: the perceiving vehicle (default: the first tested vehicle)
    """
    sc = episode.scenario
    observer = observer or sc.tested_ids()[0]
    k_obs = episode.ids.index(observer)
    states = episode.states()
    steps = np.linspace(0, len(episode.records) - 1, snapshots).round().astype(int)
    fig, axes = plt.subplots(len(steps), 1, figsize=(11, 2.3 * len(steps)), squeeze=False)
    for ax, t in zip(axes[:, 0], steps, strict=True):
        seen = episode.records[t].vehicles[k_obs]
        xs = states[t, :, 0]
        x_min, x_max = xs.min() - 10.0, xs.max() + 10.0
        draw_road(ax, sc.road, x_min, x_max)
        _draw_truth(ax, episode, t, k_obs)
        received = set(seen.received)
        for det in seen.detections:
            link = "V2V up" if det.id in received else "V2V lost"
            _draw_detection(ax, det, seen.output.margins.get(det.id), link)
        ax.set_xlim(x_min, x_max)
        ax.set_ylim(-0.5, sc.road.width + 0.5)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t * sc.dt:.2f} s: what {observer} perceives", fontsize=9)
    axes[-1, 0].set_xlabel("x [m]")
    _detections_legend(axes[0, 0])
    fig.suptitle(f"{sc.name} [{episode.method}]: perception ({sc.perception.model})")
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def plot_comparison(episodes: list[Episode], path: Path) -> None:
    """Overlay episodes of one scenario (paper Fig. 6): paths, speeds, headings, steering.

    Solid lines are the first episode, dashed the second, and so on.
    """
    sc = episodes[0].scenario
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5))
    colours = _colours(len(sc.vehicles))
    styles = ["-", "--", ":", "-."]
    for n, ep in enumerate(episodes):
        states, controls = ep.states(), ep.controls()
        t_z = np.arange(len(states)) * sc.dt
        t_u = np.arange(len(controls)) * sc.dt
        for k, spec in enumerate(sc.vehicles):
            kw = {"color": colours[k], "ls": styles[n % len(styles)], "lw": 1.2}
            label = f"{spec.id} [{ep.method}]"
            heading = wrap_angle(states[:, k, 2] - sc.road.heading(spec.lane))
            axes[0, 0].plot(states[:, k, 0], states[:, k, 1], label=label, **kw)
            axes[0, 1].plot(t_z, states[:, k, 3], **kw)
            axes[1, 0].plot(t_z, heading, **kw)
            axes[1, 1].plot(t_u, controls[:, k, 1], **kw)
    for y in sc.road.lane_edges()[1:-1]:
        axes[0, 0].axhline(y, color="0.6", ls=(0, (6, 6)), lw=0.8)
    labels = [
        ("x [m]", "y [m]"),
        ("time [s]", "speed v [m/s]"),
        ("time [s]", "heading rel. to lane [rad]"),
        ("time [s]", "steering [rad]"),
    ]
    for ax, (xl, yl) in zip(axes.ravel(), labels, strict=True):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=2)
    methods = " vs ".join(ep.method for ep in episodes)
    fig.suptitle(f"{sc.name}: {methods} (solid, dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
