"""Wave runs, the tables' rows and the command line (on small samples)."""
import csv
import json
import math

import numpy as np
import pytest

from constitutive import damage, theory
from dem_validation.__main__ import main
from dem_validation.materials import Material
from dem_validation.sample import SampleSettings, build_sample
from dem_validation.tables import COLUMNS, paper_rows, row_pattern
from dem_validation.waves import WaveSettings, wave_run

MAT = Material()


@pytest.fixture(scope="module")
def small():
    return build_sample(SampleSettings(n=200, width_diameters=14.0, seed=5))


def test_rows_map_to_the_papers_patterns():
    """The 42 rows' patterns reproduce the paper's Angular Integral column (4 decimals)."""
    rows = paper_rows()
    assert len(rows) == 42 and sum(r["table"] == 1 for r in rows) == 18
    for r in rows:
        ai = theory.angular_integral(row_pattern(r), r["wave"], MAT.alpha)
        assert ai == pytest.approx(r["paper_angular_integral"], abs=6e-5)
    assert row_pattern(rows[0]).spec["kind"] == "isotropic"
    assert row_pattern(rows[6]).spec == damage.case1(0.05, 0.40, 0.0).spec


def test_wave_run_is_linear_and_below_the_voigt_bound(small):
    """Small amplitude: no crack grows, the speed does not depend on the amplitude, and the
    measured speed stays below the affine (Voigt, upper-bound) speed of the same bonds."""
    pat = damage.isotropic(0.05)
    a = wave_run(small, MAT, pat, "p", WaveSettings(v0=0.01))
    b = wave_run(small, MAT, pat, "p", WaveSettings(v0=0.1))
    assert a["beta_changed"] == 0 and b["beta_changed"] == 0
    assert b["speed"] == pytest.approx(a["speed"], rel=1e-4)
    assert a["speed"] < a["affine_c_p"]
    s = wave_run(small, MAT, pat, "s")
    assert s["speed"] < s["affine_c_s"]
    # bond shear stiffness breaks the Cauchy relation: c_p / c_s below sqrt(3)
    assert 1.2 < a["speed"] / s["speed"] < math.sqrt(3.0)


def test_tables_cli_writes_outputs_and_refuses_a_mismatched_sample(tmp_path, capsys):
    out = tmp_path / "t270"
    assert main(["tables", "--sample", "270", "--out", str(out), "--workers", "1"]) == 0
    with open(out / "tables.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0].keys()) == COLUMNS and len(rows) == 42
    summary = json.loads((out / "summary.json").read_text())
    ff = summary["form_factor"]
    K = np.array([float(r["form_factor"]) for r in rows])
    assert ff["all"]["mean"] == pytest.approx(K.mean(), rel=1e-5)
    assert ff["all"]["percent"] == pytest.approx(100 * K.std() / K.mean(), rel=1e-3)
    assert summary["max_bonds_with_changed_beta"] == 0
    assert summary["seed"] == 1 and "code_version" in summary and "theory_comparison" in summary
    for name in ("fig3_sample", "fig4_orientation", "fig5_case1_phi0", "fig6_case1_phi90", "fig7_form_factors",
                 "fig8_form_factors"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    # a 270 run is its own Fig. 8 sample: no second sample is built
    assert summary["sample_270"]["form_factor"] == ff and not (out / "sample_270.npz").exists()
    # the saved sample is reused; asking for another seed is a clear error (exit 2)
    assert main(["tables", "--sample", "270", "--out", str(out), "--seed", "9"]) == 2
    err = capsys.readouterr().err
    assert "sample.npz" in err and "seed" in err


def test_a_failing_row_is_reported_and_the_others_run(small):
    """A row whose time step is refused (safety 1.5 > the stability bound) comes back as NaN
    with the reason; rows are independent."""
    from dem_validation.tables import run_tables
    rows = paper_rows()[:2]
    bad = run_tables(small, MAT, WaveSettings(safety=1.5), workers=1, rows=rows)
    assert all(math.isnan(r["speed"]) and "exceeds the stability bound" in r["error"] for r in bad)
    good = run_tables(small, MAT, WaveSettings(), workers=1, rows=rows)
    assert all(r["error"] is None and r["speed"] > 0 for r in good)
