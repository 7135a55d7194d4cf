"""Eq. 2 and the subcycled finite-rate growth law (exact Eq.-1 stiffness; the linear model:
tests/test_stiffness_option.py).  Expected values are computed by hand here: Eq. 1 by scipy
quadrature of its integrand, Eq. 2 with the numbers written out."""
import math

import pytest
from scipy import integrate

from constitutive import bond, griffith

R, E, NU, T, VMAX, ALPHA = 1e-3, 10e9, 0.2, 10.0, 500.0, 0.5
EXACT = bond.STIFFNESS_EXACT


def test_griffith_ratio_hand_value():
    """sigma_n = 2 MPa, sigma_s = 1 MPa, c = 0.1 mm, E = 10 GPa, nu = 0.2, T = 10 J/m^2:
    (4e12 + 1e12 / 2.4) * 2 (1 - 0.04) 1e-4 / (pi 10 1e10) = 8.48e8 / (pi 1e11) = 2.6993e-3."""
    f = griffith.griffith_ratio(2e6, 1e6, 1e-4, E, NU, T)
    assert f == pytest.approx(8.48e8 / (math.pi * 1e11), rel=1e-13)
    assert f == pytest.approx(2.6993e-3, abs=1e-7)
    # the mean ligament stress is F over the intact width 2 R (alpha - beta) = 0.8 mm
    assert griffith.ligament_stresses(10.0, 4.0, ALPHA, 0.1, R) == pytest.approx((12500.0, 5000.0), rel=1e-14)


def test_griffith_ratio_scales_as_c_and_sigma_squared():
    base = griffith.griffith_ratio(3e6, 2e6, 2e-4, E, NU, T)
    assert griffith.griffith_ratio(3e6, 2e6, 6e-4, E, NU, T) == pytest.approx(3 * base, rel=1e-14)   # f ~ c
    assert griffith.griffith_ratio(6e6, 4e6, 2e-4, E, NU, T) == pytest.approx(4 * base, rel=1e-14)   # f ~ sigma^2
    # shear counts 1 / (2 (1 + nu)) of normal stress squared
    sn = griffith.griffith_ratio(3e6, 0.0, 2e-4, E, NU, T)
    assert griffith.griffith_ratio(0.0, 3e6, 2e-4, E, NU, T) == pytest.approx(sn / 2.4, rel=1e-14)
    # a compressed crack does not see its normal stress
    assert griffith.ligament_stresses(-5.0, 0.0, ALPHA, 0.1, R) == (0.0, 0.0)


def _eq1(beta, delta):
    """k_n of Eq. 1 by quadrature of its integrand E cos p / (a - cos p) over asin beta .. asin alpha."""
    a = 1 + delta
    return E * integrate.quad(lambda p: math.cos(p) / (a - math.cos(p)), math.asin(beta), math.asin(ALPHA),
                              epsabs=0, epsrel=1e-13)[0]


def _hand_ratio(u, beta, delta):
    """Eq. 2 for a bond under stretch u: sigma = k_n u / (2 R (alpha - beta)), c = beta R."""
    sigma = _eq1(beta, delta) * u / (2 * R * (ALPHA - beta))
    return sigma ** 2 * 2 * (1 - NU ** 2) * beta * R / (math.pi * T * E)


def _stretch_for_ratio(f_target, beta, delta):
    return math.sqrt(f_target / _hand_ratio(1.0, beta, delta))


def test_no_growth_below_threshold():
    delta, beta0 = 0.2, 0.1
    u = _stretch_for_ratio(0.999, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1e-3, R, R, 2 * R * (1 + delta), E, NU, T, VMAX, 0.01,
                                         EXACT)
    assert b == beta0 and n == 0


def test_growth_runs_to_severance_under_fixed_stretch():
    """For most geometries f grows with c at fixed stretch (docs/theory.md 5): growth is unstable."""
    delta, beta0 = 0.2, 0.05
    u = _stretch_for_ratio(1.2, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1.0, R, R, 2 * R * (1 + delta), E, NU, T, VMAX, 0.01,
                                         EXACT)
    assert b == ALPHA and n > 10


def test_growth_arrests_where_f_falls_to_one():
    """delta = 0.05, beta0 = 0.3: f falls with c at fixed stretch, so the crack stops at f = 1."""
    delta, beta0, dmax = 0.05, 0.3, 1e-4
    d = 2 * R * (1 + delta)
    u = _stretch_for_ratio(1.05, beta0, delta)
    b, n = griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, 1.0, R, R, d, E, NU, T, VMAX, dmax, EXACT)
    assert beta0 < b < ALPHA
    assert _hand_ratio(u, b, delta) == pytest.approx(1.0, abs=2e-3)


def test_subcycling_converges_first_order():
    """beta after one step with sub-steps dbeta_max -> 0: differences shrink by ~2 per halving."""
    delta, beta0 = 0.2, 0.05
    d = 2 * R * (1 + delta)
    u = _stretch_for_ratio(1.5, beta0, delta)
    dt = 0.2 * R / VMAX  # grows beta by ~0.05-0.1 in the step
    bs = [griffith.grow_crack_subcycled(beta0, ALPHA, u, 0.0, dt, R, R, d, E, NU, T, VMAX, h, EXACT)[0]
          for h in (0.008, 0.004, 0.002, 0.001, 0.0005)]
    diffs = [abs(bs[i + 1] - bs[i]) for i in range(len(bs) - 1)]
    rates = [diffs[i] / diffs[i + 1] for i in range(len(diffs) - 1)]
    assert all(1.6 < r < 2.5 for r in rates), rates
    assert bs[-1] > beta0 + 0.02


