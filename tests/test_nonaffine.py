"""The non-affine law (constitutive.nonaffine) built from relaxed strain-concentration tensors
(dem_validation.longwave.measure_tensors): affine on the perfect lattice, exact at its
reference, an upper bound elsewhere, better than Eq. 8 on held-out patterns; its sample file."""
import numpy as np
import pytest

from constitutive.nonaffine import (NonAffineFileError, NonAffineTensors, load_tensors, nonaffine_moduli,
                                    orientation_bins, relative_stiffness, save_tensors,
                                    strain_concentration_tensors)
from dem_validation import longwave as lw
from dem_validation.materials import Material
from dem_validation.sample import SampleSettings, build_sample
from dem_validation.statics import relax
from dem_validation.tables import paper_rows, row_pattern

N_BINS = 36
MAT = Material()
LINEAR = Material(stiffness="linear")


@pytest.fixture(scope="module")
def smp():
    return build_sample(SampleSettings(n=200, width_diameters=14.0, seed=5))


def lattice_tensors(net, deformations, beta_bins, material):
    """T of a lattice network at beta per bin, with one basis bond, the lattice's own (every
    bond's stiffness is k / s(beta) times s: weights (3, n_bonds, 1))."""
    theta = np.arctan2(net.r[1], net.r[0])
    delta = 0.5 * np.hypot(*net.r) / 1.0e-3 - 1.0
    s = relative_stiffness(np.asarray(beta_bins)[orientation_bins(theta, N_BINS)], material.alpha,
                           np.maximum(delta, material.delta_min), material.stiffness)
    return strain_concentration_tensors(theta, deformations, (net.k / s)[:, :, None], net.area, N_BINS)


@pytest.mark.parametrize("beta", [0.0, 0.2])
def test_perfect_lattice_nonaffine_tensors_equal_the_affine_ones(beta):
    """Uniform damage keeps every disk of the perfect lattice a centre of symmetry: the relaxed
    bond deformations are the affine ones, so the relaxed tensors per bin and kind equal the
    affine direction tensors of Eq. 8's bin sum (and the bending part vanishes)."""
    net = lw.lattice_network(8, 6, beta=beta)
    relaxed, affine = relax(net)
    b = np.full(N_BINS, beta)
    T, Ta = lattice_tensors(net, relaxed, b, MAT), lattice_tensors(net, affine, b, MAT)
    scale = np.abs(Ta).max()
    np.testing.assert_allclose(T, Ta, rtol=0, atol=1e-10 * scale)
    assert np.abs(T[:, :, 2]).max() <= 1e-10 * scale and np.abs(T[:, :, 0]).max() > 0.1 * scale
    s = relative_stiffness(b[None, :], MAT.alpha, np.array([0.2])[:, None], MAT.stiffness)
    np.testing.assert_allclose(nonaffine_moduli(T, s), lw.lattice_moduli(net.k[0, 0], net.k[1, 0]),
                               rtol=1e-10, atol=1e-10 * net.k[0, 0])


def test_law_equals_the_relaxed_moduli_at_its_reference(smp):
    """At the damage the tensors were measured at, sum s T = (1/A) sum_b k_b u_b u_b, which is
    the relaxed energy form itself: exact to round-off (several references, each at its own)."""
    refs = lw.random_patterns(11, 3, N_BINS)
    T = lw.measure_tensors(smp, MAT, refs, N_BINS)
    for r, pat in enumerate(refs):
        C = lw.sample_reference(smp, MAT, pat)["relaxed"]
        law = nonaffine_moduli(T.tensors[r], T.relative_stiffness(pat.bins(N_BINS)[1]))
        np.testing.assert_allclose(law, C, rtol=0, atol=1e-12 * C[1, 1])


@pytest.mark.parametrize("material", [LINEAR, MAT], ids=["linear", "exact"])
def test_tangent_law_bounds_the_relaxed_moduli_from_above(smp, material):
    """The relaxed energy is a minimum of functions linear in the bond stiffnesses, so the
    tangent at a reference bounds it from above at any other damage: law - relaxed is
    positive semi-definite on 6 random patterns (other seed than the references).  With the
    "linear" stiffness every bond's k(beta)/k(0) is the basis' own: a theorem, asserted to
    round-off.  With Eq. 1 ("exact") it holds to the basis' fit of each bond's stiffness
    (next test): measured smallest eigenvalue of law - relaxed over C22 +2.5e-3 here, asserted
    >= -1e-4."""
    T = lw.measure_tensors(smp, material, lw.random_patterns(11, 4, N_BINS), N_BINS)
    tol = 1e-10 if material.stiffness == "linear" else 1e-4
    gaps = []
    for pat in lw.random_patterns(99, 6, N_BINS):
        C = lw.sample_reference(smp, material, pat)["relaxed"]
        gaps.append(np.linalg.eigvalsh(T.moduli(pat.bins(N_BINS)[1]) - C).min() / C[1, 1])
    assert min(gaps) >= -tol
    assert max(gaps) > 1e-3          # not trivially equal: the tangent is above, somewhere


