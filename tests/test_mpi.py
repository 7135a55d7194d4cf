"""Distributed runs (continuum.parallel): the partition on its own, then `mpiexec -n 2 python -m
continuum run` against the serial run of the same case, mesh and step count.

Tolerance of parallel against serial: 1e-8 of each quantity's scale (its largest magnitude over
the run: the history column, or the field over all snapshots; the probes' velocity components
together, their stress components together).  The two runs do the same arithmetic except the order
of the force sums at the shared nodes (serial: one element after another; parallel: the ranks'
partial sums added), a round-off difference of about 1e-16 relative per step.  The serial solver
itself carries such a difference a long way: in plane_wave_p (ny = 100) a change of one nodal
velocity by 1e-18 m/s at step 50 grows to 3e-12 m/s by step 400, 3e-10 of the pulse's 0.01 m/s
(two serial runs, measured).  1e-8 leaves a factor 30 above that; a missing force, mass or
boundary term of a shared node is an O(1) error.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from continuum import mesh as mesh_mod
from continuum.parallel import partition

ROOT = Path(__file__).resolve().parents[1]
MPIEXEC = shutil.which("mpiexec", path=str(Path(sys.executable).parent))
try:
    import mpi4py  # noqa: F401
    HAVE_MPI = MPIEXEC is not None
except ImportError:
    HAVE_MPI = False
needs_mpi = pytest.mark.skipif(not HAVE_MPI, reason="mpi4py (the [mpi] extra: pip install -e '.[mpi]') and its "
                               "mpiexec in the environment's bin/ are not installed")
RTOL = 1e-8


# --- the partition (no MPI) ---------------------------------------------------------------------

def test_dual_graph_of_a_rectangle_counts_its_inner_edges():
    m = mesh_mod.rectangle(0, 1, 0, 1, 3, 2)
    xadj, adjncy = partition.dual_graph(m.tri)
    # 3 x 2 squares, 2 triangles each: inner edges = 6 diagonals + (3 - 1) * 2 vertical + 3 * (2 - 1) horizontal
    assert xadj[-1] == 2 * (6 + 4 + 3)
    deg = np.diff(xadj)
    assert deg.min() >= 1 and deg.max() <= 3
    for e in range(m.n_elements):             # symmetric, and neighbours share two nodes
        for f in adjncy[xadj[e]:xadj[e + 1]]:
            assert e in adjncy[xadj[f]:xadj[f + 1]]
            assert len(set(m.tri[e]) & set(m.tri[f])) == 2


@pytest.mark.parametrize("n", [2, 3, 5])
def test_coordinate_bisection_balances_and_cuts_across_the_long_side(n):
    m = mesh_mod.rectangle(0, 10, 0, 1, 40, 4)
    parts = partition.rcb_parts(m.centroids(), n)
    counts = np.bincount(parts, minlength=n)
    assert counts.sum() == m.n_elements and counts.max() - counts.min() <= 1
    x = m.centroids()[:, 0]
    # a long strip is cut across x only: the parts are x intervals that do not overlap
    spans = sorted((x[parts == r].min(), x[parts == r].max()) for r in range(n))
    assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))


def test_pieces_share_the_nodes_of_a_horizontal_cut():
    m = mesh_mod.rectangle(0, 1, 0, 1, 6, 8)
    parts = (m.centroids()[:, 1] > 0.5).astype(np.int64)
    pcs = partition.pieces(m.tri, m.tri, np.zeros((0, 2), np.int64), parts)
    for r, q in ((0, 1), (1, 0)):
        shared = pcs[r]["nodes"][pcs[r]["halo"][q]]
        assert np.allclose(m.X[shared, 1], 0.5) and shared.size == 7     # the nx + 1 nodes of the cut
        assert np.array_equal(shared, pcs[q]["nodes"][pcs[q]["halo"][r]])   # the same order on both sides
    # each node owned once; the lower rank owns the cut
    owned = np.concatenate([p["nodes"][p["owned"]] for p in pcs])
    assert np.array_equal(np.sort(owned), np.arange(m.n_nodes))
    assert np.all(pcs[0]["owned"][pcs[0]["halo"][1]]) and not np.any(pcs[1]["owned"][pcs[1]["halo"][0]])


def test_pieces_put_the_elements_touching_shared_nodes_first():
    """A rank's local element order (the split step's): the elements touching a node shared with
    another rank first, the interior ones after, each group ascending; the local connectivity
    and the element -> global map follow the order."""
    m = mesh_mod.rectangle(0, 1, 0, 1, 6, 8)
    parts = (m.centroids()[:, 1] > 0.5).astype(np.int64)
    pcs = partition.pieces(m.tri, m.tri, np.zeros((0, 2), np.int64), parts)
    cut = np.flatnonzero(np.isclose(m.X[:, 1], 0.5))               # the shared nodes of a horizontal cut
    for r, p in enumerate(pcs):
        els, nb = p["elements"], p["n_boundary"]
        assert np.array_equal(np.sort(els), np.flatnonzero(parts == r))
        touch = np.isin(m.tri[els], cut).any(axis=1)
        # one row of squares along the cut: 2 x 6 triangles, of which the 6 with an edge on it and
        # the 6 with one corner on it (all 12 touch it)
        assert nb == 12 and touch[:nb].all() and not touch[nb:].any()
        assert np.all(np.diff(els[:nb]) > 0) and np.all(np.diff(els[nb:]) > 0)
        assert not np.all(np.diff(els) > 0)          # numbered column by column: the cut row's come first, renumbered
        assert np.array_equal(p["nodes"][p["tri"]], m.tri[els])


class _OneRank:
    """What distributed.Rank needs of a communicator for the look-ups (no MPI)."""

    def Get_rank(self):
        return 0

    def Get_size(self):
        return 1


@pytest.mark.parametrize("n_points", [1, 3])
def test_nonlocal_pieces_average_as_the_serial_run_bit_for_bit(n_points):
    """The nonlocal driving strain split over three pieces (each its own points in a shuffled
    order, as a rank's boundary-first order is, plus its ghosts filled through the send / recv
    lists, as exchange.PointHalo does) equals the serial average exactly, with the screening on
    (some points keep their own strain) and off."""
    from continuum import nonlocal_strain
    rng = np.random.default_rng(5)
    n_el = 300
    pts = rng.uniform(0.0, 1.0, (n_el * n_points, 2))
    area = rng.uniform(0.5, 1.5, n_el * n_points) * 1e-3
    nl = nonlocal_strain.build(pts, area, 0.12)
    strain = rng.normal(0.0, 1e-3, (n_el * n_points, 3)) * np.where(pts[:, :1] > 0.6, 10.0, 1.0)   # a loaded strip
    parts = np.minimum((pts[::n_points, 0] * 3).astype(np.int64), 2)      # three vertical strips
    pcs = [{"elements": rng.permutation(np.flatnonzero(parts == r))} for r in range(3)]
    pieces = partition.nonlocal_pieces(nl, parts, pcs, n_points)
    rows = [(n_points * p["elements"][:, None] + np.arange(n_points)).ravel() for p in pcs]
    for scale in (1e9, 3e4):        # A, B of every point: all averaged, or the less loaded ones screened out
        gv = np.zeros((n_el * n_points, 10))
        gv[:, 6] = gv[:, 7] = scale
        serial = np.zeros((n_el * n_points, 3))
        nonlocal_strain.driving_strains(strain, nl, gv, serial)
        assert 0 < np.count_nonzero(np.all(serial == strain, axis=1)) < n_el * n_points or scale > 3e4
        for r, (pc, rw) in enumerate(zip(pieces, rows)):
            own = pc["nl"][6]
            own[:rw.size] = strain[rw]
            for q, where in pc["recv"].items():
                own[where] = strain[rows[q][pieces[q]["send"][r]]]       # what rank q sends to r
            assert sorted(pc["recv"]) == sorted(q for q in range(3) if r in pieces[q]["send"])
            Ed = np.zeros((rw.size, 3))
            nonlocal_strain.driving_strains(own, pc["nl"], gv[rw], Ed)
            assert np.array_equal(Ed, serial[rw])
        assert all(pc["recv"] for pc in pieces)                           # every strip has ghosts


def test_rank_looks_elements_up_in_its_local_order():
    """Probes and per-element answers: a global element number -> its position in the rank's
    (boundary-first, not ascending) order."""
    pytest.importorskip("mpi4py", reason="the [mpi] extra: continuum.parallel.distributed imports mpi4py")
    from continuum.parallel import distributed
    rank = distributed.Rank(_OneRank(), {}, 0)
    rank.elements = np.array([7, 9, 2, 3, 11, 5])
    rank.element_order = np.argsort(rank.elements, kind="stable")
    rank.elements_sorted = rank.elements[rank.element_order]
    ids, pos, mine = rank._mine([11, 2, 4, 9], rank.elements_sorted, order=rank.element_order)
    assert mine.tolist() == [True, True, False, True]
    assert pos[mine].tolist() == [4, 2, 1]


def _split_pulse(order):
    """A granular column (Griffith on) with a tensile pulse above the threshold, 3- or 6-node
    triangles, one thread."""
    from constitutive import damage, law, theory
    from continuum import materials, solver
    h, ny = 2.5e-3, 40
    m = mesh_mod.rectangle(0, 4 * h, 0, ny * h, 4, ny)
    m = mesh_mod.to_quadratic(m) if order == 2 else m
    fabric = theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2,
                               bond_density=5.58 * 0.78 / (2 * np.pi * 0.5e-3 ** 2))
    gl = law.GranularLaw(fabric, 3 ** (order - 1) * m.n_elements, damage.isotropic(0.05), n_theta=36,
                         griffith=law.GriffithParams(T=0.5, v_max=300.0, dbeta_max=0.01))
    sim = solver.Solver(m, materials.Granular(gl, 2070.0), periodic=True, threads=1, bulk_viscosity=(0.06, 1.2))
    y = np.clip((m.X[:, 1] - 5 * h) / (20 * h), 0, 1)
    eps0 = 3.0 / np.sqrt(gl.voigt[0, 6])                       # three times the vertical bonds' threshold strain
    sim.u[:, 1] = eps0 * 20 * h * (y / 2 - np.sin(2 * np.pi * y) / (4 * np.pi))
    sim._prepare()
    return sim, gl


@pytest.mark.parametrize("order", [1, 2])
def test_split_step_does_the_one_step_call_in_two_parts(order):
    """Solver.advance_split(k, between): when between() runs, the forces of the nodes that only
    the elements 0:k touch are complete (what a rank may send) and the other nodes have no force
    yet; after it, the step is advance(1)'s: the same elements added in the same order (one
    thread), so nodal state, stress and the law's crack state are bitwise equal, through a
    step in which cracks grow."""
    a, gla = _split_pulse(order)
    b, glb = _split_pulse(order)
    split = a.n_el // 3
    first = np.zeros(a.n_nodes, dtype=bool)
    first[a.tri[:split].ravel()] = True
    later = np.zeros(a.n_nodes, dtype=bool)
    later[a.tri[split:].ravel()] = True
    seen = {}
    for _ in range(30):
        a.advance(1)
        b.advance_split(split, lambda: seen.update(f=b.fT[0].copy()))
        assert np.array_equal(seen["f"][first & ~later], a.fT[0][first & ~later])
        assert not np.any(seen["f"][~first])
    for x, y in ((a.u, b.u), (a.v, b.v), (a.S, b.S), (a.fT, b.fT), (gla.beta, glb.beta)):
        assert np.array_equal(x, y)
    assert np.any(gla.beta != 0.05)                                # cracks grew in these steps
    ea, eb = a.energies(), b.energies()
    for k in ("kinetic", "internal", "viscous", "fracture"):
        assert eb[k] == pytest.approx(ea[k], rel=1e-12)
    assert ea["fracture"] > 0 and a.step == b.step == 30 and a.t == b.t


def test_split_step_reports_an_unstable_element_of_either_part():
    """An element of the second part (or of the first) that the step makes unstable stops the
    split step with advance's message; a split outside 0..n_el is refused."""
    from continuum import materials, solver
    m = mesh_mod.rectangle(0, 0.01, 0, 0.01, 8, 8)
    for split in (0, m.n_elements):
        sim = solver.Solver(m, materials.Elastic(20e9, 0.25, 2300.0), safety=1.6)
        sim.v[:, 0] = 1.0 * m.X[:, 1]
        with pytest.raises(solver.InstabilityError, match="unstable at step 1, t = .*time step exceeds"):
            sim.advance_split(split, lambda: None)
    # a range beyond the elements is refused before any compiled call (the kernels do not check bounds)
    for split in (-1, m.n_elements + 1):
        with pytest.raises(ValueError, match=f"split {split} is not an element count 0..{m.n_elements}"):
            sim.advance_split(split, lambda: None)


