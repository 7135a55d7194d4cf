"""A validated case -> mesh, material, solver, boundary conditions -> a run with output.

    from continuum import case, runner
    c = case.load("cases/plane_wave_p", ["material.density=2000"])
    summary = runner.run(c, out_dir="results")
"""
import math
import os
import re
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from . import case as case_mod
from . import kernels_t6, materials, mesh as mesh_mod, nonlocal_strain, picking, probes, restart as restart_mod
from .case import CaseError
from .output import HISTORY_ENERGIES, Output, history_columns
from .solver import CLOSURE_BOOKS, InstabilityError, Solver


# printed before the first compiled call: numba compiles the kernels on a first run (about a
# minute on 2 cores) and loads them from its cache afterwards (a second or two)
COMPILE_NOTE = "compiling the kernels (first run only, about a minute; later runs load them) ..."


def build_mesh(c):
    m = c["mesh"]
    if m["kind"] == "rectangle":
        msh = mesh_mod.rectangle(m["x_min"], m["x_max"], m["y_min"], m["y_max"], m["nx"], m["ny"],
                                 m.get("pattern", "diagonal"))
    elif m["kind"] == "disk":
        msh = mesh_mod.disk(m["radius"], m["n_rings"], m["x0"], m["y0"])
    else:
        where = f"{c['_file']}: [mesh] key 'file'"
        path = case_mod.inside(c["_dir"], m["file"], where)
        size, limit = path.stat().st_size, m["max_elements"] * MESH_FILE_BYTES_PER_ELEMENT
        if size > limit:
            raise CaseError(f"{where}: {size:,} bytes, more than a mesh of max_elements = {m['max_elements']:,} "
                            f"elements needs ({limit:,} bytes; raise [mesh] max_elements to allow it)")
        try:
            msh = mesh_mod.read(path)
        except mesh_mod.MeshError as exc:
            raise CaseError(f"{where}: {exc}") from None
        for w in msh.warnings:
            print(f"warning: {c['_file']}: [mesh] {w}", file=sys.stderr)
        if m.get("order") == 1 and msh.order == 2:
            raise CaseError(f"{c['_file']}: [mesh] key 'order': the mesh file has 6-node triangles; expected "
                            "order = 2 (or no order key) for it")
        m["order"] = m.get("order") or msh.order      # the file's own order (the memory estimate counts its points)
        case_mod.check_size(c, msh.n_nodes, msh.n_elements, c["_file"])
    if m.get("holes"):
        try:
            msh = mesh_mod.cut_holes(msh, m["holes"])
        except mesh_mod.MeshError as exc:
            raise CaseError(f"{c['_file']}: [mesh] key 'holes': {exc}") from None
    if m.get("order") == 2:
        msh = mesh_mod.to_quadratic(msh)
    return msh


MESH_FILE_BYTES_PER_ELEMENT = 400    # an ASCII .msh / .vtu stores a triangle and its share of nodes in less


def define_sets(c, msh):
    for name, spec in c["sets"].items():
        try:
            mesh_mod.add_set(msh, name, spec, f"{c['_file']}: [sets.{name}]" + (" key 'expr'" if "expr" in spec else ""))
        except mesh_mod.MeshError as exc:
            raise CaseError(str(exc)) from None


def _set(c, msh, name, where, kind):
    table = {"node": msh.node_sets, "edge": msh.edge_sets, "element": msh.elem_sets}[kind]
    if name not in table:
        raise CaseError(f"{c['_file']}: [{where}] key 'set': unknown {kind} set {name!r}; defined: "
                        f"{sorted(set(msh.node_sets) | set(msh.elem_sets))}")
    s = table[name]
    if len(s) == 0:
        raise CaseError(f"{c['_file']}: [{where}] set {name!r} has no {kind}s"
                        + (" on the boundary" if kind == "edge" else ""))
    return s


def law_points(els, points):
    """The law's rows of elements `els`: the element's own, or with `points` integration points per
    element (6-node triangles: 3) rows points e .. points e + points - 1."""
    return (points * np.asarray(els)[:, None] + np.arange(points)).ravel()


