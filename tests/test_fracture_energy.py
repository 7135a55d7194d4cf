"""The continuum law's fracture energy account: the energy the Griffith growth releases (from the
bins' own stiffness drops in the growth sub-steps), the surface energy it is charged (2 T x the
crack length grown, the DEM's convention) and the energy balance they enter."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from constitutive import damage, law, theory

sys.path.insert(0, str(Path(__file__).parent))
from test_continuum_granular import FABRIC, tensile_pulse  # noqa: E402

N_THETA = 36


def eq1_intact_stiffness(fab):
    """Eq. 1 by quadrature: k_n(0) = E_b int_0^asin(alpha) cos p / (a - cos p) dp, a = 1 + delta."""
    a = 1.0 + fab.delta
    return fab.E_b * quad(lambda p: math.cos(p) / (a - math.cos(p)), 0.0, math.asin(fab.alpha))[0]


def grow_at_held_strain(mat, E, dt, steps):
    """Call the law's growth path `steps` times at one strain; the summed (released, surface)."""
    rel = surf = 0.0
    for _ in range(steps):
        *_, r, s = law.granular_stress_bins(0, E[0], E[1], E[2], E[0], E[1], E[2], dt, mat.beta, mat.voigt,
                                            mat.bound, mat.params, mat.cos, mat.sin, mat.weights)
        rel += r
        surf += s
    return rel, surf


@pytest.mark.parametrize("f", [1.005, 1.03])
def test_bins_severed_from_the_threshold_release_f_times_eq2s_energy(f):
    """A uniaxial vertical strain puts the two most vertical bins (+-87.5 deg, no shear stiffness) at
    Eq. 2's ratio f, every other bin below 1 (the next ones at 0.970 f); held long enough, both sever.  Independent values:
    each severed bond releases its whole spring energy F^2 / (2 k_n(beta0)) with F^2 = f x Eq. 2's
    threshold force^2, 2 pi T E_b R (alpha - beta0)^2 / ((1 - nu_b^2) beta0), and is charged
    2 T x 2 (alpha - beta0) R; with the linear model k_n(beta0) = k_n(0) (alpha - beta0) / alpha
    (k_n(0) Eq. 1 by quadrature) the ratio is  f pi E_b alpha / (4 (1 - nu_b^2) beta0 k_n(0))."""
    fab = FABRIC
    beta0, T = 0.05, 0.5
    mat = law.GranularLaw(fab, 1, damage.isotropic(beta0), n_theta=N_THETA,
                          griffith=law.GriffithParams(T=T, v_max=300.0, dbeta_max=0.01))
    k0 = eq1_intact_stiffness(fab)
    kn = k0 * (fab.alpha - beta0) / fab.alpha
    R, d, nb = fab.R, fab.centre_distance, fab.bond_density
    F2_threshold = 2 * math.pi * T * fab.E_b * R * (fab.alpha - beta0) ** 2 / ((1 - fab.nu_b ** 2) * beta0)
    s85 = math.sin(math.radians(87.5)) ** 2
    eps = math.sqrt(f * F2_threshold) / (kn * d * s85)       # bond stretch d eps sin^2(87.5 deg)
    others = np.abs(np.abs(np.degrees(mat.theta)) - 87.5) > 1.0
    start = mat.beta[0].copy()
    rel, surf = grow_at_held_strain(mat, np.array([0.0, eps, 0.0]), 2e-6, 400)
    severed = mat.beta[0] >= fab.alpha
    assert severed.sum() == 2 and np.array_equal(mat.beta[0, others], start[others])
    w = 1.0 / N_THETA
    released = 2 * nb * w * f * F2_threshold / (2 * kn)
    charged = 2 * nb * w * 2 * T * 2 * (fab.alpha - beta0) * R
    assert rel == pytest.approx(released, rel=1e-9)
    assert surf == pytest.approx(charged, rel=1e-12)
    ratio = f * math.pi * fab.E_b * fab.alpha / (4 * (1 - fab.nu_b ** 2) * beta0 * k0)
    assert rel / surf == pytest.approx(ratio, rel=1e-9)
    assert 1.5 < rel / surf < 3.0        # the model releases more than Eq. 2 charges (docs/model.md)


