"""Eq. 1 and its shear/bending analogues against direct quadrature of the fibre model; the two
stiffness models of `bond.model_stiffnesses`."""
import math

import numpy as np
import pytest
from scipy import integrate

from constitutive import bond


def _quad_fibres(R_i, R_j, d, y0, y1, power):
    h = lambda y: d - math.sqrt(R_i ** 2 - y ** 2) - math.sqrt(R_j ** 2 - y ** 2)
    return integrate.quad(lambda y: y ** power / h(y), y0, y1, epsabs=0, epsrel=1e-13, limit=200)[0]


@pytest.mark.parametrize("delta", [0.02, 0.05, 0.2, 0.5, 1.0])
@pytest.mark.parametrize("alpha", [0.1, 0.5, 0.9])
def test_eq1_equals_fibre_quadrature(alpha, delta):
    """k_n / E_b = int cos p / (a - cos p) over the intact fibres, both sides of the crack."""
    beta = 0.3 * alpha
    a = 1 + delta
    exact = integrate.quad(lambda p: math.cos(p) / (a - math.cos(p)), math.asin(beta), math.asin(alpha),
                           epsabs=0, epsrel=1e-13)[0]
    assert bond.bond_normal_stiffness(alpha, beta, delta, 1.0) == pytest.approx(exact, rel=1e-11)


@pytest.mark.parametrize("delta", [0.05, 0.4, 1.0])
def test_eq1_matches_paper_arccos_form(delta):
    """The paper's printed Eq. 1 (with the arccos restored) equals our atan evaluation."""
    a = 1 + delta
    paper = lambda w: -w + a / math.sqrt(a * a - 1) * math.acos((a * math.cos(w) - 1) / (a - math.cos(w)))
    for w in (0.1, 0.3, math.asin(0.5), 1.2):
        assert bond.fibre_integral_normal(w, a) == pytest.approx(paper(w), rel=1e-12)


def test_eq1_small_alpha_limit_and_large_alpha_correction():
    """S ~ alpha/delta for small alpha; at alpha = 0.5, delta = 0.05 the exact value is 37% below (docs/theory.md 2)."""
    assert bond.bond_normal_stiffness(1e-3, 0.0, 0.3, 1.0) == pytest.approx(1e-3 / 0.3, rel=1e-3)
    ratio = bond.bond_normal_stiffness(0.5, 0.0, 0.05, 1.0) / (0.5 / 0.05)
    assert ratio == pytest.approx(0.63, abs=0.01)


@pytest.mark.parametrize("delta", [0.05, 0.3, 1.0])
def test_bending_and_shear_analogues(delta):
    """Bending: E R^2 int sin^2 p cos p / (a - cos p); shear: the intact fibres as shear springs
    G dy / h(y), h = d - 2 sqrt(R^2 - y^2), integrated over the fibre offset y (not over p)."""
    R, E, nu, alpha, beta = 2e-3, 7e9, 0.25, 0.6, 0.2
    a = 1 + delta
    kb_quad = E * R * R * integrate.quad(lambda p: math.sin(p) ** 2 * math.cos(p) / (a - math.cos(p)),
                                         math.asin(beta), math.asin(alpha), epsrel=1e-13)[0]
    assert bond.bond_bending_stiffness(alpha, beta, delta, R, E) == pytest.approx(kb_quad, rel=1e-10)
    G = E / (2 * (1 + nu))
    ks_fibres = 2 * G * _quad_fibres(R, R, 2 * R * a, beta * R, alpha * R, 0)    # both sides of the crack
    assert bond.bond_shear_stiffness(alpha, beta, delta, E, nu) == pytest.approx(ks_fibres, rel=1e-10)