def build_material(c, msh):
    mat = c["material"]
    if mat["model"] == "elastic":
        return materials.Elastic(mat["E"], mat["nu"], mat["density"])
    n_theta = mat["n_theta"]
    pat = materials.damage_pattern(mat["damage"])
    _, bb = pat.bins(n_theta)
    points = 3 if msh.order == 2 else 1          # the law's points: one per element, or per integration point
    beta = np.tile(bb, (points * msh.n_elements, 1))
    for i, r in enumerate(mat.get("damage_region", [])):
        els = _set(c, msh, r["set"], f"material.damage_region.{i}", "element")
        beta[law_points(els, points)] = materials.damage_pattern(r["damage"]).bins(n_theta)[1]
    try:
        law_obj = materials.granular_from_spec(mat, points * msh.n_elements, beta, case_mod.relaxed_tensors_of(c))
    except ValueError as exc:
        raise CaseError(f"{c['_file']}: [material] {exc}") from None
    regions = mat.get("concentration_region", [])
    if regions:
        conc = np.full(points * msh.n_elements, float(mat["griffith"]["concentration"]))
        for i, r in enumerate(regions):
            els = _set(c, msh, r["set"], f"material.concentration_region.{i}", "element")
            conc[law_points(els, points)] = r["concentration"]
        law_obj.set_concentration(conc)
    return materials.Granular(law_obj, mat["density"])


def initial_stress(c, msh, rho):
    s = c.get("initial_stress")
    if s is None:
        return None
    if s["kind"] == "uniform":
        return np.tile(np.asarray(s["stress"], dtype=np.float64), (msh.n_elements, 1))
    g = np.asarray(c["solver"]["gravity"], dtype=np.float64)
    # at the law's points: the element centroids, or the integration points of 6-node triangles
    y = kernels_t6.point_positions(msh.X, msh.tri)[:, 1] if msh.order == 2 else msh.centroids()[:, 1]
    depth = np.maximum(s["surface_y"] - y, 0.0)
    syy = -rho * abs(g[1]) * depth           # compression negative; equilibrates gravity g_y < 0
    return np.column_stack([s["k0"] * syy, syy, np.zeros_like(syy)])


def build(c):
    """Case -> (solver, recorders dict)."""
    msh = build_mesh(c)
    define_sets(c, msh)
    pairs = normals = None
    if "contact" in c:
        body = _set(c, msh, c["contact"]["body"], "contact", "element")
        try:
            msh, pairs, normals = mesh_mod.split_body(msh, body)
        except mesh_mod.MeshError as exc:
            raise CaseError(f"{c['_file']}: [contact] {exc}") from None
        define_sets(c, msh)                      # the duplicated interface nodes join the sets
    material = build_material(c, msh)
    sol = c["solver"]
    try:
        sim = Solver(msh, material, periodic=sol["periodic"], bulk_viscosity=(sol["b1"], sol["b2"]),
                     safety=sol["safety"], gravity=sol.get("gravity") or (0.0, 0.0),
                     initial_stress=initial_stress(c, msh, material.density))
    except mesh_mod.MeshError as exc:          # the periodic sides do not pair
        raise CaseError(f"{c['_file']}: [solver] key 'periodic': {exc}") from None
    except nonlocal_strain.NonlocalError as exc:
        raise CaseError(f"{c['_file']}: [material.griffith] key 'nonlocal_radius': {exc}") from None
    if sim.band_coarse:
        print(f"warning: {c['_file']}: [material.griffith] band_length: {sim.band_coarse} law points are larger "
              "than the crack band's length (h_e = sqrt(2 A_e) > L); they keep the brittle drop and dissipate more "
              "than a band of width L (refine the mesh there)", file=sys.stderr)
    check_steps(c, sim)
    if pairs is not None:
        sim.contact(pairs, normals)
    for i, b in enumerate(c["bc"]):
        w = f"bc.{i}"
        comps = ("x", "y") if b.get("component", "both") == "both" else (b["component"],)
        if b["type"] in ("velocity", "fixed"):
            nodes = _set(c, msh, b["set"], w, "node")
            for comp in comps:
                if b["type"] == "fixed":
                    sim.fixed(nodes, comp)
                else:
                    sim.velocity_bc(nodes, comp, case_mod.function_table(b["function"]))
        elif b["type"] == "traction":
            sim.traction(_set(c, msh, b["set"], w, "edge"), b["vector"], case_mod.function_table(b["function"]))
        elif b["type"] == "pressure":
            sim.pressure(_set(c, msh, b["set"], w, "edge"), b["value"], case_mod.function_table(b["function"]))
        elif b["type"] == "point_force":
            nodes = _point_force_nodes(c, msh, b, w)
            share = np.asarray(b["vector"], dtype=np.float64) / nodes.size      # the total force, shared equally
            sim.nodal_loads(nodes, np.tile(share, (nodes.size, 1)), case_mod.function_table(b["function"]))
        else:
            sim.dashpots(_set(c, msh, b["set"], w, "edge"))
    for i, b in enumerate(c["initial"]):
        if b["set"] == "all":
            nodes = np.arange(msh.n_nodes)
        elif b["set"] in msh.elem_sets and len(msh.elem_sets[b["set"]]):
            nodes = np.unique(msh.tri[msh.elem_sets[b["set"]]])   # the region's own nodes (its side of a contact)
        else:
            nodes = _set(c, msh, b["set"], f"initial.{i}", "node")
        sim.set_velocity(nodes, b["velocity"])
    rec = {}
    if "wave" in c:
        w = c["wave"]
        rec["wave"] = probes.SlabRecorder(sim, w["n_slabs"], "y" if w["type"] == "p" else "x")
    pts = c["output"].get("probes", [])
    rec["probe_nodes"] = probes.nearest_nodes(msh.X, pts) if pts else np.zeros(0, int)
    rec["probe_elems"] = probes.nearest_elements(msh.centroids(), pts) if pts else np.zeros(0, int)
    return sim, rec


