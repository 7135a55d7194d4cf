"""Hostile input for `python -m dem_validation` and `python -m constitutive tables`: exit 2, one
line naming the option and what was expected, no traceback, nothing written; an unstable DEM
run keeps its particle/bond state in an npz file named in the message (exit 3)."""
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from constitutive.__main__ import main as constitutive_main
from dem_validation import kernels as K
from dem_validation.__main__ import MAX_SEEDS
from dem_validation.__main__ import main as dem_main
from dem_validation.dem import DEM
from dem_validation.errors import UnstableRunError
from dem_validation.materials import Material
from dem_validation.sample import Sample

ROOT = Path(__file__).resolve().parents[1]


def run(main, argv, capsys):
    """Exit code and stderr of an in-process CLI call."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def assert_one_line_error(code, err, *words):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])


MANY = ",".join(str(k) for k in range(MAX_SEEDS + 1))

DEM_OPTIONS = [
    (["sample", "--seed", "-1"], "--seed", "from 0 to"),
    (["tables", "--seed", "-5"], "--seed", "got -5"),
    (["tables", "--seed", "1.5"], "--seed", "expected an integer"),
    (["sample", "--preset", "999"], "--preset", "choose from 270, 1042"),
    (["tables", "--sample", "5"], "--sample", "choose from"),
    (["tables", "--workers", "0"], "--workers", "expected an integer from 1 to"),
    (["tables", "--workers", "-3"], "--workers", "got -3"),
    (["tables", "--workers", "1000000"], "--workers", "cores"),
    (["study", "--workers", "two"], "--workers", "'two'"),
    (["study", "--seeds", "a,b"], "--seeds", "comma-separated distinct integers"),
    (["study", "--seeds", ""], "--seeds", "got ''"),
    (["study", "--seeds", "1,,2"], "--seeds", "'1,,2'"),
    (["study", "--seeds", "1,-2"], "--seeds", "from 0 to"),
    (["study", "--seeds", "3,3"], "--seeds", "distinct"),
    (["study", "--seeds", MANY], "--seeds", f"{MAX_SEEDS + 1} items"),
    (["tables", "--bogus"], "--bogus", "unrecognized"),
]


@pytest.mark.parametrize("argv,option,phrase", DEM_OPTIONS)
def test_dem_cli_refuses_bad_options(argv, option, phrase, tmp_path, capsys):
    out = tmp_path / "out"
    code, err = run(dem_main, argv + ["--out", str(out)], capsys)
    assert_one_line_error(code, err, option, phrase)
    assert not out.exists()                          # refused before anything was created
    assert len(err) < 400                            # a huge --seeds is not echoed whole


def test_dem_cli_refuses_an_out_that_is_not_a_writable_directory(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    for out, phrase in ((f, "it is a file"), (f / "sub", "Not a directory"), ("", "expected a directory path"),
                        ("/proc/cemented_granular/out", "expected a writable directory")):
        code, err = run(dem_main, ["tables", "--out", str(out)], capsys)
        assert_one_line_error(code, err, "--out", phrase)
    assert f.read_text() == "x" and not (f.parent / "sub").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only directory")
def test_dem_cli_refuses_a_read_only_out(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        for out in (ro, ro / "sub"):
            code, err = run(dem_main, ["sample", "--out", str(out)], capsys)
            assert_one_line_error(code, err, "--out", "writable")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_dem_cli_refuses_a_corrupt_sample_file(tmp_path, capsys):
    (tmp_path / "sample.npz").write_bytes(b"not an npz")
    code, err = run(dem_main, ["tables", "--out", str(tmp_path)], capsys)
    assert_one_line_error(code, err, "sample.npz", "not a sample file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sample.npz"]


@pytest.mark.parametrize("value,phrase", [("1e8", "'1e8'"), ("0", "got 0"), ("-3", "got -3"), ("abc", "'abc'"),
                                          ("100000000", "4.2e+09 bin averages")])
def test_constitutive_cli_bounds_n_theta(value, phrase, capsys):
    code, err = run(constitutive_main, ["tables", "--n-theta", value], capsys)
    assert_one_line_error(code, err, "--n-theta", "expected an integer from 4 to 7200", phrase)
    assert capsys.readouterr().out == ""


def test_constitutive_cli_accepts_the_bounds(capsys):
    assert constitutive_main(["tables", "--csv", "--n-theta", "4"]) == 0
    rows = capsys.readouterr().out.strip().splitlines()
    assert len(rows) == 43 and "integral_bins4" in rows[0]


@pytest.mark.parametrize("args,option", [(["-m", "dem_validation", "tables", "--workers", "0"], "--workers"),
                                         (["-m", "dem_validation", "study", "--seeds", "1,,2"], "--seeds"),
                                         (["-m", "constitutive", "tables", "--n-theta", "1e8"], "--n-theta")])
def test_real_command_lines_print_one_line(args, option, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, *args], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert_one_line_error(p.returncode, p.stderr, option)
    assert list(tmp_path.iterdir()) == []


# --- unstable runs keep their state -----------------------------------------------------------

def exploding_chain(n=6, R=1.0e-3, delta=0.2):
    """A bonded chain stepped at 3 x its Gershgorin time-step bound (the bound is 0.78 of the
    exact limit for a bonded pair, docs/dem.md): above the limit central differences amplify
    the highest mode by |lambda| > 1 every step until it overflows."""
    y = np.arange(n) * 2.0 * R * (1.0 + delta)
    dem = DEM(np.stack([np.zeros(n), y]), np.full(n, R), Material())
    dem.add_bonds(np.arange(n - 1), np.arange(1, n), beta=0.05)
    dem.set_griffith(False)
    dem.vel[1] = 1e-3 * (-1.0) ** np.arange(n)
    dem.prm[K.P_DT] = 3.0 * dem.critical_time_step()        # set_time_step would refuse it
    return dem


def test_unstable_run_writes_its_state_and_names_the_file(tmp_path):
    dem = exploding_chain()
    dem.state_path = str(tmp_path / "state.npz")
    with pytest.raises(UnstableRunError) as exc:
        dem.run(100_000)
    msg = str(exc.value)
    assert dem.state_path in msg and "non-finite velocity at step" in msg
    smp = Sample.load(dem.state_path)                  # the sample tools read it
    np.testing.assert_array_equal(smp.rad, dem.rad)
    np.testing.assert_array_equal(smp.bonds, dem.bidx)
    assert smp.info["step"] == int(dem.ctr[K.C_STEP]) < 100_000
    assert smp.info["time"] == dem.time and smp.info["nonfinite_particles"] > 0
    with np.load(dem.state_path) as z:
        assert not np.all(np.isfinite(z["vel"]))      # the state at the moment it stopped
        np.testing.assert_array_equal(z["beta"], dem.beta)
        np.testing.assert_array_equal(z["bflt"], dem.bflt)
    assert [p.name for p in tmp_path.iterdir()] == ["state.npz"]


def test_unstable_run_without_a_path_writes_a_temp_file():
    dem = exploding_chain()
    with pytest.raises(UnstableRunError, match=r"state at the stop written to (\S+\.npz)") as exc:
        dem.run(100_000)
    path = str(exc.value).rsplit(" ", 1)[-1]
    try:
        assert Sample.load(path).n == dem.n
    finally:
        os.unlink(path)


def test_tables_cli_with_unstable_rows_exits_3_and_keeps_their_states(tmp_path, capsys, monkeypatch):
    """Every wave run blows up in its first step (one disk is handed a non-finite velocity when
    the time step is set: a stand-in for any blow-up, the genuine one by too large a step is
    the chain above): the command still writes its outputs, exits 3 and names each row's
    state file."""
    set_time_step = DEM.set_time_step

    def poisoned(self, dt=None, safety=0.8):
        self.vel[0, self.n // 2] = np.inf
        return set_time_step(self, dt, safety)

    monkeypatch.setattr(DEM, "set_time_step", poisoned)
    out = tmp_path / "t"
    code, err = run(dem_main, ["tables", "--sample", "270", "--out", str(out), "--workers", "1"], capsys)
    assert code == 3 and "Traceback" not in err
    assert "42 rows failed" in err and f"{out}/unstable_row_1.npz" in err
    for k in (1, 17, 42):
        st = Sample.load(out / f"unstable_row_{k}.npz")
        assert st.n == 270 and st.info["reason"] == "non-finite velocity"
    assert (out / "tables.csv").exists() and (out / "fig8_form_factors.png").exists()
    assert not list(out.glob(".*part*"))              # no half-written file left behind
    assert all(math.isnan(float(line.split(",")[6])) for line in (out / "tables.csv").read_text().splitlines()[1:])
