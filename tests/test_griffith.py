"""Eq. 2 and the subcycled finite-rate growth law."""
import math

import pytest

from constitutive import bond, griffith

R, E, NU, T, VMAX, ALPHA = 1e-3, 10e9, 0.2, 10.0, 500.0, 0.5


def critical_normal_stress(c):
    """Eq. 2 with sigma_s = 0 solved for sigma_n."""
    return math.sqrt(math.pi * T * E / (2 * (1 - NU ** 2) * c))


def test_griffith_ratio_threshold():
    c = 0.1 * R
    s = critical_normal_stress(c)
    assert griffith.griffith_ratio(s, 0.0, c, E, NU, T) == pytest.approx(1.0, rel=1e-14)
    # pure shear: sigma_s^2 / (2 (1 + nu)) plays the part of sigma_n^2
    assert griffith.griffith_ratio(0.0, s * math.sqrt(2 * (1 + NU)), c, E, NU, T) == pytest.approx(1.0, rel=1e-14)
    # compression does not open the crack
    sn, ss = griffith.ligament_stresses(-5.0, 0.0, ALPHA, 0.1, R)
    assert sn == 0.0 and ss == 0.0


def _stretch_for_ratio(f_target, beta, delta):
    kn = bond.bond_normal_stiffness(ALPHA, beta, delta, E)
    f1 = griffith.bond_griffith_ratio(1.0, 0.0, kn, 0.0, ALPHA, beta, R, E, NU, T)
    return math.sqrt(f_target / f1)


def test_no_growth_below_threshold():
    delta, beta0 = 0.2, 0.1
    u = _stretch_for_ratio(0.999, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1e-3, R, R, 2 * R * (1 + delta), E, NU, T, VMAX, 0.01)
    assert b == beta0 and n == 0


def test_growth_runs_to_severance_under_fixed_stretch():
    """For most geometries f grows with c at fixed stretch (PHYSICS.md 3): growth is unstable."""
    delta, beta0 = 0.2, 0.05
    u = _stretch_for_ratio(1.2, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1.0, R, R, 2 * R * (1 + delta), E, NU, T, VMAX, 0.01)
    assert b == ALPHA and n > 10


def test_growth_arrests_where_f_falls_to_one():
    """delta = 0.05, beta0 = 0.3: f falls with c at fixed stretch, so the crack stops at f = 1."""
    delta, beta0, dmax = 0.05, 0.3, 1e-4
    d = 2 * R * (1 + delta)
    u = _stretch_for_ratio(1.05, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1.0, R, R, d, E, NU, T, VMAX, dmax)
    assert beta0 < b < ALPHA
    kn = bond.bond_normal_stiffness(ALPHA, b, delta, E)
    assert griffith.bond_griffith_ratio(u, 0.0, kn, 0.0, ALPHA, b, R, E, NU, T) == pytest.approx(1.0, abs=2e-3)


def test_subcycling_converges_first_order():
    """beta after one step with sub-steps dbeta_max -> 0: differences shrink by ~2 per halving."""
    delta, beta0 = 0.2, 0.05
    d = 2 * R * (1 + delta)
    u = _stretch_for_ratio(1.5, beta0, delta)
    dt = 0.2 * R / VMAX  # grows beta by ~0.05-0.1 in the step
    bs = [griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, dt, R, R, d, E, NU, T, VMAX, h)[0]
          for h in (0.008, 0.004, 0.002, 0.001, 0.0005)]
    diffs = [abs(bs[i + 1] - bs[i]) for i in range(len(bs) - 1)]
    rates = [diffs[i] / diffs[i + 1] for i in range(len(diffs) - 1)]
    assert all(1.6 < r < 2.5 for r in rates), rates
    assert bs[-1] > beta0 + 0.02


def test_growth_rate_law():
    assert griffith.crack_growth_rate(0.9, VMAX) == 0.0
    assert griffith.crack_growth_rate(2.0, VMAX) == pytest.approx(0.5 * VMAX)
