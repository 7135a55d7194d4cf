"""The relaxed (non-affine) moduli selectable in the continuum law ([material] stiffness_model =
"relaxed", relaxed_tensors = FILE): tensors of affine deformations give back Eq. 8 and the
perfect lattice's analytic moduli on damaged patterns; the compiled law equals
NonAffineTensors.moduli; plane waves travel at the file's Christoffel speeds; the shipped case;
bad input is refused naming the key."""
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from constitutive import damage, law, theory
from constitutive.bond import pair_stiffnesses_array
from constitutive.nonaffine import NonAffineTensors, load_tensors, orientation_bins, strain_concentration_tensors
from continuum import bcs, case, materials, mesh, picking, probes, runner, solver
from continuum.case import CaseError
from dem_validation import longwave as lw
from dem_validation.materials import Material
from dem_validation.statics import relax

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "plane_wave_relaxed"
PATTERN = damage.case1(0.05, 0.40, 0.0).rotated(30.0)     # anisotropic, not symmetric about x


def voigt_rank_one(theta):
    """(A, B) per angle: Voigt vectors of tau tau and sym(n tau), tau = (cos, sin): the affine
    bond stretch and shear per unit strain (E11, E22, 2 E12) are d A.e and d B.e."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * c, s * s, c * s], -1), np.stack([-c * s, c * s, 0.5 * (c * c - s * s)], -1)


def fabric(stiffness):
    return theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2, bond_density=4.4e5,
                             stiffness=stiffness, shear=True)


@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_affine_tensors_by_hand_give_eq8_on_a_damaged_pattern(stiffness):
    """Tensors of the affine deformations of a fabric's bins (one basis bond, the fabric's own,
    T = n_b d^2 p_k k(0) A A^T and B B^T by hand) make the relaxed law Eq. 8 itself:
    sum_k s(beta_k) T_k = n_b d^2 sum_k p_k [k_n(beta_k) A A^T + k_s(beta_k) B B^T]
    = theory.moduli_tensor on a damaged pattern, for every element of the compiled law."""
    fab = fabric(stiffness)
    n = 36
    A, B = voigt_rank_one(damage.bin_centres(n))
    d = fab.centre_distance
    kn0, ks0, _ = pair_stiffnesses_array(fab.alpha, 0.0, fab.R, fab.R, d, fab.E_b, fab.nu_b, stiffness)
    g = fab.bond_density * d * d * fab.bin_weights(n)
    T = np.zeros((1, n, 1, 3, 3, 3))
    T[0, :, 0, 0] = (g * kn0)[:, None, None] * A[:, :, None] * A[:, None, :]
    T[0, :, 0, 1] = (g * ks0)[:, None, None] * B[:, :, None] * B[:, None, :]
    t = NonAffineTensors(T, np.zeros((1, n)), fab.alpha, np.array([fab.delta]), stiffness, 0)
    _, bb = PATTERN.bins(n)
    m = law.GranularLaw(fab, 3, PATTERN, n_theta=n, relaxed=t)
    expect = theory.voigt(theory.moduli_tensor(fab, bb))
    for C in law.voigt_array(m):
        np.testing.assert_allclose(C, expect, rtol=0, atol=1e-12 * expect[0, 0])
    assert abs(expect[1, 1] - expect[0, 0]) > 0.2 * expect[1, 1] and abs(expect[0, 2]) > 1e-3 * expect[1, 1]  # anisotropic


@pytest.mark.parametrize("stiffness", ["linear", "exact"])
def test_perfect_lattice_tensors_give_its_analytic_moduli_under_directional_damage(stiffness):
    """A periodic perfect triangular lattice (bonds at 0 and +-60 degrees, the centres of 3 of 9
    bins): its tensors from the affine bond deformations, the law at a different crack in each
    of the three directions = the lattice's analytic moduli (2/sqrt3) sum_dir [k_n A A^T +
    k_s B B^T] with each direction's own Eq.-1 stiffnesses (every disk a centre of symmetry:
    relaxed = affine), and with uniform damage longwave.lattice_moduli."""
    mat = Material(stiffness=stiffness)
    net = lw.lattice_network(6, 4, material=mat)
    _, affine = relax(net)
    theta = np.arctan2(net.r[1], net.r[0])
    n = 9
    T = strain_concentration_tensors(theta, affine, net.k[:, :, None], net.area, n)
    t = NonAffineTensors(T[None], np.zeros((1, n)), mat.alpha, np.array([0.2]), stiffness, 0)
    fab = theory.BondFabric(alpha=mat.alpha, delta=0.2, R=1e-3, E_b=mat.E_b, nu_b=mat.nu_b, bond_density=1.0,
                            stiffness=stiffness)
    dirs = np.radians([-60.0, 0.0, 60.0])
    bins = orientation_bins(dirs, n)
    assert sorted(set(orientation_bins(theta, n))) == sorted(bins)
    cases = {"directional": [0.1, 0.3, 0.45], "uniform": [0.2, 0.2, 0.2]}
    beta = np.full((2, n), 0.35)               # bins without bonds: any damage
    for i, b in enumerate(cases.values()):
        beta[i, bins] = b
    m = law.GranularLaw(fab, 2, beta, n_theta=n, relaxed=t)
    A, B = voigt_rank_one(dirs)
    for i, b in enumerate(cases.values()):
        kn, ks, _ = pair_stiffnesses_array(mat.alpha, np.array(b), 1e-3, 1e-3, 2.4e-3, mat.E_b, mat.nu_b, stiffness)
        expect = 2 / math.sqrt(3) * sum(kn[j] * np.outer(A[j], A[j]) + ks[j] * np.outer(B[j], B[j]) for j in range(3))
        np.testing.assert_allclose(law.voigt_array(m)[i], expect, rtol=0, atol=1e-11 * expect[0, 0])
    kn, ks, _ = pair_stiffnesses_array(mat.alpha, 0.2, 1e-3, 1e-3, 2.4e-3, mat.E_b, mat.nu_b, stiffness)
    np.testing.assert_allclose(law.voigt_array(m)[1], lw.lattice_moduli(float(kn), float(ks)), rtol=0,
                               atol=1e-11 * float(kn))


def test_compiled_law_is_nonaffine_moduli_on_random_damage():
    """Port check: the law's cached moduli (compiled, packed block) equal NonAffineTensors.moduli
    (numpy) on seeded random beta, several references of random PSD tensors, both stiffness
    models, severed bins included; the least-trace choice picks several references."""
    rng = np.random.default_rng(5)
    for stiffness in ("linear", "exact"):
        X = rng.normal(size=(7, 36, 3, 3, 3, 3))
        T = 1e8 * np.einsum("...ij,...kj->...ik", X, X)
        t = NonAffineTensors(T, np.zeros((7, 36)), 0.5, np.array([0.1, 0.2, 0.4]), stiffness, 0)
        beta = rng.uniform(0.0, 0.5, (40, 36))
        beta[:4, :6] = 0.5
        m = law.GranularLaw(fabric(stiffness), 40, beta, n_theta=36, relaxed=t)
        ref = np.array([t.moduli(b) for b in m.beta])
        np.testing.assert_allclose(law.voigt_array(m), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
        s = [t.relative_stiffness(b) for b in m.beta]
        chosen = {int(np.argmin([np.trace(np.einsum("kcb,bckIJ->IJ", si, Tr)) for Tr in T])) for si in s}
        assert len(chosen) >= 2


def test_griffith_growth_refreshes_the_relaxed_moduli():
    """Under tension beyond the Griffith threshold the bins' cracks grow (driving force: the
    bins' affine bond strain) and the element's moduli become the relaxed tensors' moduli of its
    new beta, softer than before."""
    t = load_tensors(CASE / "relaxed_tensors.npz")
    fab = theory.BondFabric(alpha=0.5, delta=0.1, R=1e-3, E_b=2.1e9, nu_b=0.25, bond_density=4.4e5,
                            stiffness="exact", shear=True)
    m = law.GranularLaw(fab, 2, PATTERN, n_theta=36, griffith=law.GriffithParams(T=1.0, v_max=300.0), relaxed=t)
    before = law.voigt_array(m).copy()
    beta0 = m.beta.copy()
    E = np.array([[0.0, 3e-3, 0.0], [0.0, 0.0, 0.0]])
    S = np.zeros((2, 3))
    law.granular_stress_many(E, 1e-6, m.beta, m.voigt, m.kbins, m.params, m.cos, m.sin, m.weights, S)
    assert np.any(m.beta[0] > beta0[0]) and np.array_equal(m.beta[1], beta0[1])
    after = law.voigt_array(m)
    np.testing.assert_allclose(after[0], t.moduli(m.beta[0]), rtol=0, atol=1e-12 * before[0, 1, 1])
    assert after[0, 1, 1] < before[0, 1, 1]
    np.testing.assert_array_equal(after[1], before[1])


# --- plane waves --------------------------------------------------------------------------------

H = 2.5e-3
NY = 120


def christoffel_vertical(C):
    """Eigenvalues and vectors of the Christoffel matrix [[C33, C23], [C23, C22]] (direction y)."""
    return np.linalg.eigh(np.array([[C[2, 2], C[1, 2]], [C[1, 2], C[1, 1]]]))


@pytest.mark.parametrize("wave", ["p", "s"])
def test_plane_wave_speeds_are_the_files_christoffel_speeds(wave):
    """A block with the same damage in every element and relaxed moduli from the shipped file,
    driven along the vertical quasi-mode's polarisation: the picked speed (the shared protocol,
    picking.measure_wave_speed) is sqrt(lambda / rho) of the file's moduli within 1 %."""
    t = load_tensors(CASE / "relaxed_tensors.npz")
    rho = 2037.6
    lam, vec = christoffel_vertical(t.moduli(PATTERN.bins(36)[1]))
    k = 1 if wave == "p" else 0
    c, pol = math.sqrt(lam[k] / rho), vec[:, k]
    fab = theory.BondFabric(alpha=0.5, delta=0.1, R=1e-3, E_b=2.1e9, nu_b=0.25, bond_density=4.4e5,
                            stiffness="exact")
    m = mesh.rectangle(0, 4 * H, 0, NY * H, 4, NY)
    sim = solver.Solver(m, materials.Granular(law.GranularLaw(fab, m.n_elements, PATTERN, 36, relaxed=t), rho),
                        periodic=True)
    bottom = np.nonzero(m.X[:, 1] < 1e-9)[0]
    rise = 10 * H / c
    for i, comp in enumerate("xy"):
        sim.velocity_bc(bottom, comp, bcs.pulse(-0.01 * pol[i], 3 * rise, rise))
    rec = probes.SlabRecorder(sim, 40, pol)
    sim.run(0.9 * NY * H / c, every=4, callback=rec)
    r = picking.measure_wave_speed(rec.times, rec.signals, rec.positions, picking.PICK_FRACTION, (0.2, 0.8))
    assert abs(r["speed"] / c - 1) < 0.01, (r["speed"], c)


