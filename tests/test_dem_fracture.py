"""DEM fracture tests (docs/fracture.md) on a small seeded sample: which bonds crack in tension,
Eq. 2's cone, the rate effect, the energy books; the other set-ups; the CLI's bad options."""
import json
from dataclasses import replace

import numpy as np
import pytest

from dem_validation.errors import DEMInputError
from dem_validation.fracture import FractureSettings, brazilian, run_test, uniaxial
from dem_validation.fracture_analysis import bending_over_tension, critical_cone, static_force_factor
from dem_validation.fracture_cli import main as cli_main
from dem_validation.fracture_run import rose_bins
from dem_validation.materials import Material
from dem_validation.sample import SampleSettings, bond_geometry, build_sample

MAT = Material()
LOAD_AXIS_BINS = {0, 1, 16, 17}        # bond orientation within 20 degrees of the vertical load axis
HORIZONTAL_BINS = {7, 8, 9, 10}         # within 20 degrees of the horizontal


@pytest.fixture(scope="module")
def smp():
    return build_sample(SampleSettings(n=200, width_diameters=12.0, delta_max=0.5, seed=3))


@pytest.fixture(scope="module")
def tension(smp):
    return uniaxial(smp, MAT, "tension", FractureSettings(rate=1.0))


@pytest.fixture(scope="module")
def compression(smp):
    return uniaxial(smp, MAT, "compression", FractureSettings(rate=1.0))


def _peak(res):
    return next(r for r in res.roses if r["label"] == "peak")


def test_rose_bins_edges():
    # bins (-90 + 10k, -80 + 10k]: 90 deg (vertical) in the last bin, -89.9 in the first, 0 in bin 8
    deg = np.array([90.0, -89.9, -80.0, -79.9, 0.0, 0.1])
    assert rose_bins(np.deg2rad(deg)).tolist() == [17, 0, 0, 1, 8, 9]


def test_tension_cracks_bonds_along_the_load_first(tension):
    """Vertical pull: the first bonds to grow, and the most grown bins at the peak, are those whose
    axis (the normal of their cement's crack plane) lies along the load; none near the horizontal."""
    first = next(r for r in tension.roses if r["label"] == "first growth")
    g0 = np.array(first["grown_fraction"])
    assert set(np.flatnonzero(g0 > 0)) <= LOAD_AXIS_BINS
    g = np.array(_peak(tension)["grown_fraction"])
    assert int(np.argmax(g)) in LOAD_AXIS_BINS
    assert all(g[k] == 0.0 for k in HORIZONTAL_BINS)


def test_growing_bins_lie_in_eq2_cone(tension, smp):
    """Eq. 2's ratio for the macroscopic stress at first growth (measured syy, bond sxx, sxy), with
    bond forces from the static hypothesis: every bin grown by the peak has a ratio at least half the
    largest (the stated tolerance: bond forces scatter about the mean field, so the threshold is not
    compared, only the cone), and the ratio's maximum is on the load axis."""
    fg = tension.extra["first_growth"]
    sig = (fg["bond_stress"][0], fg["stress"], fg["bond_stress"][2])
    _, d, _ = bond_geometry(smp)
    _, f = critical_cone(sig, tension.extra["area_m2"], smp.n_bonds, d.mean(), MAT.alpha, 0.05,
                         smp.rad.mean(), MAT)
    assert int(np.argmax(f)) in {0, 17}
    grown = np.flatnonzero(np.array(_peak(tension)["grown_fraction"]) > 0)
    assert grown.size >= 2
    assert np.all(f[grown] >= 0.5 * f.max())
    # the mean field's own threshold sits above the first-growth stress: the first bond carries more
    # than the mean (the static hypothesis alone would predict no growth yet)
    assert f.max() < 1.0


def test_static_force_factor_recovers_stress_on_isotropic_fan():
    """The static hypothesis' factor: bonds of length d on a fine isotropic fan carrying a sigma:nn,
    a sigma:nt give back sigma by the virial (1/A) sum F (x) d."""
    n, d, A = 3600, 2e-3, 1.0
    th = (np.arange(n) + 0.5) * np.pi / n
    sig = np.array([[1.0e6, 3.0e5], [3.0e5, -2.0e6]])
    a = static_force_factor(A, n, d)
    nv = np.stack([np.cos(th), np.sin(th)])
    tv = np.stack([-np.sin(th), np.cos(th)])
    F = a * (np.einsum("ib,ij,jb->b", nv, sig, nv) * nv + np.einsum("ib,ij,jb->b", tv, sig, nv) * tv)
    back = np.einsum("ib,jb->ij", F, d * nv) / A
    assert np.allclose(back, sig, rtol=1e-9, atol=1e-3)


