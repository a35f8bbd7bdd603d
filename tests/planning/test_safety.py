"""Pre-collision check and backup plan."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.limits import Limits
from muacp.models.prediction import constant_velocity, idm_acceleration
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.safety import BackupSettings, backup_plan, margin_shortfall

G, L = VehicleGeometry(), Limits()


def test_check_flags_plans_closer_than_margin():
    ego = constant_velocity(np.array([0.0, 0.0, 0.0, 15.0]), 10, 0.05)
    # side by side, 2.5 m centre to centre: bumper-free lateral gap 0.7 m
    beside = constant_velocity(np.array([0.0, 2.5, 0.0, 15.0]), 10, 0.05)
    sizes = [(4.5, 1.8)]
    assert margin_shortfall(ego, G, [beside], sizes, [np.full(10, 1.0)], 10, 0.05) > 0
    assert margin_shortfall(ego, G, [beside], sizes, [np.full(10, 0.5)], 10, 0.05) <= 0
    assert margin_shortfall(ego, G, [], [], [], 10, 0.05) <= 0
    # the shortfall is the intrusion: margin - tolerance - gap = 1.0 - 0.05 - 0.7
    shortfall = margin_shortfall(ego, G, [beside], sizes, [np.full(10, 1.0)], 10, 0.05)
    assert shortfall == pytest.approx(0.25)


def test_check_only_looks_at_checked_steps():
    ego = constant_velocity(np.array([0.0, 0.0, 0.0, 15.0]), 10, 0.05)
    slower = constant_velocity(np.array([9.0, 0.0, 0.0, 5.0]), 10, 0.05)  # caught up late
    margins = [np.full(10, 0.5)]
    assert margin_shortfall(ego, G, [slower], [(4.5, 1.8)], margins, 10, 0.0) > 0
    assert margin_shortfall(ego, G, [slower], [(4.5, 1.8)], margins, 2, 0.0) <= 0


def test_backup_brakes_and_keeps_lane_within_limits():
    z0 = np.array([0.0, 2.6, -0.1, 15.0])  # mid lane change, heading down
    u_prev = np.array([0.5, -0.05])
    states, inputs = backup_plan(z0, u_prev, 1.85, None, BackupSettings(G, L, 0.05, 40, 2.0))
    assert states.shape == (41, 4) and inputs.shape == (40, 2)
    du = np.diff(np.vstack([u_prev, inputs]), axis=0)
    assert np.all(np.abs(du[:, 0]) <= L.da_max + 1e-9)
    assert np.all(np.abs(du[:, 1]) <= L.ddelta_max * 0.05 + 1e-9)
    assert states[-1, 3] < z0[3]
    assert inputs[-1, 0] == pytest.approx(-2.0)
    assert abs(states[-1, 1] - 1.85) < abs(z0[1] - 1.85)


def test_a_backup_taken_over_mid_lane_change_at_speed_keeps_to_the_road():
    """The A9 case: taken over at 28 m/s, 0.13 rad towards the left edge, 0.4 m of room to
    the band the centre must keep within. At the plain gain the heading's 0.5 s time
    constant carries the centre 0.46 m past the band; the edge-aware gain keeps it within the
    room that the steering-rate limit leaves."""
    band = (0.9, 18.16 - 0.9)
    z0 = np.array([0.0, 16.88, 0.13, 27.9])
    u_prev = np.array([-1.2, -0.05])
    settings = BackupSettings(G, L, 0.05, 40, 2.0)
    plain, _ = backup_plan(z0, u_prev, 16.35, None, settings)
    kept, inputs = backup_plan(z0, u_prev, 16.35, None, settings, band)
    assert plain[:, 1].max() > band[1] + 0.4  # the plain lane keeping: 0.46 m past it
    assert kept[:, 1].max() <= band[1] + 0.05
    du = np.diff(np.vstack([u_prev, inputs]), axis=0)
    assert np.all(np.abs(du[:, 1]) <= L.ddelta_max * 0.05 + 1e-9)  # within the limits
    assert np.all(np.abs(inputs[:, 1]) <= L.delta_max + 1e-9)
    calm = np.array([0.0, 16.35, 0.0, 27.9])  # in the lane's centre, heading along it
    assert np.array_equal(
        backup_plan(calm, u_prev, 16.35, None, settings, band)[0],
        backup_plan(calm, u_prev, 16.35, None, settings)[0],
    )  # away from the edge the band changes nothing


def test_idm_brakes_harder_for_a_close_leader():
    free = idm_acceleration(15.0, 15.0, None, 0.0, L)
    close = idm_acceleration(15.0, 15.0, 5.0, 10.0, L)
    far = idm_acceleration(15.0, 15.0, 80.0, 15.0, L)
    assert free == pytest.approx(0.0)
    assert close < far <= 0.0


def test_check_matches_shapely_on_every_pair():
    """The circle prefilter changes nothing where it matters: the shortfall equals the
    brute-force Shapely one whenever either is positive, and has the same sign."""
    from muacp.models.footprint import polygon

    rng = np.random.default_rng(4)
    for _ in range(40):
        ego = constant_velocity(
            np.array([0.0, rng.uniform(-1, 1), rng.uniform(-0.1, 0.1), 15.0]), 10, 0.05
        )
        nbs = [
            constant_velocity(
                np.array(
                    [
                        rng.uniform(-15, 15),
                        rng.uniform(-4, 4),
                        rng.uniform(-0.3, 0.3),
                        rng.uniform(10, 20),
                    ]
                ),
                10,
                0.05,
            )
            for _ in range(4)
        ]
        sizes = [(4.5, 1.8), (5.0, 2.0), (4.0, 1.7), (4.5, 1.8)]
        margins = [np.full(10, rng.uniform(0.3, 2.5)) for _ in nbs]
        k = 6
        brute = max(
            margins[j][s - 1]
            - 0.05
            - polygon(*ego[s, :3], 4.5, 1.8).distance(polygon(*nb[s, :3], *sizes[j]))
            for j, nb in enumerate(nbs)
            for s in range(1, k + 1)
        )
        got = margin_shortfall(ego, G, nbs, sizes, margins, k, 0.05)
        assert (got > 0) == (brute > 0)
        if brute > 0:
            assert got == pytest.approx(brute, abs=1e-9)
        else:
            assert brute <= got + 1e-9  # a bound, never below the true value
