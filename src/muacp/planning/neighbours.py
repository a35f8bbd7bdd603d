"""The neighbour set of one vehicle: relevance, predictions, margins and OBCA slots (SPEC 3-4).

Each step the vehicle

1. keeps the tracks of its world view (:func:`muacp.planning.world.world_view`) that can
   matter: within the neighbour range, or within what two vehicles at ``v_max`` close in the
   pre-collision check's steps, and the fleet's leader (:func:`relevant_tracks`);
2. predicts them over the horizon (:func:`predict_tracks`): with the neighbour's broadcast
   plan when the V2V link delivered it (shifted one step), or its last plan read at its age
   for up to ``plan_memory`` steps after a loss (:class:`muacp.planning.world.PlanMemory`),
   else at constant velocity from its box;
3. gives each the margin ``d_kj = d_min + (1 - rho_kj) d_max`` of eq. (21) / (newmargin)
   (:func:`safety_margin`; ``d_min`` alone for methods without confidence margins), ``rho_kj``
   following the source of the prediction (:func:`margin_confidence`: the plan's age for a
   neighbour predicted from its broadcast plan, the fused box's confidence for one predicted
   from perception; ``planner.margin_source: confidence`` takes the box's confidence for
   all, the literal reading), or, for
   a method that tracks (``cov``), the chance-constraint margin ``d_min + k sigma_kj``
   (:func:`covariance_margin`), ``sigma_kj`` the track's position standard deviation along
   the line between the two vehicles (:func:`line_std`);
4. gives the ``M`` nearest within range an OBCA slot of eq. (14), a neighbour keeping its
   slot while it stays selected (:class:`SlotAssigner`); unused slots park far behind.

Everything after step 1 is in the driving frame (:mod:`muacp.models.frames`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from muacp.config import PlannerSettings
from muacp.models.checks import one_of
from muacp.models.frames import to_local
from muacp.models.prediction import constant_velocity
from muacp.planner_config import SLOT_RANKS
from muacp.planning.formation import headway_margins
from muacp.planning.interface import PlannerInput
from muacp.planning.setup import VehicleTask
from muacp.planning.world import MethodProfile, PlanMemory, tracked_view, world_view
from muacp.sensing import Detection
from muacp.uncertainty.communication import FusedTrack

if TYPE_CHECKING:  # filterpy is an extra: the tracker is imported where it is built
    from muacp.uncertainty.tracking import Tracker

FAR_AWAY = 1.0e3
"""Distance behind the ego at which unused slots park their (ignored) neighbour [m]."""


def safety_margin(confidence: float | np.ndarray, d_min: float, d_max: float) -> float | np.ndarray:
    """Eq. (21) / (newmargin): ``d = d_min + (1 - rho) d_max`` [m]."""
    return d_min + (1.0 - np.clip(confidence, 0.0, 1.0)) * d_max


def plan_confidence(age: np.ndarray, memory: int) -> np.ndarray:
    """The ``rho`` of a prediction read from a broadcast plan ``age`` steps old:
    ``1 - (age - 1) / (memory + 1)``, 1 for a fresh plan (sent last step), falling linearly
    to ``1 / (memory + 1)`` for the oldest plan :class:`muacp.planning.world.PlanMemory`
    still uses (``memory`` = ``planner.plan_memory``) [-]."""
    age = np.asarray(age, dtype=float)
    return np.clip(1.0 - (age - 1.0) / (memory + 1.0), 0.0, 1.0)


def margin_confidence(
    confidence: np.ndarray, plan_age: np.ndarray, memory: int, source: str
) -> np.ndarray:
    """The ``rho`` eq. (21) takes for each neighbour: with ``source`` ``prediction``, the
    plan's :func:`plan_confidence` where the neighbour is predicted from a plan
    (``plan_age > 0``), its fused box's ``confidence`` where it is predicted from
    perception; with ``confidence`` (the literal reading) the box's confidence always."""
    confidence = np.asarray(confidence, dtype=float)
    if source == "confidence":
        return confidence
    plan_age = np.asarray(plan_age)
    return np.where(plan_age > 0, plan_confidence(plan_age, memory), confidence)


