"""The continuum counterparts of the DEM fracture tests and `python -m dem_validation fracture`
(docs/fracture.md section 6), on the small seeded sample of tests/test_dem_fracture.py."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from dem_validation.fracture import FractureSettings, uniaxial
from dem_validation.fracture_compare import KEYS, first_growth_bins, main, rose_correlation
from dem_validation.fracture_continuum import uniaxial as continuum_uniaxial
from dem_validation.fracture_run import N_BINS, bin_centres_deg
# the DEM tests' sample (fixture `smp`), material and bin sets: the same seeded 200-disk sample
from test_dem_fracture import HORIZONTAL_BINS, LOAD_AXIS_BINS, MAT, smp  # noqa: F401


@pytest.fixture(scope="module")
def continuum_tension(smp):
    return {rate: continuum_uniaxial(smp, MAT, "tension", FractureSettings(rate=rate)) for rate in (1.0, 100.0)}


def _peak(res, label="peak"):
    """The rose kept at `label` (the peak, or "end", ...)."""
    return next(r for r in res.roses if r["label"] == label)


def test_rose_correlation_of_analytic_pairs():
    th = np.deg2rad(bin_centres_deg())
    a = np.cos(2 * th)
    assert rose_correlation(a, 3.0 * a + 1.0) == pytest.approx(1.0, abs=1e-12)
    assert rose_correlation(a, -0.5 * a) == pytest.approx(-1.0, abs=1e-12)
    # cos 2t and sin 2t over the 18 bins of the half circle (one period of 2t): orthogonal
    assert rose_correlation(a, np.sin(2 * th)) == pytest.approx(0.0, abs=1e-12)
    # x = (-1, 0, 1), y = (-1, 1, 0): r = 1 / 2; a NaN bin (an empty one) is left out
    assert rose_correlation([1.0, 2.0, 3.0, np.nan], [1.0, 3.0, 2.0, 5.0]) == pytest.approx(0.5, abs=1e-12)
    assert rose_correlation(a, np.ones(N_BINS)) is None


def test_ensemble_rose_agreement_of_a_noisy_rose_is_its_reliability():
    """Roses read with noise: n samples of a rose of variance S over the bins plus independent
    noise of variance N (seeded).  Two samples correlate at S / (S + N); the seed-mean rose's
    split-half reliability is S / (S + N / n); a noiseless model correlates with the mean at its
    square root; a flat-noise model at about 0.  (Many bins, so that each estimate is tight.)"""
    from dem_validation.fracture_compare import ensemble_rose_agreement
    rng = np.random.default_rng(7)
    n, bins = 16, 4000
    th = np.linspace(-np.pi / 2, np.pi / 2, bins, endpoint=False)
    signal = np.cos(2 * th)                               # variance S = 1/2
    S, N = 0.5, 1.0
    dem = signal + rng.normal(0.0, np.sqrt(N), (n, bins))
    perfect = ensemble_rose_agreement(dem, np.tile(signal, (n, 1)))
    assert perfect["dem_pairwise_r"] == pytest.approx(S / (S + N), abs=0.02)
    assert perfect["dem_reliability"] == pytest.approx(S / (S + N / n), abs=0.02)
    assert perfect["mean_r"] == pytest.approx(np.sqrt(S / (S + N / n)), abs=0.02)
    assert perfect["mean_r_ceiling"] == pytest.approx(perfect["mean_r"], abs=0.02)
    unrelated = ensemble_rose_agreement(dem, rng.normal(0.0, 1.0, (n, bins)))
    assert abs(unrelated["mean_r"]) < 0.05
    clean = ensemble_rose_agreement(np.tile(signal, (n, 1)) * np.arange(1, n + 1)[:, None], np.tile(signal, (n, 1)))
    assert clean["dem_pairwise_r"] == pytest.approx(1.0) and clean["mean_r"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="same >= 4 seeds"):
        ensemble_rose_agreement(dem[:3], dem[:3])


def test_continuum_tension_damages_the_bins_along_the_load_first(smp, continuum_tension):
    """Vertical pull: the continuum's first growing bins are the bonds along the load (the normal
    of their crack plane along the pull), none near the horizontal grows by the peak, and the
    DEM's first growing bonds lie in the same cone, each within one bin (10 degrees, the rose's
    resolution: the DEM's first growth is one or a few bonds) of a continuum's first bin."""
    c = continuum_tension[1.0]
    first_c = set(first_growth_bins(c))
    assert first_c and first_c <= LOAD_AXIS_BINS
    g = np.array(_peak(c)["grown_fraction"])
    assert all(g[k] == 0.0 for k in HORIZONTAL_BINS)
    d = uniaxial(smp, MAT, "tension", FractureSettings(rate=1.0))
    first_d = set(first_growth_bins(d))
    assert first_d and first_d <= LOAD_AXIS_BINS
    def gap(a, b):
        return min(abs(a - b), N_BINS - abs(a - b))
    assert all(min(gap(k, j) for j in first_c) <= 1 for k in first_d)


def test_continuum_strength_rises_with_rate(continuum_tension):
    """Two decades of rate: the finite crack speed (Eq. 2 growth at <= v_max) and inertia raise
    the continuum's tensile strength."""
    s1, s100 = continuum_tension[1.0].strength_pa, continuum_tension[100.0].strength_pa
    assert s100 > 1.01 * s1