def test_unequal_radii_quadrature():
    """Gauss-Legendre fibre integrals: exact h(y) for unequal radii, and the closed form in the equal limit."""
    E, nu, alpha, beta = 1.0, 0.2, 0.5, 0.1
    R_i, R_j = 0.8e-3, 1.2e-3
    d = R_i + R_j + 2 * 0.05 * R_i
    kn, ks, kb = bond.pair_stiffnesses(alpha, beta, R_i, R_j, d, E, nu)
    y0, y1 = beta * R_i, alpha * R_i
    assert kn == pytest.approx(2 * E * _quad_fibres(R_i, R_j, d, y0, y1, 0), rel=1e-10)
    assert kb == pytest.approx(2 * E * _quad_fibres(R_i, R_j, d, y0, y1, 2), rel=1e-10)
    assert ks == pytest.approx(2 * E / (2 * (1 + nu)) * _quad_fibres(R_i, R_j, d, y0, y1, 0), rel=1e-10)
    # nearly equal radii take the quadrature branch and must agree with the closed forms
    R = 1e-3
    for delta in (0.02, 0.05, 0.5):
        dd = 2 * R * (1 + delta)
        q = bond.pair_stiffnesses(alpha, beta, R, R * (1 + 1e-10), dd + 1e-13, E, nu)
        c = bond.pair_stiffnesses(alpha, beta, R, R, dd, E, nu)
        np.testing.assert_allclose(q, c, rtol=1e-8)
    assert bond.pair_delta(R_i, R_j, d) == pytest.approx(0.05)


def test_severed_bond_has_no_stiffness_and_array_wrapper():
    assert bond.pair_stiffnesses(0.5, 0.5, 1.0, 1.0, 2.2, 1.0, 0.2) == (0.0, 0.0, 0.0)
    for model in (bond.STIFFNESS_EXACT, bond.STIFFNESS_LINEAR):
        assert bond.model_stiffnesses(model, 0.5, 0.5, 1.0, 1.0, 2.2, 1.0, 0.2) == (0.0, 0.0, 0.0)
    R = 1e-3
    kn, ks, kb = bond.bond_stiffnesses_array([0.5, 0.5], [0.0, 0.25], [0.1, 0.1], R, 1e9, 0.2)
    for b, beta in enumerate((0.0, 0.25)):   # normal fibres E dy / h on both sides of the crack
        assert kn[b] == pytest.approx(2e9 * _quad_fibres(R, R, 2.2 * R, beta * R, 0.5 * R, 0), rel=1e-10)
    assert kn[0] > kn[1] > 0


@pytest.mark.parametrize("R_j", [1.0e-3, 1.3e-3])
def test_stiffness_models(R_j):
    """"exact": the fibre integrals at the crack; "linear": the intact bond's three stiffnesses
    times the intact ligament fraction (alpha - beta) / alpha (Eq. 8's linearisation)."""
    E, nu, alpha, R_i = 3e9, 0.25, 0.5, 1.0e-3
    d = R_i + R_j + 2 * 0.1 * R_i
    G = E / (2 * (1 + nu))
    betas = np.array([0.05, 0.3, 0.45])
    lin = np.array(bond.pair_stiffnesses_array(alpha, betas, R_i, R_j, d, E, nu, "linear"))   # (3, n_beta)
    j0, j2 = (_quad_fibres(R_i, R_j, d, 0.0, alpha * R_i, p) for p in (0, 2))
    s = (alpha - betas) / alpha
    np.testing.assert_allclose(lin, [2 * E * j0 * s, 2 * G * j0 * s, 2 * E * j2 * s], rtol=1e-10)
    for b, beta in enumerate(betas):
        ex = bond.model_stiffnesses(bond.STIFFNESS_EXACT, alpha, beta, R_i, R_j, d, E, nu)
        i0, i2 = (_quad_fibres(R_i, R_j, d, beta * R_i, alpha * R_i, p) for p in (0, 2))
        np.testing.assert_allclose(ex, [2 * E * i0, 2 * G * i0, 2 * E * i2], rtol=1e-10)
        assert lin[0, b] > ex[0]          # a crack removes the shortest, stiffest fibres first
    with pytest.raises(ValueError, match=r"stiffness must be one of \['exact', 'linear'\], got 'Exact'"):
        bond.stiffness_code("Exact")


