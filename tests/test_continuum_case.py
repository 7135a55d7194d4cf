"""Case files, the CLI and the output files: bad input gives clear errors (exit 2, no
traceback), a shipped case runs, its .vtu/.pvd read back, an unstable run keeps its output."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from continuum import case, runner
from continuum.case import CaseError

ROOT = Path(__file__).resolve().parents[1]
GOOD = (ROOT / "cases" / "plane_wave_p" / "case.toml").read_text()


def write_case(tmp_path, text):
    d = tmp_path / "c"
    d.mkdir(exist_ok=True)
    (d / "case.toml").write_text(text)
    return d


@pytest.mark.parametrize("edit,message", [
    (("[material]", "[material]\ncolour = \"red\""), r"\[material\] key 'colour' does not apply|unknown key 'colour'"),
    (("density = 2070.0", "density = \"heavy\""), r"\[material\] key 'density': expected number"),
    (("t_end = 3.4e-4", ""), r"\[solver\] missing required key 't_end'"),
    (("[wave]", "[waves]"), r"unknown section \[waves\]"),
    (("ny = 200", "ny = -3"), r"\[mesh\] key 'ny': expected a positive value"),
    (("kind = \"case1\"", "kind = \"case9\""), r"\[material.damage\] key 'kind': expected one of"),
    (("set = \"top\"", "set = \"roof\""), r"\[bc.2\] key 'set': unknown set 'roof'"),
    (("y_min = 0.5", "expr = \"__import__('os')\""), r"\[sets.top\] key 'expr': only .* may be called"),
    (("periodic = true", "periodic = 1"), r"\[solver\] key 'periodic': expected boolean"),
    (("component = \"y\"", "component = \"z\""), r"\[bc.0\] key 'component': expected one of"),
    (("griffith = \"off\"", "griffith = { T = 1.0 }"), r"\[material.griffith\] missing required key 'v_max'"),
])
def test_bad_case_files_name_file_key_and_expectation(tmp_path, edit, message):
    old, new = edit
    assert old in GOOD
    d = write_case(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(CaseError, match=message) as exc:
        case.load(d)
    assert str(d / "case.toml") in str(exc.value)


def test_bad_toml_and_overrides(tmp_path):
    d = write_case(tmp_path, GOOD.replace("[solver]", "[solver", 1))
    with pytest.raises(CaseError, match="not valid TOML"):
        case.load(d)
    d = write_case(tmp_path, GOOD)
    with pytest.raises(CaseError, match="expected section.key=value"):
        case.load(d, ["density2070"])
    with pytest.raises(CaseError, match=r"\[material\] key 'density': expected a positive value"):
        case.load(d, ["material.density=-1"])
    c = case.load(d, ["material.density=1000", "material.damage.beta1=0.3"])
    assert c["material"]["density"] == 1000 and c["material"]["damage"]["beta1"] == 0.3


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "continuum", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)


def test_cli_bad_case_exits_2_without_traceback(tmp_path):
    d = write_case(tmp_path, GOOD.replace("nu_b = 0.2", "nu_b = \"x\"", 1))
    r = run_cli("run", str(d), "--quiet")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "key 'nu_b': expected number" in r.stderr and "case.toml" in r.stderr


def test_cli_runs_plane_wave_and_output_reads_back(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "cases/plane_wave_p", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok"
    assert abs(s["measured_speed_m_s"] / s["theory_speed_m_s"] - 1) < 5e-3
    assert abs(s["energy_balance_error"]) < 1e-3
    assert s["code_version"] and s["resolved_case"]["material"]["density"] == 2070.0
    import meshio
    import pyvista as pv
    series = pv.get_reader(str(out / "plane_wave_p.pvd"))
    assert len(series.time_values) == s["outputs"] >= 10
    series.set_active_time_point(len(series.time_values) - 1)
    grid = series.read()[0]
    for f in ("stress_yy", "pressure", "von_mises", "damage", "damage_direction_deg", "moduli"):
        assert f in grid.cell_data
    assert np.allclose(grid.cell_data["damage"], s["max_damage"])          # uniform initial damage
    m = meshio.read(out / "vtu" / "plane_wave_p_00005.vtu")
    assert m.point_data["velocity"].shape == (s["n_nodes"], 3)
    hist = np.genfromtxt(out / "history.csv", delimiter=",", names=True)
    assert hist["time"][-1] == pytest.approx(s["t_final_s"])
    assert np.all(np.diff(hist["time"]) > 0)


def test_density_override_changes_speed_as_theory_says(tmp_path):
    c1 = case.load(ROOT / "cases" / "plane_wave_p")
    c4 = case.load(ROOT / "cases" / "plane_wave_p", ["material.density=8280"])
    s1 = runner.run(c1, tmp_path / "a", progress=False)
    s4 = runner.run(c4, tmp_path / "b", progress=False)
    assert s4["theory_speed_m_s"] == pytest.approx(s1["theory_speed_m_s"] / 2, rel=1e-12)
    assert s4["measured_speed_m_s"] / s1["measured_speed_m_s"] == pytest.approx(0.5, rel=3e-3)


def test_unstable_run_stops_cleanly_and_keeps_output(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "cases/plane_wave_p", "--out", str(out), "--quiet", "--set", "solver.safety=1.5")
    assert r.returncode == 3
    assert "Traceback" not in r.stderr
    assert "unstable at step 1" in r.stderr and "time step" in r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "unstable" and "unstable at step" in s["message"]
    assert (out / "plane_wave_p.pvd").exists() and (out / "vtu" / "plane_wave_p_00000.vtu").exists()
    assert (out / "history.csv").read_text().count("\n") >= 2