def test_part_of_the_rate_effect_is_the_finite_crack_speed_in_both_solvers(smp, continuum_tension):
    """A crack ten times faster (v_max_fraction 0.3 -> 3, in both solvers) takes part of the rise
    of the tensile strength from 1 to 100/s away, and leaves the rest (the inertia of a sample
    loaded within a few transits): measured, the DEM's rise 19.6 % -> 13.5 %, the continuum's
    3.6 % -> 1.0 %; asserted: at least a tenth of each rise goes, and the DEM keeps over 5 %."""
    from dataclasses import replace

    from dem_validation.fracture_continuum import uniaxial as continuum_uniaxial
    fast_crack = replace(MAT, v_max_fraction=10.0 * MAT.v_max_fraction)

    def rise(run, mat):
        s1, s100 = (run(smp, mat, "tension", FractureSettings(rate=r)).strength_pa for r in (1.0, 100.0))
        return s100 / s1 - 1.0
    c = continuum_tension[100.0].strength_pa / continuum_tension[1.0].strength_pa - 1.0
    assert 0.0 < rise(continuum_uniaxial, fast_crack) < 0.9 * c
    d = rise(uniaxial, MAT)
    d_fast = rise(uniaxial, fast_crack)
    assert 0.05 < d_fast < 0.9 * d


def test_continuum_tension_books_close(continuum_tension):
    """The comparison's tension runs (crack band, force concentration, no contacts): the work of
    the pulled top less the stored and kinetic energy gained is the law's accumulated release,
    within 0.1 % of the work (measured 0.01 %), at both rates; both are read from independent sums
    (the nodal work, the springs' energy at the end, the release of each growing bin)."""
    for res in continuum_tension.values():
        e = res.energies
        assert e["fracture"] > 0.1 * e["work"] and e["friction"] == e["switch_on"] == 0.0
        assert abs(e["balance_error"]) < 1e-3 * e["work"]


@pytest.mark.parametrize("test,rate", [("tension", 100.0), ("compression", 100.0), ("brazilian", 100.0),
                                       ("spall", 200.0)])
def test_command_writes_the_documented_keys(smp, tmp_path, test, rate):
    """Each of the four tests through the command: both blocks with every documented key, the
    rose over the 18 bins, the ratios and r computed from the blocks, the curves of both solvers,
    the figure; a real run in both (a peak, growth in the DEM's rose)."""
    smp.save(tmp_path / "sample.npz")
    assert main(["--test", test, "--rate", f"{rate:g}", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "comparison.json").read_text())
    for solver in ("dem", "continuum"):
        for k in KEYS:
            assert k in doc[solver], (solver, k)
        assert len(doc[solver]["damage_rose"]) == N_BINS
        assert doc[solver]["rate_per_s"] == rate
        assert doc[solver]["strength_pa"] > 1e6
    assert max(doc["dem"]["damage_rose"]) > 0.05            # beta0 = 0.05: some crack grew
    ratios = doc["ratios_continuum_over_dem"]
    assert ratios["strength_pa"] == pytest.approx(doc["continuum"]["strength_pa"] / doc["dem"]["strength_pa"])
    assert ratios["dissipated_j_per_m"] == pytest.approx(doc["continuum"]["dissipated_j_per_m"]
                                                         / doc["dem"]["dissipated_j_per_m"])
    assert doc["rose_r"] == pytest.approx(rose_correlation(doc["dem"]["damage_rose"], doc["continuum"]["damage_rose"]))
    with open(tmp_path / "curves.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert set(rows[0]) == {"solver", "time_s", "strain", "stress_pa"}
    assert {r["solver"] for r in rows} == {"dem", "continuum"}
    assert (tmp_path / "comparison.png").stat().st_size > 1000


@pytest.mark.parametrize("bad", [["--solvers", "dem,fem"], ["--solvers", "dem,dem"], ["--solvers", ""],
                                 ["--rate", "-1"], ["--rate", "nan"], ["--element-diameters", "0"],
                                 ["--element-diameters", "1e9"], ["--test", "shear"], ["--seed", "-3"],
                                 ["--nonlocal-diameters", "0"], ["--nonlocal-diameters", "nan"]])
def test_hostile_options_refused(bad, tmp_path, capsys):
    argv = (["--test", "tension"] if "--test" not in bad else []) + bad + ["--out", str(tmp_path / "o")]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]
    assert not (tmp_path / "o").exists()