def test_boundary_groups_stay_on_one_rank():
    m = mesh_mod.rectangle(0, 1, 0, 1, 8, 8)
    parts = (m.centroids()[:, 0] > 0.5).astype(np.int64)            # a vertical cut through the bottom row
    bottom = np.flatnonzero(m.X[:, 1] == 0.0)
    kept = partition.keep_boundary_groups(parts, m.tri, bottom)
    touching = np.isin(m.tri, bottom).any(axis=1)
    assert np.unique(kept[touching]).size == 1
    assert np.array_equal(kept[~touching], parts[~touching])        # nothing else moved
    h_node, h_rank = partition.node_holders(m.tri, kept)
    assert np.all(np.bincount(h_node, minlength=m.n_nodes)[bottom] == 1)   # no boundary node is shared


def test_too_many_ranks_for_the_mesh_is_a_clear_error():
    m = mesh_mod.rectangle(0, 1, 0, 1, 1, 1)
    with pytest.raises(partition.PartitionError, match="2 elements cannot be shared by 3 ranks"):
        partition.element_parts(m.tri, m.centroids(), 3, method="rcb")


# --- distributed runs ----------------------------------------------------------------------------

def _env(path=()):
    return dict(os.environ, PYTHONPATH=os.pathsep.join([*map(str, path), str(ROOT)]), NUMBA_NUM_THREADS="1")


