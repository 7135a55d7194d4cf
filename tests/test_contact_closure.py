"""The contact closure (constitutive.law.ContactParams): what a severed compressed bin carries, the
refusals, and the continuum's compression test softening with it."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from constitutive import damage, law, theory
from continuum import case
from continuum.case import CaseError

FAB = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                        stiffness="exact", shear=True)
STRAIN = 1e-4


def _law(beta, contact, n_theta=36):
    return law.GranularLaw(FAB, 1, np.full((1, n_theta), beta), n_theta=n_theta, crack_closure=True,
                           contact=contact)


def _stress(gl, E):
    return np.array(law.contact_stress(0, E[0], E[1], E[2], gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos, gl.sin,
                                       gl.weights))


@pytest.mark.parametrize("n_theta", [18, 36])
def test_severed_bins_under_uniaxial_compression_are_the_contact_network(n_theta):
    """Every bin severed, isotropic fabric, uniaxial strain E22 = -e: a network of contact springs,
    S22 = -n_b d^2 phi (k_c <sin^4> + k_t <sin^2 cos^2>) e with <sin^4> = 3/8, <sin^2 cos^2> = 1/8
    over equally spaced bins, S11 = -n_b d^2 phi (k_c - k_t) e / 8; without friction the tangential
    term is gone, with a friction that never caps it is the full spring."""
    kc, kt, phi = 2.0e9, 1.0e9, 0.7
    scale = FAB.bond_density * FAB.centre_distance ** 2 * phi * STRAIN
    E = (0.0, -STRAIN, 0.0)
    for mu, kt_on in ((0.0, 0.0), (1e6, 1.0)):
        S = _stress(_law(FAB.alpha, law.ContactParams(kc, kt, mu, phi), n_theta), E)
        np.testing.assert_allclose(S[1], -scale * (3 / 8 * kc + kt_on * kt / 8), rtol=1e-12)
        np.testing.assert_allclose(S[0], -scale * (kc - kt_on * kt) / 8, rtol=1e-12)
        assert abs(S[2]) < 1e-12 * abs(S[1])


def test_coulomb_cap_limits_each_bins_shear_force():
    """With a small friction every severed bin's shear force is mu times its normal force: under
    uniaxial strain the bin at theta has F_n = -k_c sin^2 e, |F_s| = mu k_c sin^2 e, so
    S22 = -n_b d^2 phi k_c e (<sin^4> + mu <sin^3 |cos|>) (the shear acts against the shortening)."""
    kc, kt, phi, mu = 2.0e9, 1.0e9, 0.8, 0.01     # mu kc sin^2 < kt |sin cos| in every bin
    gl = _law(FAB.alpha, law.ContactParams(kc, kt, mu, phi))
    S = _stress(gl, (0.0, -STRAIN, 0.0))
    s, c, w = gl.sin, gl.cos, gl.weights
    expected = -FAB.bond_density * FAB.centre_distance ** 2 * phi * kc * STRAIN * np.sum(
        w * (s ** 4 + mu * np.abs(s) ** 3 * np.abs(c)))
    np.testing.assert_allclose(S[1], expected, rtol=1e-12)


def test_severed_bins_in_tension_carry_nothing_and_cemented_bins_carry_their_bond():
    """A severed bin in tension carries nothing (the grains part); a cracked bin whose cement still
    holds carries its bond's k_n(beta) in compression too (the DEM's bond: no closure), so the
    contact law equals the open law's Eq. 8 moduli there, unlike the intact closure."""
    ct = law.ContactParams(2.0e9, 1.0e9, 0.5, 0.7)
    assert np.all(_stress(_law(FAB.alpha, ct), (STRAIN, STRAIN, 0.0)) == 0.0)
    pat = damage.isotropic(0.3)
    Ec = np.array([-STRAIN, -0.5 * STRAIN, 0.2 * STRAIN])
    contact = law.GranularLaw(FAB, 1, pat, crack_closure=True, contact=ct)
    C_open = theory.voigt(theory.moduli_tensor(FAB, pat.bins(36)[1]))
    np.testing.assert_allclose(_stress(contact, Ec), C_open @ Ec, rtol=1e-10)
    intact = law.GranularLaw(FAB, 1, pat, crack_closure=True)
    S_intact = law.closure_stress(0, *Ec, intact.beta, intact.kbins, intact.params, intact.cos, intact.sin,
                                  intact.weights)
    assert abs(S_intact[1]) > 1.5 * abs(_stress(contact, Ec)[1])


