"""The per-element law kernel of the continuum: Eq. 8 stress, the Griffith bound, growth, closure."""
from dataclasses import replace

import numpy as np
import pytest

from constitutive import damage, law, theory

FAB = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                        stiffness="exact", shear=True)
GP = law.GriffithParams(T=5.0, v_max=300.0, dbeta_max=0.005)


def _call(mat, e, E, dt=1e-7):
    return law.granular_stress(e, E[0], E[1], E[2], dt, mat.beta, mat.voigt, mat.bound, mat.params,
                               mat.cos, mat.sin, mat.weights)


@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_stress_is_eq8_tensor_times_strain(stiffness):
    """The law's cached Voigt sum equals the Eq. 8 tensor assembled by the theory (einsum over
    bins), for both stiffness models.  (The Griffith bound: tests/test_stiffness_option.py.)"""
    pat = damage.case1(0.05, 0.4, 30.0)
    fab = replace(FAB, stiffness=stiffness)
    mat = law.GranularLaw(fab, 3, pat, n_theta=36)
    C = theory.voigt(theory.moduli_tensor(fab, pat.bins(36)[1]))
    rng = np.random.default_rng(1)
    for _ in range(5):
        E = rng.normal(scale=1e-4, size=3)
        S = np.array(_call(mat, 1, E)[:3])
        np.testing.assert_allclose(S, C @ E, rtol=0, atol=1e-12 * abs(C).max() * abs(E).max())
    C0 = theory.voigt(theory.moduli_tensor(fab, np.zeros(36)))
    np.testing.assert_allclose(mat.voigt_max, C0, rtol=0, atol=1e-12 * abs(C0).max())


def test_tension_grows_cracks_normal_to_load_and_dissipates():
    """Uniaxial vertical stretch beyond the threshold damages the near-vertical bonds first;
    the released energy equals the drop of strain energy at fixed strain, with the moduli of the
    theory's Eq. 8 tensor before and after (not the law's own cache)."""
    mat = law.GranularLaw(FAB, 1, damage.isotropic(0.05), n_theta=36, griffith=GP)
    eps = np.sqrt(1.5 / mat.voigt[0, 6])        # f = 1.5 in the vertical bins (shear free there)
    E = np.array([0.0, eps, 0.0])
    C0 = law.voigt_array(mat)[0].copy()
    beta0 = mat.beta[0].copy()
    S0 = C0 @ E
    s11, s22, s12, wf = _call(mat, 0, E, dt=2e-7)
    C1 = law.voigt_array(mat)[0]
    assert wf > 0.0
    Ct0 = theory.voigt(theory.moduli_tensor(FAB, beta0))
    Ct1 = theory.voigt(theory.moduli_tensor(FAB, mat.beta[0]))
    assert wf == pytest.approx(0.5 * E @ (Ct0 - Ct1) @ E, rel=1e-9)
    assert s22 < S0[1] and C1[1, 1] < C0[1, 1]
    grown = mat.beta[0] - beta0
    vertical = np.abs(np.abs(mat.theta) - np.pi / 2) < 0.2
    horizontal = np.abs(mat.theta) < 0.2
    assert grown[vertical].min() > 0.0 and np.all(grown[horizontal] == 0.0)
    assert abs(abs(law.damage_direction(mat)[0]) - np.pi / 2) < 1e-9   # symmetric growth about vertical
    assert law.damage_scalar(mat)[0] > 0.1


def test_below_threshold_nothing_changes():
    mat = law.GranularLaw(FAB, 1, damage.isotropic(0.05), n_theta=36, griffith=GP)
    before = mat.beta.copy()
    *_, wf = _call(mat, 0, np.array([1e-6, 1e-6, 0.0]))
    assert wf == 0.0 and np.array_equal(before, mat.beta)


