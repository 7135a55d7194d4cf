"""The documents say only what the code prints, and the output they describe is what is written.

- every figure block of README.md and docs/*.md equals its rendering from docs/figures.json
  (so no figure was typed or edited by hand), and the markers are well formed;
- the cheap, deterministic producers (the constitutive tables, the test count, the case schema,
  the DEM constants, one fast case) rerun and give what docs/figures.json holds;
- the committed raw benchmark output parses to the figures.json values;
- the code blocks of docs/api.md run;
- the .vtu fields are the ones docs/continuum.md lists with units, the moduli carry their
  component names and an elastic case's values (C11 = lambda + 2 mu ...), and a run never
  deletes files it did not write, whatever the case name.
"""
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))

from docfigures import markers, registry  # noqa: E402
from docfigures.context import Context  # noqa: E402
from docfigures.p_bench import latest_raw_file, parse  # noqa: E402

PRODUCERS, BLOCKS = registry.load_all()
FIGURES = json.loads((ROOT / "docs" / "figures.json").read_text())


# --- (a) every block is its rendering -------------------------------------------------------

@pytest.mark.parametrize("path", markers.doc_files(ROOT), ids=lambda p: p.name)
def test_every_block_is_rendered_from_figures_json(path):
    text = path.read_text()
    assert markers.render_text(text, FIGURES, BLOCKS, path.name) == text, (
        f"{path.name}: a figure block differs from its rendering: run python docs/regenerate.py --render-only "
        "(or regenerate the figures) instead of editing the numbers")


def test_blocks_renderers_and_entries_match_up():
    used = {name for p in markers.doc_files(ROOT) for name, _ in markers.blocks_in(p.read_text(), p.name)}
    assert used <= set(BLOCKS), f"blocks without a renderer: {sorted(used - set(BLOCKS))}"
    assert set(BLOCKS) <= used, f"renderers no document uses: {sorted(set(BLOCKS) - used)}"
    sources = {s for b in BLOCKS.values() for s in b.sources}
    assert sources <= set(PRODUCERS)
    assert set(FIGURES) <= set(PRODUCERS), f"stale figures.json entries: {sorted(set(FIGURES) - set(PRODUCERS))}"
    for name, e in FIGURES.items():
        assert e["command"] == PRODUCERS[name].command, f"{name}: figures.json was made by another command"
        assert re.fullmatch(r"\d{4}-\d\d-\d\d", e["date"]) and "values" in e


def test_markers_refuse_malformed_and_unknown_blocks():
    with pytest.raises(markers.BlockError, match="markers"):
        markers.render_text("a <!-- figures:test_total --> b", FIGURES, BLOCKS)
    with pytest.raises(markers.BlockError, match="no renderer"):
        markers.render_text("<!-- figures:nope -->x<!-- /figures:nope -->", FIGURES, BLOCKS)
    with pytest.raises(markers.BlockError, match="needs figures.json"):
        markers.render_text("<!-- figures:test_total -->x<!-- /figures:test_total -->", {}, BLOCKS)
    hand_typed = "<!-- figures:test_total -->999 tests<!-- /figures:test_total -->"
    assert markers.render_text(hand_typed, FIGURES, BLOCKS) != hand_typed


# what a file of the project must not cite (regular expressions, so this file does not match them):
# design notes and folders the project does not ship, and the tracker it was built from
NOT_SHIPPED = (r"PHYSICS\.md", r"ARCHITECTURE\.md", r"\.\./shared", r"/wor[k]/", r"\bissues?\b")


def project_files():
    """Every document, source and case file of the project except bench/ (whose scripts may run
    the peer benchmarks installed beside a checkout)."""
    out = [ROOT / "README.md", ROOT / "pyproject.toml"]
    for folder in ("constitutive", "continuum", "dem_validation", "docs", "cases", "tests"):
        for ext in ("*.py", "*.md", "*.toml"):
            out += sorted(q for q in (ROOT / folder).rglob(ext) if "__pycache__" not in q.parts)
    return out


