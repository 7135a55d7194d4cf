"""Hostile case files and CLI options: `python -m continuum run` exits 2 with a message naming
the file (or the option) and the key, without a traceback, without a hang, and without writing
or deleting anything outside --out.  Tiny meshes: every refusal happens before a step is run."""
import json
import os
import re
import signal
import stat
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from continuum import runner
from continuum.__main__ import main
from test_continuum_case import MATERIAL_ELASTIC

ROOT = Path(__file__).resolve().parents[1]

ELASTIC = """
[case]
name = "tiny"

[mesh]
kind = "rectangle"
x_max = 0.01
y_max = 0.01
nx = 2
ny = 2

[sets.bottom]
y_max = 0.0

[sets.top]
y_min = 0.01

""" + MATERIAL_ELASTIC + """
[solver]
t_end = 2e-6

[[bc]]
set = "bottom"
type = "fixed"

[[bc]]
set = "top"
type = "velocity"
component = "y"
function = { kind = "pulse", value = -0.01, duration = 1e-6, rise = 2e-7 }
"""

GRANULAR = ELASTIC.replace(MATERIAL_ELASTIC, """[material]
model = "granular"
density = 2070.0
alpha = 0.5
delta = 0.1
R = 0.5e-3
E_b = 5e9
nu_b = 0.2
coordination = 5.58
solid_fraction = 0.78
n_theta = 8
damage = { kind = "isotropic", beta0 = 0.05 }
""")


BOTTOM = "[sets.bottom]\ny_max = 0.0\n"
NONLOCAL = "griffith = {{ T = 0.5, v_max = 300.0, {} }}"


def disk(radius, n_rings):
    """The edit that turns the rectangle of ELASTIC / GRANULAR into a disk."""
    return ('kind = "rectangle"\nx_max = 0.01\ny_max = 0.01\nnx = 2\nny = 2',
            f'kind = "disk"\nradius = {radius}\nn_rings = {n_rings}')


def edited(base, *edits, append=""):
    text = base
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text + append


def write(tmp, text, name="c"):
    d = tmp / name
    d.mkdir(exist_ok=True)
    (d / "case.toml").write_text(text)
    return d


def tri_mesh_file(path, tri, points=None, cell_type="triangle"):
    """A 2-triangle (unit square) mesh file with the given connectivity."""
    import meshio
    pts = np.array([(0, 0, 0), (0.01, 0, 0), (0.01, 0.01, 0), (0, 0.01, 0)], float) if points is None else points
    meshio.write(path, meshio.Mesh(pts, [(cell_type, np.array(tri))]))


FILE_MESH = ELASTIC.replace('''kind = "rectangle"
x_max = 0.01
y_max = 0.01
nx = 2
ny = 2''', '''kind = "file"
file = "m.vtu"''').replace('''[sets.top]
y_min = 0.01
''', "").split("[[bc]]")[0] + '''[[bc]]
set = "bottom"
type = "fixed"
'''


def file_mesh_case(tmp, **kw):
    d = write(tmp, FILE_MESH)
    tri_mesh_file(d / "m.vtu", **kw)
    return [str(d)]


def gmsh_case(tmp, elements, nodes=((0, 0, 0), (0.01, 0, 0), (0.01, 0.01, 0), (0, 0.01, 0))):
    """A gmsh 2.2 ASCII file written by hand: elements = [(gmsh type, [node tags])]."""
    d = write(tmp, FILE_MESH.replace('"m.vtu"', '"m.msh"'))
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(nodes))]
    lines += [f"{i + 1} {x} {y} {z}" for i, (x, y, z) in enumerate(nodes)] + ["$EndNodes", "$Elements", str(len(elements))]
    lines += [f"{i + 1} {t} 2 1 1 " + " ".join(map(str, ns)) for i, (t, ns) in enumerate(elements)] + ["$EndElements"]
    (d / "m.msh").write_text("\n".join(lines) + "\n")
    return [str(d)]


