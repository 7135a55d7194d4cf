"""The paper's angular integrals, Tables 1-2, the Eq. 8 moduli tensor and the bond density."""
import math

import numpy as np
import pytest
from scipy import integrate

from constitutive import damage, tables, theory

ROWS = tables.paper_rows()


@pytest.mark.parametrize("row", ROWS, ids=[f"T{r['table']}-{r['wave']}-{r['beta0']}-{r['beta1']}-{r['phi_deg']}" for r in ROWS])
def test_all_42_angular_integrals(row):
    """Quadrature, the closed forms ((a7) corrected) and the 720-bin sum all give the paper's 4 decimals."""
    pat = tables.row_pattern(row)
    q = theory.angular_integral(pat, row["wave"], 0.5)
    c = theory.angular_integral_closed(pat, row["wave"], 0.5)
    b = theory.angular_integral_bins(pat.bins(720)[1], row["wave"], 0.5)
    assert round(q, 4) == pytest.approx(row["angular_integral"], abs=1e-12)
    assert c == pytest.approx(q, abs=1e-12)
    assert round(b, 4) == pytest.approx(row["angular_integral"], abs=1e-12)


def test_a7_as_printed_is_wrong_and_corrected_form_right():
    """The printed (a7) (+ signs) misses Table 2; the corrected one reproduces it (e.g. 0.2495)."""
    a, b0, b1, phi = 0.5, 0.05, 0.40, np.deg2rad(45)
    printed = (a - b0) * 3 * np.pi / 16 + (b1 - b0) * (3 * phi / 8 + np.sin(2 * phi) / 4 + np.sin(4 * phi) / 32)
    assert abs(printed - 0.2495) > 0.1
    assert round(theory.angular_integral_a7(a, b0, b1, phi), 4) == 0.2495


@pytest.mark.parametrize("pattern", [damage.case1(0.05, 0.4, 30.0), damage.case1(0.1, 0.3, 0.0)])
def test_bin_sum_converges_second_order(pattern):
    exact = theory.angular_integral(pattern, "p", 0.5)
    ns = [9, 18, 36, 72, 144]
    err = [abs(theory.angular_integral_bins(pattern.bins(n)[1], "p", 0.5) - exact) for n in ns]
    slope = np.polyfit(np.log(ns), np.log(err), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.15)


def test_asymmetric_pattern_uses_full_range():
    pat = damage.case1(0.05, 0.4, 30.0)
    assert not pat.is_symmetric()
    t = np.linspace(-np.pi / 2, np.pi / 2, 200001)
    f = np.sin(t) ** 4 * (0.5 - pat(t))
    assert theory.angular_integral(pat, "p", 0.5) == pytest.approx(0.5 * np.trapezoid(f, t), rel=1e-8)


def test_form_factors_and_summary():
    """K = speed / sqrt(integral) reproduces the paper's column; the summary its (unevenly rounded) figures."""
    rows = tables.recompute(72)
    for r in rows:
        assert theory.form_factor(r["speed_m_s"], r["angular_integral"]) == pytest.approx(r["form_factor"], abs=0.02)
        assert r["form_factor_recomputed"] == pytest.approx(r["form_factor"], rel=4e-3)
    s = tables.form_factor_summary([r["form_factor"] for r in rows], [r["wave"] for r in rows])
    assert s["p"]["mean"] == pytest.approx(3345.49, abs=0.01) and s["s"]["mean"] == pytest.approx(3403.38, abs=0.01)
    assert s["all"]["mean"] == pytest.approx(3374.43, abs=0.01)
    assert s["p"]["std"] == pytest.approx(195.22, abs=0.01) and s["s"]["std"] == pytest.approx(282.42, abs=0.01)
    assert s["all"]["std"] == pytest.approx(244.49, abs=0.01)
    for k, pct in (("p", 5.83), ("s", 8.30), ("all", 7.24)):
        assert s[k]["percent"] == pytest.approx(pct, abs=0.006)


FAB = dict(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e6)


