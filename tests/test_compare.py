"""The comparison command (dem_validation.compare, docs/validation.md): the band-secant law on
a lattice whose answer is exact, the paper's one-K theory against its closed forms, the
outputs of `python -m dem_validation compare` on a small sample, the ensemble statistics, and
hostile pattern files."""
import csv
import json
import math

import numpy as np
import pytest

from constitutive import damage
from dem_validation import compare
from dem_validation import longwave as lw
from dem_validation.__main__ import main
from dem_validation.materials import Material
from dem_validation.sample import SampleSettings, build_sample


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    smp = build_sample(SampleSettings(n=200, width_diameters=14.0, seed=5))
    path = tmp_path_factory.mktemp("cmp") / "small.npz"
    smp.save(path)
    return smp, path


def test_band_secant_law_is_exact_on_the_perfect_lattice_at_a_damage_it_was_not_measured_at():
    """Every disk of the perfect triangular lattice is a centre of symmetry, so its
    translations follow the mean strain whatever the bonds' stiffnesses; with damage symmetric
    about the vertical (the +-60 degree bonds alike) no disk turns under e11 or e22 either, so
    the band's secant moduli C11, C22, C12 are linear in the stiffnesses, and tensors measured
    at isotropic damage must give, at an anisotropic one, exactly what a fresh statics solve
    finds there.  (Under shear the disks turn by (k_0 - k_60) / (2 (k_0 + 2 k_60)) of the
    strain, which depends on the damage: C33 is not linear, and not asserted.)  The bonds lie
    on edges of the 5-degree bins, where round-off decides the bin: the two bins either side of
    each are given the same beta."""
    smp, m = lw.lattice_sample(0.0, nx=8, ny=30), Material()
    refs = [lw.bin_pattern(np.full(36, 0.1))]
    t = lw.measure_tensors(smp, m, refs, 36, reading="secant")
    for pat in (damage.case1(0.05, 0.3, 0.0), damage.case2(0.0, 0.4, 30.0)):
        beta_bins = pat.bins(36)[1]
        for k in (6, 18, 30):                    # the bin edges at -60, 0 and 60 degrees
            beta_bins[k - 1:k + 1] = beta_bins[k - 1:k + 1].mean()
        C_fresh = lw.long_wave_moduli(lw.sample_reference(smp, m, lw.bin_pattern(beta_bins)))[0]
        C_law = t.moduli(beta_bins)
        np.testing.assert_allclose(C_law[:2, :2], C_fresh[:2, :2], rtol=0, atol=1e-9 * np.abs(C_fresh).max())
        assert abs(C_law[0, 0] / t.moduli(np.full(36, 0.1))[0, 0] - 1) > 0.05   # the damage did change them


def test_band_secant_law_equals_the_long_wave_reference_at_its_reference_damage(small):
    """At each reference the weights make every bond's stiffness exact, so the law gives the
    band's (symmetrised) secant moduli of the disordered sample there; the energy reading gives
    the whole sample's relaxed energy form instead, a different and softer functional here."""
    smp, m = small[0], Material()
    pat = lw.random_patterns(3, 1, 36, m.alpha)[0]
    beta_bins = pat.bins(36)[1]
    ref = lw.sample_reference(smp, m, pat)
    sec = lw.measure_tensors(smp, m, [pat], 36, reading="secant").moduli(beta_bins)
    C_lw = lw.long_wave_moduli(ref)[0]
    np.testing.assert_allclose(sec, C_lw, rtol=0, atol=1e-9 * np.abs(C_lw).max())
    en = lw.measure_tensors(smp, m, [pat], 36, reading="energy").moduli(beta_bins)
    np.testing.assert_allclose(en, ref["relaxed"], rtol=0, atol=1e-9 * np.abs(C_lw).max())
    assert en[1, 1] < 0.97 * C_lw[1, 1]


def test_paper_theory_follows_the_closed_form_angular_integrals():
    """c = K sqrt(I): for isotropic damage I is (a3) (alpha - beta0) 3 pi/16 for p and (a5)
    (alpha - beta0) pi/16 for s, so c_p / c_s = sqrt(3) and speeds scale as sqrt(alpha - beta0);
    K is the mean of c_dem / sqrt(I)."""
    rows = [compare.Row(f"iso{b}", damage.isotropic(b), w) for b in (0.05, 0.3) for w in ("p", "s")]
    dem = [2000.0, 1100.0, 1300.0, 760.0]
    c, K = compare.paper_theory(rows, dem, 0.5)
    I = [(0.5 - b) * math.pi * f for b in (0.05, 0.3) for f in (3 / 16, 1 / 16)]
    np.testing.assert_allclose(K, np.mean(np.array(dem) / np.sqrt(I)), rtol=1e-9)
    np.testing.assert_allclose(c[0] / c[1], math.sqrt(3), rtol=1e-9)
    np.testing.assert_allclose(c[0] / c[2], math.sqrt(0.45 / 0.2), rtol=1e-9)


def test_confidence_interval_is_students_t():
    """Three values 1, 2, 3: mean 2, sample std 1; with 2 degrees of freedom Student's quantile has
    the closed form t_p = (2p - 1) / sqrt(2 p (1 - p)), 4.3027 at p = 0.975: half-width t / sqrt(3)."""
    ci = compare.confidence([1.0, 2.0, 3.0])
    assert ci["mean"] == pytest.approx(2.0)
    t = 0.95 / math.sqrt(2 * 0.975 * 0.025)
    assert ci["ci95"] == pytest.approx(t / math.sqrt(3), rel=1e-12)
    ens = compare.ensemble([{"errors": {"law": {"mean_abs_rel_err_pct": a, "spread_pct": a},
                                        "theory_sample": {"mean_abs_rel_err_pct": a + 5, "spread_pct": a + 1}}}
                            for a in (1.0, 2.0, 3.0)])
    d = ens["differences"]["theory_sample-law"]
    assert d["mean_abs_rel_err_pct"]["mean"] == pytest.approx(5.0) and d["mean_abs_rel_err_pct"]["ci95"] == 0.0
    assert d["spread_pct"]["mean"] == pytest.approx(1.0)


