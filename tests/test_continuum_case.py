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
MATERIAL_ELASTIC = """[material]
model = "elastic"
density = 2300.0
E = 20e9
nu = 0.25
"""


def write_case(tmp_path, text):
    d = tmp_path / "c"
    d.mkdir(exist_ok=True)
    (d / "case.toml").write_text(text)
    return d


@pytest.mark.parametrize("edit,message", [
    (("[material]", "[material]\ncolour = \"red\""), r"\[material\] key 'colour' does not apply|unknown key 'colour'"),
    (("density = 2077.0", "density = \"heavy\""), r"\[material\] key 'density': expected number"),
    (("t_end = 6.8e-4", ""), r"\[solver\] missing required key 't_end'"),
    (("[wave]", "[waves]"), r"unknown section \[waves\]"),
    (("ny = 200", "ny = -3"), r"\[mesh\] key 'ny': expected a positive value"),
    (("kind = \"case1\"", "kind = \"case9\""), r"\[material.damage\] key 'kind': expected one of"),
    (("set = \"top\"", "set = \"roof\""), r"\[bc.2\] key 'set': unknown set 'roof'"),
    (("y_min = 0.5", "expr = \"__import__('os')\""), r"\[sets.top\] key 'expr': only .* may be called"),
    (("periodic = true", "periodic = 1"), r"\[solver\] key 'periodic': expected boolean"),
    (("component = \"y\"", "component = \"z\""), r"\[bc.0\] key 'component': expected one of"),
    (("griffith = \"off\"", "griffith = { T = 1.0 }"), r"\[material.griffith\] missing required key 'v_max'"),
    (("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0, concentration = 0.5 }"),
     r"\[material.griffith\] key 'concentration'"),
    (("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0, band_tail = 0.9 }"),
     r"\[material.griffith\] key 'band_tail'"),
    (("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0, nonlocal_radius = -1e-3 }"),
     r"\[material.griffith\] key 'nonlocal_radius'"),
    (("griffith = \"off\"", "griffith = \"off\"\nconcentration_region = [{ set = \"top\", concentration = 2.0 }]"),
     r"\[material.concentration_region.0\]: a force concentration .* needs \[material.griffith\]"),
    (("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0 }\n"
      "concentration_region = [{ set = \"top\", concentration = 0.5 }]"),
     r"\[material.concentration_region.0\] key 'concentration'"),
    (("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0 }\nconcentration_region = [{ set = \"top\" }]"),
     r"\[material.concentration_region.0\] missing required key 'concentration'"),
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
    d = write_case(tmp_path, GOOD.replace("nu_b = 0.25", "nu_b = \"x\"", 1))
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
    # the key figures on the console: measured against theory
    assert (f"measured speed {s['measured_speed_m_s']:.2f} m/s, theory {s['theory_speed_m_s']:.2f} m/s "
            f"(ratio {s['measured_over_theory']:.4f})") in r.stdout
    assert abs(s["energy_balance_error"]) < 1e-3
    assert s["code_version"] and s["resolved_case"]["material"]["density"] == 2077.0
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
    c4 = case.load(ROOT / "cases" / "plane_wave_p", ["material.density=8308"])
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


def test_plate_impact_case_contact_stress_and_spall(tmp_path, capsys):
    """The shipped plate impact: contact stress rho c v / 2 within 1 % until the flyer separates;
    the spall plane (where the two release waves meet, 10 mm from the target's back) is where
    the damage is; the energy balance closes with fracture, viscous and contact terms.  The
    console prints these figures."""
    from continuum.__main__ import main
    assert main(["run", str(ROOT / "cases" / "plate_impact"), "--out", str(tmp_path), "--quiet"]) == 0
    printed = capsys.readouterr().out
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "ok"
    assert s["contact_stress_median_Pa"] / s["contact_stress_theory_Pa"] == pytest.approx(1, abs=0.01)
    import meshio
    m = meshio.read(sorted((tmp_path / "vtu").glob("*.vtu"))[-1])
    d = m.cell_data["damage"][0]
    y = m.points[m.cells[0].data].mean(axis=1)[:, 1]
    cracked = d > d.min() + 0.05
    assert cracked.any()
    assert np.all(np.abs(y[cracked] - 0.010) < 0.0015)
    assert abs(s["energy_balance_error"]) < 2e-3
    # the spall band of the summary: the cracked target elements' distance from its back (y = 0)
    assert s["spall_theory_m"] == pytest.approx(0.010, rel=1e-9)                # the flyer's thickness
    assert s["spall_band_m"] == pytest.approx([y[cracked].min(), y[cracked].max()], abs=1e-9)
    assert s["spall_band_m"][0] < 0.010 < s["spall_band_m"][1]
    assert f"theory rho c v / 2 = {s['contact_stress_theory_Pa'] / 1e6:.4g} MPa" in printed
    assert (f"spall band {1e3 * s['spall_band_m'][0]:.2f}-{1e3 * s['spall_band_m'][1]:.2f} mm from the target's "
            "back") in printed and "theory 10.00 mm" in printed
    assert f"damaged elements {s['damaged_elements']} of 6400" in printed


def test_brazilian_disk_splits_along_loaded_diameter(tmp_path):
    """The shipped Brazilian disk (coarser mesh here): the damage lies along the loaded
    (vertical) diameter, over most of its length, and nowhere near the sides."""
    c = case.load(ROOT / "cases" / "brazilian_disk", ["mesh.n_rings=30", "output.png=false", "output.every=1.1e-4"])
    s = runner.run(c, tmp_path, progress=False)
    assert s["status"] == "ok"
    import meshio
    m = meshio.read(sorted((tmp_path / "vtu").glob("*.vtu"))[-1])
    d = m.cell_data["damage"][0]
    xy = m.points[m.cells[0].data].mean(axis=1)
    cracked = d > d.min() + 0.1
    R = 0.025
    assert cracked.sum() > 20
    assert np.all(np.abs(xy[cracked, 0]) < 0.2 * R)
    assert np.ptp(xy[cracked, 1]) > 1.0 * R
    assert abs(s["energy_balance_error"]) < 1e-3
    # damaged elements (any growth) include the cracked ones; the console line reports them
    assert cracked.sum() <= s["damaged_elements"] == round(s["damaged_fraction"] * s["n_elements"])
    from continuum.__main__ import key_figures
    assert any(f"damaged elements {s['damaged_elements']} of {s['n_elements']}" in x for x in key_figures(s))


def test_anisotropic_fabric_from_case(tmp_path):
    """fabric_weights (e.g. a DEM sample's bond histogram) reach the law and the theory alike:
    the measured p speed follows the theory for a fabric with more vertical bonds."""
    from constitutive.damage import bin_centres
    w = 1.0 + 0.3 * np.cos(2 * (bin_centres(36) - np.pi / 2))          # excess of vertical bonds
    w = [round(float(x), 12) for x in w / w.sum()]
    c0 = case.load(ROOT / "cases" / "plane_wave_p")
    c1 = case.load(ROOT / "cases" / "plane_wave_p", [f"material.fabric_weights={w}"])
    s0 = runner.run(c0, tmp_path / "iso", progress=False)
    s1 = runner.run(c1, tmp_path / "aniso", progress=False)
    assert s1["theory_speed_m_s"] > 1.05 * s0["theory_speed_m_s"]
    assert abs(s1["measured_speed_m_s"] / s1["theory_speed_m_s"] - 1) < 5e-3


def test_png_snapshots_and_a_failed_render_continues(tmp_path):
    """PNG snapshots render off screen; a render that fails is reported and the run goes on."""
    c = case.load(ROOT / "cases" / "plane_wave_p", ["output.png=true", "output.every=3.4e-4", "output.png_field=\"stress_yy\""])
    s = runner.run(c, tmp_path / "ok", progress=False)
    assert s["png_error"] is None and len(s["png"]) == 3
    assert all(Path(p).stat().st_size > 1000 for p in s["png"])
    c = case.load(ROOT / "cases" / "plane_wave_p", ["output.png=true", "output.every=3.4e-4", "output.png_field=\"nope\""])
    s = runner.run(c, tmp_path / "bad", progress=False)
    assert s["status"] == "ok" and "PNG rendering failed" in s["png_error"] and "nope" in s["png_error"]
    assert s["outputs"] == 3


FILE_CASE = """
[mesh]
kind = "file"
file = "{file}"
""" + MATERIAL_ELASTIC + """[solver]
t_end = 2e-6
[[bc]]
set = "base"
type = "fixed"
"""


def write_gmsh(path, m, lines):
    """Mesh m as a gmsh 2.2 file: its triangles the physical group 'rock' (tag 3), the boundary
    edges lines[tag] the line groups of tags 1 'base' and 2 'lid'."""
    import meshio
    tags = np.concatenate([np.full(len(e), t) for t, e in lines.items()])
    mm = meshio.Mesh(np.hstack([m.X, np.zeros((m.n_nodes, 1))]),
                     [("line", np.vstack(list(lines.values()))), ("triangle", m.tri)],
                     cell_data={"gmsh:physical": [tags, np.full(m.n_elements, 3)],
                                "gmsh:geometrical": [tags, np.full(m.n_elements, 3)]},
                     field_data={"base": np.array([1, 1]), "lid": np.array([2, 1]), "rock": np.array([3, 2])})
    meshio.write(path, mm, file_format="gmsh22", binary=False)


def test_file_mesh_case_with_physical_groups(tmp_path):
    """[mesh] kind = "file": a gmsh mesh's physical groups name the sets the case uses."""
    from continuum import mesh as mesh_mod
    m = mesh_mod.rectangle(0, 0.01, 0, 0.01, 8, 8)
    bnd = m.boundary_edges()
    bottom = bnd[(m.X[bnd, 1] < 1e-12).all(axis=1)]
    top = bnd[(m.X[bnd, 1] > 0.01 - 1e-12).all(axis=1)]
    d = tmp_path / "filecase"
    d.mkdir()
    write_gmsh(d / "block.msh", m, {1: bottom, 2: top})
    (d / "case.toml").write_text(FILE_CASE.format(file="block.msh") + """[[bc]]
set = "lid"
type = "pressure"
value = 1e6
[output]
every = 1e-6
""")
    s = runner.run(case.load(d), tmp_path / "out", progress=False)
    assert s["status"] == "ok" and s["n_elements"] == m.n_elements and s["energy_J_per_m"]["external"] > 0
    bad = (d / "case.toml").read_text().replace('set = "lid"', 'set = "roof"')
    (d / "case.toml").write_text(bad)
    with pytest.raises(CaseError, match=r"\[bc.1\] key 'set': unknown node set|unknown edge set 'roof'"):
        runner.run(case.load(d), tmp_path / "out2", progress=False)


def test_brazilian_disk_cracks_the_bonds_across_the_split():
    """In the Brazilian split the tension is horizontal: the near-horizontal bonds crack, the
    vertical ones (along the load) do not."""
    c = case.load(ROOT / "cases" / "brazilian_disk", ["mesh.n_rings=30", "solver.t_end=1.05e-4"])
    sim, _ = runner.build(c)
    sim.run(1.05e-4, every=200)
    gl = sim.material.law
    grown = gl.beta - gl.beta.min()
    cracked = grown.max(axis=1) > 0.01
    assert cracked.sum() > 20
    mean = grown[cracked].mean(axis=0)
    th = np.abs(np.degrees(gl.theta))
    assert mean[th < 15].mean() > 10 * mean[th > 75].mean()


SECTIONS = ("mesh", "material", "solver", "output", "wave")


@pytest.mark.parametrize("section", SECTIONS)
def test_any_unknown_key_is_named(section):
    """Whatever unknown key is slipped into a section, the error names the section and the key."""
    import tomllib
    from hypothesis import given, settings, strategies as st
    base = tomllib.loads(GOOD)
    known = set(case.SCHEMA[section])

    @settings(max_examples=25, deadline=None)
    @given(st.from_regex(r"[a-z][a-z0-9_]{0,12}", fullmatch=True).filter(lambda k: k not in known),
           st.one_of(st.integers(), st.floats(allow_nan=False), st.text(max_size=5), st.booleans()))
    def check(key, value):
        raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
        raw[section][key] = value
        with pytest.raises(CaseError) as exc:
            case.from_dict(raw, name="h.toml")
        msg = str(exc.value)
        assert "h.toml" in msg and f"[{section}]" in msg and repr(key) in msg

    check()


def _free_block(force):
    return f"""
[mesh]
kind = "rectangle"
x_max = 0.02
y_max = 0.01
nx = 8
ny = 4

[sets.left]
x_max = 0.0

{MATERIAL_ELASTIC}
[solver]
t_end = 3e-4

[[bc]]
type = "point_force"
{force}
vector = [3.0, -4.0]
function = {{ kind = "pulse", value = 2.0, duration = 2e-4, rise = 5e-5 }}
"""


@pytest.mark.parametrize("where", ["at = [0.0199, 0.0051]", 'set = "left"'])
def test_point_force_impulse_is_the_momentum_of_a_free_body(where):
    """A point force (the line load of Lamb's problem) F(t) on a free body, at a point or shared
    by a node set: afterwards the body's momentum is the impulse, the integral of F over the
    trapezoid pulse: vector * value * (duration - rise) (internal forces sum to zero)."""
    c = case.from_dict(__import__("tomllib").loads(_free_block(where)), name="free.toml")
    sim, _ = runner.build(c)
    sim.run(3e-4, every=200)
    momentum = (sim.mass[:, None] * sim.velocity_now()).sum(axis=0)
    np.testing.assert_allclose(momentum, np.array([3.0, -4.0]) * 2.0 * (2e-4 - 5e-5), rtol=1e-4)
    loaded = np.unique(sim._tr_arrays[0])
    assert loaded.size == (1 if where.startswith("at") else 5)
    if where.startswith("at"):
        assert sim.mesh.X[loaded[0]].tolist() == [0.02, 0.005]           # the nearest node


def test_empty_physical_group_is_named_on_stderr(tmp_path, capsys):
    from continuum import mesh as mesh_mod
    from continuum.__main__ import main
    m = mesh_mod.rectangle(0, 0.01, 0, 0.01, 2, 2)
    bnd = m.boundary_edges()
    bottom = bnd[(m.X[bnd, 1] < 1e-12).all(axis=1)]
    d = tmp_path / "c"
    d.mkdir()
    write_gmsh(d / "m.msh", m, {1: bottom})                     # no line of group 2, 'lid'
    (d / "case.toml").write_text(FILE_CASE.format(file="m.msh"))
    assert main(["run", str(d), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: " in err and "m.msh: physical group 'lid' (dimension 1, tag 2) has no cells" in err
    assert "'base'" not in err and "'rock'" not in err


CONCENTRATED = GOOD.replace("griffith = \"off\"", "griffith = { T = 1.0, v_max = 100.0, concentration = 1.5 }\n"
                            "concentration_region = [{ set = \"mid\", concentration = 3.0 }]").replace(
    "[sets.top]", "[sets.mid]\ny_min = 0.2\ny_max = 0.3\n\n[sets.top]")


def test_concentration_region_sets_its_elements_c(tmp_path):
    """[[material.concentration_region]]: the set's elements (centroids in 0.2 <= y <= 0.3) take its c,
    the others [material.griffith]'s; an unknown set is named at build time."""
    from constitutive.law import V_CONC
    sim, _ = runner.build(case.load(write_case(tmp_path, CONCENTRATED)))
    y = sim.mesh.centroids()[:, 1]
    c = sim.material.law.voigt[:, V_CONC]
    inside = (y >= 0.2) & (y <= 0.3)
    assert inside.any() and (~inside).any()
    assert np.all(c[inside] == 3.0) and np.all(c[~inside] == 1.5)
    d = write_case(tmp_path, CONCENTRATED.replace('set = "mid"', 'set = "core"'))
    with pytest.raises(CaseError, match=r"\[material.concentration_region.0\] key 'set': unknown element set 'core'"):
        runner.build(case.load(d))
