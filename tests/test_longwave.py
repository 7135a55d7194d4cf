"""The DEM's long-wave reference: the relaxed (non-affine) moduli tensor by statics
(dem_validation.statics.relaxed_moduli) on lattices with analytic answers, jittered lattices
(energy below affine, positive definite, symmetric) and its convergence with size."""
import math

import numpy as np
import pytest

from constitutive import damage
from dem_validation.longwave import lattice_moduli, lattice_network
from dem_validation.statics import relax, relaxed_moduli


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