def _command(case, out, sets, ranks=None, args=()):
    cmd = [sys.executable, "-m", "continuum", "run", str(ROOT / "cases" / case), "--out", str(out), "--quiet", *args]
    for s in sets:
        cmd += ["--set", s]
    return [MPIEXEC, "-n", str(ranks)] + cmd if ranks else cmd


def _run(case, out, sets, ranks=None, path=(), args=()):
    return subprocess.run(_command(case, out, sets, ranks, args), capture_output=True, text=True, env=_env(path),
                          timeout=600)


def _history(out):
    rows = list(csv.reader(open(out / "history.csv")))
    return rows[0], np.array([[float(x) if x else np.nan for x in r] for r in rows[1:]])


def _scale_groups(columns):
    """Columns compared on one scale: the energies together, the probes' velocities together, their
    stresses together (a probe on a symmetry line records round-off in some components)."""
    groups = {}
    for j, k in enumerate(columns):
        key = k
        if k in ("kinetic", "internal", "fracture", "viscous", "absorbed", "contact", "external", "balance"):
            key = "energy"
        elif k.startswith("p") and "_" in k:
            field = k.split("_", 1)[1]
            key = "probe_" + ("v" if field.startswith("v") else "s" if field.startswith("s") else field)
        groups.setdefault(key, []).append(j)
    return groups


