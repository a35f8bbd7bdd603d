"""Parallel gap creation: the formation stretches on one schedule (SPEC section 3).

Where the FVs start packed ahead of their slots (closer to the LV and to each other than
the slots are), the reference's slot errors all saturate at the same speed offset, so the
pack falls back as one block and the gaps the merges need open one after another, from
the front. :func:`stretch_schedule` makes them fall back in proportion to what each lacks,
so every gap opens at once (a platoon manager's cooperative gap creation: the vehicles in
the target lane open the gap a merging FV is assigned, by the amount needed, at once).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Stretch:
    """A schedule that opens every gap the merges need at once (:func:`stretch_schedule`).

    :param errors: per FV ahead of its slot, ``(e_k, m_k)``: its slot error and its error
        to the merge configuration (both ``slot - x`` [m], ``e_k < 0``)
    :param duration: ``T*``, when every FV is at its place in the merge configuration [s]
    """

    errors: dict[str, tuple[float, float]]
    duration: float

    def shift(self, vid: str) -> float:
        """How far the slot of ``vid`` moves towards the LV now [m]: onto the FV itself
        (its slot error ``e_k``), from where it moves at :meth:`rate`; 0 for an FV not
        ahead of its slot."""
        return self.errors[vid][0] if vid in self.errors else 0.0

    def rate(self, vid: str) -> float:
        """The speed of the slot of ``vid`` relative to the LV [m/s]: ``min(m_k, 0) / T*``,
        held over the whole horizon (a rate the reference closes only at its start, as
        ``e exp(-t / tau)``, the MPC tracks only in part); 0 for an FV not ahead of its
        slot."""
        if vid not in self.errors:
            return 0.0
        return min(self.errors[vid][1], 0.0) / self.duration


def stretch_schedule(
    errors: dict[str, tuple[float, float]], most: float, tau: float
) -> Stretch | None:
    """Parallel gap creation: the FVs ahead of their slots make room for the merges on one
    schedule, not each at the largest speed offset.

    The reference closes a slot error ``e`` as ``v_slot + clip(e / tau, -v_m, v_m)``
    (:func:`muacp.planning.reference.reference`): where the FVs start packed ahead of their
    slots, every error saturates at ``-v_m`` and the whole pack falls back as one block; the
    gaps between its members, which the merges need, open only as the front ones reach
    their slots, one after the other. On the schedule, each FV ``k`` ahead of its slot
    (``e_k < 0``) falls back at ``min(m_k, 0) / T*`` towards its place in the *merge
    configuration* (the slots at the tightest spacing that is a success, where the gap
    acceptance already holds; ``m_k`` its error to that place), with ``T* = max_j |m_j| /
    v_m`` (at least ``tau``): the one farthest from its place at ``v_m``, the others in
    proportion, so every gap opens at once, by what it lacks, and every FV reaches its
    place at ``T*``; then the reference closes the rest to the slots. The slot of such an FV
    is the FV itself, moving at that rate relative to the LV over the whole horizon
    (:meth:`Stretch.rate`, :meth:`muacp.planning.platoon.PlatoonRole.slot_rate`), so the
    reference asks for the rate at every stage (an offset that decays inside the horizon,
    as the reference closes a slot error, the MPC tracks only in part). None when no FV is
    ahead of its place in the merge configuration by more than ``v_m tau``.

    :param errors: per FV, ``(e_k, m_k)`` [m] (driving frame)
    :param most: ``v_m``, the largest speed offset [m/s]
    :param tau: the reference's time constant [s]
    """
    ahead = {vid: e for vid, e in errors.items() if e[0] < 0.0}
    if not ahead:
        return None
    duration = -min(min(m for _, m in ahead.values()), 0.0) / most
    if duration <= tau:
        return None
    return Stretch(ahead, duration)