def test_documents_stand_alone():
    """No reference to notes or folders the project does not ship, in docs or code."""
    for p in project_files():
        text = p.read_text()
        for pattern in NOT_SHIPPED:
            assert not re.search(pattern, text, re.I), f"{p.relative_to(ROOT)} matches {pattern}"
    for p in markers.doc_files(ROOT):
        for img in re.findall(r"\]\((docs/figures/[^)]+)\)", p.read_text()):
            assert (ROOT / img).is_file(), f"{p.name} shows {img}, which does not exist"


# --- (b) the cheap producers reproduce figures.json ----------------------------------------

def same(a, b, where):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool) and where.endswith("energy_balance_error"):
        # a residual of energies that cancel, in units of the run's energy scale: reproducible to the
        # round-off of those energies, not to a fraction of itself, so held to the 1e-9 of the scale
        # that every other float is held to relatively.  Measured: plane_wave_p's 4.2e-7 took two values
        # 8e-14 apart depending on whether the run compiled its kernels or loaded them from numba's
        # cache, and its 5.3e-7 moved by 1.0e-12 on another machine of the same kind (its compiled sums
        # reassociate differently); 884 steps of 1600-element sums bound the round-off at ~1e-10
        assert b == pytest.approx(a, rel=0, abs=1e-9), f"{where}: {a} now {b}"
    elif isinstance(a, float) and not isinstance(b, bool):
        assert b == pytest.approx(a, rel=1e-9, abs=1e-300), f"{where}: {a} now {b}"   # round-off only
    else:
        assert a == b, f"{where}: {a!r} now {b!r}"


RETEST = sorted(n for n, p in PRODUCERS.items() if p.retest)


def test_the_retested_producers_are_the_cheap_ones():
    assert {"constitutive_tables", "test_count", "case_plane_wave_p", "bench"} <= set(RETEST)
    assert not any(PRODUCERS[n].expensive for n in RETEST)


@pytest.mark.parametrize("name", RETEST)
def test_cheap_producer_reproduces_figures_json(name, tmp_path):
    assert name in FIGURES, f"run python docs/regenerate.py --only {name}"
    prod = PRODUCERS[name]
    now = prod.func(Context(tmp_path, verbose=False))
    old = FIGURES[name]["values"]
    keep = lambda v: {k: x for k, x in v.items() if k not in prod.volatile}   # noqa: E731
    same(keep(old), keep(json.loads(json.dumps(now))), name)


# --- (c) the committed raw benchmark output ------------------------------------------------

def test_raw_benchmark_file_parses_to_figures_json():
    path = latest_raw_file(ROOT)
    assert FIGURES["bench"]["values"]["file"] == str(path.relative_to(ROOT))
    v = parse(path.read_text())
    got = FIGURES["bench"]["values"]
    for key in ("law", "fe", "akantu", "dem", "lammps", "tables"):
        assert v[key] == got[key], key
    # the parser reads the numbers the scripts print, e.g. the first law line
    first = next(line for line in path.read_text().splitlines() if line.startswith("law regime="))
    assert f"element_updates_per_s={v['law'][0]['updates_per_s']:.3e}" in first


def test_benchmark_parser_refuses_a_file_without_the_scripts_output():
    with pytest.raises(ValueError, match="expected law, FE and DEM output"):
        parse("$ python bench/bench_law.py\nnothing printed\n")


# --- docs/api.md runs -----------------------------------------------------------------------

def test_api_page_examples_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)
    assert len(blocks) >= 2
    ns = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/api.md block {k + 1}", "exec"), ns)
    assert ns["summary"]["status"] == "ok"
    assert "measured" in capsys.readouterr().out


# --- the output the docs describe -----------------------------------------------------------

E, NU, RHO = 20e9, 0.25, 2300.0


def elastic_case(name="elastic_bar", t_end=2e-6, every=1e-6):
    from continuum import case
    raw = {"case": {"name": name},
           "mesh": {"kind": "rectangle", "x_max": 0.004, "y_max": 0.02, "nx": 2, "ny": 10},
           "sets": {"bottom": {"y_max": 0.0}},
           "material": {"model": "elastic", "E": E, "nu": NU, "density": RHO},
           "solver": {"t_end": t_end, "b1": 0.0, "b2": 0.0},
           "bc": [{"set": "bottom", "type": "velocity", "component": "y",
                   "function": {"kind": "constant", "value": -0.01}}],
           "output": {"every": every}}
    return case.from_dict(raw)