def line_std(cov: np.ndarray, ego: np.ndarray, target: np.ndarray) -> float:
    """Standard deviation [m] of a position of covariance ``cov`` ``(2, 2)`` [m^2] along the
    line from ``ego`` to ``target`` (positions first, [m]): ``sqrt(u^T P u)``, ``u`` the unit
    vector between them; the largest one when the two coincide."""
    d = np.asarray(target, float)[:2] - np.asarray(ego, float)[:2]
    norm = float(np.hypot(d[0], d[1]))
    if norm < 1e-9:
        return float(np.sqrt(max(np.linalg.eigvalsh(cov)[-1], 0.0)))
    u = d / norm
    return float(np.sqrt(max(u @ cov @ u, 0.0)))


def covariance_margin(sigma: float | np.ndarray, d_min: float, k: float) -> float | np.ndarray:
    """The chance-constraint margin ``d = d_min + k sigma`` [m] of a track whose position
    standard deviation along the line between the two vehicles is ``sigma`` [m] (for a
    Gaussian error, ``k = 2`` keeps ``d_min`` with about 97.7 % probability)."""
    return d_min + k * np.asarray(sigma, dtype=float)


def predict_tracks(tracks: list[FusedTrack], steps: int, dt: float) -> np.ndarray:
    """``(J, steps+1, 4)`` global predictions of the tracks for ``0..steps`` from now: a
    plan broadcast one step ago, shifted one step (its first row is the past) and continued
    at constant velocity past its end; constant velocity from the box when there is none."""
    out = np.zeros((len(tracks), steps + 1, 4))
    if not tracks:
        return out
    known = [
        t.plan[1 : steps + 2] if t.plan is not None and len(t.plan) > 1 else None for t in tracks
    ]
    last = np.array(
        [t.detection.state if k is None else k[-1] for t, k in zip(tracks, known, strict=True)],
        dtype=float,
    )
    ahead = constant_velocity(last, steps, dt)  # from each track's last known state
    for j, k in enumerate(known):
        start = 0 if k is None else len(k) - 1
        out[j, start:] = ahead[j, : steps + 1 - start]
        if k is not None:
            out[j, : len(k)] = k
    return out


def relevant_tracks(
    view: dict[str, FusedTrack], ego: np.ndarray, reach: float, leader: str
) -> dict[str, FusedTrack]:
    """The tracks within ``reach`` [m] of the ego's position (global frame), and the
    ``leader``'s wherever it is (its plan makes the reference)."""
    if not view:
        return view
    where = np.array([track.detection.state[:2] for track in view.values()])
    near = np.hypot(*(where - ego[:2]).T) <= reach
    return {
        vid: track
        for (vid, track), ok in zip(view.items(), near, strict=True)
        if ok or vid == leader
    }


@dataclass(frozen=True)
class Neighbours:
    """The vehicles a planner considers this step, in the driving frame.

    :param detections: their boxes, in world-view order
    :param predictions: ``(J, N+1, 4)`` predicted states, row 0 now
    :param margins: ``(J, N)`` margins for steps ``1..N`` [m]
    :param leader: the fleet leader's predicted states ``(N+1, 4)``, None when unknown
    :param planned: which predictions come from a broadcast plan (the rest: constant
        velocity from a box)
    """

    detections: tuple[Detection, ...]
    predictions: np.ndarray
    margins: np.ndarray
    leader: np.ndarray | None
    planned: tuple[bool, ...] = ()

    @property
    def sizes(self) -> list[tuple[float, float]]:
        """``(length, width)`` of each [m]."""
        return [(d.length, d.width) for d in self.detections]


@dataclass(frozen=True)
class Slots:
    """The ``M`` OBCA slots of one problem (eq. 14).

    :param poses: ``(M, N, 3)`` neighbour poses for steps ``1..N``
    :param half: ``(M, 2)`` neighbour half sizes [m]
    :param margins: ``(M, N)`` margins [m] (0 in unused slots)
    :param active: ``(M,)`` which slots hold a neighbour
    :param changed: ``(M,)`` which slots hold another vehicle than last step
    """

    poses: np.ndarray
    half: np.ndarray
    margins: np.ndarray
    active: np.ndarray
    changed: tuple[bool, ...]


