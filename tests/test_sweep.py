"""Sweeps (continuum.sweep): the points of a sweep are the runs done one by one, a failed point
is a row of sweep.csv and sets the exit status, hostile --vary values are refused before
anything runs (exit 2, no traceback)."""
import csv
import json
from pathlib import Path

import pytest

from continuum import case, runner, sweep
from continuum.__main__ import main

ROOT = Path(__file__).resolve().parents[1]
WAVE = ["mesh.ny=100", "solver.t_end=4.5e-4", "output.every=1.5e-4", "output.history_every=2e-6"]


def sweep_args(out, *vary, case_dir="plane_wave_p", extra=()):
    args = ["sweep", str(ROOT / "cases" / case_dir), "--out", str(out), *extra]
    for v in vary:
        args += ["--vary", v]
    for o in WAVE:
        args += ["--set", o]
    return args


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_two_point_sweep_equals_the_runs_one_by_one(tmp_path, capsys):
    """material.density = 2070, 1035 on 2 local workers: each point's summary figures are those of
    the same case run directly, and the measured speeds scale as 1 / sqrt(density) (x sqrt 2)."""
    out = tmp_path / "sw"
    assert main(sweep_args(out, "material.density=2070.0,1035.0", extra=["--workers", "2"])) == 0
    rows = read_rows(out / "sweep.csv")
    assert [r["material.density"] for r in rows] == ["2070.0", "1035.0"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for r in rows:
        c = case.load(ROOT / "cases" / "plane_wave_p", WAVE + [f"material.density={r['material.density']}"])
        direct = runner.run(c, tmp_path / f"direct_{r['k']}", progress=False)
        point = json.loads((out / r["dir"] / "summary.json").read_text())
        for k in sweep.KEY_FIGURES:
            if k in direct:
                assert point[k] == direct[k], k
                assert r[k] == repr(direct[k]), k
    ratio = float(rows[1]["measured_speed_m_s"]) / float(rows[0]["measured_speed_m_s"])
    assert ratio == pytest.approx(2 ** 0.5, rel=0.01)


def test_a_failed_point_is_reported_and_sets_the_exit_status(tmp_path, capsys):
    """solver.max_steps = 10 makes point 0 refuse to run (t_end / dt steps); point 1 runs: exit 3,
    the row holds the error."""
    out = tmp_path / "sw"
    code = main(sweep_args(out, "solver.max_steps=10,1000000"))
    err = capsys.readouterr().err
    assert code == 3 and "Traceback" not in err
    rows = read_rows(out / "sweep.csv")
    assert rows[0]["status"] == "error" and "more than max_steps = 10" in rows[0]["message"]
    assert rows[1]["status"] == "ok"
    assert "point 0 (plane_wave_p_0): error" in err


@pytest.mark.parametrize("vary,message", [
    (["material.densty=1000.0,2000.0"], r"--vary point 0 \(material.densty=1000.0\): .*unknown key 'densty'"),
    (["material.density="], r"--vary 'material.density=': an empty value"),
    (["material.density=1000.0,,2000.0"], r"an empty value"),
    (["density=1000.0"], r"expected section.key=v1,v2"),
    (["material.density"], r"expected section.key=v1,v2"),
    (["material.density=1000.0", "material.density=2000.0"], r"material.density is varied twice"),
    (["material.density=" + ",".join(str(1000.0 + k) for k in range(17)),
      "material.nu_b=" + ",".join(str(0.01 * k) for k in range(17))],
     r"17 x 17 = 289 points, more than MAX_POINTS = 256"),
    (["material.density=" + ",".join(["1000.0"] * 300)], r"300 values, more than a sweep's 256 points"),
    (["material.density=-5.0,1000.0"], r"--vary point 0 .*key 'density': expected a positive value"),
])
def test_hostile_vary_refused(tmp_path, capsys, vary, message):
    import re
    out = tmp_path / "sw"
    code = main(sweep_args(out, *vary))
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert re.search(message, err), err
    assert not (out / "sweep.csv").exists()


def test_no_vary_and_bad_executor_refused(tmp_path, capsys):
    assert main(sweep_args(tmp_path / "a")) == 2
    assert "expected at least one section.key=v1,v2" in capsys.readouterr().err
    assert main(sweep_args(tmp_path / "b", "material.density=1000.0", extra=["--executor", "slurm"])) == 2
    assert "--executor 'slurm': expected one of ['local', 'mpi']" in capsys.readouterr().err
    assert main(sweep_args(tmp_path / "c", "material.density=1000.0", extra=["--workers", "0"])) == 2
    assert "--workers 0: expected 1.." in capsys.readouterr().err


def test_mpi_executor_without_mpi4py_names_the_extra(tmp_path, capsys, monkeypatch):
    """With mpi4py not importable (hidden here), --executor mpi is refused with the extra to install."""
    import sys
    monkeypatch.setitem(sys.modules, "mpi4py", None)
    monkeypatch.setitem(sys.modules, "mpi4py.futures", None)
    assert main(sweep_args(tmp_path / "a", "material.density=1000.0", extra=["--executor", "mpi"])) == 2
    assert 'mpi4py is not installed; install the extra: pip install -e ".[mpi]"' in capsys.readouterr().err


def test_mpi_executor_gives_the_local_results(tmp_path, capsys):
    """The same 2-point sweep on MPI workers (mpi4py.futures, spawned) and on local processes:
    the same sweep.csv figures."""
    pytest.importorskip("mpi4py.futures", reason="mpi4py is not installed (the [mpi] extra)")
    vary = "material.density=2070.0,1035.0"
    assert main(sweep_args(tmp_path / "mpi", vary, extra=["--executor", "mpi", "--workers", "2"])) == 0
    assert main(sweep_args(tmp_path / "local", vary, extra=["--workers", "2"])) == 0
    a, b = read_rows(tmp_path / "mpi" / "sweep.csv"), read_rows(tmp_path / "local" / "sweep.csv")
    assert a == b and [r["status"] for r in a] == ["ok", "ok"]


def test_split_values_keeps_lists_and_quoted_commas():
    assert sweep.split_values('1.0, [1, 2],"a,b" ,{ x = 1, y = 2 }') == ["1.0", "[1, 2]", '"a,b"',
                                                                        "{ x = 1, y = 2 }"]


def test_dem_rows_on_either_executor_equal_the_serial_rows():
    """Three rows of the tables on a 200-disk sample: serial, 2 forked local workers (the sample
    inherited) and 2 MPI workers (the sample sent once to each) give the same speeds, bit for
    bit (each row is a deterministic run on its own)."""
    from dem_validation.materials import Material
    from dem_validation.sample import SampleSettings, build_sample
    from dem_validation.tables import paper_rows, run_tables
    from dem_validation.waves import WaveSettings
    smp = build_sample(SampleSettings(n=200, width_diameters=14.0, seed=5))
    rows = [paper_rows()[k] for k in (0, 1, 8)]
    serial = run_tables(smp, Material(), WaveSettings(), workers=1, rows=rows)
    kinds = ["local"] + (["mpi"] if sweep.mpi_available() else [])
    for kind in kinds:
        res = run_tables(smp, Material(), WaveSettings(), workers=2, rows=rows, executor=kind)
        assert [r["speed"] for r in res] == [r["speed"] for r in serial], kind
        assert all(r["error"] is None and r["speed"] > 0 for r in res)