def read_only_dir(tmp):
    """A directory this process cannot write in (as root: /sys, which refuses new entries)."""
    if os.geteuid() == 0:
        return "/sys/continuum-results"
    ro = tmp / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    return str(ro / "results")


def named_victim(tmp, name):
    """A .vtu file outside --out that a glob of the run name would match (and delete)."""
    (tmp / "victim_00000.vtu").write_text("not ours")
    return [str(write(tmp, edited(ELASTIC, ('name = "tiny"', f'name = "{name}"'))))]


def case_with(base, *edits, append=""):
    return lambda tmp: [str(write(tmp, edited(base, *edits, append=append)))]


def args_with(base, *args):
    return lambda tmp: [str(write(tmp, base)), *args]


def outside_file(kind):
    def setup(tmp):
        if kind == "mesh":
            tri_mesh_file(tmp / "outside.vtu", [[0, 1, 2], [0, 2, 3]])
            return [str(write(tmp, FILE_MESH.replace('"m.vtu"', '"../outside.vtu"')))]
        np.savez(tmp / "s.npz", pos=np.zeros((2, 2)), bonds=np.zeros((2, 1), int))
        return [str(write(tmp, edited(GRANULAR, ("n_theta = 8", 'n_theta = 8\nfabric_sample = "../s.npz"'))))]
    return setup


def fifo_mesh(tmp):
    d = write(tmp, FILE_MESH)
    os.mkfifo(d / "m.vtu")
    return [str(d)]


def toml_dir(tmp):
    d = tmp / "c"
    (d / "case.toml").mkdir(parents=True)
    return [str(d)]


def not_utf8(tmp):
    d = tmp / "c"
    d.mkdir()
    (d / "case.toml").write_bytes(ELASTIC.replace("tiny", "t\xe9").encode("latin-1"))
    return [str(d)]


def out_is_file(tmp):
    (tmp / "out").write_text("a file")
    return [str(write(tmp, ELASTIC))]


def out_read_only(tmp):
    return [str(write(tmp, ELASTIC)), "--out", read_only_dir(tmp)]