def test_crack_closure_option():
    """With closure, a damaged element in compression has the intact normal stiffness; without, the damaged one."""
    pat = damage.isotropic(0.3)
    fab = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5, stiffness="exact")
    shut = law.GranularLaw(fab, 1, pat, crack_closure=True)
    open_ = law.GranularLaw(fab, 1, pat, crack_closure=False)
    Ec = np.array([-1e-4, -1e-4, 0.0])
    intact = law.voigt_array(law.GranularLaw(fab, 1, damage.isotropic(0.0)))[0] @ Ec
    tol = 1e-12 * abs(intact).max()
    np.testing.assert_allclose(_call(shut, 0, Ec)[:3], intact, rtol=0, atol=tol)
    C_open = theory.voigt(theory.moduli_tensor(fab, pat.bins(36)[1]))      # the damaged Eq. 8 moduli
    np.testing.assert_allclose(_call(open_, 0, Ec)[:3], C_open @ Ec, rtol=0, atol=tol)
    # in tension closure changes nothing
    Et = -Ec
    np.testing.assert_allclose(_call(shut, 0, Et)[:3], _call(open_, 0, Et)[:3], rtol=0, atol=tol)


def test_many_elements_kernel_matches_single():
    mat = law.GranularLaw(FAB, 50, damage.case1(0.05, 0.4, 0.0), griffith=GP)
    rng = np.random.default_rng(3)
    E = np.ascontiguousarray(rng.normal(scale=3e-4, size=(50, 3)))
    ref = law.GranularLaw(FAB, 50, damage.case1(0.05, 0.4, 0.0), griffith=GP)
    S = np.zeros((50, 3))
    wsum = law.granular_stress_many(E, 1e-7, mat.beta, mat.voigt, mat.bound, mat.params, mat.cos, mat.sin,
                                    mat.weights, S)
    single = np.array([_call(ref, e, E[e]) for e in range(50)])
    np.testing.assert_allclose(S, single[:, :3], rtol=1e-12, atol=1e-3)
    assert wsum == pytest.approx(single[:, 3].sum(), rel=1e-12)
    np.testing.assert_array_equal(mat.beta, ref.beta)


def test_damage_direction_is_the_principal_axis():
    """Case 1 with phi: most damaged bonds at theta = -phi; several severed bins do not bias it."""
    for phi in (0.0, 30.0, -50.0):
        mat = law.GranularLaw(FAB, 1, damage.case1(0.05, 0.4, phi))
        assert law.damage_direction(mat)[0] == pytest.approx(np.deg2rad(-phi), abs=1e-9)
    mat = law.GranularLaw(FAB, 1, damage.case2(0.05, 0.5, 30.0))        # bins within +-30 deg severed
    assert law.damage_direction(mat)[0] == pytest.approx(0.0, abs=1e-9)
    D11, D22, D12 = law.damage_tensor(mat)
    assert D11[0] + D22[0] == pytest.approx(law.damage_scalar(mat)[0], rel=1e-12)


@pytest.mark.parametrize("conc", [1.0, 1.6])
@pytest.mark.parametrize("E_dir", [(1.0, -0.2, 0.0), (0.2, 1.0, 0.6), (0.3, 0.3, -1.0)])
def test_bins_that_grow_are_eq2s_critical_cone(E_dir, conc):
    """The cone of orientations that crack follows the stress: for a strain state (the given
    direction, scaled so that the largest Eq. 2 ratio is 2.5), the bins whose bonds' ratio
    exceeds 1 (computed here the long way, from the bin bond's forces c k u through the
    ligament's mean stresses and `griffith.griffith_ratio`, u = d times the bin's stretch and
    shear strain, c the force concentration) are exactly the bins whose beta grows in one law
    update, and a bin below the threshold does not change."""
    from constitutive import bond, griffith
    mat = law.GranularLaw(FAB, 1, damage.isotropic(0.05), n_theta=36, griffith=replace(GP, concentration=conc))
    beta0 = mat.beta[0].copy()
    d, R = FAB.centre_distance, FAB.R
    kn, ks, _ = bond.pair_stiffnesses_array(FAB.alpha, beta0, R, R, d, FAB.E_b, FAB.nu_b, "exact")
    t = damage.bin_centres(36)
    c, s = np.cos(t), np.sin(t)

    def ratios(E):
        e_n = c * c * E[0] + s * s * E[1] + c * s * E[2]
        gam = -c * s * E[0] + c * s * E[1] + 0.5 * (c * c - s * s) * E[2]
        return np.array([griffith.griffith_ratio(*griffith.ligament_stresses(conc * kn[k] * d * e_n[k],
                                                                             conc * ks[k] * d * gam[k],
                                                                             FAB.alpha, beta0[k], R),
                                                 beta0[k] * R, FAB.E_b, FAB.nu_b, GP.T) for k in range(36)])

    E = np.array(E_dir) * 1e-4
    E *= np.sqrt(2.5 / ratios(E).max())          # Eq. 2's ratio is quadratic in the strain
    critical = ratios(E) > 1.0
    assert 0 < critical.sum() < 36                 # a cone, not all or nothing
    _call(mat, 0, E, dt=1e-8)
    grown = mat.beta[0] > beta0
    np.testing.assert_array_equal(grown, critical)
    np.testing.assert_array_equal(mat.beta[0][~critical], beta0[~critical])


