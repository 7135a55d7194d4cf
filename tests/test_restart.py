"""Checkpoint and restart (continuum.restart): a run continued from a checkpoint writes the same
history.csv, VTU series and summary figures, and ends in the same state, bit for bit, as the run
done in one go; a checkpoint of another case, code version or a damaged, misplaced or hostile
file is refused with a clear error (exit 2, no traceback)."""
import io
import itertools
import json
import os
import shutil
import signal
import zipfile
from pathlib import Path

import numpy as np
import pytest

from continuum import case, restart, runner, solver
from continuum.__main__ import main
from continuum.case import CaseError

ROOT = Path(__file__).resolve().parents[1]
# plate_impact shrunk: periodic sides, contact, Griffith on (the target cracks), two probes
IMPACT = ["mesh.nx=2", "mesh.ny=100", "output.restart_every=8e-6", "output.every=4e-6",
          "output.history_every=5e-7"]
# plane_wave_p shrunk: periodic, a velocity pulse, dashpots, the wave recorder and its pick
WAVE = ["mesh.ny=100", "solver.t_end=2e-4", "output.every=4e-5", "output.history_every=2e-6",
        "output.restart_every=1e-4"]
TIMING = ("wall_s", "loop_s", "first_call_s", "ns_per_element_cycle", "restarted_from")


def run_keeping_solver(monkeypatch, case_dir, overrides, out, restart_file=None):
    """runner.run, also returning the solver it built (for its final arrays)."""
    built = []
    build = runner.build

    def keep(c):
        sim, rec = build(c)
        built.append(sim)
        return sim, rec
    monkeypatch.setattr(runner, "build", keep)
    s = runner.run(case.load(case_dir, overrides), out, progress=False, restart=restart_file)
    monkeypatch.setattr(runner, "build", build)
    return s, built[0]


def signal_after(n_calls):
    """Solver.advance that sends this process SIGINT after its n_calls-th call (as a Ctrl-C would)."""
    advance, count = solver.Solver.advance, itertools.count(1)

    def advance_and_count(self, n):
        done = advance(self, n)
        if next(count) == n_calls:
            os.kill(os.getpid(), signal.SIGINT)
        return done
    return advance_and_count


def assert_same_run(a, b, sa, sb, sim_a, sim_b, name):
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()
    assert (a / f"{name}.pvd").read_text() == (b / f"{name}.pvd").read_text()
    vtus = sorted(p.name for p in (a / "vtu").iterdir())
    assert vtus == sorted(p.name for p in (b / "vtu").iterdir()) and len(vtus) >= 3
    for f in vtus:
        assert (a / "vtu" / f).read_bytes() == (b / "vtu" / f).read_bytes(), f
    for k in set(sa) | set(sb):
        if k not in TIMING:
            assert sa.get(k) == sb.get(k), k
    for k in ("u", "v", "S", "fT", "energy", "stab"):
        assert np.array_equal(getattr(sim_a, k), getattr(sim_b, k)), k
    assert sim_a.t == sim_b.t and sim_a.step == sim_b.step and sim_a.dt == sim_b.dt
    if sim_a.material.kind == 1:
        assert np.array_equal(sim_a.material.law.beta, sim_b.material.law.beta)
        assert np.array_equal(sim_a.material.law.voigt, sim_b.material.law.voigt)


@pytest.fixture(scope="module")
def impact(tmp_path_factory):
    """The shrunk plate impact run to t_end, checkpoints every 8 us (its folder, summary, solver)."""
    mp = pytest.MonkeyPatch()
    out = tmp_path_factory.mktemp("impact") / "A"
    s, sim = run_keeping_solver(mp, ROOT / "cases" / "plate_impact", IMPACT, out)
    mp.undo()
    return out, s, sim


def test_plate_impact_continued_from_a_checkpoint_equals_the_run_in_one_go(impact, tmp_path, monkeypatch):
    """The copy of the finished run's folder continued from its first checkpoint (t about 8 us
    of 20: after impact, before the spall) rewrites history.csv, the VTU files and the summary
    exactly; the target cracked and the interface carried a stress, so the law's crack state
    and the contact state crossed the checkpoint."""
    a, sa, sim_a = impact
    assert sa["status"] == "ok" and sa["damaged_elements"] > 0 and sa["max_contact_stress_Pa"] > 0
    files = sorted((a / "restart").iterdir())
    assert [f.name for f in files] == sorted(f.name for f in files) and len(files) == 2
    b = tmp_path / "B"
    shutil.copytree(a, b)
    first = b / "restart" / files[0].name
    with np.load(first, allow_pickle=False) as z:
        t_ck = float(z["sim_scalars"][0])
        assert 0.3 * 2e-5 < t_ck < 0.6 * 2e-5
        assert np.any(z["sim_ct_force"] > 0) or np.any(z["sim_ct_open"] > 0)
    sb, sim_b = run_keeping_solver(monkeypatch, ROOT / "cases" / "plate_impact", IMPACT, b, first)
    assert sb["restarted_from"] == f"restart/{first.name}"
    assert_same_run(a, b, sa, sb, sim_a, sim_b, "plate_impact")