def test_stiffness_basis_fits_every_bonds_eq1_stiffness(smp):
    """Each bond's k_b(beta)/k_b(0) (Eq. 1 by the fibre integrals at its own radii and half-gap,
    `pair_stiffnesses_array`) against its fit on the three basis bonds, beta in 0..0.95 alpha:
    measured within 5.6e-5 here (5.4e-5 on the 1042 sample), asserted within 1e-3; the stiffness
    floor's basis bond alone misses by 0.08 (asserted > 1e-2), which is why the law has three."""
    from constitutive.bond import pair_stiffnesses_array
    from dem_validation.dem import stiffness_distance
    from dem_validation.sample import bond_geometry
    deltas, k0, coef = lw.stiffness_basis(smp, MAT)
    _, d, _ = bond_geometry(smp)
    i, j = smp.bonds
    Ri, Rj = smp.rad[i][:, None], smp.rad[j][:, None]
    grid = np.linspace(0.0, 0.95 * MAT.alpha, 11)[None, :]
    k = np.stack(pair_stiffnesses_array(MAT.alpha, grid, Ri, Rj, stiffness_distance(Ri, Rj, d[:, None], MAT.delta_min),
                                        MAT.E_b, MAT.nu_b, MAT.stiffness))
    s_true = k / k[:, :, :1]
    basis = relative_stiffness(grid, MAT.alpha, deltas[:, None], MAT.stiffness)
    fit = np.einsum("knc,kcg->kng", coef, basis)
    assert deltas.size == 3 and np.abs(fit - s_true).max() < 1e-3
    assert np.abs(s_true - basis[:, :1]).max() > 1e-2
    np.testing.assert_allclose(k0, k[:, :, 0], rtol=1e-12)


def speed_ratios(smp, law, affine):
    """c / c_relaxed (vertical p or s) over the paper's 42 rows, for the law and the affine sum."""
    rho = lw.bulk_density(smp, MAT)
    out = {"law": [], "affine": []}
    cache = {}
    for row in paper_rows():
        pat = row_pattern(row)
        if pat.name not in cache:
            b = pat.bins(N_BINS)[1]
            cache[pat.name] = (lw.sample_reference(smp, MAT, pat)["relaxed"], law.moduli(b), affine.moduli(b))
        C, L, A = cache[pat.name]
        w = 0 if row["wave"] == "p" else 1
        c = lw.vertical_speeds(C, rho)[w]
        out["law"].append(lw.vertical_speeds(L, rho)[w] / c)
        out["affine"].append(lw.vertical_speeds(A, rho)[w] / c)
    return {k: np.array(v) for k, v in out.items()}


def test_held_out_rows_are_closer_to_relaxed_than_affine(smp):
    """Calibrated on 16 seeded random patterns only, evaluated on the paper's 42 rows (held
    out).  Measured on this 200-disk sample: mean |c_law/c_relaxed - 1| = 3.3 % against 9.1 %
    for the affine sum of the same bonds, spread (std/mean) 3.4 % against 4.9 %; asserted: the
    law's error below half the affine one and its spread below the affine spread.  Every ratio
    is >= 1 up to the tangent's measured slack (upper bound)."""
    law = lw.measure_tensors(smp, MAT, lw.random_patterns(11, 16, N_BINS), N_BINS)
    r = speed_ratios(smp, law, lw.affine_tensors(smp, MAT, N_BINS))
    err = {k: np.mean(np.abs(v - 1.0)) for k, v in r.items()}
    spread = {k: v.std() / v.mean() for k, v in r.items()}
    assert err["law"] < 0.5 * err["affine"]
    assert spread["law"] < spread["affine"]
    assert r["law"].min() > 0.995 and r["affine"].min() > 1.0


# --- the sample file ---------------------------------------------------------------------------------

def small_tensors():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((2, 8, 2, 3, 3, 3))
    return NonAffineTensors(a + np.swapaxes(a, -1, -2), rng.uniform(0, 0.4, (2, 8)), 0.5, np.array([0.1, 0.2]),
                            "exact", 7, {"note": "test"})


def test_sample_file_round_trip(tmp_path):
    t = small_tensors()
    back = load_tensors(save_tensors(tmp_path / "t.npz", t))
    np.testing.assert_array_equal(back.tensors, t.tensors)
    np.testing.assert_array_equal(back.beta_ref, t.beta_ref)
    np.testing.assert_array_equal(back.delta, t.delta)
    assert (back.alpha, back.stiffness, back.seed, back.info) == (0.5, "exact", 7, {"note": "test"})
    np.testing.assert_allclose(back.moduli(np.full(8, 0.1)), t.moduli(np.full(8, 0.1)), rtol=1e-15)


def rewrite(path, **change):
    z = dict(np.load(path, allow_pickle=False))
    for k, v in change.items():
        if v is None:
            z.pop(k)
        else:
            z[k] = v
    np.savez(path, **z)


@pytest.mark.parametrize("change, key", [
    ({"version": 2}, "version"), ({"kind": "sample"}, "kind"), ({"tensors": None}, "tensors"),
    ({"tensors": np.zeros((2, 8, 3, 3))}, "tensors"), ({"beta_ref": np.zeros((2, 7))}, "beta_ref"),
    ({"beta_ref": np.full((2, 8), 0.6)}, "beta_ref"), ({"delta": np.array([0.1])}, "delta"),
    ({"stiffness": "soft"}, "stiffness"), ({"alpha": "x"}, "alpha"), ({"info": "{not json"}, "info")])
def test_loader_names_the_file_and_the_bad_key(tmp_path, change, key):
    path = save_tensors(tmp_path / "t.npz", small_tensors())
    rewrite(path, **change)
    with pytest.raises(NonAffineFileError) as exc:
        load_tensors(path)
    assert str(path) in str(exc.value) and repr(key) in str(exc.value)


def test_loader_refuses_a_file_that_is_not_npz(tmp_path):
    bad = tmp_path / "t.npz"
    bad.write_text("not a zip")
    with pytest.raises(NonAffineFileError, match="not a readable npz"):
        load_tensors(bad)
    with pytest.raises(ValueError, match="8 bins"):
        small_tensors().moduli(np.zeros(9))
