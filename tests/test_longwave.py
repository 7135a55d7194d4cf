"""The DEM's long-wave reference: the relaxed (non-affine) moduli tensor by statics
(dem_validation.statics.relaxed_moduli) on lattices with analytic answers, jittered lattices
(energy below affine, positive definite, symmetric) and its convergence with size."""
import math

import numpy as np
import pytest

from constitutive import damage
from dem_validation import longwave as lw
from dem_validation.longwave import lattice_moduli, lattice_network
from dem_validation.materials import Material
from dem_validation.sample import Sample
from dem_validation.statics import relax, relaxed_moduli
from dem_validation.waves import WaveSettings, wave_run


@pytest.mark.parametrize("beta", [0.0, 0.1, 0.3])
def test_perfect_periodic_lattice_relaxes_to_the_affine_and_analytic_moduli(beta):
    """Every disk of the perfect triangular lattice is a centre of symmetry: opposite bonds'
    forces cancel and the midpoint shear torques sum to zero over the three bond directions,
    so each uniform strain (e11, e22, 2e12) is already in equilibrium.  The relaxed field is
    the affine one for all three strains, and the moduli are the lattice's analytic
    C11 = C22 = sqrt3/4 (3kn + ks), C12 = sqrt3/4 (kn - ks), C33 = sqrt3/4 (kn + ks)."""
    net = lattice_network(8, 6, beta=beta)
    kn, ks = net.k[0, 0], net.k[1, 0]
    np.testing.assert_allclose(net.k, net.k[:, :1] * np.ones_like(net.k), rtol=1e-12)
    assert ks > 0 and net.k[2, 0] > 0
    relaxed, affine = relax(net)
    scale = np.abs(affine).max()
    assert np.abs(relaxed - affine).max() <= 1e-10 * scale
    out = relaxed_moduli(net)
    expected = lattice_moduli(kn, ks)
    for key in ("relaxed", "affine", "virial"):
        np.testing.assert_allclose(out[key], expected, rtol=1e-10, atol=1e-10 * kn)


def test_perfect_lattice_strip_with_held_rows_measures_the_analytic_moduli_in_its_window():
    """Periodic in x only, the bottom and top rows held at the affine displacement: the
    interior still relaxes to the affine field, and the window average (bonds weighted by the
    share of their segment in the band, rows 2..6 and half a row spacing either side) gives
    the analytic moduli exactly."""
    ny = 10
    net = lattice_network(8, ny, beta=0.1, periodic_y=False)
    h = net.pos[1, 8]                       # row spacing (disk 8 starts row 1)
    rows = np.rint(net.pos[1] / h).astype(int)
    held = (rows == 0) | (rows == ny - 1)
    out = relaxed_moduli(net, held=held, window=(1.5 * h, 6.5 * h))
    kn, ks = net.k[0, 0], net.k[1, 0]
    expected = lattice_moduli(kn, ks)
    np.testing.assert_allclose(out["window_relaxed"], expected, rtol=1e-10, atol=1e-10 * kn)
    np.testing.assert_allclose(out["window_affine"], expected, rtol=1e-10, atol=1e-10 * kn)
    np.testing.assert_allclose(out["virial"], expected, rtol=1e-10, atol=1e-10 * kn)
    np.testing.assert_allclose(out["window_strain"], np.eye(3), rtol=0, atol=1e-10)
    np.testing.assert_allclose(out["window_secant"], expected, rtol=1e-10, atol=1e-10 * kn)