def test_released_energy_is_the_bond_springs_drop():
    """A compressed, sheared element whose bins sever: the law's released energy is the drop of
    the bonds' own energy (the open law's moduli), not the net of the contacts that then form."""
    g = law.GriffithParams(T=0.05, v_max=1e4, dbeta_max=0.07)     # sub-steps that pass alpha: severed exactly
    ct = law.ContactParams(2.0e9, 1.0e9, 0.5, 0.7)
    gl = law.GranularLaw(FAB, 1, damage.isotropic(0.05), griffith=g, crack_closure=True, contact=ct)
    E = (-2e-3, -2e-3, 4e-3)
    bond_before = law.strain_energy(gl.voigt, 0, *E)
    S11, S22, S12, released, surface = law.granular_stress_bins(0, *E, *E, 1e-3, gl.beta, gl.voigt, gl.kbins,
                                                                gl.params, gl.cos, gl.sin, gl.weights)
    assert np.any(gl.beta[0] >= FAB.alpha)                   # some bins severed
    assert released == pytest.approx(bond_before - law.strain_energy(gl.voigt, 0, *E), rel=1e-12)
    assert released > surface > 0.0
    np.testing.assert_allclose((S11, S22, S12), _stress(gl, E), rtol=1e-12)


def test_refused_contacts():
    with pytest.raises(ValueError, match="needs crack_closure on"):
        law.GranularLaw(FAB, 1, damage.isotropic(0.05), contact=law.ContactParams(1e9, 1e8, 0.5))
    with pytest.raises(ValueError, match="must not exceed the intact bond"):
        _law(0.05, law.ContactParams(1e12, 1e8, 0.5))
    for bad in (dict(kn=-1.0), dict(friction=float("nan")), dict(touching_fraction=1.5)):
        with pytest.raises(ValueError, match="contact."):
            law.ContactParams(**{**dict(kn=1e9, kt=1e8, friction=0.5), **bad})


CASE = Path(__file__).resolve().parents[1] / "cases" / "brazilian_disk"


@pytest.mark.parametrize("overrides,match", [
    (["material.crack_closure=false", "material.contact={kn=1e9, kt=1e8, friction=0.5}"],
     r"\[material.contact\]: a contact closure needs crack_closure = true"),
    (["material.contact={kn=1e9, friction=0.5}"], r"\[material.contact\].*'kt'"),
    (["material.contact={kn=1e9, kt=1e8, friction=0.5, touching_fraction=2.0}"], r"touching_fraction"),
])
def test_case_contact_table_is_checked(overrides, match):
    with pytest.raises(CaseError, match=match) as exc:
        case.load(CASE, overrides)
    assert "case.toml" in str(exc.value)


def test_a_contact_stiffer_than_the_bond_is_refused_by_the_cli(tmp_path):
    p = subprocess.run([sys.executable, "-m", "continuum", "run", str(CASE), "--out", str(tmp_path), "--set",
                        "material.contact={kn=1e13, kt=1e8, friction=0.5}"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert "case.toml: [material] contact:" in p.stderr and "must not exceed the intact bond" in p.stderr


def _bin_strain_voigt(theta, en, gam):
    """The Voigt strain (E11, E22, G12) whose normal strain along tau = (cos, sin) theta is en and
    whose shear n.E.tau (n = (-sin, cos)) is gam: E = en tau tau + gam (n tau + tau n)."""
    t = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-t[1], t[0]])
    E = en * np.outer(t, t) + gam * (np.outer(n, t) + np.outer(t, n))
    return E[0, 0], E[1, 1], 2.0 * E[0, 1]


