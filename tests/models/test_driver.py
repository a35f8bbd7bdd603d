"""IDM and MOBIL against hand-computed accelerations and lane-change decisions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from muacp.models.driver import (
    DriverParams,
    DriverSettings,
    DriverSpread,
    MobilAccelerations,
    Spread,
    idm,
    mobil_change,
    mobil_incentive,
    mobil_safe,
)


def test_idm_by_hand():
    # v = 20, v0 = 30, gap 30 m to a leader at 15 m/s, a = 1.5, b = 2, s0 = 2, T = 1.5:
    # free term 1 - (2/3)^4 = 0.802469; s* = 2 + 30 + 20 * 5 / (2 sqrt 3) = 60.867513;
    # (s*/s)^2 = 4.116505; a = 1.5 (0.802469 - 4.116505) = -4.971053
    p = DriverParams(desired_speed=30.0, accel=1.5, decel=2.0, min_gap=2.0, time_gap=1.5)
    a = idm(20.0, 30.0, 15.0, p)
    assert a == pytest.approx(-4.971053, abs=1e-6)


def test_idm_free_road_and_equilibrium():
    p = DriverParams(desired_speed=30.0, accel=1.0, decel=2.0, min_gap=2.0, time_gap=1.5)
    assert idm(15.0, None, 0.0, p) == pytest.approx(1.0 * (1 - 0.5**4))
    assert idm(15.0, math.inf, 0.0, p) == pytest.approx(0.9375)
    # equal speeds at the gap s = s0 + vT (desired speed far away): a = a_max (1 - 0 - 1) ~ 0
    far = DriverParams(desired_speed=100.0, accel=1.0, decel=2.0, min_gap=2.0, time_gap=1.5)
    assert idm(10.0, 2.0 + 10.0 * 1.5, 10.0, far) == pytest.approx(-1e-4, abs=1e-9)
    # faster than the leader: s* grows by v dv / (2 sqrt(ab)) = 10 * 5 / (2 sqrt 2)
    a = idm(10.0, 17.0, 5.0, far)
    s_star = 17.0 + 50.0 / (2 * math.sqrt(2.0))
    assert a == pytest.approx(1.0 - 0.1**4 - (s_star / 17.0) ** 2, rel=1e-9)


def test_idm_uses_the_drivers_parameters():
    p = DriverSettings(style="aggressive").params(25.0)
    # aggressive: T 0.8, s0 1.5, a 2.5, b 3: s* = 1.5 + 16 + 20 * 2 / (2 sqrt 7.5) = 24.803
    s_star = 1.5 + 16.0 + 40.0 / (2 * math.sqrt(7.5))
    expected = 2.5 * (1 - 0.8**4 - (s_star / 20.0) ** 2)
    assert idm(20.0, 20.0, 18.0, p) == pytest.approx(expected)


def test_mobil_decisions_by_hand():
    p = DriverParams(desired_speed=30.0, politeness=0.3, threshold=0.2, safe_decel=4.0)
    acc = MobilAccelerations(
        own=0.1,
        own_after=1.0,
        new_follower=-0.2,
        new_follower_after=-1.0,
        old_follower=0.0,
        old_follower_after=0.0,
    )
    # incentive 0.9 + 0.3 * (-0.8 + 0) = 0.66 > 0.2, and -1.0 >= -4: change
    assert mobil_incentive(acc, 0.3) == pytest.approx(0.66)
    assert mobil_safe(acc, 4.0) and mobil_change(acc, p)
    # politeness 2: 0.9 - 1.6 = -0.7, not worth it
    assert not mobil_change(acc, DriverParams(desired_speed=30.0, politeness=2.0))
    # the new follower would brake at 1 m/s^2 > b_safe 0.5: unsafe
    assert not mobil_change(acc, DriverParams(desired_speed=30.0, safe_decel=0.5))
    # a bias of 0.5 against the change: 0.66 < 0.7
    assert not mobil_change(acc, p, bias=0.5)
    # the old follower gains 1.0: 0.9 + 0.3 (-0.8 + 1.0) = 0.96
    helped = MobilAccelerations(0.1, 1.0, -0.2, -1.0, -1.0, 0.0)
    assert mobil_incentive(helped, 0.3) == pytest.approx(0.96)
    # no followers at all: the incentive is the driver's own gain
    assert mobil_incentive(MobilAccelerations(0.0, 0.15), 0.5) == pytest.approx(0.15)
    assert not mobil_change(MobilAccelerations(0.0, 0.15), p)


def test_driver_settings_styles_and_overrides():
    timid, rude = DriverSettings("timid").params(20.0), DriverSettings("aggressive").params(20.0)
    assert timid.time_gap > rude.time_gap and timid.politeness > rude.politeness == 0.0
    custom = DriverSettings("normal", politeness=0.0, time_gap=1.1).params(22.0)
    assert (custom.politeness, custom.time_gap, custom.desired_speed) == (0.0, 1.1, 22.0)
    assert DriverSettings(desired_speed=12.0).params(30.0).desired_speed == 12.0
    with pytest.raises(ValueError, match="style: must be one of"):
        DriverSettings("reckless")
    with pytest.raises(ValueError, match=r"politeness: must be a number in \[0, 2\]"):
        DriverSettings(politeness=-1.0)


def test_spread_draws_within_range_and_reproducibly():
    spread = DriverSpread(politeness=Spread(0.0, 0.5))
    a = spread.draw(20.0, np.random.default_rng(3))
    b = spread.draw(20.0, np.random.default_rng(3))
    assert a == b and 0.0 <= a.politeness <= 0.5 and a.max_brake == 8.0
    assert Spread(2.0, 2.0).draw(np.random.default_rng(0)) == 2.0
    with pytest.raises(ValueError, match="low <= high"):
        Spread(2.0, 1.0)
