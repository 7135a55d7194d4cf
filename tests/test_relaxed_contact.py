"""Relaxed moduli under the contact closure (constitutive.law.contact_stress with P_MODULI
relaxed): the cemented bins' bonds carry the relaxed tensors' moduli, the severed compressed
bins the contacts' affine bin sum, the release is the relaxed bonds' drop, and the time step
bounds the affine intact moduli."""
import numpy as np
import pytest

from constitutive import damage, law, theory
from constitutive.bond import pair_stiffnesses_array
from constitutive.nonaffine import NonAffineTensors
from continuum.materials import Granular

FAB = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                        stiffness="exact", shear=True)
N = 36
CONTACT = law.ContactParams(2.0e9, 1.0e9, 0.5, 0.7)
STRAIN = 1e-4


def eq8_tensors(scale):
    """Tensors of the fabric's own affine bin deformations times scale (one basis bond, the
    fabric's): the relaxed law is then scale x Eq. 8 on every damage pattern (scale 1: Eq. 8
    itself, tests/test_relaxed_law.py), a network that much softer than the affine one."""
    c, s = np.cos(damage.bin_centres(N)), np.sin(damage.bin_centres(N))
    A = np.stack([c * c, s * s, c * s], -1)
    B = np.stack([-c * s, c * s, 0.5 * (c * c - s * s)], -1)
    d = FAB.centre_distance
    kn0, ks0, _ = pair_stiffnesses_array(FAB.alpha, 0.0, FAB.R, FAB.R, d, FAB.E_b, FAB.nu_b, FAB.stiffness)
    g = scale * FAB.bond_density * d * d * FAB.bin_weights(N)
    T = np.zeros((1, N, 1, 3, 3, 3))
    T[0, :, 0, 0] = (g * kn0)[:, None, None] * A[:, :, None] * A[:, None, :]
    T[0, :, 0, 1] = (g * ks0)[:, None, None] * B[:, :, None] * B[:, None, :]
    return NonAffineTensors(T, np.zeros((1, N)), FAB.alpha, np.array([FAB.delta]), FAB.stiffness, 0)


def _law(beta, scale=None, griffith=None):
    relaxed = None if scale is None else eq8_tensors(scale)
    return law.GranularLaw(FAB, 1, np.asarray(beta, dtype=float).reshape(1, N), n_theta=N, griffith=griffith,
                           crack_closure=True, relaxed=relaxed, contact=CONTACT)


def _stress(gl, E):
    return np.array(law.contact_stress(0, *E, gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos, gl.sin, gl.weights))


def _mixed_beta():
    """Every third bin severed, the others cracked to 0.1 .. 0.4: some bins carry bonds, some contacts."""
    beta = np.linspace(0.1, 0.4, N)
    beta[::3] = FAB.alpha
    return beta


def test_relaxed_contact_with_eq8_tensors_is_the_affine_contact_law():
    """With tensors that reproduce Eq. 8 the relaxed path (bonds by the cached moduli, contacts
    by their bin sum) gives the affine contact law's stress on a mixed pattern, through a
    loading that compresses, slips the contacts past their cap and unloads them."""
    beta = _mixed_beta()
    aff, rel = _law(beta), _law(beta, scale=1.0)
    path = [(-1e-4, -3e-4, 2e-4), (-1e-4, -3e-4, 8e-4), (-1e-4, -3e-4, 3e-4), (2e-4, -1e-4, 0.0)]
    for E in path:
        Sa, Sr = _stress(aff, E), _stress(rel, E)
        np.testing.assert_allclose(Sr, Sa, rtol=1e-10, atol=1e-10 * np.abs(Sa).max())
    np.testing.assert_allclose(rel.kbins[0, -N:], aff.kbins[0, -N:], rtol=1e-12, atol=1e-18)   # the same slips