def test_shipped_case_shrunk_picks_the_files_speed(tmp_path):
    """cases/plane_wave_relaxed on a block half as tall: the summary's measured p speed is the
    file's vertical qP speed (numpy Christoffel here) within 1 %, and so is its theory speed."""
    c = case.load(CASE, ["mesh.y_max=0.25", "mesh.ny=100", "sets.top.y_min=0.25", "solver.t_end=2.4e-4",
                         "output.vtu=false", "output.every=1.2e-4"])
    s = runner.run(c, tmp_path, progress=False)
    t = load_tensors(CASE / "relaxed_tensors.npz")
    lam, _ = christoffel_vertical(t.moduli(damage.case1(0.05, 0.40, 0.0).bins(36)[1]))
    cp = math.sqrt(lam[1] / c["material"]["density"])
    assert s["status"] == "ok"
    assert s["theory_speed_m_s"] == pytest.approx(cp, rel=1e-12)
    assert abs(s["measured_speed_m_s"] / cp - 1) < 0.01, (s["measured_speed_m_s"], cp)


# --- hostile input -------------------------------------------------------------------------------

@pytest.fixture
def case_dir(tmp_path):
    d = tmp_path / "c"
    shutil.copytree(CASE, d, ignore=shutil.ignore_patterns("results"))
    return d