def test_clear_cache_deletes_the_packages_kernels_only(tmp_path):
    """`python -m constitutive clear-cache`'s file set: the packages' .nbi/.nbc files and, under
    NUMBA_CACHE_DIR, those named after the packages' modules; nothing else."""
    from constitutive import numba_cache
    for pkg in numba_cache.PACKAGES:
        (tmp_path / pkg / "__pycache__").mkdir(parents=True)
        (tmp_path / pkg / "kernels.py").write_text("")
        (tmp_path / pkg / "__pycache__" / "kernels.run-1.py311.nbi").write_text("")
        (tmp_path / pkg / "__pycache__" / "kernels.cpython-311.pyc").write_text("")
    cache = tmp_path / "cache"
    (cache / "x").mkdir(parents=True)
    (cache / "x" / "kernels.run-1.py311.1.nbc").write_text("")
    (cache / "x" / "other.f-1.py311.nbi").write_text("")
    assert numba_cache.clear(tmp_path, cache) == 4
    left = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    assert left == ["kernels.cpython-311.pyc"] * 3 + ["kernels.py"] * 3 + ["other.f-1.py311.nbi"]


def test_each_element_can_carry_its_own_force_concentration():
    """`GranularLaw.set_concentration`: Eq. 2's ratio is quadratic in the bond force, so an element
    whose force concentration is c has its Griffith bound (the worst bin's ratio) c^2 times that
    of c = 1 and first cracks at 1/c of the strain; under a strain between two elements'
    thresholds only the more concentrated one grows, and an element given c on its own grows
    exactly as a law whose every element has c (`GriffithParams.concentration`)."""
    cs = np.array([1.0, 1.5, 2.0])
    mat = law.GranularLaw(FAB, 3, damage.isotropic(0.05), n_theta=36, griffith=GP)
    mat.set_concentration(cs)
    np.testing.assert_allclose(mat.voigt[:, 6] / mat.voigt[0, 6], cs ** 2, rtol=1e-12)
    eps1 = 1.0 / np.sqrt(mat.voigt[0, 6])                 # c = 1's first-crack strain in pure stretch
    E = np.array([0.0, 0.8 * eps1, 0.0])                   # past c = 1.5's threshold (eps1 / 1.5), below c = 1's
    beta0 = mat.beta.copy()
    for e in range(3):
        _call(mat, e, E, dt=1e-8)
    grew = (mat.beta > beta0).any(axis=1)
    assert list(grew) == [False, True, True]
    uniform = law.GranularLaw(FAB, 1, damage.isotropic(0.05), n_theta=36, griffith=replace(GP, concentration=2.0))
    _call(uniform, 0, E, dt=1e-8)
    assert np.array_equal(uniform.beta[0], mat.beta[2])
    for bad in (np.ones(2), np.array([1.0, np.nan, 1.0]), np.array([1.0, 0.5, 1.0]), np.array([1.0, 101.0, 1.0])):
        with pytest.raises(ValueError, match="force concentrations must be 3 numbers"):
            mat.set_concentration(bad)