@pytest.mark.parametrize("shear", [False, True])
@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_moduli_symmetries(shear, stiffness):
    fab = theory.BondFabric(**FAB, stiffness=stiffness, shear=shear)
    M = theory.moduli_tensor(fab, damage.case1(0.05, 0.4, 30.0).bins(36)[1])
    np.testing.assert_allclose(M, M.transpose(2, 3, 0, 1), atol=1e-6 * abs(M).max())   # major
    np.testing.assert_allclose(M, M.transpose(1, 0, 2, 3), atol=1e-6 * abs(M).max())   # minor
    np.testing.assert_allclose(M, M.transpose(0, 1, 3, 2), atol=1e-6 * abs(M).max())


def test_undamaged_isotropic_and_cauchy():
    fab = theory.BondFabric(**FAB)
    M = theory.moduli_tensor(fab, np.zeros(36))
    for psi in (0.3, 1.0):
        np.testing.assert_allclose(theory.rotate_tensor(M, psi), M, atol=1e-10 * abs(M).max())
    assert M[0, 0, 1, 1] == pytest.approx(M[0, 1, 0, 1], rel=1e-12)          # Cauchy relation
    lam, mu = M[0, 0, 1, 1], M[0, 1, 0, 1]
    assert lam / (2 * (lam + mu)) == pytest.approx(0.25, rel=1e-12)         # plane-strain nu = 1/4
    cp, cs = theory.wave_speeds(M, 2000.0)
    assert cp / cs == pytest.approx(np.sqrt(3.0), rel=1e-12)
    # bond shear breaks the Cauchy relation and lowers c_p/c_s (docs/theory.md 2)
    Ms = theory.moduli_tensor(theory.BondFabric(**FAB, shear=True), np.zeros(36))
    assert Ms[0, 1, 0, 1] > Ms[0, 0, 1, 1]
    cp, cs = theory.wave_speeds(Ms, 2000.0)
    assert cp / cs < np.sqrt(3.0)


def test_triangular_lattice_moduli():
    """A triangular lattice (bonds at 0, 60, 120 deg) gives C_2222 = sqrt3/4 (3kn + ks), C_1212 = sqrt3/4 (kn + ks)."""
    kn, ks, dd = 3.0, 1.0, 1.0
    theta = np.deg2rad([0.0, 60.0, 120.0])
    M = theory.affine_moduli_from_bonds(theta, np.full(3, dd), np.full(3, kn), np.full(3, ks), np.sqrt(3) / 2 * dd ** 2)
    assert M[1, 1, 1, 1] == pytest.approx(np.sqrt(3) / 4 * (3 * kn + ks))
    assert M[0, 1, 0, 1] == pytest.approx(np.sqrt(3) / 4 * (kn + ks))


def test_rotating_pattern_rotates_tensor():
    fab = theory.BondFabric(**FAB, shear=True, stiffness="exact")
    pat = damage.case2(0.05, 0.4, 45.0)
    n = 360
    M0 = theory.moduli_tensor(fab, pat.bins(n)[1])
    M1 = theory.moduli_tensor(fab, pat.rotated(30.0).bins(n)[1])   # 30 deg = 30 whole bins
    np.testing.assert_allclose(M1, theory.rotate_tensor(M0, np.deg2rad(30.0)), atol=1e-9 * abs(M0).max())