def closest_approach(path: np.ndarray, predictions: np.ndarray) -> np.ndarray:
    """``(J,)`` the least centre distance [m] between the ego's ``path`` ``(N+1, >=2)`` and
    each neighbour's prediction ``(J, N+1, >=2)`` over the steps they share (same frame)."""
    steps = min(len(path), predictions.shape[1])
    gaps = predictions[:, :steps, :2] - np.asarray(path, float)[None, :steps, :2]
    return np.min(np.hypot(gaps[..., 0], gaps[..., 1]), axis=1)


class SlotAssigner:
    """Gives the neighbours within range the ``M`` slots, stable over steps: the nearest now
    (``rank`` ``distance``), or those the ego's path comes closest to over the horizon
    (``approach``: a stopped car ahead before the cars level with it in the next lanes)."""

    def __init__(self, slots: int, neighbour_range: float, rank: str = "distance") -> None:
        one_of("slot_rank", rank, SLOT_RANKS)
        self.slots = slots
        self.neighbour_range = neighbour_range
        self.rank = rank
        self._ids: list[str | None] = [None] * slots
        self.changed: tuple[bool, ...] = (True,) * slots

    def assign(
        self, ego: np.ndarray, dets: tuple[Detection, ...], key: np.ndarray | None = None
    ) -> list[int | None]:
        """Indices into ``dets`` per slot (None: unused), and remember who holds which;
        those within range go by ``key`` (smallest first; default: the distance now)."""
        where = np.array([d.state[:2] for d in dets]).reshape(-1, 2)
        dist = np.hypot(*(where - ego[:2]).T)
        rank = dist if key is None else np.asarray(key, float)
        order = np.argsort(rank, kind="stable")  # first first, ties in detection order
        chosen = [int(i) for i in order if dist[i] <= self.neighbour_range]
        chosen = chosen[: self.slots]
        ids = {dets[i].id: i for i in chosen}
        slots: list[int | None] = [None] * self.slots
        for j, vid in enumerate(self._ids):
            if vid in ids:
                slots[j] = ids.pop(vid)
        free = [j for j in range(self.slots) if slots[j] is None]
        for j, i in zip(free, ids.values(), strict=False):
            slots[j] = i
        new_ids = [dets[i].id if i is not None else None for i in slots]
        self.changed = tuple(a != b for a, b in zip(new_ids, self._ids, strict=True))
        self._ids = new_ids
        return slots

    def fill(
        self,
        ego: np.ndarray,
        z0: np.ndarray,
        nbrs: Neighbours,
        horizon: int,
        path: np.ndarray | None = None,
    ) -> Slots:
        """The slot arrays of this step: ``ego`` the global state, ``z0`` the driving-frame
        one, ``path`` the ego's intended states ``(N+1, 4)`` in the driving frame (its
        reference; ``approach`` ranks by it)."""
        key = None
        if self.rank == "approach" and path is not None and nbrs.detections:
            key = closest_approach(path, nbrs.predictions)
        slots = self.assign(ego, nbrs.detections, key)
        m, n = self.slots, horizon
        poses = np.zeros((m, n, 3))
        half = np.full((m, 2), 0.5)
        margins = np.zeros((m, n))
        active = np.zeros(m, dtype=bool)
        for j, i in enumerate(slots):
            if i is None:
                poses[j, :, 0] = z0[0] - FAR_AWAY
                continue
            poses[j] = nbrs.predictions[i][1:, :3]
            half[j] = (nbrs.detections[i].length / 2, nbrs.detections[i].width / 2)
            margins[j] = nbrs.margins[i]
            active[j] = True
        return Slots(poses, half, margins, active, self.changed)