@pytest.mark.parametrize("seed", [3, 4])
def test_jittered_lattice_relaxes_below_affine_and_stays_positive_definite_and_symmetric(seed):
    """Disorder breaks the symmetry: the affine field is admissible but not in equilibrium,
    and relaxation lowers the energy of every strain, so C_affine - C_relaxed is positive
    definite (its smallest eigenvalue is measured at 1.8-1.9 % of C11 for jitter 0.1; asserted
    above 0.5 %).  C_relaxed is positive definite, and in a periodic cell in equilibrium the
    bond-force (virial) tensor equals the energy form and is symmetric to solver round-off."""
    net = lattice_network(12, 12, jitter=0.1, seed=seed)
    out = relaxed_moduli(net)
    C, Ca = out["relaxed"], out["affine"]
    assert np.linalg.eigvalsh(Ca - C).min() > 5e-3 * C[0, 0]
    assert np.linalg.eigvalsh(C).min() > 0.1 * C[0, 0]
    np.testing.assert_allclose(out["virial"], C, rtol=0, atol=1e-10 * C[0, 0])
    np.testing.assert_allclose(out["virial"], out["virial"].T, rtol=0, atol=1e-10 * C[0, 0])
    assert out["virial_asym"] < 1e-10


def test_relaxed_tensor_carries_the_damage_patterns_anisotropy():
    """Case 1 at phi = 0 (Eq. 9: beta0 + beta1 cos^2 theta) cracks the near-horizontal bonds
    most: the horizontal modulus C11 falls below the vertical C22; turned by 90 degrees the
    order swaps; at 45 degrees the normal-shear couplings C13, C23 appear (zero by the
    lattice's mirror symmetry at 0 and 90 degrees, up to the jitter)."""
    pat = damage.case1(0.05, 0.4, 0.0)
    C0 = relaxed_moduli(lattice_network(12, 12, jitter=0.05, seed=1, beta=pat))["relaxed"]
    C90 = relaxed_moduli(lattice_network(12, 12, jitter=0.05, seed=1, beta=pat.rotated(90.0)))["relaxed"]
    C45 = relaxed_moduli(lattice_network(12, 12, jitter=0.05, seed=1, beta=pat.rotated(45.0)))["relaxed"]
    assert C0[0, 0] < 0.8 * C0[1, 1] and C90[1, 1] < 0.8 * C90[0, 0]
    assert abs(C0[0, 2]) < 0.02 * C0[0, 0] and abs(C45[0, 2]) > 0.05 * C45[0, 0]


def test_relaxed_moduli_converge_with_cell_size():
    """Jittered lattices (jitter 0.1) of 8^2, 16^2 and 32^2 disks, 8 seeds each; the scalar is
    tr(C_relaxed) / tr(C_affine).  Measured: means 0.9607, 0.9584, 0.9589 and seed-to-seed std
    0.34 %, 0.13 %, 0.09 %: the spread shrinks with size (about as 1/sqrt(disks) from 8^2 to
    16^2) while the mean settles, differing between 16^2 and 32^2 by less than its standard
    error: the relaxed moduli converge to a size-independent limit ~4 % below affine."""
    stats = []
    for n in (8, 16, 32):
        r = []
        for seed in range(8):
            out = relaxed_moduli(lattice_network(n, n, jitter=0.1, seed=seed))
            r.append(np.trace(out["relaxed"]) / np.trace(out["affine"]))
        stats.append((np.mean(r), np.std(r, ddof=1) / math.sqrt(len(r))))
    (m8, e8), (m16, e16), (m32, e32) = stats
    assert e8 > 2.0 * e16 and e8 > 2.0 * e32
    assert abs(m16 - m32) < 3.0 * math.hypot(e16, e32)
    assert abs(m8 - m32) < 3.0 * math.hypot(e8, e32)
    assert 0.95 < m32 < 0.97