PATTERNS = """
[[pattern]]
name = "iso_low"
kind = "isotropic"
beta0 = 0.05

[[pattern]]
name = "two_cone"
kind = "tabulated"
theta_deg = [-90, -60, -45, -30, 0, 30, 45, 60, 90]
beta = [0.05, 0.05, 0.35, 0.05, 0.05, 0.05, 0.35, 0.05, 0.05]

[[pattern]]
name = "case2_turned"
kind = "rotated"
psi_deg = 30.0
of = { kind = "case2", beta0 = 0.05, beta1 = 0.4, phi_deg = 45.0 }
"""


def test_compare_command_writes_the_columns_and_the_summary(small, tmp_path, capsys):
    """A patterns file of three patterns beyond the paper (isotropic, a two-cone tabulated one, a
    rotated case 2), the law from a few references, no continuum: compare.csv has the
    documented columns and six rows, summary.json the figures per method; the affine theory
    overestimates the speeds of a disordered packing (its mean ratio to the DEM above 1)."""
    pf = tmp_path / "patterns.toml"
    pf.write_text(PATTERNS)
    out = tmp_path / "out"
    assert main(["compare", "--sample", str(small[1]), "--patterns", str(pf), "--refs", "8", "--no-continuum",
                 "--out", str(out)]) == 0
    with open(out / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == compare.COLUMNS
    assert [(r["pattern"], r["wave"]) for r in rows] == [(n, w) for n in ("iso_low", "two_cone", "case2_turned")
                                                        for w in ("p", "s")]
    assert all(r["paper_m_s"] == "" and r["continuum_m_s"] == "" for r in rows)
    s = json.loads((out / "summary.json").read_text())
    for m in ("theory_paper", "theory_sample", "law"):
        assert set(s[m]) >= {"mean_abs_rel_err_pct", "spread_pct"}
    assert s["theory_sample"]["mean_ratio"] > 1.0
    assert (out / "fig_compare.png").stat().st_size > 10_000
    assert (out / "sample_small" / "nonaffine_tensors.npz").exists()


@pytest.mark.parametrize("text, expect", [
    ("[[pattern]]\nname = 'a'\nkind = 'isotropic'\nbeta0 = 0.6\n", "beta reaches 0.6"),
    ("[[pattern]]\nname = 'a/b'\nkind = 'isotropic'\nbeta0 = 0.1\n", "key 'name'"),
    ("[[pattern]]\nname = 'a'\nkind = 'isotropic'\nbeta0 = 0.1\n[[pattern]]\nname = 'a'\nkind = 'isotropic'\n"
     "beta0 = 0.2\n", "given twice"),
    ("[[pattern]]\nname = 'a'\nkind = 'isotropic'\nbeta0 = 0.1\nbeta1 = 0.2\n", "beta1"),
    ("[[pattern]]\nname = 'a'\nkind = 'spiral'\n", "kind"),
    ("title = 'x'\n", "unknown top-level key"),
    ("[[pattern\n", "not valid TOML"),
])
def test_hostile_patterns_files_are_refused_with_the_file_and_key(tmp_path, capsys, text, expect):
    pf = tmp_path / "p.toml"
    pf.write_text(text)
    assert main(["compare", "--patterns", str(pf), "--no-continuum", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(pf) in err and expect in err and "Traceback" not in err


def test_a_sample_file_with_seeds_or_a_missing_sample_is_refused(tmp_path, capsys, small):
    assert main(["compare", "--sample", str(small[1]), "--seeds", "1,2", "--out", str(tmp_path / "o")]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert main(["compare", "--sample", str(tmp_path / "none.npz"), "--out", str(tmp_path / "o")]) == 2
    assert "expected 1042, 270 or an existing sample file" in capsys.readouterr().err


def test_the_continuum_runs_the_law_it_is_given(small, tmp_path):
    """The continuum column: a meshed block with the pattern in every element and the relaxed
    law from the sample's tensor file, picked by the shared protocol, agrees with the law's own
    speed (the file's moduli, Christoffel) within 1 % for p and s."""
    smp, m = small[0], Material()
    rows = [compare.Row("case1", damage.case1(0.05, 0.4, 30.0), w) for w in ("p", "s")]
    res = compare.compare_sample(smp, m, rows, tmp_path, refs=4, ref_seed=11, progress=lambda s: None)
    for r in res["rows"]:
        assert abs(r["continuum_m_s"] / r["law_m_s"] - 1) < 0.01, r
    assert res["continuum_vs_law_max_abs_pct"] < 1.0


def test_the_shipped_patterns_file_is_what_its_generator_writes_and_loads():
    """dem_validation/beyond_paper.toml (a smooth random pattern, two cones, case 2 turned) is
    reproducible from its seed and passes the patterns file's checks."""
    assert compare.EXAMPLE_FILE.read_text() == compare.example_patterns()
    rows = compare.file_patterns(compare.EXAMPLE_FILE, 0.5)
    assert [(r.name, r.wave) for r in rows][::2] == [("smooth_random_7", "p"), ("two_cone", "p"),
                                                     ("case2_turned_30", "p")]
    two = rows[2].pattern(np.deg2rad(np.array([-45.0, 0.0, 45.0, 90.0])))
    np.testing.assert_allclose(two, [0.4, 0.05, 0.4, 0.05])