def observe(
    inp: PlannerInput,
    task: VehicleTask,
    profile: MethodProfile,
    settings: PlannerSettings,
    reach: float,
    dt: float,
    memory: PlanMemory | None = None,
    tracker: Tracker | None = None,
) -> Neighbours:
    """Steps 1-3: the relevant tracks of the method's world view, predicted over the horizon
    in the driving frame, with their margins; ``reach`` from :func:`reach`; a cooperative
    method's tracks without a fresh plan take their sender's last plan from ``memory``; with
    a ``tracker`` the view's boxes are filtered and the margins come from the tracks'
    covariances."""
    n = settings.horizon
    view = world_view(profile, task.id, inp, dt)
    covs = None
    if tracker is not None:
        view, covs = tracked_view(view, tracker, inp.step)
    if memory is not None and profile.cooperative:
        view = memory.recall(view, inp)
    view = relevant_tracks(view, inp.ego, reach, task.leader)
    dets = tuple(track.detection for track in view.values())
    preds = to_local(predict_tracks(list(view.values()), n, dt), task.direction)
    if covs is None or tracker is None:
        d_max = settings.d_max if profile.confidence_margin else 0.0
        confidence = margin_confidence(
            np.array([d.confidence for d in dets], dtype=float),
            np.array([t.plan_age for t in view.values()], dtype=int),
            settings.plan_memory,
            settings.margin_source,
        )
        margin = safety_margin(confidence, settings.d_min, d_max)
    else:
        sigma = np.array([line_std(covs[d.id], inp.ego, d.state) for d in dets], dtype=float)
        margin = covariance_margin(sigma, settings.d_min, tracker.settings.margin_k)
    margins = np.repeat(np.asarray(margin, dtype=float)[:, None], n, axis=1)
    leader = preds[list(view).index(task.leader)] if task.leader in view else None
    planned = tuple(t.plan is not None and len(t.plan) > 1 for t in view.values())
    return Neighbours(dets, preds, margins, leader, planned)


def reach(settings: PlannerSettings, v_max: float, dt: float) -> float:
    """How far [m] a track can be and still matter: the neighbour range, or what two
    vehicles at ``v_max`` [m/s] close in the pre-collision check's steps, whichever is
    larger."""
    return max(settings.neighbour_range, 2.0 * v_max * settings.check_steps * dt + 20.0)


def traffic_ahead(
    task: VehicleTask, z0: np.ndarray, y_target: float, nbrs: Neighbours
) -> tuple[float, float] | None:
    """The bumper gap [m] to, and the speed [m/s] of, the nearest vehicle ahead in the ego's
    lane or its target lane (driving frame) when it is not of the scenario's fleets; None
    when there is none, or when the nearest is a fleet vehicle (whose plan the ego follows:
    the traffic beyond it is that vehicle's to follow)."""
    best: tuple[float, float, bool] | None = None
    for det, pred in zip(nbrs.detections, nbrs.predictions, strict=True):
        x, y, _, v = pred[0]
        same = abs(y - z0[1]) < 0.5 * (task.geometry.width + det.width) + 0.3
        target = abs(y - y_target) < 0.5 * task.lane_width
        gap = x - z0[0] - 0.5 * (task.geometry.length + det.length)
        if (same or target) and x > z0[0] and (best is None or gap < best[0]):
            best = (gap, float(v), det.id in task.cooperative)
    return None if best is None or best[2] else (best[0], best[1])


def with_headway(
    nbrs: Neighbours,
    zref: np.ndarray,
    ego: tuple[float, float],
    headway: float,
    brake: float | None,
) -> Neighbours:
    """The neighbours with the headway of :func:`muacp.planning.formation.headway_margins`
    (time headway ``h v_ref``, and with ``brake`` the distance to brake down to their speed)
    added to the margin of every one ahead in the ego's lane: the OBCA rows and the
    pre-collision check then keep a headway as well as the margin of eq. (21).

    :param ego: the ego's ``(width [m], speed now [m/s])``
    """
    if (headway <= 0.0 and brake is None) or not nbrs.detections:
        return nbrs
    widths = np.array([d.width for d in nbrs.detections])
    width, speed = ego
    extra = headway_margins(zref, width, nbrs.predictions, widths, headway, brake, speed)
    return replace(nbrs, margins=nbrs.margins + extra)
