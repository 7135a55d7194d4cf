"""The continuum Brazilian disk's caps (held in x or sliding) and how a tensile band opens in
each solver (fracture_cascade), docs/fracture.md section 6."""
import numpy as np
import pytest

from dem_validation.fracture import FractureSettings
from dem_validation.fracture_cascade import CUT_LEVEL, CutClock, band_cut_times, single_crack_cut_time, tension_cascade
from dem_validation.fracture_compare import main
from dem_validation.fracture_continuum import ContinuumSettings, brazilian
from test_dem_fracture import MAT, smp  # noqa: F401


def test_sliding_caps_let_the_cap_nodes_spread_where_held_ones_stay(smp):  # noqa: F811
    """The Brazilian disk's caps held in x keep their nodes' x; sliding caps let the rim under
    them spread away from the load axis as the disk is squeezed (Poisson)."""
    st = FractureSettings(rate=100.0, max_strain=0.001)
    spread = {caps: brazilian(smp, MAT, st, ContinuumSettings(caps=caps)).extra["cap_spread_m"]
              for caps in ("held", "sliding")}
    assert spread["held"] == 0.0
    assert spread["sliding"] > 0.0


def test_caps_option_only_for_the_brazilian_disk(tmp_path, capsys):
    assert main(["--test", "tension", "--caps", "sliding", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--caps sliding" in err[0] and "tension" in err[0]
    assert not (tmp_path / "o").exists()


def test_band_cut_times_reads_the_band_members_only():
    clock = CutClock(6)
    clock.tick(1.0, np.array([0.6, 0.1, 0.0, 0.0, 0.0, 0.9]))
    clock.tick(2.0, np.array([0.7, 0.5, 0.2, 0.0, 0.0, 1.0]))
    clock.tick(4.0, np.array([0.7, 0.6, 0.5, 0.0, 0.0, 1.0]))
    assert np.array_equal(clock.cut_time[[0, 1, 2, 5]], [1.0, 2.0, 4.0, 1.0]) and np.isnan(clock.cut_time[3])
    coord = np.array([0.0, 0.1, -0.1, 0.05, 5.0, 5.0])       # members 4 and 5 far from the band at 0
    b = band_cut_times(clock.cut_time, coord, 0.0, 0.05, t_first_growth=0.5)
    assert (b["members"], b["cut"]) == (4, 3)
    assert b["first_cut_after_growth_s"] == 0.5
    assert b["after_first_cut_s"]["0.5"] == 1.0 and b["after_first_cut_s"]["0.9"] == pytest.approx(2.6)


def test_a_row_of_identical_elements_cuts_at_once_where_the_dem_band_cuts_bond_after_bond(smp):  # noqa: F811
    """At 100/s the continuum's seeded weak row is cut across its width in one step: at least half
    of its band's cut elements are cut with the first; the DEM's band takes longer than one
    crack's own cut time, one bond after another (the medians of the later cuts)."""
    out = tension_cascade(smp, MAT, FractureSettings(rate=100.0))
    tc = single_crack_cut_time(MAT, FractureSettings().beta0, float(np.mean(smp.rad)))
    assert tc == pytest.approx(CUT_LEVEL * (MAT.alpha - FractureSettings().beta0) * np.mean(smp.rad) / MAT.v_max)
    c, d = out["continuum"], out["dem"]
    assert c["cut"] >= 2 and d["cut"] >= 2
    assert c["after_first_cut_s"]["0.5"] == 0.0
    assert d["after_first_cut_s"]["0.5"] > 2.0 * tc


def test_before_any_crack_the_dem_caps_load_passes_through_their_bonds(smp):  # noqa: F811
    """`cap_bond_readings` on a DEM disk squeezed short of its first crack: no cap link severed,
    and the cap links carry the caps' load (the share the grain contacts take is a few per cent)."""
    from dem_validation.fracture import brazilian as dem_brazilian
    res = dem_brazilian(smp, MAT, FractureSettings(rate=100.0, max_strain=0.0005))
    c = res.extra["caps_at_end"]
    assert res.extra["first_growth"] is None and c["cap_bonds"] > 0
    assert c["cap_bonds_severed_fraction"] == 0.0
    assert 0.9 < c["cap_load_share_bonds"] < 1.1


def test_spall_below_its_window_grows_no_crack_and_far_above_it_the_continuum_stops_cleanly(smp):  # noqa: F811
    """A pulse a decade below the spall rates leaves every bond and bin uncracked in both solvers;
    a decade above them the continuum's run stops with the time step's reason (docs/fracture.md,
    spall over two decades)."""
    from dem_validation.errors import UnstableRunError
    from dem_validation.fracture import run_test as dem_test
    from dem_validation.fracture_continuum import run_test as continuum_test
    low = FractureSettings(rate=20.0)
    for fn in (dem_test, continuum_test):
        res = fn("spall", smp, settings=low)
        assert max(res.extra["damage_profile"]) == 0.0 and res.strength_pa > 0
    with pytest.raises(UnstableRunError, match="time step"):
        continuum_test("spall", smp, settings=FractureSettings(rate=2000.0))


def test_an_uncracked_dem_disk_passes_the_caps_load_through_its_mid_section_by_its_bonds(smp):  # noqa: F811
    """Static equilibrium of the DEM's section reading (`fracture_analysis.section_load`, bonds and
    `DEM.contact_loads`): a disk squeezed slowly with cracks that cannot grow carries the caps'
    load through its horizontal mid-section, to 1 % (measured 0.03 %), all of it through bonds."""
    from dem_validation.fracture import brazilian as dem_brazilian
    res = dem_brazilian(smp, MAT, FractureSettings(rate=1.0, max_strain=1e-3, beta0=1e-9))
    s = res.extra["section_at_end"]
    assert s["caps_load_n_per_m"] > 0.0
    assert s["section_load_n_per_m"] == pytest.approx(s["caps_load_n_per_m"], rel=0.01)
    assert s["section_share_bonds"] == pytest.approx(1.0, abs=1e-12)
    assert s["severed_fraction"] == 0.0 and s["severed_touching_fraction"] is None


def test_dem_contact_loads_are_the_kernels_contact_forces(smp):  # noqa: F811
    """`DEM.contact_loads` summed per disk is the force kernels.contact_forces puts on it, on a
    sample whose bonds are all severed (every touching pair a contact)."""
    from dem_validation import kernels as K
    dem = smp.to_dem(MAT)
    dem.bflt[K.B_BETA] = dem.bflt[K.B_ALPHA]
    dem.set_time_step()
    dem.run(20)
    i, j, fx, fy = dem.contact_loads()
    assert i.size > 0
    want = np.zeros((2, dem.n))
    dem.refresh_neighbours()
    K.contact_forces(dem.pos, dem.vel, dem.omg, dem.rad, want, np.zeros(dem.n), dem.bflt, dem.nl_ptr, dem.nl_j,
                     dem.nl_b, dem.nl_ut.copy(), dem.prm[K.P_KCN], dem.prm[K.P_KCT], dem.prm[K.P_MU], 0.0,
                     dem.width)
    got = np.zeros((2, dem.n))
    np.add.at(got[0], i, fx)
    np.add.at(got[1], i, fy)
    np.add.at(got[0], j, -fx)
    np.add.at(got[1], j, -fy)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_the_continuum_disk_s_mid_section_is_all_bonds_uncracked_and_mostly_contacts_once_split(smp):  # noqa: F811
    """`fracture_continuum.section_load`: before any crack the cemented bins carry the whole
    mid-section (share 1); at the end of a 2/s disk, split along its load axis, the severed bins'
    contacts carry most of what the section still carries."""
    before = brazilian(smp, MAT, FractureSettings(rate=1.0, max_strain=1e-3, beta0=1e-9)).extra["section_at_end"]
    assert before["section_load_n_per_m"] > 0 and before["section_share_bonds"] == pytest.approx(1.0, abs=1e-9)
    assert before["severed_fraction"] == 0.0 and before["severed_compressed_fraction"] is None
    after = brazilian(smp, MAT, FractureSettings(rate=2.0)).extra["section_at_end"]
    assert after["section_load_n_per_m"] > 0 and 0.0 < after["section_share_bonds"] < 0.5
    assert 0.0 < after["severed_fraction"] < 1.0 and 0.0 < after["severed_compressed_fraction"] <= 1.0


def test_the_contact_closure_s_books_converge_at_first_order_under_crushing(smp):  # noqa: F811
    """A spall pulse at crushing speed severs many bins in compression: the contacts' switch-on
    gain is a fifth of the work, and the books that count it (with the friction) close to a few
    per cent, that error halving with the time step (first order: the two sums' quadratures;
    measured 2.2, 1.2, 0.6 % at safety 0.5, 0.25, 0.125)."""
    from dem_validation.fracture_continuum import run_test as continuum_test
    err = {}
    for safety in (0.5, 0.25):
        e = continuum_test("spall", smp, MAT, FractureSettings(rate=1000.0), ContinuumSettings(safety=safety)).energies
        assert e["switch_on"] - e["friction"] > 0.15 * e["work"]
        err[safety] = abs(e["balance_error"]) / e["work"]
    assert err[0.5] < 0.04 and err[0.25] < 0.7 * err[0.5]