def test_strength_rises_with_rate(smp, tension):
    """Two decades: a crack needs >= (alpha - beta0) R / v_max to cross a bond and the sample needs
    transit times to unload, so the faster pull reaches a higher peak (measured +20 %; asserted +5 %;
    a quarter of the rise is the crack speed, docs/fracture.md section 2)."""
    fast = uniaxial(smp, MAT, "tension", FractureSettings(rate=100.0))
    assert fast.strength_pa > 1.05 * tension.strength_pa


def test_energy_books_close_without_friction(smp):
    """External work - (stored + kinetic) gained = the springs' energy lost where cracks grew, when
    contacts have no friction (friction is the one other sink): within 2.5 % at rate 10/s and the
    default step (measured 1.7 %), and the remainder shrinks at least 4x when dt is divided by 4
    (measured 11x): integration error, not a missing term."""
    mat = replace(MAT, friction=0.0)
    coarse, fine = (uniaxial(smp, mat, "tension", FractureSettings(rate=10.0, safety=s)).energies for s in (0.8, 0.2))
    assert coarse["released"] > 0.5                    # a real fracture, J/m
    assert abs(coarse["balance_minus_released"]) < 0.025 * coarse["released"]
    assert abs(fine["balance_minus_released"]) < 0.25 * abs(coarse["balance_minus_released"])
    # Eq. 2's charge, 2 T x crack length, is a fraction of the energy the bonds lose (docs/fracture.md)
    assert 0.0 < coarse["surface"] < coarse["dissipated_balance"]


def test_energy_books_elastic_run_conserve(smp):
    """No growth (beta0 = 1e-9: Eq. 2's ratio, proportional to beta, stays far below 1): the work of
    the platens is the stored + kinetic energy to 0.1 %."""
    res = uniaxial(smp, MAT, "tension", FractureSettings(rate=1.0, max_strain=6e-4, beta0=1e-9))
    e = res.energies
    assert e["growth_events"] == 0
    assert abs(e["dissipated_balance"]) < 1e-3 * e["work"]


def test_brazilian_splits_along_the_load(smp):
    """Brazilian disk: the centre is in horizontal tension (2P/(pi D)) under the vertical load, so the
    bonds that crack first and most by the peak are the near-horizontal ones, opposite to uniaxial
    tension's, and the first crack is inside the disk's central half, not at a cap."""
    res = brazilian(smp, MAT, FractureSettings(rate=2.0))
    first = next(r for r in res.roses if r["label"] == "first growth")
    assert set(np.flatnonzero(np.array(first["grown_fraction"]) > 0)) <= HORIZONTAL_BINS
    x, y = np.array(res.extra["first_growth"]["bond_midpoints_m"])
    D = res.extra["diameter_m"]
    assert np.all(np.hypot(x - 0.5 * smp.width, y - res.extra["centre_y_m"]) < 0.25 * D)
    assert int(np.argmax(_peak(res)["grown_fraction"])) in HORIZONTAL_BINS
    assert res.extra["bonds_kept"] < smp.n_bonds and res.strength_pa > 0


def test_energy_books_close_with_friction_and_the_contacts_switch_on(compression):
    """Compression crushes the sample: bonds are cut through in compression, and the contact that
    then switches on at the pair's overlap (a pair joined by an intact bond interacts only
    through it) holds energy the work never put there; the sliding contacts do friction work.
    Both are booked apart (kernels.contact_forces' friction, fracture_run's switch-on), and the
    work balance is the bonds' release + friction - switch-on to 2 % of the work (measured
    0.8 %), where leaving out either would miss it by over 15 %."""
    e = compression.energies
    assert e["friction"] > 0.15 * e["work"] and e["switch_on"] > 0.15 * e["work"]
    assert abs(e["balance_error"]) < 0.02 * e["work"]