def _point_force_nodes(c, msh, b, where):
    """The nodes of a point force: its node set, or the node nearest to `at` (refused when that
    node is more than one element size away: the point is off the body)."""
    if "set" in b:
        return np.asarray(_set(c, msh, b["set"], where, "node"), dtype=np.int64)
    node = int(probes.nearest_nodes(msh.X, [b["at"]])[0])
    dist, size = float(np.hypot(*(msh.X[node] - b["at"]))), mesh_mod.typical_size(msh)
    if dist > size:
        raise CaseError(f"{c['_file']}: [{where}] key 'at': the nearest node, at {msh.X[node].tolist()}, is {dist:.4g} m "
                        f"away, more than an element size ({size:.4g} m); expected a point on the body")
    return np.array([node], dtype=np.int64)


def check_steps(c, sim):
    """Refuse, before anything runs, a case whose t_end needs more than [solver] max_steps time
    steps: t_end / dt with dt the initial step (deformation only shortens it, so this is a lower
    bound of the count)."""
    sol = c["solver"]
    if not (math.isfinite(sim.dt) and sim.dt > 0):
        raise CaseError(f"{c['_file']}: [material] the stable time step is {sim.dt!r} for this material and mesh; "
                        "expected a positive number (check density and moduli)")
    steps = math.ceil(sol["t_end"] / sim.dt * (1 - 1e-12))
    if steps > sol["max_steps"]:
        raise CaseError(f"{c['_file']}: [solver] key 't_end': t_end / dt = {sol['t_end']:g} s / {sim.dt:.4g} s = "
                        f"{steps:,} steps, more than max_steps = {sol['max_steps']:,} (dt is set by the smallest "
                        "element and the fastest wave; raise [solver] max_steps to allow it)")
    return steps


def theory_speed(c, sim):
    """The plane-wave speed the theory predicts for the case's material and direction:
    constitutive.theory.wave_speeds on the Eq. 8 moduli (granular), or Christoffel on the
    relaxed tensors' moduli (stiffness_model = "relaxed": NonAffineTensors.moduli) or on the
    elastic moduli."""
    from constitutive import theory
    w, mat = c["wave"], c["material"]
    rho = mat["density"]
    if mat["model"] == "granular":
        m = sim.material.law
        _, bb = materials.damage_pattern(mat["damage"]).bins(m.n_theta)
    if mat["model"] == "granular" and m.relaxed is None:
        M = theory.moduli_tensor(m.fabric, bb)
        cp, cs = theory.wave_speeds(M, rho, w["direction_deg"])
    else:
        C = m.relaxed.moduli(bb) if mat["model"] == "granular" else sim.material.C
        Mp, Ms = materials.wave_moduli(C, math.radians(w["direction_deg"]))
        cp, cs = math.sqrt(Mp / rho), math.sqrt(Ms / rho)
    return cp if w["type"] == "p" else cs


