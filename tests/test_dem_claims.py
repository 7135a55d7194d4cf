"""The README's DEM claims, each against an independent value: the relaxed (non-affine)
modulus and the affine bond sum on a triangular lattice (analytic), the figures' content,
and the headline numbers of `python -m dem_validation tables` on the shipped seed."""
import json
import math
import os

import numpy as np
import pytest

from constitutive import theory
from dem_validation import figures
from dem_validation import kernels as K
from dem_validation.__main__ import main as dem_main
from dem_validation.dem import DEM
from dem_validation.materials import Material
from dem_validation.sample import Sample, SampleSettings, build_sample
from dem_validation.statics import relaxed_modulus_ratio
from dem_validation.tables import PAPER_FORM_FACTOR, paper_rows, run_tables
from dem_validation.waves import WaveSettings, affine_speeds

MAT = Material()


def triangular_lattice(nx=12, ny=10, R=1.0e-3, delta=0.2, beta=0.1, jitter=0.0, seed=0):
    """Equal disks on a triangular lattice of spacing a = 2R(1+delta), rows horizontal and
    periodic in x (width nx a), every nearest-neighbour pair bonded: nx ny horizontal bonds
    and 2 nx (ny-1) at +/-60 degrees.  `jitter` moves every disk by up to jitter x a
    (seeded) before bonding, stress-free."""
    a = 2.0 * R * (1.0 + delta)
    jj, ii = np.divmod(np.arange(nx * ny), nx)
    pos = np.stack([(ii + 0.5 * (jj % 2)) * a, jj * a * math.sqrt(3.0) / 2.0])
    node = lambda i, j: j * nx + np.mod(i, nx)  # noqa: E731
    bi, bj = [node(ii, jj)], [node(ii + 1, jj)]
    low = jj < ny - 1
    i, j = ii[low], jj[low]
    odd = j % 2
    bi += [node(i, j), node(i, j)]
    bj += [node(i, j + 1), node(i - 1 + 2 * odd, j + 1)]
    pos = pos + jitter * a * np.random.default_rng(seed).uniform(-1.0, 1.0, pos.shape)
    dem = DEM(pos, np.full(nx * ny, R), MAT, width=nx * a)
    dem.add_bonds(np.concatenate(bi), np.concatenate(bj), beta=beta)
    return dem, a, jj


def held_rows(rows, ny):
    return (rows < 2) | (rows > ny - 3)


# --- relaxed (non-affine) modulus, statics.relaxed_modulus_ratio ------------------------------

@pytest.mark.parametrize("wave", ["p", "s"])
def test_perfect_lattice_relaxes_to_the_affine_modulus(wave):
    """Every disk of a perfect triangular lattice is a centre of symmetry: the bond forces of
    opposite neighbours cancel and the midpoint shear torques sum to zero over the three bond
    directions, so the uniform strain (with the continuum's rotation for s) is already in
    equilibrium with normal, shear and bending bonds: relaxed / affine = 1 to round-off."""
    dem, _, rows = triangular_lattice()
    assert np.all(dem.intact) and dem.n_bonds == 12 * 10 + 2 * 12 * 9
    for window in (np.ones(dem.n, bool), (rows > 2) & (rows < 7)):
        assert relaxed_modulus_ratio(dem, wave, held_rows(rows, 10), window) == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("wave", ["p", "s"])
def test_jittered_lattice_relaxes_below_the_affine_modulus(wave):
    """Disorder breaks the symmetry: the affine field is admissible but not in equilibrium,
    and the relaxed field minimises the energy over the same boundary values, so the total
    bond energy (window = every disk) drops strictly below the affine one."""
    dem, _, rows = triangular_lattice(jitter=0.05, seed=3)
    ratio = relaxed_modulus_ratio(dem, wave, held_rows(rows, 10), np.ones(dem.n, bool))
    assert 0.5 < ratio < 1.0 - 1e-3


# --- affine moduli and speeds of a bond set ------------------------------------------------------