def test_crack_band_arrests_the_brittle_drop_at_the_tail_start():
    """The crack band (law.GranularLaw.set_crack_band, griffith.crack_band_factor) keeps Eq. 2's
    threshold (the Griffith bound, hence the strength, is unchanged) and changes what follows it:
    at a held strain 1.2 x the threshold, the unregularised vertical bins sever, the regularised
    ones drop past band_tail and settle on the tail where it crosses u = 1.2 u_c (within one
    sub-step of dbeta_max): the tail is the line from (u_c, lam F_c) to ((omega + 1 - lam) u_c, 0),
    lam (omega - lam) = r - 1, and F = s k_nc u, so s = lam (omega + 1 - lam - X) / ((omega - lam) X)
    at X = 1.2; they were charged more than T per unit growth.  L / h_e < 1 is counted and kept at
    the brittle drop."""
    fab = theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2, bond_density=2e5, stiffness="linear")
    g = law.GriffithParams(T=0.5, v_max=300.0, dbeta_max=0.001, band_tail=0.25)
    a, b = (law.GranularLaw(fab, 1, damage.isotropic(0.05), n_theta=N_THETA, griffith=g) for _ in range(2))
    assert b.set_crack_band(np.array([4.0])) == 0
    assert b.voigt[0, 6] == a.voigt[0, 6] and b.kbins.shape == (1, 4 * N_THETA)
    eps = 1.2 / math.sqrt(a.voigt[0, 6])
    ra, sa = grow_at_held_strain(a, np.array([0.0, eps, 0.0]), 1e-5, 200)
    rb, sb = grow_at_held_strain(b, np.array([0.0, eps, 0.0]), 1e-5, 200)
    vertical = np.argmax(a.beta[0])
    assert a.beta[0, vertical] == fab.alpha                          # the brittle drop severs
    s = b.kbins[0, vertical] / b.kbins[0, 3 * N_THETA + vertical]    # k_n / k_nc
    ds = 0.001 / (fab.alpha - 0.05)                                  # one sub-step in s (linear model)
    lam, omega, X = 0.25, 0.25 + 3.0 / 0.25, 1.2
    s_tail = lam * (omega + 1 - lam - X) / ((omega - lam) * X)       # 0.2049
    assert s_tail - ds <= s <= s_tail
    grown = np.sum(b.weights * (b.beta[0] - 0.05))
    assert sb > law.bin_surface_charge(grown, 0.5, fab.R, fab.bond_density) * (1 + 1e-9)
    assert 0.0 < rb < ra
    c = law.GranularLaw(fab, 2, damage.isotropic(0.05), n_theta=N_THETA, griffith=g)
    assert c.set_crack_band(np.array([0.5, 2.0])) == 1 and list(c.voigt[:, law.V_TFAC]) == [1.0, 2.0]
    with pytest.raises(ValueError, match="positive"):
        c.set_crack_band(np.array([0.0, 1.0]))


def test_tensile_wave_residual_converges_with_dt():
    """A tensile pulse cracks a band (tests/test_continuum_granular.py).  "balance" closes by
    construction (the central-difference release); "residual", with the law's own release in its
    place, is not an identity: it drifts by O(dt) where cracks grow, and falls as dt falls
    (measured 1.1 %, 0.68 %, 0.32 % of the initial energy at safety 0.8, 0.4, 0.2).  The surface
    energy equals 4 T R n_b sum_e A_e sum_k p_k (beta - beta0) from the final damage."""
    drift, rel = [], []
    for safety in (0.8, 0.4, 0.2):
        sim, e0, gl = tensile_pulse(1.3, safety=safety)
        e = sim.energies()
        drift.append(abs(e["residual"] - e0["residual"]) / e0["balance"])
        rel.append(e["released"])
        assert abs(e["balance"] - e0["balance"]) < 1e-3 * e0["balance"]
        assert e["released"] == pytest.approx(e["fracture"], rel=0.05)
        grown = (gl.beta - damage.isotropic(0.05).bins(N_THETA)[1]) @ gl.weights
        T, R, nb = gl.params[law.P_T], FABRIC.R, FABRIC.bond_density
        assert e["surface"] == pytest.approx(4 * T * R * nb * np.sum(sim.area * grown), rel=1e-9)
        assert 1.5 < e["released"] / e["surface"] < 5.0
    assert drift[0] < 0.02 and drift[0] > 10 * 1e-3             # small, and not zero by construction
    assert drift[1] < 0.75 * drift[0] and drift[2] < 0.6 * drift[1]
