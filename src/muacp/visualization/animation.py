"""Animated episodes: ``muacp animate RUN_DIR`` writes ``animation.gif`` (and ``.mp4``).

Each frame shows, at one step: the road, every vehicle's exact rectangle (the fleet in
colour, the plant's uncontrolled traffic in grey), every fleet vehicle's planned horizon,
the boxes one observer detected with their margin ellipses (semi-axes the half sizes grown
by ``d = d_min + (1 - rho) d_max``, eq. 21, for methods with confidence margins, ``d_min``
otherwise), and the observer's V2V links: solid green when the broadcast arrived, dashed
red when it was lost. The camera follows the fleet.
"""

from __future__ import annotations

import shutil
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
from muacp.planning.world import PROFILES  # noqa: E402
from muacp.records import EpisodeFrames  # noqa: E402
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


def _margin(scenario: Scenario, method: str, confidence: float) -> float:
    st = scenario.planner
    profile = PROFILES.get(method)
    if profile is not None and not profile.confidence_margin:
        return st.d_min
    return st.d_min + (1.0 - confidence) * st.d_max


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
    k_obs = ids.index(observer)
    road, dt = scenario.road, scenario.dt
    colours = _colours(len(ids))
    steps = frame_steps(frames.steps, every)
    xs = frames.states[..., 0]
    span = float(np.max(xs.max(axis=1) - xs.min(axis=1))) + AHEAD + BEHIND
    fig, ax = plt.subplots(figsize=(float(np.clip(span / 8.0, 7.0, 16.0)), 1.4 + 0.5 * road.lanes))
    detections = frames.detections

    def draw(t: int) -> None:
        ax.clear()
        x_lo = float(xs[t].min()) - BEHIND
        x_lo = min(x_lo, float(xs[t].max()) + AHEAD - span)
        x_hi = x_lo + span
        draw_road(ax, road, x_lo, x_hi)
        for m, tid in enumerate(frames.traffic_ids):
            z = frames.traffic_states[t, m]
            pts = corners(z[0], z[1], z[2], *frames.traffic_sizes[m])
            ax.add_patch(PolygonPatch(pts, closed=True, fc="0.55", ec="k", lw=0.5, zorder=3))
            ax.text(z[0], z[1], str(tid), fontsize=5, ha="center", va="center", zorder=6)
        for k, vid in enumerate(ids):
            z = frames.states[t, k]
            pts = corners(z[0], z[1], z[2], *frames.sizes[k])
            ax.add_patch(
                PolygonPatch(pts, closed=True, fc=colours[k], ec="k", lw=0.6, alpha=0.9, zorder=3)
            )
            ax.text(z[0], z[1], vid, fontsize=6, ha="center", va="center", zorder=6)
            if t < frames.steps:
                plan = frames.plans[t, k]
                ax.plot(plan[:, 0], plan[:, 1], color=colours[k], lw=1.0, zorder=4)
                if str(frames.status[t, k]).startswith("backup"):
                    ax.text(z[0], z[1] + 1.4, "backup", fontsize=6, color="red", ha="center")
        if t < frames.steps:
            rows = np.flatnonzero((detections[:, 0] == t) & (detections[:, 1] == k_obs))
            for r in rows:
                _, _, x, y, phi, _, length, width, rho = detections[r]
                d = _margin(scenario, frames.method, rho)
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
                ax.text(x, y - width / 2 - d - 0.6, f"{rho:.2f}", fontsize=5, ha="center")
            z_obs = frames.states[t, k_obs]
            for ell in range(len(ids)):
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
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-0.5, road.width + 0.5)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_title(
            f"{scenario.name} [{frames.method}, {frames.plant}] t = {t * dt:5.2f} s; "
            f"{observer}'s detections (dashed), margins (pink), V2V up / lost",
            fontsize=7,
        )

    fig.tight_layout()
    anim = FuncAnimation(fig, draw, frames=steps, interval=1000 * dt * every)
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

    :raises ValueError: not a run folder, or a bad observer
    """
    import tempfile

    from muacp.records import load_frames
    from muacp.scenario import load_scenario

    run_dir = Path(run_dir)
    for name in ("scenario.yaml", "episode.npz"):
        if not (run_dir / name).is_file():
            raise ValueError(f"RUN_DIR: {run_dir} has no {name} (not a muacp run folder)")
    scenario = load_scenario(run_dir / "scenario.yaml")
    frames = load_frames(run_dir / "episode.npz")
    with tempfile.TemporaryDirectory(prefix=".animate-", dir=run_dir) as tmp:
        written = animate(frames, scenario, Path(tmp), every, observer, mp4)
        final = []
        for path in written:
            target = run_dir / path.name
            path.replace(target)
            final.append(target)
    return final