def test_nonlocal_run_continued_from_a_checkpoint_equals_the_run_in_one_go(tmp_path, monkeypatch):
    """The same with [material.griffith] nonlocal_radius: the driving strain is recomputed from u
    each step (no state of its own), so a continued run equals the one in one go bit for bit."""
    over = IMPACT + ["material.griffith.nonlocal_radius=2e-3"]
    a, b = tmp_path / "A", tmp_path / "B"
    sa, sim_a = run_keeping_solver(monkeypatch, ROOT / "cases" / "plate_impact", over, a)
    assert sa["status"] == "ok" and sa["damaged_elements"] > 0 and sim_a.Ed.shape[0] == sim_a.mesh.n_elements
    shutil.copytree(a, b)
    first = sorted((b / "restart").iterdir())[0]
    sb, sim_b = run_keeping_solver(monkeypatch, ROOT / "cases" / "plate_impact", over, b, first)
    assert_same_run(a, b, sa, sb, sim_a, sim_b, "plate_impact")


def test_interrupted_wave_run_continues_bitwise(tmp_path, monkeypatch, capsys):
    """plane_wave_p (periodic, pulse, dashpots, wave pick) interrupted by SIGINT after 40
    compiled calls writes a checkpoint where it stopped (then its last row and snapshot); `run
    --restart` on it (exit 0) ends with the history, VTU series, measured speed and state of an
    uninterrupted run."""
    d = ROOT / "cases" / "plane_wave_p"
    sa, sim_a = run_keeping_solver(monkeypatch, d, WAVE, tmp_path / "A")
    assert sa["status"] == "ok" and sa["measured_speed_m_s"] > 0
    with monkeypatch.context() as m:
        m.setattr(solver.Solver, "advance", signal_after(40))
        b = tmp_path / "B"
        s_int = runner.run(case.load(d, WAVE), b, progress=False)
    assert s_int["status"] == "interrupted" and 0 < s_int["steps"] < sa["steps"]
    ck = b / s_int["restart_file"]
    assert ck.name == f"plane_wave_p_{s_int['steps']:09d}.npz" and "--restart" in s_int["message"]
    sb, sim_b = run_keeping_solver(monkeypatch, d, WAVE, b, str(ck))
    assert_same_run(tmp_path / "A", b, sa, sb, sim_a, sim_b, "plane_wave_p")
    args = ["run", str(d), "--out", str(b), "--quiet", "--restart", str(ck)]
    for o in WAVE:
        args += ["--set", o]
    assert main(args) == 0
    assert (tmp_path / "A" / "history.csv").read_bytes() == (b / "history.csv").read_bytes()


def test_merged_chunks_give_the_same_node_stage():
    """A checkpoint of 3 element chunks continued on 1: the node stage (v += dt f / m,
    u += dt v) on the merged forces gives bit for bit the velocities and displacements of the
    3-chunk node stage (kernels.node_stage_scatter sums the chunks left to right)."""
    from continuum import kernels
    rng = np.random.default_rng(7)
    n = 50
    fT = rng.normal(size=(3, n, 2)) * 10.0 ** rng.integers(-8, 8, size=(3, n, 2))
    minv, g = rng.uniform(0.5, 2.0, n), np.array([0.0, -9.81])
    v0, u0 = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    outs = []
    for f in (fT.copy(), restart.merge_chunks(fT, 1), restart.merge_chunks(fT, 2)):
        v, u = v0.copy(), u0.copy()
        kernels.node_stage_scatter(f, minv, g, v, u, 1e-3)
        outs.append((v, u))
    for v, u in outs[1:]:
        assert np.array_equal(v, outs[0][0]) and np.array_equal(u, outs[0][1])


# --- refusals ----------------------------------------------------------------------------------