def _close(a, b):
    scale = np.nanmax(np.abs(a)) if np.isfinite(a).any() else 0.0
    return np.array_equal(np.isnan(a), np.isnan(b)) and np.nanmax(np.abs(a - b), initial=0.0) <= RTOL * scale


def _compare(serial, par, ranks=2):
    cs, s = _history(serial)
    cp, p = _history(par)
    assert cs == cp and s.shape == p.shape
    for key, cols in _scale_groups(cs).items():
        assert _close(s[:, cols], p[:, cols]), key
    ss, sp = (json.loads((d / "summary.json").read_text()) for d in (serial, par))
    assert sp["status"] == ss["status"] == "ok" and sp["steps"] == ss["steps"] and sp["ranks"] == ranks
    import pyvista as pv
    name, pairs = ss["case"], []
    for k in range(ss["outputs"]):
        g = pv.read(str(par / "vtu" / f"{name}_{k:05d}.pvtu"))
        q = pv.read(str(serial / "vtu" / f"{name}_{k:05d}.vtu"))
        assert g.n_cells == q.n_cells and np.array_equal(np.sort(g.cell_data["element_id"]), np.arange(q.n_cells))
        pairs.append((q.cell_data, g.cell_data, g.cell_data["element_id"]))
        pairs.append((q.point_data, g.point_data, g.point_data["node_id"]))
    # the ranks' local element order is boundary-first: the pieces list their elements renumbered,
    # so the comparison above and below by element_id checks the map back to global numbers
    first = [pv.read(str(f)) for f in sorted((par / "vtu").glob(f"{name}_00000_r*.vtu"))]
    assert len(first) == ranks and any(np.any(np.diff(f.cell_data["element_id"]) < 0) for f in first)
    nb, ne = sp["parallel"]["boundary_elements_per_rank"], sp["parallel"]["elements_per_rank"]
    assert all(0 < b < n for b, n in zip(nb, ne))
    stress = ("stress_xx", "stress_yy", "stress_xy")      # the stress tensor on one scale
    scale = {}
    for a, _, _ in pairs:
        for k in a.keys():
            m = np.abs(a[k]).max() if a[k].size else 0.0
            for key in (stress if k in stress else (k,)):
                scale[key] = max(scale.get(key, 0.0), m)
    for a, b, ids in pairs:
        # the damage direction is the principal axis of the damage tensor: any angle (round-off)
        # where that tensor is isotropic, so it is compared where the moduli are anisotropic,
        # modulo 180 degrees (a near-vertical axis comes out at +-90 with a round-off difference)
        aniso = np.ones(len(ids), dtype=bool)
        if "moduli" in a.keys():
            C = a["moduli"][ids]
            aniso = np.abs(C[:, 0] - C[:, 1]) > 1e-6 * np.abs(C[:, 0])
        for k in a.keys():
            diff = np.abs(a[k][ids] - b[k])
            if k == "damage_direction_deg":     # an axis: -90 and 90 degrees are one direction
                diff = np.abs((a[k][ids] - b[k] + 90.0) % 180.0 - 90.0)[aniso]
            assert diff.max(initial=0.0) <= RTOL * scale[k], k
    return ss, sp