def test_the_contact_remembers_its_slip_and_forgets_it_when_it_opens():
    """One severed bin (all the fabric's weight in it): sheared past the Coulomb cap it slips, so a
    smaller shear at the same compression unloads the tangential spring from the cap (F_s = cap -
    k_t d delta, where a memoryless cap would stay at the cap); opened in tension it carries
    nothing and forgets its slip, and closed again its tangential force starts from zero."""
    from dataclasses import replace as _replace
    k0, kc, kt, mu, phi = 9, 2.0e9, 1.0e9, 0.5, 1.0
    fab = _replace(FAB, weights=tuple(1.0 if k == k0 else 0.0 for k in range(36)))
    gl = law.GranularLaw(fab, 1, np.full((1, 36), FAB.alpha), crack_closure=True,
                         contact=law.ContactParams(kc, kt, mu, phi))
    theta = gl.theta[k0]
    t, nrm = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
    scale = FAB.bond_density * FAB.centre_distance ** 2

    def forces(en, gam):
        S = _stress(gl, _bin_strain_voigt(theta, en, gam)) / scale
        M = np.array([[S[0], S[2]], [S[2], S[1]]])
        return t @ M @ t, 2.0 * nrm @ M @ t          # F_n and F_s per unit d (n.S.tau = F_s / 2)
    en = -1e-4
    cap = mu * kc * abs(en)
    fn, fs = forces(en, 4e-4)                         # kt gam = 4 cap: slips
    assert fn == pytest.approx(kc * en, rel=1e-12) and fs == pytest.approx(cap, rel=1e-12)
    delta = 0.5 * cap / kt
    assert forces(en, 4e-4 - delta)[1] == pytest.approx(cap - kt * delta, rel=1e-12)
    assert forces(en, 4e-4 - delta)[1] == pytest.approx(cap - kt * delta, rel=1e-12)   # idempotent
    assert forces(-en, 1e-4) == pytest.approx((0.0, 0.0), abs=1e-9 * cap)         # open: nothing
    assert forces(en, 1e-4 + 0.1 * cap / kt)[1] == pytest.approx(0.1 * cap, rel=1e-10)


def _energy(gl, E):
    return law.contact_energy(0, E[0], E[1], E[2], gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos, gl.sin, gl.weights)


def test_a_slipped_contact_stores_its_springs_energy_not_the_secant_one():
    """One severed bin sheared past its Coulomb cap: its stored energy is k_c eps_n^2 / 2 + cap^2 /
    (2 k_t), the springs' own, where the secant S:E/2 of its stress would count cap gamma / 2."""
    from dataclasses import replace as _replace
    k0, kc, kt, mu = 9, 2.0e9, 1.0e9, 0.5
    fab = _replace(FAB, weights=tuple(1.0 if k == k0 else 0.0 for k in range(36)))
    gl = law.GranularLaw(fab, 1, np.full((1, 36), FAB.alpha), crack_closure=True,
                         contact=law.ContactParams(kc, kt, mu, 1.0))
    scale = FAB.bond_density * FAB.centre_distance ** 2
    en, gam = -1e-4, 4e-4
    E = _bin_strain_voigt(gl.theta[k0], en, gam)
    S = _stress(gl, E)                                    # slips: the tangential force sits on the cap
    cap = mu * kc * abs(en)
    assert _energy(gl, E) / scale == pytest.approx(0.5 * kc * en ** 2 + 0.5 * cap ** 2 / kt, rel=1e-10)
    secant = 0.5 * (S[0] * E[0] + S[1] * E[1] + S[2] * E[2]) / scale
    assert secant == pytest.approx(0.5 * kc * en ** 2 + 0.5 * cap * gam, rel=1e-10)
    assert _energy(gl, _bin_strain_voigt(gl.theta[k0], -en, gam)) == 0.0          # opened: nothing stored


def test_work_round_a_closed_path_is_the_friction_the_contacts_dissipate():
    """Every bin severed, a closed strain path in compression with shear: the work of the stress
    round it is the change of the springs' energy (zero: back where it started, with the slips it
    took) plus the friction work, the Coulomb force times each bin's slip summed step by step;
    with the secant energy in its place the books would not close."""
    gl = _law(FAB.alpha, law.ContactParams(2.0e9, 1.0e9, 0.5, 1.0))
    n = gl.cos.shape[0]
    at = 2 * n                                            # the slip block (law.contact_tail)
    scale = FAB.bond_density * FAB.centre_distance ** 2
    t = np.linspace(0.0, 2.0 * np.pi, 4001)
    path = np.column_stack([-3e-4 + 1e-4 * np.sin(t), -2e-4 + 1e-4 * np.sin(t + 1.0), 2e-4 * np.sin(2.0 * t)])
    S_prev, work, friction = _stress(gl, path[0]), 0.0, 0.0
    w0, secant0 = _energy(gl, path[0]), 0.5 * (S_prev @ path[0])
    for a, b in zip(path[:-1], path[1:]):
        slip0 = gl.kbins[0, at:at + n].copy()
        S = _stress(gl, b)
        work += 0.5 * (S_prev + S) @ (b - a)
        _, _, _, _, en, gam = law.bin_strain(gl.cos, gl.sin, b[0], b[1], b[2])
        ft = gl.params[law.P_KT] * (gam - gl.kbins[0, at:at + n])       # the tangential force after the step
        friction += scale * float(np.sum(gl.weights * ft * (gl.kbins[0, at:at + n] - slip0)))
        S_prev = S
    stored = _energy(gl, path[-1]) - w0
    assert friction > 0.1 * abs(work)                     # the path slips
    assert work == pytest.approx(stored + friction, rel=2e-3)
    # the law's own account of it (no switch-on: every bin was severed from the start)
    assert law.contact_books_total(np.ones(1), gl.kbins) == pytest.approx((friction, 0.0), rel=1e-12, abs=1e-300)
    secant = 0.5 * (S_prev @ path[-1]) - secant0
    assert abs(work - (secant + friction)) > 10 * abs(work - (stored + friction))