def documented_fields():
    """The field names of the units table in docs/continuum.md section 3."""
    text = (ROOT / "docs" / "continuum.md").read_text()
    sec = text[text.index("## 3. Output"):text.index("## 4.")]
    names = set()
    for row in re.findall(r"^\| (`[^|]+`) \| (points|cells) \| ([^|]+) \|", sec, re.M):
        names |= set(re.findall(r"`([a-z_]+)`", row[0]))
        assert row[2].strip(), f"no unit for {row[0]}"
    return names


def test_vtu_fields_are_the_documented_ones_and_moduli_are_named(tmp_path):
    import meshio
    import pyvista as pv
    from continuum import run
    s = run(elastic_case(), tmp_path, progress=False)
    assert s["status"] == "ok"
    path = tmp_path / "vtu" / "elastic_bar_00001.vtu"
    grid = pv.read(path)
    written = set(grid.point_data.keys()) | set(grid.cell_data.keys())
    assert written == documented_fields()
    arr = grid.GetCellData().GetArray("moduli")
    names = [arr.GetComponentName(i) for i in range(arr.GetNumberOfComponents())]
    assert names == ["C11", "C22", "C33", "C12", "C13", "C23"]
    # plane strain, independent of the code: lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu))
    lam, mu = E * NU / ((1 + NU) * (1 - 2 * NU)), E / (2 * (1 + NU))
    C = dict(zip(names, meshio.read(path).cell_data["moduli"][0].T))
    assert np.allclose(C["C11"], lam + 2 * mu, rtol=1e-12) and np.allclose(C["C22"], lam + 2 * mu, rtol=1e-12)
    assert np.allclose(C["C12"], lam, rtol=1e-12) and np.allclose(C["C33"], mu, rtol=1e-12)
    assert np.all(C["C13"] == 0) and np.all(C["C23"] == 0)
    # units as documented: the bottom moves down at 0.01 m/s (velocity in m/s)
    v = grid.point_data["velocity"]
    assert math.isclose(v[grid.points[:, 1] < 1e-12, 1].mean(), -0.01, rel_tol=1e-9)


def test_a_rerun_removes_only_its_own_earlier_files(tmp_path):
    from continuum import run
    run(elastic_case(t_end=4e-6, every=1e-6), tmp_path, progress=False)      # 5 snapshots
    first = sorted(p.name for p in (tmp_path / "vtu").iterdir())
    assert len(first) == 5
    other = tmp_path / "vtu" / "another_case_00000.vtu"
    other.write_text("not ours")
    run(elastic_case(t_end=2e-6, every=1e-6), tmp_path, progress=False)      # 3 snapshots
    left = sorted(p.name for p in (tmp_path / "vtu").iterdir())
    assert left == sorted(first[:3] + [other.name])                           # the old 4th and 5th are gone
    man = json.loads((tmp_path / "manifest.json").read_text())["files"]
    assert sorted(man) == sorted([f"vtu/{n}" for n in first[:3]] + ["elastic_bar.pvd"])


def test_a_hostile_case_name_or_manifest_cannot_delete_anything(tmp_path):
    from continuum import output
    out = tmp_path / "out"
    (out / "vtu").mkdir(parents=True)
    victims = [out / "vtu" / "x_00000.vtu", out / "keep_1.vtu", tmp_path / "outside.txt", out / "history_1.png"]
    for p in victims:
        p.write_text("someone else's")
    # the old writer globbed f"{name}_*.vtu" in vtu/: the name "*" removed every .vtu there
    output.Output(out, None, name="*").close()
    assert all(p.exists() for p in victims)
    # a hand-edited manifest that points outside the writer's places is ignored
    (out / "manifest.json").write_text(json.dumps({"files": ["../outside.txt", "keep_1.vtu", "vtu/../keep_1.vtu",
                                                             str(tmp_path / "outside.txt"), "history_1.png",
                                                             "vtu", {"not": "a path"}]}))
    output.Output(out, None, name="bar").close()
    assert all(p.exists() for p in victims)
    assert json.loads((out / "manifest.json").read_text())["files"] == []
    for bad in ("../up", "a/b", "", ".hidden", "a\\b", "nul\0"):
        with pytest.raises(ValueError, match="plain file name"):
            output.check_name(bad)