def test_affine_moduli_and_speeds_of_a_lattice_bond_set_are_analytic():
    """Affine (Voigt) moduli (1/A) sum_b d^2 [k_n tttt + k_s S(t)] of the triangular lattice.
    Per disk (area A0 = sqrt(3)/2 a^2) one bond at 0 degrees and two at +/-60: with
    sum cos^4 = 1 + 2/16, sum sin^4 = 2 x 9/16, sum sin^2 cos^2 = 2 x 3/16 and the shear terms
    S_1111 = S_2222 = sin^2 cos^2, S_1212 = cos^2(2t)/4, S_1122 = -sin^2 cos^2:
        C_1111 = C_2222 = (2/sqrt 3)(9/8 k_n + 3/8 k_s),  C_1212 = (2/sqrt 3)(3/8)(k_n + k_s),
        C_1122 = (2/sqrt 3)(3/8)(k_n - k_s)   (central springs: C_11 = 3 sqrt(3)/4 k, Cauchy).
    The strip of ny rows lacks the diagonals above its top row: those terms carry f = (ny-1)/ny."""
    nx, ny = 12, 10
    dem, a, _ = triangular_lattice(nx, ny)
    kn, ks = dem.bflt[K.B_KN, 0], dem.bflt[K.B_KS, 0]
    np.testing.assert_allclose(dem.bflt[K.B_KN], kn, rtol=1e-12)      # one geometry: one stiffness
    assert ks > 0
    theta = dem.bond_angles()
    _, _, d = dem.pair_vectors(dem.bidx[0], dem.bidx[1])
    area = nx * ny * math.sqrt(3.0) / 2.0 * a * a
    M = theory.affine_moduli_from_bonds(theta, d, dem.bflt[K.B_KN], dem.bflt[K.B_KS], area)
    f, c = (ny - 1) / ny, 2.0 / math.sqrt(3.0)
    expected = c * np.array([[kn + f * (kn + 3 * ks) / 8, f * 3 * (kn - ks) / 8, 0.0],
                             [f * 3 * (kn - ks) / 8, f * (9 * kn + 3 * ks) / 8, 0.0],
                             [0.0, 0.0, ks / 4 + f * (3 * kn + ks) / 8]])
    np.testing.assert_allclose(theory.voigt(M), expected, rtol=1e-12, atol=1e-12 * kn)
    rho = float(np.sum(dem.mass)) / area
    cp, cs = affine_speeds(dem, rho, area)
    assert cp == pytest.approx(math.sqrt(expected[1, 1] / rho), rel=1e-12)
    assert cs == pytest.approx(math.sqrt(expected[2, 2] / rho), rel=1e-12)


# --- figures ----------------------------------------------------------------------------------------

def fake_results():
    """The 42 rows with made-up DEM form factors (figure content only)."""
    rng = np.random.default_rng(0)
    return [dict(r, form_factor=3000.0 + 100.0 * rng.standard_normal()) for r in paper_rows()]


def labelled_axes(fig):
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    for ax in axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert label and label.endswith(")") and "(" in label, label   # a unit in brackets
    return axes


def test_fig8_plots_the_papers_270_disk_result_not_its_1042_rows(tmp_path):
    res = fake_results()
    paper = PAPER_FORM_FACTOR[270]["all"]
    assert (paper["mean"], paper["percent"]) == (3477.9, 8.8)         # the caption of the paper's Fig. 8
    fig = figures.fig8_form_factors(res, tmp_path / "f8.png", "t", paper)
    (ax,) = labelled_axes(fig)
    levels = [ln.get_ydata()[0] for ln in ax.lines if np.ptp(ln.get_ydata()) == 0 and len(ln.get_ydata()) == 2]
    assert 3477.9 in levels
    paper_rows_1042 = np.array([r["paper_form_factor"] for r in res])
    assert not any(np.array_equal(np.asarray(ln.get_ydata(), float), paper_rows_1042) for ln in ax.lines)
    spans = []
    for p in ax.patches:                                  # axhspan: x in axes, y in data coordinates
        y = p.get_patch_transform().transform(p.get_path().vertices)[:, 1]
        spans.append((y.min(), y.max()))
    assert any(np.allclose(sp, [3477.9 * (1 - 0.088), 3477.9 * (1 + 0.088)]) for sp in spans), spans
    fig7 = figures.fig7_form_factors(res, tmp_path / "f7.png", "t")
    (ax7,) = labelled_axes(fig7)
    assert any(np.array_equal(np.asarray(ln.get_ydata(), float), paper_rows_1042) for ln in ax7.lines)


