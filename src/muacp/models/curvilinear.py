"""The road's curvilinear frame: arc length ``s`` along a reference line, offset ``d`` to its left.

A road whose lanes follow a curved reference line is the straight road of
:mod:`muacp.models.road` in the frame ``(s, d)``: lane ``i`` has its centre at
``d = (i + 1/2) w`` and the reference line is the right edge of lane 0. A pose maps between
the frames as

* world of Frenet: ``P = c(s) + d n(s)``, ``psi = phi + theta(s)``,
* Frenet of world: ``s`` the foot of the perpendicular from ``P`` on the line
  (``(P - c(s)) . t(s) = 0``, Newton's method from the nearest sample), ``d = (P - c(s)) . n(s)``,
  ``phi = psi - theta(s)``,

with ``c`` the line, ``t = c'`` its unit tangent, ``n`` the left normal, ``theta`` the heading of
``t`` and ``kappa = theta'`` the curvature (positive turning left). Speeds are unchanged.

The line is a cubic Hermite spline of ``x(s), y(s)`` through samples at most
:data:`SAMPLE_STEP` apart in arc length: of constant-curvature segments (straights and arcs,
exact points and tangents), or of a polyline (resampled by arc length along a natural cubic
spline, whose tangents it takes, so ``|c'| = 1`` to the spline's accuracy). Past its
ends the line continues straight for :data:`EXTENSION` metres. The frame is one-to-one while
``|d| < 1 / |kappa|``; :meth:`ReferencePath.check_offset` refuses roads wider than that.

The exact kinematic bicycle of eq. (2) in this frame (:func:`muacp.models.vehicle.frenet_step`):
``s' = v cos(phi + beta) / (1 - kappa d)``, ``d' = v sin(phi + beta)``,
``phi' = v cos(beta) tan(delta) / L - kappa s'``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from muacp.models.checks import finite, in_range

SAMPLE_STEP = 1.0
"""Largest arc length between two samples of the spline [m]."""
EXTENSION = 1000.0
"""Length of the straight continuation past each end of the line [m]."""
NEWTON_STEPS = 6
"""Newton iterations of the projection on the line [-]."""
MAX_CURVATURE = 0.1
"""Largest curvature of a road's reference line (a 10 m radius) [1/m]."""
MAX_POINTS = 20000
"""Most points of a polyline reference line [-]."""


@dataclass(frozen=True)
class Segment:
    """A piece of constant curvature: a straight (``curvature`` 0) or a circular arc.

    :param length: arc length, in (0, 100000] [m]
    :param curvature: ``1 / radius``, positive turning left, ``|curvature| <= 0.1`` [1/m]
    """

    length: float
    curvature: float = 0.0

    def __post_init__(self) -> None:
        in_range("length", self.length, 1e-3, 1e5, "[m]")
        in_range("curvature", self.curvature, -MAX_CURVATURE, MAX_CURVATURE, "[1/m]")


