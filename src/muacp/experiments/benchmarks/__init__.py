"""``muacp bench`` and ``muacp peer``: solver and episode timing (:mod:`.bench`), its growth
with horizon and neighbours (:mod:`.scaling`), the time per planning stage (:mod:`.stages`)
and the comparison with CommonRoad's reactive planner (:mod:`.peer`)."""