def test_compression_cracks_oblique_bonds_and_is_stronger(smp, tension, compression):
    """Uniaxial compression: a compressed bond's crack sees no normal stress (Eq. 2 with sigma_n = 0),
    so only the shear on oblique bonds grows cracks: the first growth is between 20 and 70 degrees
    from the horizontal, and Eq. 2's mean-field ratio for that stress peaks there too; the peak is
    several times the tensile one (measured 7.4x; asserted > 3x)."""
    res = compression
    first = next(r for r in res.roses if r["label"] == "first growth")
    oblique = set(range(2, 7)) | set(range(11, 16))
    assert set(np.flatnonzero(np.array(first["grown_fraction"]) > 0)) <= oblique
    fg = res.extra["first_growth"]
    _, d, _ = bond_geometry(smp)
    _, f = critical_cone((fg["bond_stress"][0], -fg["stress"], fg["bond_stress"][2]), res.extra["area_m2"],
                         smp.n_bonds, d.mean(), MAT.alpha, 0.05, smp.rad.mean(), MAT)
    assert int(np.argmax(f)) in oblique
    assert res.strength_pa > 3.0 * tension.strength_pa


def test_spall_plane_follows_the_pulse_length(smp):
    """Spall: the compressive pulse reflects at the free top as tension, at full amplitude from half
    a pulse length c t0 / 2 below the top; the most damaged slab sits there (within 1.5 slabs of one
    mean diameter; measured +1 slab for both pulses) and moves down with a longer pulse."""
    depth = {}
    for pulse in (0.3, 0.6):
        res = run_test("spall", smp, MAT, FractureSettings(rate=200.0, spall_pulse=pulse))
        x = res.extra
        slab = 2.0 * float(np.mean(smp.rad))
        assert abs(x["spall_depth_m"] - x["expected_depth_m"]) < 1.5 * slab
        assert x["spall_severed_fraction"] > 2.0 * np.mean(x["damage_profile"])
        depth[pulse] = x["spall_depth_m"]
    assert depth[0.6] > depth[0.3] + slab


def test_cli_refuses_a_bad_sample_file(tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "sample.npz").write_bytes(b"not a sample")
    assert cli_main(["--test", "tension", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "sample.npz" in err and "Traceback" not in err


def test_rate_too_slow_is_refused(smp):
    with pytest.raises(DEMInputError, match="--rate"):
        uniaxial(smp, MAT, "tension", FractureSettings(rate=1e-6))


def test_cli_writes_json_csv_png(tmp_path):
    out = tmp_path / "fr"
    assert cli_main(["--test", "tension", "--rate", "100", "--preset", "270", "--out", str(out)]) == 0
    doc = json.loads((out / "dem_fracture.json").read_text())
    for key in ("strength_pa", "strain_at_peak", "dissipated_j_per_m", "damage_rose", "rate_per_s", "curve"):
        assert key in doc
    assert len(doc["damage_rose"]) == 18 and doc["rate_per_s"] == 100.0
    curve = np.loadtxt(out / "dem_fracture.csv", delimiter=",", skiprows=1)
    assert curve.shape[1] == 3 and np.isclose(curve[:, 2].max(), doc["strength_pa"])
    assert (out / "dem_fracture.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv, word", [
    (["--test", "bend"], "--test"),
    (["--test", "tension", "--rate", "-1"], "--rate"),
    (["--test", "tension", "--rate", "nan"], "--rate"),
    (["--test", "tension", "--beta0", "0.7"], "--beta0"),
    (["--test", "tension", "--preset", "99"], "--preset"),
    (["--test", "tension", "--v-max-fraction", "0"], "--v-max-fraction"),
])
def test_cli_bad_options_exit_2(argv, word, capsys):
    with pytest.raises(SystemExit) as exc:
        cli_main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert word in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_bending_over_tension_is_a_linear_ligament_stress_edge_over_mean():
    """A linear stress s0 + s1 y across the ligament (width a = 2 R (alpha - beta)), integrated
    numerically into F_n and M: the bending term over the tensile one is the edge's s1 a / 2 over the
    mean s0; a bond without tension (F_n <= 0) gives inf."""
    R, alpha, beta = 1.3e-3, 0.45, 0.12
    a = 2.0 * R * (alpha - beta)
    y, w = np.polynomial.legendre.leggauss(8)
    y, w = 0.5 * a * y, 0.5 * a * w
    s0 = 2.0e6
    for s1 in (0.0, 3.0e9, -7.5e9):
        F, M = np.sum(w * (s0 + s1 * y)), np.sum(w * (s0 + s1 * y) * y)
        assert bending_over_tension(F, M, alpha, beta, R) == pytest.approx(abs(s1) * 0.5 * a / s0, rel=1e-12, abs=1e-12)
    assert np.isinf(bending_over_tension(-1.0, 0.1, alpha, beta, R))