def test_growth_rate_law():
    assert griffith.crack_growth_rate(0.9, VMAX) == 0.0
    assert griffith.crack_growth_rate(1.0, VMAX) == 0.0
    assert griffith.crack_growth_rate(2.0, VMAX) == pytest.approx(0.5 * VMAX)
    assert griffith.crack_growth_rate(5.0, VMAX) == pytest.approx(0.8 * VMAX)


def _pull_through(r, lam, model, beta0=0.05):
    """A bond pulled quasi-statically (a long step: each growth runs in sub-steps of 1e-5 until f <= 1)
    from 0.9 u_c to past the tail's end; returns (u_c, F_c, stretches, forces, betas)."""
    d = 2.2 * R
    kn, ks, kb = bond.model_stiffnesses(model, ALPHA, beta0, R, R, d, E, NU)
    c0, _ = griffith.griffith_constants(R, E, NU, T)
    F_c = (ALPHA - beta0) / math.sqrt(c0 * beta0)      # f = c0 beta F^2 / (alpha - beta)^2 = 1
    u_c = F_c / kn
    omega = lam + (r - 1.0) / lam if r > 1.0 else 1.0
    steps = int(1000 * (omega + 1.0))      # increments of u_c / 1000
    us = [u_c * (0.9 + (omega + 1.0) * i / steps) for i in range(steps + 1)]
    beta, k, F, B = beta0, (kn, ks, kb), [], []
    for u in us:
        nb, _, k1, k2, k3, _ = griffith.grow_crack_from_stiffness(
            beta, k[0], k[1], k[2], ALPHA, u, 0.0, 1.0, R, R, d, E, NU, T, VMAX, 1e-5, model,
            math.nan, math.nan, math.nan, bond.NO_TABLE, r, lam, beta0, kn)
        beta, k = nb, (k1, k2, k3)
        F.append(k[0] * u)
        B.append(beta)
    return u_c, F_c, us, F, B


@pytest.mark.parametrize("model", [bond.STIFFNESS_EXACT, bond.STIFFNESS_LINEAR])
@pytest.mark.parametrize("r", [1.0, 4.0, 16.0])
def test_crack_band_tail_keeps_the_strength_and_scales_the_work(model, r):
    """The crack band's R-curve (griffith.crack_band_factor) on one bond pulled quasi-statically:
    the peak force is Eq. 2's threshold F_c whatever r; the brittle drop arrests at lam F_c; the
    work of the force through severance is r x 1/2 F_c u_c (the bilinear law's area, worked out
    by hand: 1/2 F_c u_c + 1/2 lam F_c u_c (omega - lam), lam (omega - lam) = r - 1); r = 1 is
    the brittle drop at u_c (no tail)."""
    lam = 0.25
    u_c, F_c, us, F, B = _pull_through(r, lam, model)
    assert max(F) == pytest.approx(F_c, rel=2e-3)
    assert B[-1] == ALPHA                                          # severed by the end
    work = 0.5 * F[0] * us[0] + sum(0.5 * (F[i] + F[i + 1]) * (us[i + 1] - us[i]) for i in range(len(us) - 1))
    assert work == pytest.approx(r * 0.5 * F_c * u_c, rel=0.02)
    after = [(f, u / u_c) for f, u in zip(F, us) if u > 1.001 * u_c]
    if r > 1.0:                 # the tail: the line from (u_c, lam F_c) to ((omega + 1 - lam) u_c, 0)
        omega = lam + (r - 1.0) / lam
        line = [max(0.0, lam * F_c * (omega + 1.0 - lam - x) / (omega - lam)) for _, x in after]
        assert max(abs(f - g) for (f, _), g in zip(after, line)) < 0.01 * F_c
    else:
        assert max(f for f, _ in after) == 0.0


def test_crack_band_factor_is_one_before_the_tail():
    """No crack band (r <= 1), no growth yet (beta <= beta_c), or above the tail's start (s > lam):
    Eq. 2's own surface energy; on the tail the factor exceeds 1 and grows as the bond softens."""
    kc = 1e9
    assert griffith.crack_band_factor(1.0, 0.25, 0.3, 0.05, 0.1 * kc, kc, ALPHA) == 1.0
    assert griffith.crack_band_factor(4.0, 0.25, 0.05, 0.05, kc, kc, ALPHA) == 1.0
    assert griffith.crack_band_factor(4.0, 0.25, 0.1, 0.05, 0.5 * kc, kc, ALPHA) == 1.0
    f = [griffith.crack_band_factor(4.0, 0.25, b, 0.05, (ALPHA - b) / (ALPHA - 0.05) * kc, kc, ALPHA)
         for b in (0.4, 0.45, 0.49)]
    assert 1.0 < f[0] < f[1] < f[2]