def test_sample_figures_have_units(tmp_path):
    from constitutive import damage
    smp = build_sample(SampleSettings(n=60, width_diameters=8.0, seed=2))
    for fig in (figures.fig3_sample(smp, tmp_path / "3.png"), figures.fig4_orientation(smp, tmp_path / "4.png"),
                figures.fig_damage(smp, damage.case1(0.05, 0.40, 0.0), MAT.alpha, tmp_path / "5.png", "t")):
        assert labelled_axes(fig)
    assert [p.name for p in sorted(tmp_path.iterdir())] == ["3.png", "4.png", "5.png"]


# --- the README's headline numbers on the shipped seed ----------------------------------------
# Band: a run on another machine may settle into another packing (settling is chaotic and
# numba compiles for the host CPU, so last bits can differ), which then varies like another
# seed.  Six seeds (python -m dem_validation study --seeds 1,2,3,4,5,6, 2026-12-16) scatter by
# (sample std): K mean 29.3, spread 0.20 / p 0.19 / s 0.15 percentage points, bonds 25, fabric
# share of the spread 0.10, Eq. 1 nonlinearity share 0.13, relaxed spread 0.61; each band is
# seed 1's README value +- 3 of those.  On one machine the run is exactly reproducible (checked
# below on rows rerun from the saved sample).

@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    out = tmp_path_factory.mktemp("dem_tables_1042")
    assert dem_main(["tables", "--out", str(out), "--workers", str(min(2, os.cpu_count() or 1))]) == 0
    return out, json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_tables_headline_form_factors(shipped):
    out, s = shipped
    assert s["seed"] == 1 and s["sample"]["particles"] == 1042
    assert abs(s["sample"]["bonds"] - 2946) <= 3 * 25
    ff = s["form_factor"]
    assert ff["all"]["mean"] == pytest.approx(3463.1, abs=3 * 29.3)
    assert ff["all"]["percent"] == pytest.approx(6.39, abs=3 * 0.20)
    assert ff["p"]["percent"] == pytest.approx(4.03, abs=3 * 0.19)
    assert ff["s"]["percent"] == pytest.approx(6.34, abs=3 * 0.15)
    assert ff["all"]["percent"] < PAPER_FORM_FACTOR[1042]["all"]["percent"]      # "below the paper's 7.24 %"
    assert s["max_bonds_with_changed_beta"] == 0 and s["failed_rows"] == []
    for name in ("fig3_sample", "fig4_orientation", "fig5_case1_phi0", "fig6_case1_phi90",
                 "fig7_form_factors", "fig8_form_factors"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    assert s["sample_270"]["particles"] == 270 and s["sample_270"]["form_factor"]["all"]["n"] == 42


@pytest.mark.slow
def test_tables_theory_comparison_claims(shipped):
    """README: the fabric accounts for 0.4 % of the spread, Eq. 1's nonlinearity for about
    0.4 %, and the relaxed (non-affine) modulus of the same bonds leaves 1.7 %."""
    _, s = shipped
    tc = {k: v["std_percent"] for k, v in s["theory_comparison"].items()}
    assert tc["eq8_linear_central_iso"] == pytest.approx(s["form_factor"]["all"]["percent"], abs=0.1)
    assert tc["eq8_linear_central_iso"] - tc["eq8_linear_central_fabric"] == pytest.approx(0.42, abs=3 * 0.10)
    assert tc["eq8_linear_central_fabric"] - tc["eq8_exact_central_fabric"] == pytest.approx(0.44, abs=3 * 0.13)
    assert tc["relaxed_bonds"] == pytest.approx(1.68, abs=3 * 0.61)
    # "nearly all the rest": six seeds leave 0.18-0.42 of the affine spread
    assert tc["relaxed_bonds"] < 0.5 * tc["affine_bonds"]


@pytest.mark.slow
def test_tables_rows_rerun_from_the_saved_sample_are_identical(shipped):
    """Same sample, same code, same machine: rows rerun serially equal the CLI's (2 workers)."""
    out, _ = shipped
    smp = Sample.load(out / "sample.npz")
    cli = json.loads((out / "rows.json").read_text())
    rows = paper_rows()
    picked = [0, 25, 41]
    again = run_tables(smp, MAT, WaveSettings(), workers=1, rows=[rows[k] for k in picked])
    for k, r in zip(picked, again):
        assert r["speed"] == cli[k]["speed"] and r["relaxed_ratio"] == cli[k]["relaxed_ratio"]