def prepare_out_dir(out_dir):
    """Create the output directory and check that it takes files (CaseError naming --out)."""
    out = Path(out_dir)
    where = f"--out {str(out)!r}"
    if out.exists() and not out.is_dir():
        raise CaseError(f"{where}: exists and is not a directory; expected a directory for the results")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise CaseError(f"{where}: cannot write the results there ({exc.strerror or exc}); expected a writable "
                        "directory") from None
    for sub in ("vtu", "png", restart_mod.SUBDIR):
        p = out / sub
        if p.is_symlink() or (p.exists() and not p.is_dir()):
            raise CaseError(f"{where}: {sub!r} in it is a link or a file; expected a plain directory (or none)")
    return out


def clear_previous_run(out, name):
    """Remove what an earlier run named `name` wrote in `out`, by the exact names this code gives
    its files (summary.json, history.csv, NAME.pvd, vtu/NAME_00000.vtu, png/NAME_00000.png, ...),
    so no stale result stays beside the new ones; nothing else is touched."""
    for f in ("summary.json", "summary.json.tmp", "history.csv", f"{name}.pvd", f"{name}.pvd.tmp"):
        p = out / f
        if p.is_symlink() or p.is_file():
            p.unlink()
    for sub, own in (("vtu", None), ("png", None), (restart_mod.SUBDIR, restart_mod.own_file(name))):
        d = out / sub
        if d.is_dir() and not d.is_symlink():
            own = own or re.compile(re.escape(name) + r"_\d{5,}\." + sub)
            for e in os.scandir(d):
                if own.fullmatch(e.name) and (e.is_symlink() or e.is_file()):
                    os.unlink(e.path)


class _Stop:
    """SIGINT / SIGTERM during a run: the first asks the time loop to stop after the current
    compiled call (the run ends with status "interrupted" and its summary), a second interrupts
    at once (KeyboardInterrupt, also caught by run)."""

    def __init__(self):
        self.signum = None
        self._old = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    def __exit__(self, *exc):
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
        return False