def test_crack_band_and_nonlocal_radius_together_are_refused(tmp_path, capsys):
    argv = ["--test", "tension", "--band-diameters", "2", "--nonlocal-diameters", "1", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "'band_diameters' and 'nonlocal_diameters' are two regularisations" in err
    assert not (tmp_path / "o").exists()


def test_the_subcommand_routes_to_the_comparison(tmp_path):
    r = subprocess.run([sys.executable, "-m", "dem_validation", "fracture", "--test", "tension", "--solvers", "x"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert "python -m dem_validation fracture" in r.stderr and "--solvers" in r.stderr


def _curve_result(test, stress, growth_at):
    from dem_validation.fracture import FractureResult
    t = np.arange(len(stress), dtype=float)
    fg = None if growth_at is None else {"time": float(growth_at), "strain": 0.0, "stress": stress[growth_at]}
    return FractureResult(test, 1.0, t, t, np.asarray(stress, float), max(stress), 0.0, {}, [], {"first_growth": fg})


def test_first_peak_is_the_load_at_the_first_drop_after_growth():
    """A curve rising to 10, dropping to 8.5 (15 % below), rising to 20: the first peak is 10;
    a dip of 5 % is not a drop; a dip before the first growth (ringing) does not count; without
    growth, or for spall, there is none."""
    from dem_validation.fracture_compare import first_peak
    rise = [0.0, 4.0, 3.5, 7.0, 10.0, 8.5, 12.0, 20.0]
    assert first_peak(_curve_result("brazilian", rise, growth_at=3)) == 10.0
    shallow = [0.0, 5.0, 10.0, 9.6, 14.0, 11.0]
    assert first_peak(_curve_result("tension", shallow, growth_at=2)) == 14.0
    assert first_peak(_curve_result("tension", rise, growth_at=1)) == 4.0    # 4 -> 3.5: a 12.5 % drop after growth
    assert first_peak(_curve_result("tension", rise, growth_at=3)) == 10.0
    assert first_peak(_curve_result("tension", [0.0, 1.0, 2.0], growth_at=None)) is None
    assert first_peak(_curve_result("spall", rise, growth_at=3)) is None


def _initial_slope(res):
    """The stress-strain slope over the first half of the rise to the peak (a least-squares line;
    compression's strains are negative, its stresses positive: the slope of |strain|)."""
    e, ep = np.abs(res.strain), abs(res.strain_at_peak)
    m = (e > 0.1 * ep) & (e < 0.5 * ep)
    return float(np.polyfit(e[m], res.stress[m], 1)[0])


def test_relaxed_moduli_soften_the_continuum_at_the_same_first_crack_strain(smp, continuum_tension, tmp_path):
    """--stiffness-model relaxed: the sample's own non-affine tangents (statics) replace the affine
    moduli, an upper bound of the same network's (the relaxed state minimises the energy the affine
    one bounds), so the continuum's initial slope falls; Eq. 2 keeps the affine driving force, so
    the brittle peak comes at the same strain (within 3 %) and the strength falls by the ratio of
    the slopes (within 5 %).  (The DEM test's own slope, platens and contacts included, is not
    bounded by either: on this sample it is above both, on the 270 preset's seed 1 between them.)"""
    from dem_validation.fracture_continuum import ContinuumSettings, measure_relaxed_tensors
    path = measure_relaxed_tensors(smp, MAT, FractureSettings().beta0, tmp_path / "relaxed_tensors.npz")
    relaxed = continuum_uniaxial(smp, MAT, "tension", FractureSettings(rate=1.0),
                                 ContinuumSettings(relaxed_tensors=str(path)))
    affine = continuum_tension[1.0]
    s_rel, s_aff = _initial_slope(relaxed), _initial_slope(affine)
    assert s_rel < 0.97 * s_aff
    assert relaxed.strain_at_peak == pytest.approx(affine.strain_at_peak, rel=0.03)
    assert relaxed.strength_pa / affine.strength_pa == pytest.approx(s_rel / s_aff, rel=0.05)


def test_relaxed_moduli_are_refused_with_the_intact_closure(tmp_path, capsys):
    assert main(["--test", "compression", "--stiffness-model", "relaxed", "--closure", "intact",
                 "--out", str(tmp_path / "o")]) == 2
    assert "relaxed moduli cannot take" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_concentration_profile_puts_the_first_crack_and_the_band_in_the_worst_slab(smp):
    """`--concentration profile`: each element row takes its slab's c, with no seeded weak row, so
    at 1/s the first crack grows where Eq. 2 first reaches 1 in the most concentrated slab, at
    the strain 1 / (c_max sqrt(A)) of the law's intact bound A (within 2 %: the recorder's window
    is 0.6 % of it, and the ramp's waves load the block a little unevenly), and the band forms in
    that slab."""
    from dem_validation.fracture_continuum import ContinuumSettings
    res = continuum_uniaxial(smp, MAT, "tension", FractureSettings(rate=1.0), ContinuumSettings(concentration_profile=True))
    prof = res.extra["concentration_profile"]
    c, bottoms = np.array(prof["c"]), np.array(prof["slab_bottoms_m"])
    A1 = _intact_bound_at_c1(smp)
    assert res.extra["first_growth"]["strain"] == pytest.approx(1.0 / (c.max() * np.sqrt(A1)), rel=0.02)
    k = int(np.argmax(c))
    slab = bottoms[1] - bottoms[0]
    assert bottoms[k] - 0.5 * slab <= res.extra["band_position_m"] <= bottoms[k] + 1.5 * slab


def _intact_bound_at_c1(smp):
    """The law's Griffith bound A (Eq. 2's worst-bin ratio per unit strain squared) of the
    sample's intact material at c = 1 under a uniaxial stretch."""
    from dem_validation.force_concentration import law_bounds
    return float(law_bounds(smp, MAT, FractureSettings().beta0, np.array([[0.0, 1.0, 0.0]]))[0])


def test_concentration_profile_only_for_the_uniaxial_tests(tmp_path, capsys):
    argv = ["--test", "brazilian", "--concentration", "profile", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--concentration profile" in err[0] and "brazilian" in err[0]
    assert not (tmp_path / "o").exists()


def test_rows_of_their_own_strength_raise_the_rate_effect(smp, continuum_tension):
    """With each element row's own c (the sample's slabs) the block is heterogeneous along the
    load: at 100/s the loading wave passes the strong rows next to the pulled platen and the block
    breaks later, in a weak one, at a larger platen stress, so from 1 to 100/s the strength rises
    more than in the homogeneous block with the seeded weak row (docs/fracture.md section 6)."""
    from dem_validation.fracture_continuum import ContinuumSettings
    rows = {rate: continuum_uniaxial(smp, MAT, "tension", FractureSettings(rate=rate),
                                     ContinuumSettings(concentration_profile=True)).strength_pa for rate in (1.0, 100.0)}
    one = continuum_tension[100.0].strength_pa / continuum_tension[1.0].strength_pa
    assert rows[100.0] / rows[1.0] > one + 0.02


def test_contact_closure_softens_compression_where_the_intact_closure_does_not(smp):
    """Uniaxial compression: with the intact closure every compressed bin keeps k_n(0) and the
    load rises to the strain limit; with the contact closure (the DEM's: a severed pair touches
    through a frictional contact, a cracked one carries its bond) the shear cracks sever the
    oblique bins, the stress peaks and falls, and the severed bins' contacts carry what is left."""
    from dataclasses import replace as _replace
    from dem_validation.fracture_continuum import ContinuumSettings
    st = FractureSettings(rate=100.0)
    runs = {c: continuum_uniaxial(smp, MAT, "compression", st, ContinuumSettings(closure=c))
            for c in ("intact", "contact")}
    intact, contact = runs["intact"], runs["contact"]
    assert intact.stress[-1] >= 0.98 * intact.strength_pa          # still rising at the end
    assert contact.strength_pa < 0.8 * intact.strength_pa
    after = contact.stress[np.argmax(contact.stress):]
    assert after.min() < 0.8 * contact.strength_pa                 # it softens
    assert contact.stress[-1] > 0.1 * contact.strength_pa          # the contacts carry the rest
    # the DEM's dissipation measure, the work balance; the bonds' release is part of it
    assert contact.dissipated_key == "dissipated_balance" and intact.dissipated_key == "fracture"
    assert contact.energies["fracture"] > 0.0 and contact.energies["dissipated_balance"] > 0.0
    with pytest.raises(Exception, match="'closure' must be one of contact, intact"):
        _replace(ContinuumSettings(), closure="glued").check()


def test_contact_closure_books_close_the_solvers_balance(smp):
    """Compression at 1/s under the contact closure severs compressed bins: each contact that
    switches on holds phi k_c eps_n^2 / 2 at held strain, and the slipping ones do friction work
    (law.contact_stress keeps both).  With both booked the solver's balance closes to 3 % of the
    work (measured 2.3 %), where without them it would miss by over a fifth; the books are those
    the DEM keeps (tests/test_dem_fracture.py)."""
    from dem_validation.fracture_continuum import ContinuumSettings
    e = continuum_uniaxial(smp, MAT, "compression", FractureSettings(rate=1.0), ContinuumSettings(closure="contact")).energies
    assert e["switch_on"] - e["friction"] > 0.2 * e["work"] and e["friction"] > 0.0
    assert abs(e["balance_error"]) < 0.03 * e["work"]


def test_relaxed_moduli_with_the_contact_closure_soften_compression_by_the_tensors_ratio(smp, tmp_path):
    """Compression under the contact closure with the sample's relaxed tangents: before the first
    crack the block is under uniaxial strain, so its slope is C22; relaxed over affine it is the
    tensor file's C22 over Eq. 8's at beta0 (within 1 %; 0.2 % measured); the stress still peaks
    and softens, and the released energy is the relaxed bonds' (below the affine run's)."""
    from constitutive import law
    from constitutive.nonaffine import load_tensors
    from continuum.materials import granular_from_spec
    from dem_validation.fracture_continuum import ContinuumSettings, measure_relaxed_tensors
    from dem_validation.sample import continuum_material
    st = FractureSettings(rate=100.0)
    path = measure_relaxed_tensors(smp, MAT, st.beta0, tmp_path / "relaxed_tensors.npz")
    affine = continuum_uniaxial(smp, MAT, "compression", st, ContinuumSettings())
    relaxed = continuum_uniaxial(smp, MAT, "compression", st, ContinuumSettings(relaxed_tensors=str(path)))
    t = load_tensors(path)
    beta0 = np.full(t.n_bins, st.beta0)
    c22_rel = t.moduli(beta0)[1, 1]
    spec = continuum_material(smp, MAT, 2000.0, t.n_bins)
    c22_aff = law.voigt_array(granular_from_spec(spec, 1, beta0[None]))[0, 1, 1]       # Eq. 8's bin sum
    assert c22_rel < 0.97 * c22_aff
    assert _initial_slope(relaxed) / _initial_slope(affine) == pytest.approx(c22_rel / c22_aff, rel=0.01)
    after = relaxed.stress[np.argmax(relaxed.stress):]
    assert after.min() < 0.8 * relaxed.strength_pa
    assert relaxed.strength_pa < affine.strength_pa
    assert 0.0 < relaxed.energies["fracture"] < affine.energies["fracture"]


def test_contact_relaxation_is_one_on_a_perfect_lattice_and_below_on_a_packing(smp):
    """`contact_relaxation`: the touching pairs' contact network relaxed by statics against its
    affine stiffness.  On a perfect triangular lattice of touching disks every disk is a centre
    of symmetry and no fluctuation lowers the energy (ratio 1); on the seeded packing the
    disks' free moves take a large part of it."""
    from dem_validation.fracture_continuum import contact_relaxation
    from dem_validation.longwave import lattice_sample
    assert contact_relaxation(lattice_sample(0.0, nx=8, ny=30, delta=-1e-4), MAT) == pytest.approx(1.0, abs=1e-9)
    assert 0.1 < contact_relaxation(smp, MAT) < 0.9


def test_relaxed_contacts_unload_the_split_brazilian_disk_further_at_the_same_strength(smp):
    """The contacts act once a bin is severed: scaling them by the contact network's relaxation
    leaves the Brazilian disk's peak (its first split) alone and lowers what its split halves
    carry at the end."""
    from dem_validation.fracture_continuum import ContinuumSettings, brazilian
    st = FractureSettings(rate=2.0)
    affine, relaxed = (brazilian(smp, MAT, st, ContinuumSettings(contacts=c)) for c in ("affine", "relaxed"))
    assert relaxed.strength_pa == pytest.approx(affine.strength_pa, rel=0.01)
    assert relaxed.stress[-1] < 0.9 * affine.stress[-1]


@pytest.mark.parametrize("argv, word", [(["--test", "tension", "--contacts", "relaxed"], "compresses no crack"),
                                        (["--test", "compression", "--closure", "intact", "--contacts", "relaxed"],
                                         "the intact closure has none")])
def test_relaxed_contacts_need_the_contact_closure(argv, word, tmp_path, capsys):
    assert main(argv + ["--out", str(tmp_path / "o")]) == 2
    assert word in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_fast_compression_leaves_the_continuum_s_axis_bins_uncut_where_the_dem_cracks_every_orientation(smp):
    """Compression at 100/s, before any band forms: the block's strain is uniaxial, so a bin at
    angle theta has e_n = e22 sin^2 theta < 0 and a shear e22 sin theta cos theta, zero along both
    axes, and Eq. 2 (which a compressed crack's normal stress does not drive) grows nothing in the
    bins within 10 degrees of the axes; the DEM's bonds crack at every orientation (measured at
    least 0.15 of each bin's bonds).  Those uncut bins carry the load at the run's end: the bins
    within 20 degrees of the vertical, under a twentieth of which have grown (measured 0.02), carry
    over 0.6 of the block's S22 (measured 0.77; their cemented bonds' stress from the strains,
    `law.voigt_stress` of a law with every other bin severed).  At 1/s, where the continuum's band
    forms, every bin grows.  What the mean-field law misses here is the non-affine load of the
    DEM's bonds along the axes."""
    from constitutive import law
    from continuum import kernels
    from dem_validation.fracture_continuum import ContinuumRun, ContinuumSettings
    axis_bins = [0, 8, 9, 17]
    kept = {}

    class Kept(ContinuumRun):
        def __init__(self, sim, *args):
            super().__init__(sim, *args)
            kept["run"] = self

    def end_grown(res):
        return np.array(_peak(res, "end")["grown_fraction"])
    fast = FractureSettings(rate=100.0)
    res = continuum_uniaxial(smp, MAT, "compression", fast, ContinuumSettings(closure="contact"), run_class=Kept)
    cont = end_grown(res)
    assert np.all(cont[axis_bins] == 0.0) and cont.max() > 0.5
    assert np.all(end_grown(uniaxial(smp, MAT, "compression", fast)) > 0.1)
    sim = kept["run"].sim
    gl = sim.material.law
    near = np.abs(np.degrees(gl.theta)) >= 70.0
    strains = np.empty((sim.n_points * sim.n_el, 3))
    kernels.own_strains(sim.tri, sim.G, sim.u, strains)
    beta = gl.beta.copy()
    beta[:, ~near] = gl.fabric.alpha
    vertical = law.GranularLaw(gl.fabric, gl.n_elements, beta, n_theta=gl.n_theta)
    s22 = np.array([law.voigt_stress(vertical.voigt, p, *strains[p])[1] for p in range(strains.shape[0])])
    w = sim.point_weights()
    assert (w @ s22) / (w @ sim.S[:, 1]) > 0.6
    assert np.mean(kept["run"].grown()[:, near]) < 0.05
    slow = continuum_uniaxial(smp, MAT, "compression", FractureSettings(rate=1.0), ContinuumSettings(closure="contact"))
    assert np.all(end_grown(slow) > 0.1)