CASES = {
    # Griffith on, a contact interface, periodic sides
    "plate_impact": ["mesh.nx=4", "mesh.ny=100"],
    # periodic sides, a prescribed velocity pulse, dashpots on top, the slab recorder
    "plane_wave_p": ["mesh.ny=100"],
    # dashpots on three sides, a pressure pulse in a hole, Griffith on
    "buried_source": ["mesh.nx=100", "mesh.ny=50", "solver.t_end=1e-4", "output.png=false"],
    # a disk mesh, pressure on two arcs, crack closure (every element sums its bins), probes
    "brazilian_disk": ["mesh.n_rings=15", "solver.t_end=3e-5", "output.png=false"],
}
CRACKING = ("plate_impact", "buried_source")     # Griffith growth within the shrunk runs


@needs_mpi
@pytest.mark.parametrize("case", sorted(CASES))
def test_two_ranks_equal_the_serial_run(case, tmp_path):
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    r = _run(case, serial, CASES[case])
    assert r.returncode == 0, r.stderr
    r = _run(case, par, CASES[case], ranks=2)
    assert r.returncode == 0, r.stderr
    ss, sp = _compare(serial, par)
    assert sp["parallel"]["shared_nodes"] > 0
    if case in CRACKING:
        assert ss["damaged_elements"] > 0 and sp["damaged_elements"] == ss["damaged_elements"]
    if case == "plane_wave_p":
        assert sp["measured_speed_m_s"] == pytest.approx(ss["measured_speed_m_s"], rel=RTOL)


@needs_mpi
def test_three_ranks_equal_the_serial_run(tmp_path):
    # nodes shared by three ranks, several neighbours per rank
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    assert _run("buried_source", serial, CASES["buried_source"]).returncode == 0
    r = _run("buried_source", par, CASES["buried_source"], ranks=3)
    assert r.returncode == 0, r.stderr
    _, sp = _compare(serial, par, ranks=3)
    assert max(sp["parallel"]["shared_nodes_per_rank"]) > 0