@pytest.mark.parametrize("overrides,match", [
    (['material.relaxed_tensors="missing.npz"'], r"key 'relaxed_tensors': no such file .*missing\.npz"),
    (['material.relaxed_tensors="../outside.npz"'], r"key 'relaxed_tensors': '\.\./outside\.npz' resolves to .*"
                                                    r"outside the case folder"),
    (["material.n_theta=18"], r"key 'relaxed_tensors': 'relaxed_tensors\.npz' has 36 orientation bins, the case "
                              r"n_theta = 18"),
    (["material.alpha=0.6"], r"key 'relaxed_tensors': 'relaxed_tensors\.npz' has alpha = 0\.5, the case alpha = 0\.6"),
    (['material.stiffness="linear"'], r"key 'relaxed_tensors': 'relaxed_tensors\.npz' has stiffness = 'exact', the case stiffness = 'linear'"),
    (['material.relaxed_tensors="corrupt.npz"'], r"key 'relaxed_tensors': .*corrupt\.npz: not a readable npz file"),
    (['material.relaxed_tensors="other.npz"'], r"key 'relaxed_tensors': .*other\.npz: key\(s\) .* missing"),
    (['material.stiffness_model="affine"'], r"key 'relaxed_tensors': given with stiffness_model = 'affine'; "
                                            r"expected it only with stiffness_model = \"relaxed\""),
    (["material.crack_closure=true"], r"key 'crack_closure': with stiffness_model = \"relaxed\" expected false or the "
                                       r"contact closure"),
    (['material.stiffness_model="relaxd"'], r"key 'stiffness_model': expected one of \['affine', 'relaxed'\]"),
])
def test_bad_relaxed_input_is_refused_naming_the_key(case_dir, overrides, match):
    (case_dir.parent / "outside.npz").write_bytes((case_dir / "relaxed_tensors.npz").read_bytes())
    (case_dir / "corrupt.npz").write_bytes(b"PK\x03\x04 not really a zip")
    np.savez(case_dir / "other.npz", x=np.zeros(3))
    with pytest.raises(CaseError, match=r"case\.toml: \[material\] " + match):
        case.load(case_dir, overrides)


def test_relaxed_without_a_file_is_refused_and_the_cli_exits_2(case_dir):
    text = (case_dir / "case.toml").read_text()
    (case_dir / "case.toml").write_text(text.replace('relaxed_tensors = "relaxed_tensors.npz"\n', ""))
    with pytest.raises(CaseError, match=r"\[material\] key 'relaxed_tensors': required with stiffness_model = "
                                        r"\"relaxed\""):
        case.load(case_dir)
    p = subprocess.run([sys.executable, "-m", "continuum", "run", str(case_dir)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "key 'relaxed_tensors': required" in p.stderr


def test_relaxed_file_with_wrong_bins_in_the_law_is_a_value_error():
    """The law itself (not only the case file) refuses tensors that do not fit it."""
    t = load_tensors(CASE / "relaxed_tensors.npz")
    with pytest.raises(ValueError, match="36 bins, n_theta is 18"):
        law.GranularLaw(fabric("exact"), 1, PATTERN, n_theta=18, relaxed=t)
    with pytest.raises(ValueError, match="stiffness = 'exact', the material stiffness = 'linear'"):
        law.GranularLaw(fabric("linear"), 1, PATTERN, n_theta=36, relaxed=t)
