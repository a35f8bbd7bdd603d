"""Animated episodes: ``muacp animate RUN_DIR`` writes ``animation.gif`` (and ``.mp4``).

Each frame shows, at one step: the road, every vehicle's exact rectangle (the fleet in
colour, the plant's uncontrolled traffic in grey), every fleet vehicle's planned horizon,
the boxes one observer detected with their margin ellipses (semi-axes the half sizes grown
by the margin ``d_kj,t`` the observer's planner recorded against that neighbour, eq. 21 /
newmargin as the method computes it; no ellipse around a box the planner left out), and the
observer's V2V links: solid green when the broadcast arrived, dashed red when it was lost.
The camera follows the fleet. Everything comes from the run folder's ``episode.npz`` and
``scenario.yaml`` (:class:`muacp.records.RunFolder`); nothing is recomputed.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from muacp.config import Scenario  # noqa: E402
from muacp.models.footprint import corners  # noqa: E402
from muacp.records import EPISODE, SCENARIO, EpisodeFrames, RunFolder  # noqa: E402
from muacp.visualization.plots import _colours, draw_road  # noqa: E402

AHEAD = 25.0
"""Road shown ahead of the leading fleet vehicle [m]."""
BEHIND = 15.0
"""Road shown behind the last fleet vehicle [m]."""


def frame_steps(steps: int, every: int) -> list[int]:
    """The steps drawn: every ``every``-th and the last one (state after the last input)."""
    out = list(range(0, steps + 1, every))
    if out[-1] != steps:
        out.append(steps)
    return out


@dataclass(frozen=True)
class _Frame:
    """What every frame of one animation shares.

    :param frames: the recorded episode
    :param scenario: the scenario that ran
    :param observer: index (in ``frames.ids``) of the vehicle whose view is drawn
    :param colours: a colour per fleet vehicle
    :param span: width of the window [m]
    """

    frames: EpisodeFrames
    scenario: Scenario
    observer: int
    colours: list
    span: float

    @property
    def ids(self) -> list[str]:
        return [str(i) for i in self.frames.ids]

    def window(self, t: int) -> tuple[float, float]:
        """The ``x`` range shown at step ``t`` [m]: following the fleet."""
        xs = self.frames.states[t, :, 0]
        x_lo = min(float(xs.min()) - BEHIND, float(xs.max()) + AHEAD - self.span)
        return x_lo, x_lo + self.span


def _draw_traffic(ax: plt.Axes, frames: EpisodeFrames, t: int) -> None:
    """The plant's uncontrolled vehicles, in grey."""
    for m, tid in enumerate(frames.traffic_ids):
        z = frames.traffic_states[t, m]
        pts = corners(z[0], z[1], z[2], *frames.traffic_sizes[m])
        ax.add_patch(PolygonPatch(pts, closed=True, fc="0.55", ec="k", lw=0.5, zorder=3))
        ax.text(z[0], z[1], str(tid), fontsize=5, ha="center", va="center", zorder=6)


def _draw_fleet(ax: plt.Axes, view: _Frame, t: int) -> None:
    """The fleet's rectangles, planned horizons and backup flags."""
    frames = view.frames
    backup = frames.backup
    for k, vid in enumerate(view.ids):
        z = frames.states[t, k]
        pts = corners(z[0], z[1], z[2], *frames.sizes[k])
        ax.add_patch(
            PolygonPatch(pts, closed=True, fc=view.colours[k], ec="k", lw=0.6, alpha=0.9, zorder=3)
        )
        ax.text(z[0], z[1], vid, fontsize=6, ha="center", va="center", zorder=6)
        if t < frames.steps:
            plan = frames.plans[t, k]
            ax.plot(plan[:, 0], plan[:, 1], color=view.colours[k], lw=1.0, zorder=4)
            if backup[t, k]:
                ax.text(z[0], z[1] + 1.4, "backup", fontsize=6, color="red", ha="center")


def _draw_detections(ax: plt.Axes, frames: EpisodeFrames, t: int, k_obs: int) -> None:
    """The observer's detected boxes and, around those it planned against, the margin
    ellipse: semi-axes the half sizes grown by the margin ``d`` the planner recorded."""
    margins = frames.margins_at(t, k_obs)
    dets = frames.detections
    for r in np.flatnonzero((dets[:, 0] == t) & (dets[:, 1] == k_obs)):
        _, _, x, y, phi, _, length, width, rho = dets[r]
        d = margins.get(str(frames.detection_ids[r]))
        if d is not None:
            ax.add_patch(
                Ellipse(
                    (x, y),
                    length + 2 * d,
                    width + 2 * d,
                    angle=np.degrees(phi),
                    fc="hotpink",
                    ec="hotpink",
                    alpha=0.22,
                    zorder=2,
                )
            )
        ax.add_patch(
            PolygonPatch(
                corners(x, y, phi, length, width),
                closed=True,
                fill=False,
                ec="darkorange",
                lw=1.1,
                ls="--",
                zorder=5,
            )
        )
        ax.text(x, y - width / 2 - (d or 0.0) - 0.6, f"{rho:.2f}", fontsize=5, ha="center")