@needs_mpi
def test_without_pymetis_the_bisection_partition_runs_the_same(tmp_path):
    hide = tmp_path / "hide"
    hide.mkdir()
    (hide / "pymetis.py").write_text("raise ImportError('pymetis hidden by the test')\n")
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    assert _run("plate_impact", serial, CASES["plate_impact"]).returncode == 0
    r = _run("plate_impact", par, CASES["plate_impact"], ranks=2, path=[hide])
    assert r.returncode == 0, r.stderr
    _, sp = _compare(serial, par)
    assert sp["parallel"]["partition"] == "rcb"


@needs_mpi
def test_pvtu_reads_back_as_one_mesh(tmp_path):
    r = _run("plate_impact", tmp_path, CASES["plate_impact"] + ["solver.t_end=2e-6"], ranks=2)
    assert r.returncode == 0, r.stderr
    import pyvista as pv
    pieces = sorted((tmp_path / "vtu").glob("plate_impact_00000_r*.vtu"))
    assert len(pieces) == 2
    g = pv.read(str(tmp_path / "vtu" / "plate_impact_00000.pvtu"))
    assert g.n_cells == 2 * 4 * 100                                   # 2 nx ny triangles
    assert g.n_points == sum(pv.read(str(p)).n_points for p in pieces)   # a shared node is in both pieces
    # 5 x 101 nodes, plus the 5 interface nodes duplicated for the contact
    assert np.unique(g.point_data["node_id"]).size == 5 * 101 + 5
    pvd = (tmp_path / "plate_impact.pvd").read_text()
    assert pvd.count(".pvtu") == json.loads((tmp_path / "summary.json").read_text())["outputs"]


@needs_mpi
def test_a_failing_rank_stops_the_world_with_its_message(tmp_path):
    # rank 1 cannot write its first piece: a directory sits where the file goes
    (tmp_path / "vtu" / "plate_impact_00000_r0001.vtu").mkdir(parents=True)
    r = _run("plate_impact", tmp_path, CASES["plate_impact"], ranks=2)
    assert r.returncode != 0
    assert "error: rank 1 of 2: OSError: cannot write the piece" in r.stderr


@needs_mpi
def test_a_bad_case_exits_2_on_every_rank_with_one_message(tmp_path):
    r = _run("plate_impact", tmp_path, ["mesh.nx=-1"], ranks=2)
    assert r.returncode == 2
    assert r.stderr.count("[mesh] key 'nx': expected a positive value") == 1


@needs_mpi
@pytest.mark.parametrize("order", [1, 2])
def test_four_ranks_equal_the_serial_run_with_a_nonlocal_driving_strain(order, tmp_path):
    """A bell average over 2.5 element heights ([material.griffith] nonlocal_radius) in the plate
    impact, whose spall plane (10 mm above the target's back) four ranks cut: each rank averages
    over its ghost points (6-node triangles: three law points an element), received every step,
    and the run equals the serial one, with the spall's damaged elements on both ranks of that cut."""
    sets = CASES["plate_impact"] + ["material.griffith.nonlocal_radius=1e-3", f"mesh.order={order}"]
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    assert _run("plate_impact", serial, sets).returncode == 0
    r = _run("plate_impact", par, sets, ranks=4)
    assert r.returncode == 0, r.stderr
    ss, sp = _compare(serial, par, ranks=4)
    assert ss["damaged_elements"] > 0 and sp["damaged_elements"] == ss["damaged_elements"]
    import pyvista as pv
    last = sorted((par / "vtu").glob("plate_impact_*_r*.vtu"))[-4:]
    damaged = [int(np.count_nonzero(pv.read(str(f)).cell_data["damage"] > 0.11)) for f in last]   # 0.1: beta0 / alpha
    assert sum(d > 0 for d in damaged) >= 2, damaged


@needs_mpi
def test_an_unstable_run_stops_every_rank_at_the_serial_step(tmp_path):
    sets = CASES["plate_impact"] + ["solver.safety=1.9", "solver.t_end=2e-6"]
    serial = _run("plate_impact", tmp_path / "s", sets)
    par = _run("plate_impact", tmp_path / "p", sets, ranks=2)
    assert serial.returncode == par.returncode == 3
    ss, sp = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "sp")
    assert sp["status"] == ss["status"] == "unstable" and sp["steps"] == ss["steps"]
    assert sp["message"] == ss["message"]