@dataclass(frozen=True)
class RoadPath:
    """A road's reference line, as a scenario states it: the road's right edge (``d = 0``).

    Either ``segments`` (straights and arcs from ``start`` in direction ``heading``) or
    ``points`` (a polyline, at least 2 points, ``start``/``heading`` unused).

    :param start: where the line begins [m]
    :param heading: its direction there [rad]
    :param segments: constant-curvature pieces, in order
    :param points: ``(x, y)`` vertices of a polyline [m]
    :param smoothing: how far (RMS) the line may pass from the ``points``, in [0, 1] [m]: 0
        draws it through them, more irons out survey noise and kinks where pieces of a map
        meet
    """

    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    segments: tuple[Segment, ...] = ()
    points: tuple[tuple[float, float], ...] = ()
    smoothing: float = 0.0

    def __post_init__(self) -> None:
        for k, value in enumerate(self.start):
            finite(f"start[{k}]", value)
        in_range("heading", self.heading, -4 * math.pi, 4 * math.pi, "[rad]")
        in_range("smoothing", self.smoothing, 0.0, 1.0, "[m]")
        if bool(self.segments) == bool(self.points):
            raise ValueError("segments: give either segments or points (exactly one of them)")
        if self.points:
            if not 2 <= len(self.points) <= MAX_POINTS:
                raise ValueError(f"points: needs 2 to {MAX_POINTS} points, got {len(self.points)}")
            pts = np.asarray(self.points, dtype=float)
            if not np.all(np.isfinite(pts)):
                raise ValueError("points: every coordinate must be a finite number")
            if np.any(np.hypot(*np.diff(pts, axis=0).T) < 1e-6):
                raise ValueError("points: two consecutive points coincide")

    @functools.cached_property
    def line(self) -> ReferencePath:
        """The spline of this line (built once)."""
        if self.points:
            return ReferencePath.from_points(np.asarray(self.points, dtype=float), self.smoothing)
        return ReferencePath.from_segments(self.start, self.heading, self.segments)


def sample_segments(
    start: tuple[float, float], heading: float, segments: tuple[Segment, ...], step: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact samples ``s (K,)``, points ``(K, 2)`` and headings ``(K,)`` of a chain of
    straights and arcs, at most ``step`` apart in arc length, the ends included."""
    x, y, th = float(start[0]), float(start[1]), float(heading)
    s_all, p_all, s0 = [np.zeros(1)], [np.array([[x, y]])], 0.0
    h_all = [np.array([th])]
    for seg in segments:
        k = max(1, math.ceil(seg.length / step))
        u = np.linspace(0.0, seg.length, k + 1)[1:]
        h_all.append(th + seg.curvature * u)
        if seg.curvature == 0.0:
            px, py, th_end = x + u * math.cos(th), y + u * math.sin(th), th
        else:
            r = 1.0 / seg.curvature
            px = x + r * (np.sin(th + seg.curvature * u) - math.sin(th))
            py = y - r * (np.cos(th + seg.curvature * u) - math.cos(th))
            th_end = th + seg.curvature * seg.length
        s_all.append(s0 + u)
        p_all.append(np.column_stack([px, py]))
        x, y, th, s0 = float(px[-1]), float(py[-1]), th_end, s0 + seg.length
    return np.concatenate(s_all), np.vstack(p_all), np.concatenate(h_all)


class _SmoothLine:
    """Cubic smoothing splines of ``x`` and ``y`` over chord length, passing within
    ``smoothing`` (RMS) of the points (:class:`scipy.interpolate.UnivariateSpline`)."""

    def __init__(self, chord: np.ndarray, points: np.ndarray, smoothing: float) -> None:
        from scipy.interpolate import UnivariateSpline

        budget = len(points) * smoothing**2
        self.parts = [UnivariateSpline(chord, points[:, j], k=3, s=budget) for j in range(2)]

    def __call__(self, u: np.ndarray, nu: int = 0) -> np.ndarray:
        return np.column_stack([p(u, nu) for p in self.parts])


def resample_polyline(
    points: np.ndarray, step: float, smoothing: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples ``s (K,)``, points ``(K, 2)`` and headings ``(K,)`` of the natural cubic spline
    through ``points`` (or, with ``smoothing`` [m], of the smoothing spline near them), at most
    ``step`` apart in its own arc length (chord length first, then arc length by the trapezoid
    rule on a fine grid)."""
    from scipy.interpolate import CubicSpline

    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    if len(points) == 2:
        k = max(1, math.ceil(chord[-1] / step))
        s = np.linspace(0.0, chord[-1], k + 1)
        e = points[1] - points[0]
        heading = np.full(len(s), math.atan2(e[1], e[0]))
        return s, points[0] + (s / chord[-1])[:, None] * e, heading
    if smoothing > 0.0 and len(points) > 3:
        spline: Any = _SmoothLine(chord, points, smoothing)
    else:
        spline = CubicSpline(chord, points, bc_type="natural")
    fine = np.linspace(0.0, chord[-1], 8 * max(len(points), math.ceil(chord[-1] / step)) + 1)
    speed = np.hypot(*spline(fine, 1).T)
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))])
    k = max(1, math.ceil(arc[-1] / step))
    s = np.linspace(0.0, arc[-1], k + 1)
    at = np.interp(s, arc, fine)
    d = spline(at, 1)
    return s, spline(at), np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