def run(c, out_dir=None, progress=True, restart=None, builder=None):
    """Run a validated case; returns the summary dict (also written to summary.json).  With
    restart (a checkpoint file in OUT/restart/, continuum.restart) the run continues from it.
    builder(c) -> (solver, recorders) replaces build (a distributed run's, continuum.parallel).

    Before anything is written: the run name (a file name, NAME_PATTERN), the output directory
    (writable), the mesh size and memory, and the step count t_end / dt are checked (CaseError).
    A SIGINT or SIGTERM stops the loop after the current compiled call with status
    "interrupted" (summary["signal"] the signal's number)."""
    import constitutive
    name = case_mod.run_name(c)
    out_dir = prepare_out_dir(out_dir if out_dir else Path(c["_dir"]) / "results")
    t_wall0 = time.perf_counter()
    if progress:
        print(COMPILE_NOTE, file=sys.stderr, flush=True)
    sim, rec = (builder or build)(c)
    o, sol = c["output"], c["solver"]
    t_end = sol["t_end"]
    every = o.get("every") or t_end / 10
    h_every = o.get("history_every") or every / 10
    # energies cost a pass over every node and element: at their own interval, so probes can be dense
    e_every = o.get("energy_every") or max(h_every, every / 10)
    sim.dt_check_every = sol["chunk"]
    r_every = o.get("restart_every")
    probe_cols = []
    for k in range(len(rec["probe_nodes"])):
        probe_cols += [f"p{k}_vx", f"p{k}_vy", f"p{k}_sxx", f"p{k}_syy", f"p{k}_sxy", f"p{k}_damage"]
    summary = {"case": name, "status": "running", "n_elements": sim.n_el, "n_nodes": sim.n_nodes,
               "threads": sim.threads, "steps_estimate": math.ceil(t_end / sim.dt * (1 - 1e-12)),
               "code_version": constitutive.__version__, "resolved_case": _public(c)}
    resumed = None
    store = getattr(sim, "checkpoints", restart_mod)     # a distributed run's own (continuum.parallel.checkpoint)
    if restart is not None:
        path = restart_mod.locate(out_dir, restart)
        resumed = store.read(path, c, sim, rec, history_columns(probe_cols))
        restart_mod.check_outputs(out_dir, resumed)
        summary["restarted_from"] = f"{restart_mod.SUBDIR}/{path.name}"
        if resumed["threads_saved"] != sim.threads:
            print(f"warning: {path}: written on {resumed['threads_saved']} threads, continued on {sim.threads}: the "
                  "first step after it is the saved run's, later steps round their nodal sums differently "
                  "(set NUMBA_NUM_THREADS to continue bitwise)", file=sys.stderr)
    else:
        clear_previous_run(out_dir, name)
    try:
        out = Output(out_dir, sim, name=name, vtu=o["vtu"], png=o["png"], png_field=o["png_field"],
                     probe_cols=probe_cols, keep=resumed["written"] if resumed else ())
        if resumed:
            out.resume(resumed["entries"], resumed["png_error"], resumed["history_rows"])
    except OSError as exc:
        raise CaseError(f"--out {str(out_dir)!r}: cannot write the results there ({exc})") from None
    out.summary(summary)                         # a run that dies leaves "running", never an older summary
    max_contact = [resumed["max_contact"] if resumed else 0.0]
    contact_hist = resumed["contact_hist"] if resumed else []
    width = _contact_length(sim)
    if width > 0:
        summary["contact_stress_theory_Pa"] = impact_stress_theory(c, sim)
    damage0 = resumed["damage0"] if resumed else np.array(sim.material_fields()[0], dtype=np.float64)

    def history_row(energies=True):
        e = sim.energies() if energies else None
        cs = sim.contact_force() / width if width > 0 else 0.0
        max_contact[0] = max(max_contact[0], cs)
        contact_hist.append(cs)
        row = [sim.t] + ([e[k] for k in HISTORY_ENERGIES] if e else [""] * len(HISTORY_ENERGIES)) + [cs, sim.dt]
        if len(rec["probe_nodes"]):
            # the probes' own nodes and elements only: a row's cost does not grow with the mesh
            vn = sim.velocity_now(rec["probe_nodes"])
            sig = sim.cauchy_stress(rec["probe_elems"])
            dmg = sim.element_damage(rec["probe_elems"])
            for k in range(len(rec["probe_nodes"])):
                row += [vn[k, 0], vn[k, 1], sig[k, 0], sig[k, 1], sig[k, 2], float(dmg[k])]
        out.history([x if x == "" else float(x) for x in row])
        if "wave" in rec:
            rec["wave"](sim)
        return e

    bar = None
    status, message = "ok", ""
    e0 = None
    t_loop = 0.0
    steps0 = 0
    first_call_s = None    # the first compiled call also loads or compiles the kernels: timed apart

    def checkpoint():
        loop = {"next_h": next_h, "next_o": next_o, "next_e": next_e, "next_r": next_r, "max_contact": max_contact[0],
                "contact_hist": contact_hist, "damage0": damage0, "e0": e0}
        summary["restart_file"] = f"{restart_mod.SUBDIR}/{store.write(out, c, sim, rec, loop).name}"

    with _Stop() as stop:
        try:
            if resumed:
                e0 = resumed["e0"]
                next_h, next_o, next_e = (resumed[k] for k in ("next_h", "next_o", "next_e"))
            else:
                sim._prepare()
                e0 = history_row()
                out.snapshot()
                next_h, next_o, next_e = h_every, every, e_every
            next_r = (math.floor(sim.t / r_every + 1e-9) + 1) * r_every if r_every else math.inf
            while sim.t < t_end * (1 - 1e-12) and stop.signum is None:
                if sim.step > sol["max_steps"]:
                    raise InstabilityError(f"stopped: more than max_steps = {sol['max_steps']} steps", sim.step, sim.t)
                if not sim.dt > 0:           # the deformed mesh's critical step collapsed (not finite or 0)
                    raise InstabilityError(f"unstable at step {sim.step}, t = {sim.t:.6g} s: the time step fell to "
                                           f"{sim.dt!r} (an element collapsed)", sim.step, sim.t)
                target = min(next_h, next_o, t_end)
                n = max(1, min(sol["chunk"], int(math.ceil((target - sim.t) / sim.dt - 1e-9))))
                if first_call_s is None and not resumed:
                    n = 1          # the compiling call: one step, so the step rate (and the ETA) is measured after it
                t0 = time.perf_counter()
                s0 = sim.step
                try:
                    sim.advance(n)
                finally:
                    if first_call_s is None:
                        first_call_s = time.perf_counter() - t0
                    else:
                        t_loop += time.perf_counter() - t0
                        steps0 += sim.step - s0
                    if progress:
                        bar = _progress(bar, name, sim.t, t_end)
                if sim.t >= next_h * (1 - 1e-9) or sim.t >= t_end * (1 - 1e-12):
                    with_e = sim.t >= next_e * (1 - 1e-9) or sim.t >= t_end * (1 - 1e-12)
                    history_row(with_e)
                    next_h = (math.floor(sim.t / h_every + 1e-9) + 1) * h_every
                    if with_e:
                        next_e = (math.floor(sim.t / e_every + 1e-9) + 1) * e_every
                if sim.t >= next_o * (1 - 1e-9) or sim.t >= t_end * (1 - 1e-12):
                    out.snapshot()
                    next_o = (math.floor(sim.t / every + 1e-9) + 1) * every
                if sim.t >= next_r * (1 - 1e-9) and sim.t < t_end * (1 - 1e-12):
                    next_r = (math.floor(sim.t / r_every + 1e-9) + 1) * r_every
                    checkpoint()
            if stop.signum is not None:
                if r_every:
                    checkpoint()         # where it stopped, before the final row and snapshot below
                raise KeyboardInterrupt
        except InstabilityError as exc:
            status, message = "unstable", str(exc)
            message += _final_output(history_row, out)
        except KeyboardInterrupt:
            signum = stop.signum or signal.SIGINT
            status = "interrupted"
            message = f"interrupted by {signal.Signals(signum).name} at step {sim.step}, t = {sim.t:.6g} s"
            summary["signal"] = int(signum)
            if summary.get("restart_file"):
                message += f" (latest checkpoint {summary['restart_file']}: continue with --restart)"
            message += _final_output(history_row, out)
        except OSError as exc:
            status, message = "failed", f"cannot write the results in {str(out_dir)!r}: {exc}"
        finally:
            if bar is not None:
                bar.close()
            out.close()
        e = sim.energies()
        summary.update({
            "status": status, "message": message, "steps": sim.step, "t_final_s": sim.t, "dt_s": sim.dt,
            "wall_s": time.perf_counter() - t_wall0, "loop_s": t_loop, "first_call_s": first_call_s,
            "ns_per_element_cycle": 1e9 * t_loop / steps0 / sim.n_el if steps0 else None,
            "energy_J_per_m": {k: e[k] for k in ("kinetic", "internal", "fracture", "viscous", "absorbed",
                                                  "contact", "external", "released", "surface",
                                                  *CLOSURE_BOOKS) if k in e},
            "energy_balance_error": relative_drift(e, e0, "balance"),
            "energy_residual_error": relative_drift(e, e0, "residual"),
            "released_over_surface": e["released"] / e["surface"] if e["surface"] > 0.0 else None,
            "outputs": len(out.entries), "pvd": f"{out.name}.pvd" if out.vtu else None,
            "png": out.pngs, "png_error": out.png_error,
        })
        summarise(c, sim, rec, summary, status, damage0, width, max_contact[0], contact_hist)
        try:
            out.summary(summary)
        except OSError as exc:
            summary["status"], summary["message"] = "failed", f"cannot write summary.json: {exc}"
    return summary