@needs_mpi
def test_two_ranks_equal_the_serial_run_with_6_node_triangles(tmp_path):
    """The law's state lives per integration point (three per 6-node element): the pieces carry
    their elements' points, and a cracking run at order 2 equals the serial one."""
    sets = CASES["plate_impact"] + ["mesh.order=2"]
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    assert _run("plate_impact", serial, sets).returncode == 0
    r = _run("plate_impact", par, sets, ranks=2)
    assert r.returncode == 0, r.stderr
    ss, sp = _compare(serial, par)
    assert ss["damaged_elements"] > 0 and sp["damaged_elements"] == ss["damaged_elements"]


@needs_mpi
def test_two_ranks_keep_each_elements_force_concentration(tmp_path):
    """[[material.concentration_region]] lives in the law's per-point state, not in the case's
    material spec that every rank builds its law from: rank 0 sends each piece its points' c, and
    the cracking run (a more concentrated ring around the borehole) equals the serial one."""
    edits = CASES["buried_source"] + ['material.concentration_region=[{ set = "borehole", concentration = 3.0 }]']
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    r = _run("buried_source", serial, edits)
    assert r.returncode == 0, r.stderr
    r = _run("buried_source", par, edits, ranks=2)
    assert r.returncode == 0, r.stderr
    ss, sp = _compare(serial, par)
    plain = tmp_path / "plain"
    assert _run("buried_source", plain, CASES["buried_source"]).returncode == 0
    without = json.loads((plain / "summary.json").read_text())
    # the region changes the run (its bonds crack earlier, releasing more per surface charged), so
    # a rank that dropped it could not have matched the serial run above
    assert sp["damaged_elements"] == ss["damaged_elements"] > 0
    assert abs(ss["released_over_surface"] / without["released_over_surface"] - 1.0) > 0.01


@needs_mpi
def test_two_ranks_equal_the_serial_run_with_the_contact_closure(tmp_path):
    """[material.contact] travels in the case's spec that every rank builds its law from: the
    Brazilian disk under the contact closure on two ranks equals the serial run, and differs from
    the intact closure's (a cracked compressed bond then carries k_n(beta), not k_n(0))."""
    contact = CASES["brazilian_disk"] + ["material.contact={kn=2e8, kt=1e8, friction=0.5, touching_fraction=0.7}"]
    serial, par, intact = tmp_path / "serial", tmp_path / "mpi", tmp_path / "intact"
    for d, sets, ranks in ((serial, contact, None), (par, contact, 2), (intact, CASES["brazilian_disk"], None)):
        r = _run("brazilian_disk", d, sets, ranks=ranks)
        assert r.returncode == 0, r.stderr
    _compare(serial, par)
    cs, s = _history(serial)
    _, i = _history(intact)
    assert not np.allclose(s, i, rtol=1e-6, atol=0.0)


def test_two_ranks_book_the_contacts_friction_and_switch_on_as_the_serial_run(tmp_path):
    """A weak cement (T = 0.01) splits the contact closure's Brazilian disk within the shrunk run
    and cuts bins through in compression: the contacts' friction and switch-on energies, each
    rank's law points summed (distributed.CLOSURE_BOOKS), are the serial run's, and the balance
    that counts them is too."""
    sets = CASES["brazilian_disk"] + ["material.contact={kn=2e8, kt=1e8, friction=0.5, touching_fraction=0.7}",
                                      "material.griffith={T=0.01, v_max=300.0, dbeta_max=0.01}"]
    serial, par = tmp_path / "serial", tmp_path / "mpi"
    for d, ranks in ((serial, None), (par, 2)):
        r = _run("brazilian_disk", d, sets, ranks=ranks)
        assert r.returncode == 0, r.stderr
    es, ep = (json.loads((d / "summary.json").read_text()) for d in (serial, par))
    for k in ("closure_friction", "closure_switch_on"):
        assert es["energy_J_per_m"][k] > 0.0
        assert ep["energy_J_per_m"][k] == pytest.approx(es["energy_J_per_m"][k], rel=1e-6)
    assert ep["energy_balance_error"] == pytest.approx(es["energy_balance_error"], rel=1e-4)