@dataclass(frozen=True, eq=False)
class ReferencePath:
    """A reference line parameterised by arc length (module docstring): build it with
    :meth:`from_segments` or :meth:`from_points`.

    :param s: sample arc lengths, increasing, from ``-EXTENSION`` to ``length + EXTENSION`` [m]
    :param points: ``(K, 2)`` sample points [m]
    :param headings: ``(K,)`` the line's direction there [rad]
    :param length: arc length of the line itself (without the extensions) [m]
    """

    s: np.ndarray
    points: np.ndarray
    headings: np.ndarray
    length: float

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicHermiteSpline  # SciPy only where a road bends

        tangents = np.column_stack([np.cos(self.headings), np.sin(self.headings)])
        spline = CubicHermiteSpline(self.s, self.points, tangents)
        object.__setattr__(self, "_c", spline)
        object.__setattr__(self, "_dc", spline.derivative(1))
        object.__setattr__(self, "_ddc", spline.derivative(2))

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def from_samples(cls, s: np.ndarray, points: np.ndarray, headings: np.ndarray) -> ReferencePath:
        """The line through samples ``points`` with directions ``headings`` at arc lengths
        ``s`` (from 0), extended straight past both ends."""
        s = np.asarray(s, dtype=float) - float(s[0])
        points = np.asarray(points, dtype=float)
        headings = np.asarray(headings, dtype=float)
        k = max(2, math.ceil(EXTENSION / SAMPLE_STEP))
        ext = np.linspace(0.0, EXTENSION, k + 1)[1:]
        t0 = np.array([math.cos(headings[0]), math.sin(headings[0])])
        t1 = np.array([math.cos(headings[-1]), math.sin(headings[-1])])
        before = points[0] - ext[::-1, None] * t0
        after = points[-1] + ext[:, None] * t1
        return cls(
            s=np.concatenate([-ext[::-1], s, s[-1] + ext]),
            points=np.vstack([before, points, after]),
            headings=np.concatenate([np.full(k, headings[0]), headings, np.full(k, headings[-1])]),
            length=float(s[-1]),
        )

    @classmethod
    def from_segments(
        cls, start: tuple[float, float], heading: float, segments: tuple[Segment, ...]
    ) -> ReferencePath:
        """The line of straights and arcs (exact samples :data:`SAMPLE_STEP` apart)."""
        return cls.from_samples(*sample_segments(start, heading, segments, SAMPLE_STEP))

    @classmethod
    def from_points(cls, points: np.ndarray, smoothing: float = 0.0) -> ReferencePath:
        """The line through (``smoothing`` [m]: near) a polyline's vertices, resampled by arc
        length."""
        pts = np.asarray(points, dtype=float)
        return cls.from_samples(*resample_polyline(pts, SAMPLE_STEP, smoothing))

    # -- geometry --------------------------------------------------------------------------
    def point(self, s: np.ndarray | float) -> np.ndarray:
        """``c(s)`` ``(..., 2)`` [m]."""
        return self._c(np.asarray(s, dtype=float))

    def tangent(self, s: np.ndarray | float) -> np.ndarray:
        """Unit tangent ``t(s)`` ``(..., 2)``."""
        d = self._dc(np.asarray(s, dtype=float))
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def heading(self, s: np.ndarray | float) -> np.ndarray:
        """``theta(s)`` [rad], continuous along the line."""
        d = self._dc(np.asarray(s, dtype=float))
        return np.arctan2(d[..., 1], d[..., 0])

    def curvature(self, s: np.ndarray | float) -> np.ndarray:
        """``kappa(s)`` [1/m], positive turning left."""
        s = np.asarray(s, dtype=float)
        d1, d2 = self._dc(s), self._ddc(s)
        cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        return cross / np.linalg.norm(d1, axis=-1) ** 3

    def max_curvature(self) -> float:
        """Largest ``|kappa|`` over the line's samples [1/m]."""
        return float(np.max(np.abs(self.curvature(self.s))))

    def check_offset(self, d_max: float) -> None:
        """Raise ``ValueError`` when offsets up to ``d_max`` [m] from the line are not one to one
        (a lane further out than the tightest bend's radius)."""
        k = self.max_curvature()
        if k * d_max >= 0.9:
            raise ValueError(
                f"path: the road reaches {d_max:.1f} m from its reference line, but a "
                f"bend of radius {1 / k:.1f} m folds the frame there (needs a radius > "
                f"{d_max / 0.9:.1f} m)"
            )

    # -- frames ----------------------------------------------------------------------------
    def to_world(self, states: np.ndarray) -> np.ndarray:
        """World ``[X, Y, psi, ...]`` of curvilinear ``[s, d, phi, ...]`` ``(..., >=3)``."""
        z = np.asarray(states, dtype=float)
        out = np.array(z, dtype=float, copy=True)
        c, t = self.point(z[..., 0]), self.tangent(z[..., 0])
        out[..., 0] = c[..., 0] - z[..., 1] * t[..., 1]
        out[..., 1] = c[..., 1] + z[..., 1] * t[..., 0]
        out[..., 2] = z[..., 2] + np.arctan2(t[..., 1], t[..., 0])
        return out

    def project(self, xy: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
        """Arc lengths ``(...)`` of the feet of the perpendiculars from points ``(..., 2)``."""
        p = np.asarray(xy, dtype=float)
        flat = p.reshape(-1, 2)
        if guess is None:
            s = self._nearest_sample(flat)
        else:
            s = np.asarray(guess, dtype=float).reshape(-1).copy()
        for _ in range(NEWTON_STEPS):
            r = flat - self._c(s)
            d1, d2 = self._dc(s), self._ddc(s)
            f = np.einsum("ij,ij->i", r, d1)
            df = np.einsum("ij,ij->i", r, d2) - np.einsum("ij,ij->i", d1, d1)
            s = np.clip(s - f / np.where(np.abs(df) > 1e-12, df, -1.0), self.s[0], self.s[-1])
        return s.reshape(p.shape[:-1])

    def to_frenet(self, states: np.ndarray) -> np.ndarray:
        """Curvilinear ``[s, d, phi, ...]`` of world ``[X, Y, psi, ...]`` ``(..., >=3)``;
        ``phi`` wrapped to ``[-pi, pi)``."""
        z = np.asarray(states, dtype=float)
        out = np.array(z, dtype=float, copy=True)
        s = self.project(z[..., :2])
        c, t = self.point(s), self.tangent(s)
        r = z[..., :2] - c
        out[..., 0] = s
        out[..., 1] = r[..., 1] * t[..., 0] - r[..., 0] * t[..., 1]
        phi = z[..., 2] - np.arctan2(t[..., 1], t[..., 0])
        out[..., 2] = (phi + np.pi) % (2 * np.pi) - np.pi
        return out

    def _nearest_sample(self, flat: np.ndarray) -> np.ndarray:
        """Arc length of the sample nearest to each point (a start for Newton's method)."""
        out = np.empty(len(flat))
        for lo in range(0, len(flat), 256):  # bounded memory for many points
            chunk = flat[lo : lo + 256]
            dist = np.sum((chunk[:, None, :] - self.points[None]) ** 2, axis=-1)
            out[lo : lo + 256] = self.s[np.argmin(dist, axis=1)]
        return out