def _draw_links(ax: plt.Axes, frames: EpisodeFrames, t: int, k_obs: int) -> None:
    """The observer's V2V links: solid green when the broadcast arrived, dashed red when
    lost."""
    z_obs = frames.states[t, k_obs]
    for ell in range(len(frames.ids)):
        if ell == k_obs:
            continue
        z = frames.states[t, ell]
        up = bool(frames.received[t, k_obs, ell]) if t > 0 else True
        ax.plot(
            [z_obs[0], z[0]],
            [z_obs[1], z[1]],
            color="green" if up else "red",
            ls="-" if up else "--",
            lw=0.7,
            alpha=0.7,
            zorder=2,
        )


def _draw_frame(ax: plt.Axes, view: _Frame, t: int) -> None:
    """Everything at step ``t``."""
    frames, road = view.frames, view.scenario.road
    ax.clear()
    x_lo, x_hi = view.window(t)
    draw_road(ax, road, x_lo, x_hi)
    _draw_traffic(ax, frames, t)
    _draw_fleet(ax, view, t)
    if t < frames.steps:
        _draw_detections(ax, frames, t, view.observer)
        _draw_links(ax, frames, t, view.observer)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(-0.5, road.width + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(
        f"{view.scenario.name} [{frames.method}, {frames.plant}] "
        f"t = {t * view.scenario.dt:5.2f} s; {view.ids[view.observer]}'s detections (dashed), "
        "margins (pink), V2V up / lost",
        fontsize=7,
    )


def animate(
    frames: EpisodeFrames,
    scenario: Scenario,
    out_dir: Path,
    every: int = 2,
    observer: str | None = None,
    mp4: bool | None = None,
) -> list[Path]:
    """Write ``animation.gif`` (and ``animation.mp4`` when ffmpeg is found) into ``out_dir``.

    :param every: steps per frame
    :param observer: whose detections and links are drawn (default: the first tested vehicle)
    :param mp4: write the MP4 (default: when ffmpeg is on the PATH)
    :raises ValueError: unknown observer
    """
    ids = [str(i) for i in frames.ids]
    observer = observer or scenario.tested_ids()[0]
    if observer not in ids:
        raise ValueError(f"--observer: unknown vehicle {observer!r} (one of {', '.join(ids)})")
    xs = frames.states[..., 0]
    span = float(np.max(xs.max(axis=1) - xs.min(axis=1))) + AHEAD + BEHIND
    view = _Frame(frames, scenario, ids.index(observer), _colours(len(ids)), span)
    lanes = scenario.road.lanes
    fig, ax = plt.subplots(figsize=(float(np.clip(span / 8.0, 7.0, 16.0)), 1.4 + 0.5 * lanes))
    fig.tight_layout()
    dt = scenario.dt
    anim = FuncAnimation(
        fig,
        lambda t: _draw_frame(ax, view, t),
        frames=frame_steps(frames.steps, every),
        interval=1000 * dt * every,
    )
    fps = max(1.0, 1.0 / (dt * every))
    out_dir = Path(out_dir)
    written = [out_dir / "animation.gif"]
    anim.save(written[0], writer=PillowWriter(fps=fps), dpi=90)
    if mp4 if mp4 is not None else shutil.which("ffmpeg") is not None:
        written.append(out_dir / "animation.mp4")
        anim.save(written[-1], writer=FFMpegWriter(fps=fps), dpi=110)
    plt.close(fig)
    return written


def animate_run(
    run_dir: Path, every: int = 2, observer: str | None = None, mp4: bool | None = None
) -> list[Path]:
    """Animate a run folder written by ``muacp run`` (its ``scenario.yaml`` and
    ``episode.npz``); the files appear only when complete.

    :raises ValueError: not a run folder, a missing, truncated or corrupted file in it
        (named), a folder that cannot be written, or a bad observer
    """
    import tempfile

    folder = RunFolder.open(run_dir, require=(SCENARIO, EPISODE))
    run_dir = folder.path
    scenario, frames = folder.episode()
    try:  # before drawing a frame
        staging = tempfile.TemporaryDirectory(prefix=".animate-", dir=run_dir)
    except OSError as exc:
        raise ValueError(f"RUN_DIR: cannot write to {run_dir} ({exc.strerror or exc})") from None
    with staging as tmp:
        written = animate(frames, scenario, Path(tmp), every, observer, mp4)
        final = []
        for path in written:
            target = run_dir / path.name
            path.replace(target)
            final.append(target)
    return final