@pytest.mark.parametrize("alpha,delta", [(0.5, 0.01), (0.5, 0.2), (0.9, 0.05), (0.99, 0.2)])
def test_tabulated_fibre_integrals_against_quadrature(alpha, delta):
    """The growth path's table of Eq. 1 (cubic Hermite, bond.fibre_table) against direct
    quadrature of the fibre integrands: at random cracks, k_n and k_b within 2e-10 of the
    intact bond's (the bound the table's comment states); and fourth-order convergence: at the
    midpoints of the intervals (where the Hermite error is h^4 f^(4) / 384), halving the
    interval cuts the error about 16x."""
    a = 1 + delta
    q = lambda x, power: integrate.quad(lambda p: math.sin(p) ** power * math.cos(p) / (a - math.cos(p)), 0.0,
                                        math.asin(x), epsabs=0, epsrel=1e-13)[0]
    k0 = np.array([q(alpha, 0), q(alpha, 2)])

    def error(n, xs):
        table = bond.fibre_table(alpha, a, n)
        got = np.array([bond.fibre_integrals_tabulated(x, table) for x in xs])
        return np.abs(got - np.array([[q(x, 0), q(x, 2)] for x in xs])).max(axis=0) / k0

    xs = np.random.default_rng(3).uniform(0.0, alpha, 40)
    err = error(bond.FIBRE_TABLE_INTERVALS, xs)
    assert np.all(err < 2e-10), err
    x0 = np.array([0.3, 0.6, 0.9]) * alpha
    mid = lambda n: (np.floor(x0 * n / alpha) + 0.5) * alpha / n
    coarse, fine = error(64, mid(64)), error(128, mid(128))
    assert np.all((coarse / fine > 12) & (coarse / fine < 20)), coarse / fine


@pytest.mark.parametrize("delta", [0.02, 0.1, 0.5])
def test_stiffness_after_growth_unequal_radii_against_quadrature(delta):
    """A bond of unequal radii whose crack grows by sub-steps of at most GL4_SPAN keeps
    stiffnesses equal to the full fibre quadrature at its final crack, to 1e-12 of the intact
    ones, although each sub-step only subtracts the fibres it cut (4-point rule)."""
    R_i, R_j, alpha, E_b, nu_b = 1.0e-3, 0.7e-3, 0.5, 2e9, 0.25
    d = R_i + R_j + 2 * delta * min(R_i, R_j)
    exact = bond.STIFFNESS_EXACT
    k = bond.pair_stiffnesses(alpha, 0.05, R_i, R_j, d, E_b, nu_b)
    k0 = bond.pair_stiffnesses(alpha, 0.0, R_i, R_j, d, E_b, nu_b)
    beta = 0.05
    for step in np.full(20, bond.GL4_SPAN):
        k = bond.stiffnesses_after_growth(exact, alpha, beta, beta + step, *k, R_i, R_j, d, E_b, nu_b,
                                          *k0, bond.NO_TABLE)
        beta += step
    direct = [_quad_fibres(R_i, R_j, d, beta * R_j, alpha * R_j, p) for p in (0, 0, 2)]
    want = (2 * E_b * direct[0], E_b / (1 + nu_b) * direct[1], 2 * E_b * direct[2])
    assert np.allclose(k, want, rtol=0, atol=1e-12 * np.array(k0)), (k, want)


@pytest.mark.parametrize("model", ["exact", "linear"])
@pytest.mark.parametrize("R_j", [1.0e-3, 0.7e-3])
def test_stiffness_after_growth_from_the_old_ones(model, R_j):
    """Without intact stiffnesses or a table (the DEM's case), the sub-step update from the old
    stiffnesses equals model_stiffnesses at the new crack (closed form for equal radii, the
    32-point quadrature otherwise) to 1e-12 of the intact ones after 20 sub-steps."""
    R_i, alpha, delta, E_b, nu_b = 1.0e-3, 0.5, 0.1, 2e9, 0.25
    d = R_i + R_j + 2 * delta * min(R_i, R_j)
    code = bond.stiffness_code(model)
    k0 = np.array(bond.model_stiffnesses(code, alpha, 0.0, R_i, R_j, d, E_b, nu_b))
    k = bond.model_stiffnesses(code, alpha, 0.05, R_i, R_j, d, E_b, nu_b)
    beta, nan = 0.05, float("nan")
    for step in np.full(20, 0.7 * bond.GL4_SPAN):
        k = bond.stiffnesses_after_growth(code, alpha, beta, beta + step, *k, R_i, R_j, d, E_b, nu_b, nan, nan, nan,
                                          bond.NO_TABLE)
        beta += step
    want = bond.model_stiffnesses(code, alpha, beta, R_i, R_j, d, E_b, nu_b)
    assert np.allclose(k, want, rtol=0, atol=1e-12 * k0), (k, want)