@pytest.mark.parametrize("wave", ["p", "s"])
def test_dynamic_speed_follows_the_relaxed_not_the_affine_static_limit(wave):
    """The wave experiment (waves.wave_run, t0 = 20 transits) on lattice columns against the
    static limits sqrt(C/rho) from the statics.  Perfect lattice (relaxed = affine): the pick
    sits at r0 = 0.991 (p and s) of the static speed (the lattice's dispersion at the half-peak
    pick).  Jitter 0.1 lowers the relaxed modulus 2 % below affine (speeds 0.981 / 0.980 of
    affine); the measured speed keeps r0 against the relaxed limit (measured 0.989 / 0.990) and
    falls against the affine one (0.970 / 0.970): it follows the relaxed limit, with its
    deviation from r0 under half of the affine one's."""
    mat, pat = Material(), damage.isotropic(0.05)
    w = 0 if wave == "p" else 1
    ratios = []
    for jitter in (0.0, 0.1):
        smp = lw.lattice_sample(jitter)
        st = lw.static_speeds(lw.sample_reference(smp, mat, pat), lw.bulk_density(smp, mat))
        speed = wave_run(smp, mat, pat, wave, WaveSettings(pulse_transits=20.0))["speed"]
        ratios.append((speed / st["relaxed"][w], speed / st["affine"][w], st["relaxed"][w] / st["affine"][w]))
    (r0, a0, q0), (rj, aj, qj) = ratios
    assert q0 == pytest.approx(1.0, abs=1e-9) and r0 == pytest.approx(a0, rel=1e-9)
    assert 0.98 < r0 < 1.0 and qj < 0.99
    assert abs(rj - r0) < 0.5 * abs(aj - r0)


def test_damped_dem_relaxation_reaches_the_statics_energy():
    """The statics against the DEM's own kernel: a 200-disk sample (case 2, phi = 60, the most
    non-affine of the paper's patterns) is given the affine e22 field in one step (velocities
    E x / dt, so the incremental shear springs see it too), put at rest (translations and
    rotations), then relaxes under local damping with the statics' layers held.  Its bond
    energy falls from the affine value to the relaxed one: relaxed/affine of the DEM is the
    statics' (measured 0.7438 against 0.7435; asserted within 2e-3, against a drop of 26 %),
    and it has stopped changing.  (e11 and e12 would need a change of the periodic width.)"""
    from dem_validation.sample import SampleSettings, build_sample
    from dem_validation.statics import UNIT_STRAINS
    mat, pat = Material(), damage.case2(0.05, 0.4, 60.0)
    smp = build_sample(SampleSettings(n=200, width_diameters=14.0, seed=5))
    ref = lw.sample_reference(smp, mat, pat)
    static = ref["relaxed"][1, 1] / ref["affine"][1, 1]
    dem = smp.to_dem(mat)
    dem.set_beta(pat(dem.bond_angles()))
    dem.set_gravity(0.0)
    dem.set_wall(False)
    dem.set_damping(0.0)
    dem.set_griffith(False)
    dt = dem.set_time_step()
    dem.vel[:] = (UNIT_STRAINS[1] * 1e-7) @ dem.pos / dt
    dem.run(1)
    dem.vel[:] = 0.0
    dem.omg[:] = 0.0
    e_affine = dem.potential_energy()
    dem.set_damping(0.7)
    dem.drive(lw.held_layers(smp)[0], (0.0, 0.0), 1e9)
    energies = []
    for _ in range(2):
        dem.run(40000)
        energies.append(dem.potential_energy() / e_affine)
    assert dem.kinetic_energy() < 1e-12 * e_affine
    assert static < 0.95
    assert energies[-1] == pytest.approx(energies[-2], abs=1e-6)
    assert energies[-1] == pytest.approx(static, abs=2e-3)


@pytest.mark.parametrize("argv, expected", [
    (["--heights", "5"], "--heights: expected distinct integers from 40 to 400"),
    (["--pulses", "10,x"], "--pulses: expected comma-separated integers"),
    (["--refs", "0"], "--refs: expected an integer from 1 to 256"),
])
def test_study_command_refuses_bad_options_in_one_line(argv, expected, capsys):
    from dem_validation.longwave_study import main
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and expected in err and len(err.strip().splitlines()) == 1


def test_study_command_refuses_an_out_that_is_a_file_and_a_mismatched_sample(tmp_path, capsys):
    from dem_validation.longwave_study import main
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["--out", str(f)]) == 2
    assert "expected a directory" in capsys.readouterr().err
    d = tmp_path / "out"
    d.mkdir()
    Sample(np.zeros((2, 10)), np.ones(10), 1.0, np.zeros((2, 0), np.int64), {"n": 10, "seed": 1}, {}).save(
        d / "sample_1042.npz")
    assert main(["--out", str(d)]) == 2
    assert "sample_1042.npz: sample has n = 10" in capsys.readouterr().err