def refused(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2, err
    assert "Traceback" not in err
    return err


def impact_args(b, ck, *extra):
    args = ["run", str(ROOT / "cases" / "plate_impact"), "--out", str(b), "--quiet", "--restart", str(ck)]
    for o in IMPACT + list(extra):
        args += ["--set", o]
    return args


@pytest.fixture
def copy(impact, tmp_path):
    b = tmp_path / "B"
    shutil.copytree(impact[0], b)
    return b, sorted((b / "restart").iterdir())[0]


def test_refuses_another_case(copy, capsys):
    b, ck = copy
    history = (b / "history.csv").read_bytes()
    err = refused(impact_args(b, ck, "material.griffith.T=0.6"), capsys)
    assert (b / "history.csv").read_bytes() == history           # refused before anything is written
    assert "written for another case" in err and "[material] griffith.T: 0.5 in the checkpoint, 0.6 here" in err
    assert ck.name in err


def test_a_free_output_key_may_change(copy, capsys):
    """[output] restart_every is not part of the state: a restart with another value runs."""
    b, ck = copy
    assert main(impact_args(b, ck, "output.restart_every=5e-6")) == 0


def test_refuses_another_code_version(copy, capsys, monkeypatch):
    import constitutive
    b, ck = copy
    monkeypatch.setattr(constitutive, "__version__", "9.9.9")
    err = refused(impact_args(b, ck), capsys)
    assert "written by code version '0.1.0'; this is '9.9.9'" in err


def test_refuses_a_truncated_file(copy, capsys):
    b, ck = copy
    data = ck.read_bytes()
    ck.write_bytes(data[: len(data) // 2])
    err = refused(impact_args(b, ck), capsys)
    assert "corrupt or truncated" in err and ck.name in err


def test_refuses_a_path_outside_and_a_directory(copy, capsys, tmp_path):
    b, ck = copy
    outside = tmp_path / ck.name
    shutil.copy(ck, outside)
    err = refused(impact_args(b, outside), capsys)
    assert "outside" in err and "restart" in err
    err = refused(impact_args(b, b / "restart" / ".." / ".." / ck.name), capsys)
    assert "outside" in err
    (b / "restart" / "x.npz").mkdir()
    err = refused(impact_args(b, b / "restart" / "x.npz"), capsys)
    assert "is a directory" in err
    err = refused(impact_args(b, b / "restart" / "none.npz"), capsys)
    assert "no such file" in err


def rewrite(ck, change):
    """The checkpoint with its members changed by change(dict of arrays) -> the same file."""
    with np.load(ck, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    with open(ck, "wb") as f:
        np.savez(f, **arrays)


def test_refuses_hostile_members(copy, capsys):
    """A member of the wrong shape (declared huge), an object array, a path in the file list,
    a header that is not JSON: each named, before any of its data is used."""
    b, ck = copy
    good = ck.read_bytes()

    def meta_edit(key, value):
        def f(a):
            m = json.loads(a["meta"].tobytes())
            m[key] = value
            a["meta"] = np.frombuffer(json.dumps(m).encode(), np.uint8)
        return f
    cases = [
        (lambda a: a.update(sim_u=np.zeros((3, 2))), "'sim_u' is <f8 (3, 2); expected <f8"),
        (lambda a: a.update(sim_beta=np.zeros(5, dtype=np.int32)), "'sim_beta' is <i4"),
        (meta_edit("written", ["../../../etc/passwd"]), "lists '../../../etc/passwd'"),
        (meta_edit("format_version", 7), "format version 7; this code reads 1"),
        (meta_edit("threads", 10 ** 9), "threads 1000000000"),
        (lambda a: a.update(meta=np.frombuffer(b"{not json", np.uint8)), "header is not valid JSON"),
    ]
    for change, message in cases:
        ck.write_bytes(good)
        rewrite(ck, change)
        err = refused(impact_args(b, ck), capsys)
        assert message in err, (message, err)
    # an object array (a pickle) is refused by its dtype, never unpickled
    ck.write_bytes(good)
    buf = io.BytesIO()
    np.save(buf, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    with pytest.warns(UserWarning, match="Duplicate name"), zipfile.ZipFile(ck, "a") as z:
        z.writestr("sim_u.npy", buf.getvalue())          # a second member of the same name: the object one
    err = refused(impact_args(b, ck), capsys)
    assert "'sim_u' is |O" in err


def test_restart_files_of_a_fresh_run_are_removed(copy, capsys):
    """A new run (not a restart) in the folder removes the earlier run's checkpoints, like its
    other files; a file of another name stays."""
    b, ck = copy
    (b / "restart" / "other_000000001.npz").write_text("keep")
    c = case.load(ROOT / "cases" / "plate_impact", IMPACT[:2] + ["solver.t_end=1e-6"])
    runner.run(c, b, progress=False)
    assert sorted(p.name for p in (b / "restart").iterdir()) == ["other_000000001.npz"]


def test_restart_every_is_checked():
    with pytest.raises(CaseError, match=r"\[output\] key 'restart_every': expected a positive value"):
        case.load(ROOT / "cases" / "plate_impact", ["output.restart_every=0"])
    with pytest.raises(CaseError, match=r"t_end / restart_every = 2e\+05 checkpoints, more than max_outputs"):
        case.load(ROOT / "cases" / "plate_impact", ["output.restart_every=1e-10"])
