"""Dynamics against hand-computed steps, and CasADi against NumPy."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from muacp.models.vehicle import VehicleGeometry, exact_step, slip_angle, small_angle_step

G = VehicleGeometry(length=4.5, width=1.8, lf=1.0, lr=1.5)  # wheelbase 2.5 m
DT = 0.1


def test_exact_step_by_hand():
    z = np.array([1.0, 2.0, 0.1, 10.0])
    u = np.array([2.0, 0.2])
    beta = math.atan(math.tan(0.2) * 1.5 / 2.5)
    expected = [
        1.0 + 10.0 * math.cos(0.1 + beta) * DT,
        2.0 + 10.0 * math.sin(0.1 + beta) * DT,
        0.1 + 10.0 * math.cos(beta) * math.tan(0.2) / 2.5 * DT,
        10.0 + 2.0 * DT,
    ]
    assert exact_step(z, u, G, DT) == pytest.approx(expected, abs=1e-12)


def test_small_angle_step_by_hand():
    z = np.array([1.0, 2.0, 0.1, 10.0])
    u = np.array([-1.0, 0.2])
    beta = 0.2 * 1.5 / 2.5
    expected = [1.0 + 1.0, 2.0 + 10.0 * (0.1 + beta) * DT, 0.1 + 10.0 * 0.2 / 2.5 * DT, 10.0 - 0.1]
    assert small_angle_step(z, u, G, DT) == pytest.approx(expected, abs=1e-12)


def test_straight_driving_keeps_lane():
    z = np.array([0.0, 1.85, 0.0, 15.0])
    nxt = exact_step(z, np.zeros(2), G, 0.05)
    assert nxt == pytest.approx([0.75, 1.85, 0.0, 15.0])


@pytest.mark.parametrize("step", [exact_step, small_angle_step])
def test_casadi_matches_numpy(step):
    z = np.array([3.0, -1.0, -0.2, 12.0])
    u = np.array([0.5, -0.1])
    zs, us = ca.SX.sym("z", 4), ca.SX.sym("u", 2)
    f = ca.Function("f", [zs, us], [step(zs, us, G, DT)])
    assert np.asarray(f(z, u)).ravel() == pytest.approx(step(z, u, G, DT), abs=1e-12)


def test_small_angle_approximates_exact_for_small_angles():
    z = np.array([0.0, 0.0, 0.01, 15.0])
    u = np.array([0.0, 0.005])
    assert small_angle_step(z, u, G, 0.05) == pytest.approx(exact_step(z, u, G, 0.05), abs=1e-4)


def test_slip_angle_zero_and_sign():
    assert slip_angle(0.0, G) == 0.0
    assert slip_angle(0.2, G) > 0 > slip_angle(-0.2, G)


@pytest.mark.parametrize("field", ["length", "width", "lf", "lr"])
def test_geometry_rejects_non_positive(field):
    with pytest.raises(ValueError, match=field):
        VehicleGeometry(**{field: 0.0})