def _final_output(history_row, out):
    """A last history row and snapshot after a stop; the state may be NaN: the earlier output stays."""
    try:
        history_row()
        out.snapshot()
        return ""
    except Exception as exc:  # noqa: BLE001 -- any failure here only loses the last snapshot
        return f" (final snapshot not written: {exc})"


def _progress(bar, name, t, t_end):
    """The progress bar in microseconds of simulated time, made after the first (compiling) call
    so that its rate and ETA come from real steps."""
    now = round(min(t, t_end) * 1e6, 3)
    if bar is None:
        from tqdm import tqdm
        return tqdm(total=round(t_end * 1e6, 3), initial=now, unit="us", desc=name, leave=True,
                    bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} us [{elapsed}<{remaining}]")
    bar.update(now - bar.n)
    return bar


def relative_drift(e, e0, key):
    """The change of an energy sum (solver.with_balances: "balance" or "residual") since t = 0 over the
    largest energy of the run (None without a t = 0 row)."""
    if not e0:
        return None
    return (e[key] - e0[key]) / max(abs(e0["balance"]), abs(e["external"]), e["kinetic"] + e["internal"], 1e-300)


def summarise(c, sim, rec, summary, status, damage0, width, max_contact, contact_hist):
    """The case's key figures into the summary: contact stress and spall band (contact cases),
    damaged elements, measured and theory wave speed ([wave])."""
    if width > 0:
        summary["max_contact_stress_Pa"] = max_contact
        ch = np.array(contact_hist)
        # median over the history rows with the interface closed: the plateau rho c v / 2
        summary["contact_stress_median_Pa"] = float(np.median(ch[ch > 0])) if np.any(ch > 0) else 0.0
    dmg = np.asarray(sim.material_fields()[0], dtype=np.float64)
    summary["max_damage"] = float(np.max(dmg)) if dmg.size else 0.0
    griffith = c["material"]["model"] == "granular" and c["material"]["griffith"] != "off"
    grown = dmg - damage0
    summary["damaged_elements"] = int(np.sum(grown > 1e-9)) if griffith else 0
    summary["damaged_fraction"] = summary["damaged_elements"] / sim.n_el
    if griffith and width > 0:
        summary.update(spall_band(c, sim, grown))
    if "wave" in rec and status == "ok":
        w = c["wave"]
        try:
            r = picking.measure_wave_speed(rec["wave"].times, rec["wave"].signals, rec["wave"].positions,
                                           w["fraction"], tuple(w["interior"]))
            summary["measured_speed_m_s"] = r["speed"]
            summary["pick_residual_m"] = r["residual"]
        except ValueError as exc:
            summary["measured_speed_m_s"] = None
            summary["pick_error"] = str(exc)
        summary["theory_speed_m_s"] = theory_speed(c, sim)
        if summary.get("measured_speed_m_s"):
            summary["measured_over_theory"] = summary["measured_speed_m_s"] / summary["theory_speed_m_s"]