def test_the_contact_switches_on_at_severance_and_a_compressed_bin_gains_energy():
    """As in the DEM (a pair joined by an intact bond interacts only through it), a cemented bin
    carries its cracked bond alone, in compression too; cut through at held compression, its
    contact switches on, and as the contact is stiffer than the last of the bond the stored
    energy rises: k_n(beta) eps_n^2 / 2 before, phi k_c eps_n^2 / 2 after (per n_b d^2)."""
    from dataclasses import replace as _replace
    k0, kc = 9, 2.0e9
    fab = _replace(FAB, weights=tuple(1.0 if k == k0 else 0.0 for k in range(36)))
    contact = law.ContactParams(kc, 1.0e9, 0.5, 1.0)
    laws = {b: law.GranularLaw(_replace(fab), 1, np.full((1, 36), b), crack_closure=True, contact=contact)
            for b in (0.999 * FAB.alpha, FAB.alpha)}
    nearly, severed = laws[0.999 * FAB.alpha], laws[FAB.alpha]
    en = -1e-4
    E = _bin_strain_voigt(severed.theta[k0], en, 0.0)
    scale = FAB.bond_density * FAB.centre_distance ** 2
    kn = nearly.kbins[0, k0]
    assert kn < kc
    _stress(nearly, E), _stress(severed, E)
    assert _energy(nearly, E) / scale == pytest.approx(0.5 * kn * en ** 2, rel=1e-9)
    assert _energy(severed, E) / scale == pytest.approx(0.5 * kc * en ** 2, rel=1e-9)


def test_the_switch_on_gain_is_booked_once_on_the_update_that_severs():
    """One bin held in compression while its crack reaches alpha: the update that finds it cut
    through books the contact's energy phi k_c eps_n^2 / 2 (per n_b d^2) as the switch-on gain;
    the stored energy jumps by that less what the bond held (its release).  Further updates at the
    same strain, an opening and a closing again book nothing more: a contact that closes starts
    from eps_n = 0, and a bin severed from the start never switches on."""
    from dataclasses import replace as _replace
    k0, kc, en = 9, 2.0e9, -1e-4
    fab = _replace(FAB, weights=tuple(1.0 if k == k0 else 0.0 for k in range(36)))
    gl = law.GranularLaw(fab, 1, np.full((1, 36), 0.999 * FAB.alpha), crack_closure=True,
                         contact=law.ContactParams(kc, 1.0e9, 0.5, 1.0))
    scale = FAB.bond_density * FAB.centre_distance ** 2
    E = _bin_strain_voigt(gl.theta[k0], en, 0.0)
    books = lambda: law.contact_books_total(np.ones(1), gl.kbins)      # noqa: E731
    _stress(gl, E)
    before = _energy(gl, E)
    assert books() == (0.0, 0.0) and before > 0.0                        # the cracked bond carries it
    gl.beta[0, k0] = FAB.alpha                                            # the crack reaches the cement's edge
    law.refresh_element(0, gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos, gl.sin, gl.weights)
    _stress(gl, E)
    gain = 0.5 * kc * en ** 2 * scale
    assert books() == pytest.approx((0.0, gain), rel=1e-12)
    assert _energy(gl, E) - before == pytest.approx(gain - before, rel=1e-9)   # the bond's energy went as release
    _stress(gl, E)
    _stress(gl, _bin_strain_voigt(gl.theta[k0], -en, 0.0))               # opens
    _stress(gl, E)                                                        # and closes again
    assert books() == pytest.approx((0.0, gain), rel=1e-12)
    severed = _law(FAB.alpha, law.ContactParams(kc, 1.0e9, 0.5, 1.0))
    _stress(severed, (-1e-4, -1e-4, 0.0))
    assert law.contact_books_total(np.ones(1), severed.kbins) == (0.0, 0.0)