def test_p_speed_goes_with_sin4_integral():
    """Vertical p-speed^2 is proportional to the (a1) integral for the linear central law, s to (a2),
    with the form factor K = sqrt(2 n_b d^2 k_n(0) / (alpha pi rho)) of docs/theory.md (k_n(0) of
    Eq. 1 by quadrature here), and the undamaged p modulus n_b d^2 k_n(0) <sin^4> = 3/8 n_b d^2 k_n(0)."""
    fab = theory.BondFabric(**FAB)
    rho = 2000.0
    a = 1 + fab.delta
    kn0 = fab.E_b * integrate.quad(lambda p: math.cos(p) / (a - math.cos(p)), 0.0, math.asin(fab.alpha),
                                   epsabs=0, epsrel=1e-13)[0]
    nd2k = fab.bond_density * (2 * fab.R * a) ** 2 * kn0
    K = theory.predicted_form_factor(fab, rho)
    assert K == pytest.approx(math.sqrt(2 * nd2k / (fab.alpha * math.pi * rho)), rel=1e-12)
    assert theory.eq8_effective_length(fab) == pytest.approx(fab.R * a ** 2 * kn0 / (fab.alpha * fab.E_b), rel=1e-12)
    cp0, _ = theory.wave_speeds(theory.moduli_tensor(fab, np.zeros(720)), rho, 90.0)
    assert cp0 == pytest.approx(math.sqrt(3 / 8 * nd2k / rho), rel=1e-9)
    for pat in (damage.case1(0.05, 0.4, 0.0), damage.case2(0.4, 0.05, 30.0), damage.isotropic(0.25)):
        M = theory.moduli_tensor(fab, pat.bins(720)[1])
        cp, cs = theory.wave_speeds(M, rho, 90.0)
        assert cp == pytest.approx(K * np.sqrt(theory.angular_integral(pat, "p")), rel=1e-5)
        assert cs == pytest.approx(K * np.sqrt(theory.angular_integral(pat, "s")), rel=1e-5)
    assert theory.eq8_effective_length(fab) < fab.R * (1.2) ** 2 / 0.2   # Eq. 1 is below its small-alpha limit


def test_pattern_api():
    p1 = damage.case1(beta0=0.05, beta1=0.40, phi_deg=0.0)
    assert p1(np.array([0.0]))[0] == pytest.approx(0.45) and p1(np.array([np.pi / 2]))[0] == pytest.approx(0.05)
    p2 = damage.case2(beta0=0.05, beta1=0.40, phi_deg=45.0)
    assert p2(np.array([0.1, 1.0, np.pi - 0.1]))[[0, 1, 2]].tolist() == [0.4, 0.05, 0.4]
    c, b = p2.bins(4)    # bins (-90,-45), (-45,0), (0,45), (45,90)
    np.testing.assert_allclose(b, [0.05, 0.4, 0.4, 0.05])
    tab = damage.tabulated([0, 90], [0.1, 0.3])
    assert tab(np.array([np.pi / 4]))[0] == pytest.approx(0.2)
    assert damage.from_spec(p2.spec)(np.array([0.3]))[0] == 0.4
    with pytest.raises(ValueError, match="unknown kind"):
        damage.from_spec({"kind": "spiral"})
    assert theory.angular_integral(p1, "s") == pytest.approx(theory.angular_integral(damage.case1(0.05, 0.4, 90.0), "s"))


def _triangular_lattice_bond_count(R, nx=8, ny=6):
    """Disks of radius R touching on a periodic triangular lattice (spacing 2R): count the pairs
    at centre distance 2R (minimum image) and the cell area."""
    a = 2.0 * R
    W, H = nx * a, ny * a * math.sqrt(3) / 2          # ny even: the lattice closes periodically
    pos = np.array([(a * (q + 0.5 * (r % 2)), a * math.sqrt(3) / 2 * r) for r in range(ny) for q in range(nx)])
    d = pos[None, :, :] - pos[:, None, :]
    d[..., 0] -= W * np.round(d[..., 0] / W)
    d[..., 1] -= H * np.round(d[..., 1] / H)
    touching = np.abs(np.hypot(d[..., 0], d[..., 1]) - a) < 1e-9 * a
    return int(np.triu(touching, 1).sum()), W * H, len(pos)


def test_bond_density_on_a_triangular_lattice():
    """n_b = coordination phi / (2 pi R^2) against a count: coordination 6, phi = pi / (2 sqrt 3)."""
    R = 0.7e-3
    n_bonds, area, n = _triangular_lattice_bond_count(R)
    assert n_bonds == 3 * n                            # 6 neighbours, each bond shared by two disks
    phi = n * math.pi * R ** 2 / area
    assert phi == pytest.approx(math.pi / (2 * math.sqrt(3)), rel=1e-12)
    assert theory.bond_density(R, 6.0, math.pi / (2 * math.sqrt(3))) == pytest.approx(n_bonds / area, rel=1e-12)
    assert theory.bond_density(R, 6.0, phi, given=123.0) == 123.0
    with pytest.raises(ValueError, match="coordination and solid_fraction"):
        theory.bond_density(R, 6.0)
