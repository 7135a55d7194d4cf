"""One stiffness per option: the stress, the Griffith criterion and the crack growth of a bond use
the same stiffness model ("linear" or "exact"), in the continuum law and in the DEM.

Every expected value here is computed by hand in this file: Eq. 1 by scipy quadrature of its
integrand, the linear model as k(0) (alpha - beta) / alpha, Eq. 2 written out.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, optimize

from constitutive import bond, damage, griffith, law, theory
from continuum import case, materials
from dem_validation import kernels as K
from dem_validation.dem import DEM
from dem_validation.errors import DEMInputError
from dem_validation.materials import Material

R, E_B, NU_B, T, VMAX, ALPHA = 1e-3, 10e9, 0.2, 10.0, 500.0, 0.5
ROOT = Path(__file__).resolve().parents[1]


def eq1_quad(alpha, beta, delta):
    """Eq. 1's k_n / E: the integral of cos p / (a - cos p) over asin beta .. asin alpha."""
    a = 1.0 + delta
    return integrate.quad(lambda p: math.cos(p) / (a - math.cos(p)), math.asin(beta), math.asin(alpha),
                          epsabs=0, epsrel=1e-13)[0]


def hand_stiffness(model, alpha, beta, delta, E, nu):
    """(k_n, k_s) of an equal-radius bond: Eq. 1 (shear: the same fibres with G = E / (2 (1 + nu)))
    at beta ("exact"), or the intact values times (alpha - beta) / alpha ("linear")."""
    if model == "exact":
        s = eq1_quad(alpha, beta, delta)
    else:
        s = eq1_quad(alpha, 0.0, delta) * (alpha - beta) / alpha
    return E * s, E / (2.0 * (1.0 + nu)) * s


def hand_ratio(kn, ks, u_n, u_s, alpha, beta, Rg, E, nu, Tg):
    """Eq. 2 written out: mean ligament stresses k u / (2 R (alpha - beta)) (tension only for the
    normal one), c = beta R, f = (s_n^2 + s_s^2 / (2 (1 + nu))) 2 (1 - nu^2) c / (pi T E)."""
    lig = 2.0 * Rg * (alpha - beta)
    sn, ss = max(kn * u_n, 0.0) / lig, ks * u_s / lig
    return (sn ** 2 + ss ** 2 / (2.0 * (1.0 + nu))) * 2.0 * (1.0 - nu ** 2) * beta * Rg / (math.pi * Tg * E)


def bin_strains(mat, E11, E22, G12):
    """Bond normal strain tau.E.tau and shear n.E.tau of every bin."""
    c, s = mat.cos, mat.sin
    return c * c * E11 + s * s * E22 + c * s * G12, c * s * (E22 - E11) + 0.5 * (c * c - s * s) * G12


def hand_bin_ratios(mat, E11, E22, G12, kn, ks):
    """Eq. 2's ratio of every bin of element 0 for a strain, with per-bin stiffnesses (kn, ks)."""
    fab, d = mat.fabric, mat.fabric.centre_distance
    en, gam = bin_strains(mat, E11, E22, G12)
    return np.array([hand_ratio(kn[k], ks[k], d * en[k], d * gam[k], fab.alpha, mat.beta[0, k], fab.R,
                                fab.E_b, fab.nu_b, mat.griffith.T) for k in range(mat.n_theta)])


def along(mat, k, eps):
    """(E11, E22, G12) of a uniaxial strain eps along bin k."""
    c, s = mat.cos[k], mat.sin[k]
    return c * c * eps, s * s * eps, 2.0 * c * s * eps


def check_bound(mat, n_samples=200, seed=11, tight=True):
    """The law's bound is >= the hand per-bin ratio for random strains and (tight) equals the
    worst bin's ratio under uniaxial tension along that bin."""
    fab = mat.fabric
    ks_on = fab.shear
    kk = [hand_stiffness(fab.stiffness, fab.alpha, b, fab.delta, fab.E_b, fab.nu_b) for b in mat.beta[0]]
    kn = np.array([k[0] for k in kk])
    ks = np.array([k[1] if ks_on else 0.0 for k in kk])
    rng = np.random.default_rng(seed)
    for _ in range(n_samples):
        E11, E22, G12 = rng.normal(scale=1e-4, size=3)
        fmax = hand_bin_ratios(mat, E11, E22, G12, kn, ks).max()
        assert law.griffith_bound(mat.voigt, 0, E11, E22, G12) >= fmax * (1 - 1e-12)
    if not tight:
        return None
    # the worst bin: the largest ratio under the same stretch along each bin's own direction
    own = [hand_bin_ratios(mat, *along(mat, k, 1e-4), kn, ks)[k] for k in range(mat.n_theta)]
    worst = int(np.argmax(own))
    f = hand_bin_ratios(mat, *along(mat, worst, 1e-4), kn, ks)
    assert f.max() == pytest.approx(f[worst], rel=1e-12)
    assert law.griffith_bound(mat.voigt, 0, *along(mat, worst, 1e-4)) == pytest.approx(f[worst], rel=1e-10)
    return worst


