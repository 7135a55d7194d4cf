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