def test_cemented_bins_carry_the_relaxed_moduli_and_severed_ones_the_contacts():
    """Tensors at half Eq. 8: with no bin severed the stress is half the Eq. 8 moduli's, in
    compression as in tension (the DEM's bond has no closure); with every bin severed it is the
    contact network's analytic uniaxial-strain stress, which the tensors do not enter:
    S22 = -n_b d^2 phi (k_c <sin^4> + k_t <sin^2 cos^2>) e, <sin^4> = 3/8, <sin^2 cos^2> = 1/8,
    with a friction that never caps."""
    pat = np.full(N, 0.2)
    C8 = theory.voigt(theory.moduli_tensor(FAB, pat))
    gl = _law(pat, scale=0.5)
    for E in ((-STRAIN, -0.5 * STRAIN, 0.3 * STRAIN), (STRAIN, 0.2 * STRAIN, -0.1 * STRAIN)):
        np.testing.assert_allclose(_stress(gl, E), 0.5 * C8 @ np.array(E), rtol=1e-10)
    ct = law.ContactParams(CONTACT.kn, CONTACT.kt, 1e6, CONTACT.touching_fraction)     # no cap
    sev = law.GranularLaw(FAB, 1, np.full((1, N), FAB.alpha), n_theta=N, crack_closure=True,
                          relaxed=eq8_tensors(0.5), contact=ct)
    S = _stress(sev, (0.0, -STRAIN, 0.0))
    scale = FAB.bond_density * FAB.centre_distance ** 2 * ct.touching_fraction * STRAIN
    np.testing.assert_allclose(S[1], -scale * (3 / 8 * ct.kn + ct.kt / 8), rtol=1e-12)
    np.testing.assert_allclose(S[0], -scale * (ct.kn - ct.kt) / 8, rtol=1e-12)


def test_release_is_the_relaxed_bonds_drop():
    """A compressed, sheared element whose bins crack and sever: the released energy is the drop of
    the relaxed bonds' energy, here half Eq. 8's: (E.C8(beta_before).E - E.C8(beta_after).E) / 4."""
    g = law.GriffithParams(T=0.05, v_max=1e4, dbeta_max=0.07)
    gl = _law(np.full(N, 0.05), scale=0.5, griffith=g)
    E = np.array([-2e-3, -2e-3, 4e-3])
    before = theory.voigt(theory.moduli_tensor(FAB, gl.beta[0].copy()))
    S11, S22, S12, released, surface = law.granular_stress_bins(0, *E, *E, 1e-3, gl.beta, gl.voigt, gl.kbins,
                                                                gl.params, gl.cos, gl.sin, gl.weights)
    assert np.any(gl.beta[0] >= FAB.alpha)
    after = theory.voigt(theory.moduli_tensor(FAB, gl.beta[0]))
    assert released == pytest.approx(0.25 * E @ (before - after) @ E, rel=1e-9)
    assert released > 0.0


def test_time_step_bounds_the_affine_intact_moduli_under_the_contact_closure():
    """A contact is no stiffer than its bin's intact bond, so relaxed bonds plus affine contacts
    stay below the affine intact moduli; the time step takes them (without contacts, the relaxed
    intact tangent, which is half of them here)."""
    C0 = theory.voigt(theory.moduli_tensor(FAB, np.zeros(N)))
    with_contact = Granular(_law(np.zeros(N), scale=0.5), 2000.0)
    np.testing.assert_allclose(with_contact.voigt_max(), C0, rtol=1e-10, atol=1e-12 * C0.max())
    alone = Granular(law.GranularLaw(FAB, 1, np.zeros((1, N)), n_theta=N, relaxed=eq8_tensors(0.5)), 2000.0)
    np.testing.assert_allclose(alone.voigt_max(), 0.5 * C0, rtol=1e-10, atol=1e-12 * C0.max())


def test_the_intact_closure_is_still_refused_with_relaxed_moduli():
    with pytest.raises(ValueError, match="intact crack closure cannot be combined with relaxed moduli"):
        law.GranularLaw(FAB, 1, np.zeros((1, N)), n_theta=N, crack_closure=True, relaxed=eq8_tensors(1.0))


def test_a_case_takes_relaxed_moduli_with_the_contact_closure_and_refuses_the_intact_one():
    """[material] stiffness_model = "relaxed" with crack_closure = true: accepted with a
    [material.contact] table, refused without one (the intact closure), naming the key."""
    from pathlib import Path

    from continuum import case
    from continuum.case import CaseError
    d = Path(__file__).resolve().parents[1] / "cases" / "plane_wave_relaxed"
    c = case.load(d, ["material.crack_closure=true", "material.contact={kn=1e8, kt=5e7, friction=0.5}"])
    assert c["material"]["crack_closure"] and c["material"]["contact"]["kn"] == 1e8
    with pytest.raises(CaseError, match=r"case\.toml: \[material\] key 'crack_closure': with stiffness_model = "
                                        r"\"relaxed\" expected false or the contact closure"):
        case.load(d, ["material.crack_closure=true"])