GP = law.GriffithParams(T=T, v_max=VMAX, dbeta_max=0.005)


def fabric(stiffness, shear=False, delta=0.2, nu_b=NU_B):
    return theory.BondFabric(alpha=ALPHA, delta=delta, R=R, E_b=E_B, nu_b=nu_b, bond_density=2.0e5,
                             stiffness=stiffness, shear=shear)


@pytest.mark.parametrize("shear", [False, True])
def test_linear_criterion_sees_the_linear_stiffness(shear):
    """With "linear" the law's criterion is (k_lin u / ligament)^2 2 (1 - nu^2) c / (pi T E) with
    k_lin = k(0) (alpha - beta) / alpha, the k_n of the stress (the criterion used to take the exact
    Eq.-1 k_n, 26 % below k_lin at beta = 0.45, delta = 0.2)."""
    beta0, eps = 0.45, 1e-4
    mat = law.GranularLaw(fabric("linear", shear), 1, damage.isotropic(beta0), n_theta=36, griffith=GP)
    d = mat.fabric.centre_distance
    k_lin = E_B * eq1_quad(ALPHA, 0.0, 0.2) * (ALPHA - beta0) / ALPHA
    sigma = k_lin * d * eps / (2 * R * (ALPHA - beta0))
    f_hand = sigma ** 2 * 2 * (1 - NU_B ** 2) * beta0 * R / (math.pi * T * E_B)
    assert law.griffith_bound(mat.voigt, 0, *along(mat, 7, eps)) == pytest.approx(f_hand, rel=1e-10)
    # and the stress of that bin's bonds uses the same k_lin: the law's cached k_n
    assert mat.kbins[0, 7] == pytest.approx(k_lin, rel=1e-10)
    # the two models really differ here (Eq. 1 is far from linear at beta = 0.45)
    k_exact = E_B * eq1_quad(ALPHA, beta0, 0.2)
    assert k_exact / k_lin == pytest.approx(0.742, abs=0.001)


@pytest.mark.parametrize("shear", [False, True])
@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_law_bound_is_an_upper_bound_and_tight(stiffness, shear):
    mat = law.GranularLaw(fabric(stiffness, shear), 1, damage.case2(0.05, 0.3, 40.0), n_theta=36, griffith=GP)
    check_bound(mat)


def test_law_bound_holds_when_shear_dominates():
    """nu_b = -0.7: the shear coefficients exceed the normal ones (B_k / A_k = (2 (1 + nu))^-3 > 1);
    the bound stays an upper bound (no longer tight)."""
    mat = law.GranularLaw(fabric("exact", True, nu_b=-0.7), 1, damage.case2(0.05, 0.3, 40.0), n_theta=36,
                          griffith=GP)
    check_bound(mat, tight=False)


def test_bound_for_the_case_file_defaults():
    """The shipped plane-wave case with Griffith on and every other option at its default
    (stiffness "linear", shear false): the bound is a true upper bound, tight for the worst bin,
    and the worst bin is the most damaged one (linear model: A_k is proportional to beta_k)."""
    c = case.load(ROOT / "cases" / "plane_wave_p", overrides=["material.griffith={T=5.0, v_max=300.0}"])
    spec = c["material"]
    assert (spec["stiffness"], spec["shear"]) == ("linear", False)
    mat = materials.granular_from_spec(spec, 1, materials.damage_pattern(spec["damage"]))
    worst = check_bound(mat)
    assert mat.beta[0, worst] == pytest.approx(mat.beta[0].max())


def linear_stretch(beta_c, delta):
    """The fixed stretch u with f_lin(beta_c) = 1: under the linear model the ligament stress
    k(0) u / (2 R alpha) does not depend on beta, so f = beta / beta_c; Eq. 2 at c = beta_c R
    gives the stress sqrt(pi T E / (2 (1 - nu^2) beta_c R))."""
    sigma = math.sqrt(math.pi * T * E_B / (2 * (1 - NU_B ** 2) * beta_c * R))
    return sigma * 2 * R * ALPHA / (E_B * eq1_quad(ALPHA, 0.0, delta))


def linear_growth_time(beta, beta0, beta_c):
    """Time for dc/dt = v_max (1 - 1/f), f = beta / beta*, to take beta0 to beta (integrated by hand):
    t = (R / v_max) [beta - beta0 + beta* ln((beta - beta*) / (beta0 - beta*))]."""
    return R / VMAX * (beta - beta0 + beta_c * math.log((beta - beta_c) / (beta0 - beta_c)))