P = pytest.param
TABLE = [
    # -- tracebacks before
    P(case_with(ELASTIC, ("rise = 2e-7", "rise = 6e-7")), r"\[bc\.1\.function\] key 'rise': expected rise <= duration / 2",
      id="pulse-rise-over-half-duration"),
    P(case_with(GRANULAR, ("n_theta = 8", "n_theta = 8\nfabric_weights = [0, 0, 0, 0, 0, 0, 0, 0]")),
      r"\[material\] key 'fabric_weights': expected values >= 0 with a positive sum", id="fabric-weights-all-zero"),
    P(case_with(GRANULAR, ("nu_b = 0.2", "nu_b = -1\nshear = true")), r"\[material\] key 'nu_b': expected -1 < nu_b < 0.5",
      id="nu_b-minus-one-with-shear"),
    P(case_with(ELASTIC, ("density = 2300.0", "density = 5e-324")), r"\[material\] key 'density': expected 0.1 <= density",
      id="density-denormal"),
    P(lambda tmp: file_mesh_case(tmp, tri=[[0, 1, 2], [0, 2, 9]]),
      r"\[mesh\] key 'file': .*m\.vtu: a triangle refers to node index 9, outside the 4 points", id="mesh-index-out-of-range"),
    P(out_is_file, r"--out .*out': exists and is not a directory", id="out-is-a-file"),
    P(out_read_only, r"--out .*: cannot write the results there", id="out-read-only"),
    P(args_with(ELASTIC, "--set", "material.density.x=1"),
      r"--set 'material\.density\.x=1': material\.density is a float \(2300\.0\), not a table", id="set-into-a-number"),
    P(args_with(ELASTIC, "--set", "bc.type=1"), r"--set 'bc\.type=1': bc is a list", id="set-key-of-a-list"),
    P(args_with(ELASTIC, "--set", "solver.t_end=" + "[" * 3000 + "]" * 3000), r"--set 'solver\.t_end=\[.*nested too deeply",
      id="set-value-nested-deeply"),
    P(toml_dir, r"case\.toml: the case file is a directory", id="case-toml-is-a-directory"),
    P(not_utf8, r"case\.toml: not UTF-8 text \(byte 0xe9", id="case-toml-not-utf8"),
    P(case_with(ELASTIC, append="\n[output]\nprobes = " + "[" * 3000 + "]" * 3000 + "\n"),
      r"case\.toml: not valid TOML: tables or lists nested too deeply", id="toml-nested-3000-deep"),
    P(case_with(ELASTIC, append="\n[output]\nprobes = " + "[" * 40 + "]" * 40 + "\n"),
      r"case\.toml: tables or lists nested deeper than 32 levels", id="toml-nested-40-deep"),
    # -- hangs before
    P(case_with(ELASTIC, (BOTTOM, '[sets.bottom]\nexpr = "minimum(x, y, x) < 1"\n')),
      r"case\.toml: \[sets\.bottom\] key 'expr': minimum\(\) takes 2 arguments, got 3", id="expr-ufunc-out-argument"),
    P(case_with(ELASTIC, ("t_end = 2e-6", "t_end = 80.0")),
      r"\[solver\] key 't_end': t_end / dt = 80 s / [\d.e-]+ s = [\d,]+ steps, more than max_steps = 50,000,000",
      id="t_end-needs-1e8-steps"),
    P(fifo_mesh, r"\[mesh\] key 'file': .*m\.vtu' is not a regular file", id="mesh-file-is-a-fifo"),
    # -- silently wrong before
    P(case_with(GRANULAR, ("beta0 = 0.05", "beta0 = 0.6")),
      r"\[material\.damage\] beta reaches 0\.6, expected beta <= alpha = 0\.5", id="beta-above-alpha"),
    P(case_with(GRANULAR, ('kind = "isotropic", beta0 = 0.05', 'kind = "case1", beta0 = 0.3, beta1 = 0.3')),
      r"\[material\.damage\] beta reaches 0\.6", id="case1-peak-above-alpha"),
    P(case_with(ELASTIC, ("E = 20e9", "E = 1e-300")), r"\[material\] key 'E': expected 1000 <= E <= 1e\+13", id="E-1e-300"),
    P(case_with(GRANULAR, ("nu_b = 0.2", "nu_b = 5")), r"\[material\] key 'nu_b': expected -1 < nu_b < 0.5", id="nu_b-5"),
    P(case_with(ELASTIC, ("{ kind = \"pulse\", value = -0.01, duration = 1e-6, rise = 2e-7 }",
                          "{ kind = \"table\", t = [0.0, 1e-6], values = [0.0, nan] }")),
      r"\[bc\.1\.function\] key 'values': expected a list of finite numbers, entry 1 is nan", id="nan-in-time-table"),
    P(case_with(ELASTIC, ("ny = 2", "ny = 2\nholes = [[nan, 0.005, 0.001]]")),
      r"\[mesh\] key 'holes': entry 0 must be \[xc, yc, r\] with r > 0 of finite numbers", id="nan-hole-centre"),
    P(case_with(ELASTIC, ("{ kind = \"pulse\", value = -0.01, duration = 1e-6, rise = 2e-7 }",
                          "{ kind = \"constant\", value = -0.01, duration = 1e-6 }")),
      r"\[bc\.1\.function\] key 'duration' does not apply to kind = 'constant'", id="duration-on-constant"),
    P(case_with(ELASTIC, ('component = "y"', 'component = "y"\nvector = [1.0, 0.0]')),
      r"\[bc\.1\] key 'vector' does not apply to type = 'velocity'", id="vector-on-velocity-bc"),
    P(case_with(ELASTIC, ('kind = "rectangle"', 'kind = "disk"\nradius = 0.01\nn_rings = 2')),
      r"\[mesh\] key 'nx' does not apply to kind = 'disk'", id="rectangle-keys-on-disk"),
    P(lambda tmp: gmsh_case(tmp, [(3, [1, 2, 3, 4]), (2, [1, 2, 3])]),
      r"\[mesh\] key 'file': .*cells of type 'quad' \(1\) are not supported", id="quads-in-mesh-file"),
    P(lambda tmp: file_mesh_case(tmp, tri=[[0, 1, 2], [0, 2, 3]],
                                 points=np.array([(0, 0, 0), (0.01, 0, 0.003), (0.01, 0.01, 0), (0, 0.01, 0)], float)),
      r"\[mesh\] key 'file': .*the points are not in a plane z = const", id="3d-triangles-in-mesh-file"),
    P(lambda tmp: file_mesh_case(tmp, tri=[[0, 1, 2], [0, 2, -1]]),
      r"\[mesh\] key 'file': .*a triangle refers to node index -1", id="node-index-minus-one"),
    P(case_with(ELASTIC, disk("0.01", 2), ("t_end = 2e-6", "t_end = 2e-6\nperiodic = true")),
      r"\[solver\] key 'periodic': a disk has no straight x_min and x_max sides", id="periodic-on-a-disk"),
    P(case_with(ELASTIC, ("t_end = 2e-6", "t_end = 2e-6\ngravity = [nan, 0.0]")),
      r"\[solver\] key 'gravity': expected a list of finite numbers, entry 0 is nan", id="nan-in-gravity"),
    P(case_with(ELASTIC, append="\n[output]\nprobes = [[inf, 0.0]]\n"),
      r"\[output\] key 'probes': entry 0 must be \[x, y\] of finite numbers", id="inf-in-probes"),
    P(case_with(ELASTIC, append="\n[[initial]]\nvelocity = [-inf, 0.0]\n"),
      r"\[initial\.0\] key 'velocity': expected a list of finite numbers", id="inf-in-initial-velocity"),
    P(case_with(GRANULAR, ("n_theta = 8", "n_theta = 8\nfabric_weights = [1, 1, 1, -1, 1, 1, 1, 1]")),
      r"\[material\] key 'fabric_weights': expected values >= 0", id="negative-fabric-weight"),
    P(case_with(ELASTIC, (BOTTOM, "[sets.bottom]\nx_min = 0.01\nx_max = 0.0\n")),
      r"\[sets\.bottom\] key 'x_min': expected x_min <= x_max", id="inverted-box"),
    P(case_with(ELASTIC, ("value = -0.01", "value = 1" + "0" * 400)),
      r"\[bc\.1\.function\] key 'value': expected a finite number", id="integer-beyond-float"),
    P(case_with(ELASTIC, ("t_end = 2e-6", "t_end = 2e-6\nsafety = 1e300")),
      r"\[solver\] key 'safety': expected 1e-06 <= safety <= 2", id="safety-1e300-overflows-dt-squared"),
    P(case_with(ELASTIC, disk("1e-300", 2)),
      r"\[mesh\] key 'radius': expected 1e-06 <= radius <= 1e\+06", id="disk-radius-1e-300"),
    P(case_with(ELASTIC, ("x_max = 0.01", "x_min = 999999.0\nx_max = 999999.000001")),
      r"\[mesh\] elements of 5e-07 m at coordinates up to 1e\+06 m: below the resolution", id="mesh-below-float-resolution"),
    P(case_with(ELASTIC, append='\n[wave]\ntype = "p"\ndirection_deg = 1' + "0" * 30 + "\n"),
      r"\[wave\] key 'direction_deg': expected -360 <= direction_deg <= 360", id="integer-beyond-int64-in-numpy"),
    # -- huge meshes and runs, refused before any allocation
    P(case_with(ELASTIC, ("nx = 2\nny = 2", "nx = 100000\nny = 100000")),
      r"\[mesh\] nx = 100000, ny = 100000: 20,000,000,000 elements .* more than max_elements = 4,000,000",
      id="nx-1e5"),
    P(case_with(ELASTIC, disk("0.01", 1000000)),
      r"\[mesh\] n_rings = 1000000: 6,000,000,000,000 elements .* more than max_elements", id="n_rings-1e6"),
    P(case_with(ELASTIC, ("ny = 2", "ny = 2\nmax_memory_gb = 0.01")),
      r"\[mesh\] nx = 2, ny = 2: 8 elements need about 0\.25 GB, more than max_memory_gb = 0\.01", id="memory-limit"),
    P(case_with(ELASTIC, append="\n[output]\nevery = 1e-15\n"),
      r"\[output\] key 'every': t_end / every = 2e\+09 output times, more than max_outputs = 10000", id="outputs-every-1e-15"),
    # -- the nonlocal driving strain
    P(case_with(GRANULAR, ("n_theta = 8", "n_theta = 8\n" + NONLOCAL.format("band_length = 0.002, nonlocal_radius = 0.002"))),
      r"\[material\.griffith\] keys 'band_length' and 'nonlocal_radius': two regularisations", id="band-and-nonlocal"),
    P(case_with(GRANULAR, ("n_theta = 8", "n_theta = 8\n" + NONLOCAL.format("nonlocal_radius = 100.0"))),
      r"\[material\.griffith\] key 'nonlocal_radius': a nonlocal radius of 100 m needs about 2\.\d+e\+10 neighbour entries",
      id="nonlocal-radius-too-many-neighbours"),
    # -- paths and names
    P(lambda tmp: named_victim(tmp, "../evil"), r"\[case\] key 'name': '\.\./evil' is not allowed", id="name-with-dotdot"),
    P(lambda tmp: named_victim(tmp, "../../*"), r"\[case\] key 'name': '\.\./\.\./\*' is not allowed", id="name-glob"),
    P(lambda tmp: named_victim(tmp, "**/*"), r"\[case\] key 'name': '\*\*/\*' is not allowed", id="name-recursive-glob"),
    P(outside_file("mesh"), r"\[mesh\] key 'file': '\.\./outside\.vtu' resolves to .*, outside the case folder",
      id="mesh-file-outside-the-case"),
    P(outside_file("sample"), r"\[material\] key 'fabric_sample': '\.\./s\.npz' resolves to .*, outside the case folder",
      id="fabric-sample-outside-the-case"),
    # -- expressions
    P(case_with(ELASTIC, (BOTTOM, '[sets.bottom]\nexpr = "sqrt(x, y) > 0"\n')),
      r"\[sets\.bottom\] key 'expr': sqrt\(\) takes 1 argument, got 2", id="expr-wrong-arity"),
    P(case_with(ELASTIC, (BOTTOM, '[sets.bottom]\nexpr = "x + y"\n')),
      r"\[sets\.bottom\] key 'expr': 'x \+ y' gives numbers, not true/false", id="expr-not-a-condition"),
    P(case_with(ELASTIC, (BOTTOM, '[sets.bottom]\nexpr = "x' + " + x" * 1200 + ' > 0"\n')),
      r"\[sets\.bottom\] key 'expr': expression of \d+ characters; at most 2000", id="expr-too-long"),
    # -- the point force
    P(case_with(ELASTIC, append='\n[[bc]]\ntype = "point_force"\nset = "top"\nat = [0.0, 0.0]\nvector = [1.0, 0.0]\n'),
      r"\[bc\.2\] type = 'point_force' needs either 'set' \(a node set\) or 'at'", id="point-force-set-and-at"),
    P(case_with(ELASTIC, append='\n[[bc]]\ntype = "point_force"\nat = [1.0, 1.0]\nvector = [1.0, 0.0]\n'),
      r"\[bc\.2\] key 'at': the nearest node, at \[0\.01, 0\.01\], is 1\.4\d* m away", id="point-force-off-the-body"),
]