SPALL_GROWTH = 0.05    # damage growth (mean beta / alpha) that marks an element of the spall band


def spall_band(c, sim, grown):
    """Where a struck target cracked: the distance range of its elements whose damage grew by
    more than SPALL_GROWTH from its free back (the face opposite the contact), beside the
    theory: the two release waves (from the flyer's back and the target's) meet at the flyer's
    thickness from the target's back."""
    n = sim._ct[2].mean(axis=0)
    n /= np.linalg.norm(n)                          # out of the target into the flyer
    body = np.zeros(sim.n_el, dtype=bool)
    body[sim.mesh.elem_sets[c["contact"]["body"]]] = True
    xn = sim.mesh.X @ n
    back = float(xn[sim.mesh.tri[~body]].min())
    flyer = float(np.ptp(xn[sim.mesh.tri[body]]))
    cracked = ~body & (grown > SPALL_GROWTH)
    d = sim.mesh.centroids()[cracked] @ n - back
    out = {"spall_theory_m": flyer, "spall_elements": int(cracked.sum())}
    if d.size:
        out["spall_band_m"] = [float(d.min()), float(d.max())]
    return out


def impact_stress_theory(c, sim):
    """rho c v / 2 for a body striking an identical one at rest: c the plane-wave speed normal to
    the interface (initial moduli of the body), v the body's initial normal velocity."""
    body = c["contact"]["body"]
    vel = [np.asarray(b["velocity"], dtype=float) for b in c["initial"] if b["set"] == body]
    rest = [np.asarray(b["velocity"], dtype=float) for b in c["initial"] if b["set"] == "all"]
    v = (vel[-1] if vel else np.zeros(2)) - (rest[-1] if rest else np.zeros(2))
    n = sim._ct[2].mean(axis=0)
    n /= np.linalg.norm(n)
    mat = sim.material
    first = sim.law_points([sim.mesh.elem_sets[body][0]])[0, 0]      # the body's first law point
    C = mat.C if mat.kind == 0 else materials.law.voigt_array(mat.law)[first]
    Mp, _ = materials.wave_moduli(C, math.atan2(n[1], n[0]))
    rho = mat.density
    return float(rho * math.sqrt(Mp / rho) * abs(v @ n) / 2)


def _contact_length(sim):
    """Length of the contact interface (to turn the contact force into a stress)."""
    if sim._ct is None:
        return 0.0
    a = sim._ct[0]
    X = sim.mesh.X[a]
    n = sim._ct[2]
    # extent across the mean normal
    t = np.array([-n[:, 1].mean(), n[:, 0].mean()])
    s = X @ t
    L = float(s.max() - s.min())
    if sim.slaves.size:
        # periodic: the interface wraps around, one more element width
        L = float(np.ptp(sim.mesh.X[:, 0]))
    return L


def _public(c):
    return {k: v for k, v in c.items() if not k.startswith("_")}