def test_linear_growth_follows_the_linear_f():
    """Subcycled growth with the linear model: the crack stands at f_lin = 1 (beta = beta*), grows
    above it along the analytic trajectory, and never arrests short of severance (f_lin rises as c)."""
    delta = 0.05
    d = 2 * R * (1 + delta)
    bc = 0.2
    u = linear_stretch(bc, delta)
    lin = bond.STIFFNESS_LINEAR
    grow = lambda b0, dt, h: griffith.grow_crack_subcycled(b0, ALPHA, u, 0.0, dt, R, R, d, E_B, NU_B, T, VMAX, h, lin)
    b, n = grow(0.999 * bc, 1e-3, 0.01)
    assert n == 0 and b == 0.999 * bc                      # f_lin = 0.999: no growth
    b0 = 1.05 * bc
    # the exact Eq.-1 stiffness would see f < 1 here (the old criterion would not crack the bond)
    k_ex = E_B * eq1_quad(ALPHA, b0, delta)
    assert hand_ratio(k_ex, 0.0, u, 0.0, ALPHA, b0, R, E_B, NU_B, T) < 0.6
    target = 0.35
    dt = linear_growth_time(target, b0, bc)
    # forward Euler in the rate law: first order in the sub-step size, to the analytic point
    errs = [abs(grow(b0, dt, h)[0] - target) for h in (4e-4, 2e-4, 1e-4, 1e-5)]
    assert 1.6 < errs[0] / errs[1] < 2.5 and 1.6 < errs[1] / errs[2] < 2.5 and 8 < errs[2] / errs[3] < 12, errs
    assert errs[-1] < 1e-4
    b, n = grow(b0, 10 * dt, 0.01)
    assert b == ALPHA and n > 5                            # runs to severance


def test_analytic_trajectory_is_the_rate_law():
    """The hand-integrated trajectory above solves dbeta/dt = (v/R)(1 - beta*/beta) (a check of the
    test's own formula against scipy's ODE solver)."""
    b0, bc, t1 = 0.21, 0.2, 2e-7
    sol = integrate.solve_ivp(lambda t, b: VMAX / R * (1 - bc / b), (0, t1), [b0], rtol=1e-11, atol=1e-14)
    b1 = optimize.brentq(lambda b: linear_growth_time(b, b0, bc) - t1, b0 + 1e-12, ALPHA)
    assert sol.y[0, -1] == pytest.approx(b1, rel=1e-8)


@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_dem_and_law_grow_the_same_crack(stiffness):
    """One DEM bond and one continuum bin with the same geometry, the same model and the same
    imposed stretch for one step dt: same crack growth, same force afterwards."""
    mat_d = Material(stiffness=stiffness)
    Rg, delta, beta0, k = mat_d.r_mean, 0.2, 0.2, 8
    fab = theory.BondFabric(alpha=mat_d.alpha, delta=delta, R=Rg, E_b=mat_d.E_b, nu_b=mat_d.nu_b,
                            bond_density=1e5, stiffness=stiffness)
    gp = law.GriffithParams(T=mat_d.T, v_max=mat_d.v_max, dbeta_max=mat_d.dbeta_max)
    cont = law.GranularLaw(fab, 1, damage.isotropic(beta0), n_theta=36, griffith=gp)
    d = fab.centre_distance
    tau = np.array([cont.cos[k], cont.sin[k]])
    dem = DEM(np.stack([np.zeros(2), d * tau], axis=1), np.array([Rg, Rg]), mat_d)
    dem.add_bonds([0], [1], beta=beta0)
    kn0, _ = hand_stiffness(stiffness, mat_d.alpha, beta0, delta, mat_d.E_b, mat_d.nu_b)
    f1 = hand_ratio(kn0, 0.0, 1.0, 0.0, mat_d.alpha, beta0, Rg, mat_d.E_b, mat_d.nu_b, mat_d.T)
    u = math.sqrt(1.5 / f1)                                   # f = 1.5 before growth
    dem.pos[:, 1] += u * tau
    dt = 5e-7
    dem.prm[K.P_DT] = dt
    K.bond_forces(dem.pos, dem.vel, dem.rot, dem.omg, dem.frc, dem.trq, dem.bidx, dem.bflt, dem.prm, dem.ctr)
    un = float(np.hypot(*(dem.pos[:, 1] - dem.pos[:, 0]))) - dem.bflt[K.B_D0, 0]
    eps = un / d
    law.granular_stress(0, *along(cont, k, eps), dt, cont.beta, cont.voigt, cont.bound, cont.params,
                        cont.cos, cont.sin, cont.weights)
    beta_dem, beta_law = dem.beta[0], cont.beta[0, k]
    assert beta0 + 0.02 < beta_dem < mat_d.alpha
    assert beta_law == pytest.approx(beta_dem, rel=1e-10)
    kn1, _ = hand_stiffness(stiffness, mat_d.alpha, beta_dem, delta, mat_d.E_b, mat_d.nu_b)
    assert dem.bond_loads()[0][0] == pytest.approx(kn1 * un, rel=1e-9)    # the force it carries
    assert cont.kbins[0, k] * d * eps == pytest.approx(kn1 * un, rel=1e-9)


def test_dem_refuses_an_unknown_stiffness_model():
    with pytest.raises(DEMInputError, match="stiffness must be one of"):
        DEM(np.zeros((2, 1)), np.ones(1), Material(stiffness="quadratic"))
    with pytest.raises(DEMInputError, match="material key 'stiffness'"):
        Material.from_dict({"stiffness": 3.0})
    assert Material.from_dict({"stiffness": "linear"}).stiffness == "linear"
    with pytest.raises(ValueError, match="stiffness must be one of"):
        law.GranularLaw(fabric("quadratic"), 1, damage.isotropic(0.1))