@contextmanager
def deadline(seconds):
    """Fail (instead of hanging) when the call takes longer than `seconds`."""
    def on_alarm(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s (a hang)")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def tree(root):
    """{path: (size, mtime)} of every file below root."""
    out = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            p = Path(dirpath) / f
            st = p.lstat()
            out[p] = (st.st_size, st.st_mtime_ns)
    return out


def run_main(args, capsys, seconds=60):
    """main([...]) in-process: (exit code, stdout, stderr); an escaping exception is a traceback;
    `seconds` bounds a hang (a run that compiles the kernels on a cold cache needs minutes)."""
    try:
        with deadline(seconds):
            code = main(args)
    except SystemExit as exc:
        code = exc.code
    except BaseException as exc:  # noqa: BLE001 -- a traceback is what the test looks for
        out, err = capsys.readouterr()
        pytest.fail(f"traceback: {type(exc).__name__}: {exc}\n{err[-2000:]}")
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("setup,message", TABLE)
def test_hostile_input_exits_2_naming_file_and_key(tmp_path, capsys, setup, message):
    args = setup(tmp_path)
    if "--out" not in args:
        args += ["--out", str(tmp_path / "out")]
    before = tree(tmp_path)
    code, out, err = run_main(["run", *args, "--quiet"], capsys)
    assert code == 2, (out, err)
    assert "Traceback" not in err
    assert re.search(message, err), err
    assert err.startswith("error: ") and ("case.toml" in err or "--out" in err or "--set" in err)
    after = tree(tmp_path)
    assert set(before) <= set(after), f"deleted: {set(before) - set(after)}"
    changed = {p for p in after if before.get(p) != after[p]}
    assert all(p.is_relative_to(tmp_path / "out") for p in changed), f"written outside --out: {changed}"


def run_cli(args, timeout=120, env=None):
    e = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1", **(env or {})}
    return subprocess.run([sys.executable, "-m", "continuum", "run", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=e)


def test_fifo_as_case_file_is_refused_without_hanging(tmp_path):
    d = tmp_path / "c"
    d.mkdir()
    os.mkfifo(d / "case.toml")
    r = run_cli([str(d), "--out", str(tmp_path / "out"), "--quiet"], timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert re.search(r"case\.toml: the case file is a FIFO, expected a regular file", r.stderr)


def test_dev_zero_as_case_file_is_refused(tmp_path):
    r = run_cli(["/dev/zero", "--out", str(tmp_path / "out"), "--quiet"], timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "/dev/zero: the case file is a device, expected a regular file" in r.stderr


def test_name_with_dotdot_writes_nothing_outside_out_in_a_real_run(tmp_path):
    victim = tmp_path / "victim_00000.vtu"
    args = named_victim(tmp_path, "../../*")
    r = run_cli([*args, "--out", str(tmp_path / "a" / "out"), "--quiet"], timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "[case] key 'name'" in r.stderr
    assert victim.read_text() == "not ours"


def test_wave_that_never_arrives_reports_it(tmp_path, capsys):
    """A [wave] case without a source: the run is fine, the speed is not measurable; the console
    says so (it crashed printing None)."""
    d = write(tmp_path, edited(ELASTIC, ("value = -0.01", "value = 0.0"), append='\n[wave]\ntype = "p"\nn_slabs = 4\n'))
    code, out, err = run_main(["run", str(d), "--out", str(tmp_path / "out"), "--quiet"], capsys, seconds=600)
    assert code == 0, err
    assert "wave speed not measured (measure_wave_speed: 0 interior slabs with an arrival" in out
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["measured_speed_m_s"] is None and "interior slabs" in s["pick_error"]


LONG = edited(ELASTIC, ("t_end = 2e-6", "t_end = 30.0\nchunk = 2000"), append="\n[output]\nevery = 10.0\nhistory_every = 1e-4\n")


def test_sigint_stops_the_run_with_an_interrupted_summary(tmp_path, capsys, monkeypatch):
    """SIGINT after the third compiled call: the loop stops, summary.json (which an earlier, finished
    run of the case had written) says "interrupted", the exit code is 130."""
    from continuum import solver
    d = write(tmp_path, ELASTIC)
    out = tmp_path / "out"
    assert run_main(["run", str(d), "--out", str(out), "--quiet"], capsys, seconds=600)[0] == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    (d / "case.toml").write_text(LONG)
    calls = []
    advance = solver.Solver.advance

    def advance_then_signal(self, n):
        done = advance(self, n)
        calls.append(n)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGINT)
        return done

    monkeypatch.setattr(solver.Solver, "advance", advance_then_signal)
    handler = signal.getsignal(signal.SIGINT)
    code, stdout, err = run_main(["run", str(d), "--out", str(out), "--quiet"], capsys, seconds=600)
    assert code == 130 and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["signal"] == signal.SIGINT
    assert s["steps"] == sum(calls) < s["steps_estimate"]
    assert "interrupted by SIGINT" in err
    assert signal.getsignal(signal.SIGINT) is handler      # the run restores the handler it replaced


def test_sigterm_on_a_real_run_writes_interrupted_summary(tmp_path):
    d = write(tmp_path, LONG)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "continuum", "run", str(d), "--out", str(out), "--quiet"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 300:        # until the time loop writes history rows
            h = out / "history.csv"
            if h.exists() and h.read_text().count("\n") >= 3:
                break
            assert p.poll() is None, p.communicate()
            time.sleep(0.2)
        p.send_signal(signal.SIGTERM)
        stdout, stderr = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 128 + signal.SIGTERM, stderr
    assert "Traceback" not in stderr and "interrupted by SIGTERM" in stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and 0 < s["steps"] < s["steps_estimate"]


def _run_twice(tmp_path, capsys, keep, second=()):
    d = write(tmp_path, ELASTIC)
    out = tmp_path / "out"
    assert run_main(["run", str(d), "--out", str(out), "--quiet"], capsys, seconds=600)[0] == 0
    assert (out / "tiny.pvd").exists() and len(list((out / "vtu").iterdir())) >= 2
    for f in keep:
        (out / f).write_text("keep")
    code, _, err = run_main(["run", str(d), "--out", str(out), "--quiet", *second], capsys, seconds=600)
    assert code == 0, err
    return out


def test_rerun_leaves_no_stale_results_and_touches_no_other_files(tmp_path, capsys):
    """A re-run with vtu = false removes the earlier run's .pvd and .vtu of this case; files that
    only look alike stay."""
    keep = ["vtu/tiny_00000.vtu.bak", "vtu/tiny.vtu", "notes.txt", "tiny.pvd.old"]
    out = _run_twice(tmp_path, capsys, keep, ["--set", "output.vtu=false"])
    assert not (out / "tiny.pvd").exists()
    assert sorted(p.name for p in (out / "vtu").iterdir()) == ["tiny.vtu", "tiny_00000.vtu.bak"]
    assert all((out / f).read_text() == "keep" for f in keep)
    assert json.loads((out / "summary.json").read_text())["outputs"] == 0


def test_rerun_keeps_the_files_of_a_case_whose_name_extends_this_one(tmp_path, capsys):
    out = _run_twice(tmp_path, capsys, ["vtu/tiny_b_00000.vtu"])
    assert (out / "vtu" / "tiny_b_00000.vtu").read_text() == "keep"


def test_summary_reports_the_threads_the_solver_used(tmp_path):
    """With 2 numba threads available, an 8-element mesh runs on one (Solver.threads); the summary
    said 2 (numba's setting)."""
    d = write(tmp_path, ELASTIC)
    r = run_cli([str(d), "--out", str(tmp_path / "out"), "--quiet"], env={"NUMBA_NUM_THREADS": "2"})
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["threads"] == 1 and "8 elements, 1 thread" in r.stdout


def test_first_run_says_it_compiles_and_shows_no_eta_before_a_step_rate(tmp_path, capsys):
    d = write(tmp_path, ELASTIC)
    code, out, err = run_main(["run", str(d), "--out", str(tmp_path / "out")], capsys, seconds=600)
    assert code == 0
    assert err.startswith(runner.COMPILE_NOTE + "\n")
    bars = [b for b in err.split("\n", 1)[1].replace("\r", "\n").split("\n") if b.startswith("tiny:")]
    # the bar appears after the first compiled call, already past 0, with no ETA yet
    assert bars and not bars[0].startswith("tiny:   0%") and bars[0].endswith("<?]")
