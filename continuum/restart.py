"""Checkpoint and restart of a continuum run: `[output] restart_every` writes
OUT/restart/NAME_STEP.npz (and an interrupted run writes one where it stopped);
`python -m continuum run CASE_DIR --restart FILE` continues from it, so that history.csv, the
VTU series and summary.json equal those of the run done in one go.

The file (NumPy .npz, read with allow_pickle=False) holds every array and scalar the rest of
the run depends on (Solver.state_arrays / state_scalars: u, v, the element chunks' nodal forces
fT, S, vold, the energies, the elements' step factors stab, the law's beta, moduli and bin
stiffnesses, contact state, the boundary workspaces), the runner's own state (the next output,
history, energy and restart times, the largest contact stress and the contact history, the
initial damage, the energies at t = 0, the wave recorder's samples, the .pvd entries and the
history rows written so far), and a JSON header: FORMAT_VERSION, the code version
(constitutive.__version__), the resolved case (minus FREE_OUTPUT_KEYS) and its hash, hashes of
the mesh and of the material's fixed arrays.  A file from another format or code version, case,
mesh or material, or a corrupt, truncated or hostile one, is refused with a CaseError naming the
file and what differs; every member's dtype and shape are checked against the solver built from
the case before its data is read.
"""
import hashlib
import json
import math
import os
import re
import stat
import zipfile
from pathlib import Path

import numpy as np

from .case import CaseError

FORMAT_VERSION = 1
SUBDIR = "restart"
# [output] keys a restart may change: they do not touch the state or the output series
FREE_OUTPUT_KEYS = ("restart_every", "png", "png_field")
META_MAX_BYTES = 16 << 20
CELL_MAX_BYTES = 40            # a history cell is "%.10e" (17 characters) and a comma
MAX_CHUNKS = 4096              # element chunks (threads) a checkpoint may hold
E0_KEYS = ("external", "viscous", "fracture", "absorbed", "contact", "kinetic", "internal", "balance", "released",
           "surface", "residual")


def file_name(name, step):
    return f"{name}_{step:09d}.npz"


def own_file(name):
    """The names this module and continuum.parallel.checkpoint give the restart files of run
    `name`: NAME_STEP.npz (serial), NAME_STEP.json and NAME_STEP.rankRofN.npz (distributed)."""
    return re.compile(re.escape(name) + r"_\d{9,}(\.npz|\.json|\.rank\d+of\d+\.npz)")


# a part of a distributed checkpoint (continuum.parallel.checkpoint)
PART = re.compile(r".+_\d{9,}\.rank\d+of\d+\.npz")


def resolved_case(c):
    """The resolved case a checkpoint must match: without the private keys and FREE_OUTPUT_KEYS."""
    d = {k: v for k, v in c.items() if not k.startswith("_")}
    d["output"] = {k: v for k, v in d.get("output", {}).items() if k not in FREE_OUTPUT_KEYS}
    return json.loads(json.dumps(d, sort_keys=True))


def _digest(obj):
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def array_digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def mesh_hash(sim):
    return array_digest(sim.mesh.X, sim.mesh.tri, sim.tri)


def material_hash(sim, mat_arrays=None):
    """The material's fixed kernel arrays (moduli of the elastic law, the law's parameters, bin
    directions and fabric weights; sim.mat_arrays unless given) and the mass: a changed fabric
    sample file shows here."""
    voigt, _, _, _, params, cs, sn, w = sim.mat_arrays if mat_arrays is None else mat_arrays
    return array_digest(voigt, params, cs, sn, w, sim.mass, sim.S0)


def _differences(a, b, path=""):
    """Where two resolved cases differ: ["[material] griffith.T: 0.5 in the checkpoint, 0.6 here", ...]."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            p = f"{path}.{k}" if path else k
            if k not in a or k not in b:
                out.append(f"{_key(p)}: {'absent' if k not in a else json.dumps(a[k])[:80]} in the checkpoint, "
                           f"{'absent' if k not in b else json.dumps(b[k])[:80]} here")
            else:
                out += _differences(a[k], b[k], p)
        return out
    if a != b:
        return [f"{_key(path)}: {json.dumps(a)[:80]} in the checkpoint, {json.dumps(b)[:80]} here"]
    return []


def _key(path):
    sec, _, rest = path.partition(".")
    return f"[{sec}] {rest}" if rest else f"[{sec}]"


# --- writing -----------------------------------------------------------------------------------

def solver_arrays(sim):
    """The members of a solver's state (Solver.state_arrays / state_scalars): sim_*, sim_scalars
    (t, dt) and sim_counters (step, steps since the time-step check)."""
    arrays = {f"sim_{k}": a for k, a in sim.state_arrays().items()}
    sc = sim.state_scalars()
    arrays["sim_scalars"] = np.array([sc["t"], sc["dt"]], dtype=np.float64)
    arrays["sim_counters"] = np.array([sc["step"], sc["since_dt_check"]], dtype=np.int64)
    return arrays


def runner_arrays(out, rec, loop):
    """The runner's own state (loop: next_h, next_o, next_e, next_r, max_contact, contact_hist,
    damage0, e0), the output's series and history rows and the wave recorder's samples: (the
    members, their header fields)."""
    arrays = {"run_next": np.array([loop[k] for k in ("next_h", "next_o", "next_e", "next_r")], dtype=np.float64),
              "run_max_contact": np.array([loop["max_contact"]], dtype=np.float64),
              "run_contact_hist": np.array(loop["contact_hist"], dtype=np.float64),
              "run_damage0": np.asarray(loop["damage0"], dtype=np.float64),
              "run_e0": np.array([loop["e0"][k] for k in E0_KEYS], dtype=np.float64),
              "out_entry_times": np.array([t for t, _ in out.entries], dtype=np.float64)}
    text = (out.dir / "history.csv").read_bytes()
    arrays["out_history"] = np.frombuffer(text[text.index(b"\n") + 1:], dtype=np.uint8)
    if "wave" in rec:
        w = rec["wave"]
        arrays["wave_t"] = np.array(w.t, dtype=np.float64)
        arrays["wave_rows"] = np.array(w.rows, dtype=np.float64).reshape(len(w.t), w.weight.size)
    meta = {"name": out.name, "rows": len(loop["contact_hist"]), "columns": out.columns,
            "entries": [f for _, f in out.entries], "written": out.written, "png_error": out.png_error}
    return arrays, meta


def case_header(c, mesh_digest, material_digest):
    """The header fields a checkpoint must match: format and code version, the resolved case
    and its hash, the mesh and material hashes."""
    import constitutive
    return {"format_version": FORMAT_VERSION, "code_version": constitutive.__version__,
            "case_hash": _digest(resolved_case(c)), "case": resolved_case(c), "mesh_hash": mesh_digest,
            "material_hash": material_digest}


def atomic_write(path, fill):
    """fill(binary file) writes the file `path`, atomically: into a temporary file in its
    folder, synced, then os.replace; returns path."""
    tmp = path.parent / f".{path.name}.tmp"
    try:
        with open(tmp, "wb") as f:
            fill(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def save(path, arrays, meta):
    """arrays and the JSON header meta as the .npz `path`, atomically."""
    arrays = dict(arrays, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))
    return atomic_write(path, lambda f: np.savez(f, **arrays))


def write(out, c, sim, rec, loop):
    """Write a checkpoint of the run at its current state into out.dir/restart/ (atomically);
    returns its path.  out is the run's continuum.output.Output, loop the runner's state
    (next_h, next_o, next_e, next_r, max_contact, contact_hist, damage0, e0)."""
    folder = out.dir / SUBDIR
    folder.mkdir(exist_ok=True)
    arrays = solver_arrays(sim)
    run, meta = runner_arrays(out, rec, loop)
    arrays.update(run)
    meta.update(case_header(c, mesh_hash(sim), material_hash(sim)), threads=int(sim.fT.shape[0]))
    return save(folder / file_name(out.name, sim.step), arrays, meta)


# --- reading -----------------------------------------------------------------------------------

def locate(out_dir, text):
    """The checkpoint named by --restart: a regular file inside OUT/restart/ (OUT the run's
    output folder), else CaseError."""
    where = f"--restart {text!r}"
    base = (Path(out_dir) / SUBDIR).resolve()
    p = Path(text).resolve()
    if not p.is_relative_to(base):
        raise CaseError(f"{where}: resolves to {str(p)!r}, outside {str(base)!r}; expected a checkpoint the run "
                        f"wrote in its output folder's {SUBDIR}/ (name the folder with --out)")
    try:
        mode = p.stat().st_mode
    except OSError as exc:
        raise CaseError(f"{where}: no such file {str(p)!r} ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise CaseError(f"{where}: {str(p)!r} is a directory; expected a checkpoint file NAME_STEP.npz "
                        "(or the manifest NAME_STEP.json of a distributed run's)")
    if not stat.S_ISREG(mode):
        raise CaseError(f"{where}: {str(p)!r} is not a regular file; expected a checkpoint file NAME_STEP.npz "
                        "(or the manifest NAME_STEP.json of a distributed run's)")
    return p


class _Reader:
    """The members of a checkpoint, each checked (dtype, shape, size) before its data is read."""

    def __init__(self, path):
        self.where = f"--restart {str(path)!r}"
        try:
            self.zf = zipfile.ZipFile(path)
            self.names = set(self.zf.namelist())
        except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
            raise CaseError(f"{self.where}: not a readable checkpoint (corrupt or truncated: {exc})") from None

    def fail(self, what):
        raise CaseError(f"{self.where}: {what}")

    def get(self, key, dtype, shape):
        """Member `key` as an array of `dtype` and `shape` (a tuple; None in it: any length,
        given back by the caller's own check)."""
        name = key + ".npy"
        if name not in self.names:
            self.fail(f"has no {key!r}; expected a checkpoint of this code (format version {FORMAT_VERSION})")
        try:
            info = self.zf.getinfo(name)
            with self.zf.open(info) as f:
                version = np.lib.format.read_magic(f)
                read = {(1, 0): np.lib.format.read_array_header_1_0,
                        (2, 0): np.lib.format.read_array_header_2_0}.get(version)
                if read is None:
                    self.fail(f"{key!r}: unknown .npy version {version}")
                got_shape, fortran, got_dtype = read(f)
                want = np.dtype(dtype)
                if got_dtype != want or fortran or len(got_shape) != len(shape) or any(
                        s is not None and g != s for g, s in zip(got_shape, shape)):
                    self.fail(f"{key!r} is {got_dtype.str} {got_shape}; expected {want.str} "
                              f"{tuple('any' if s is None else s for s in shape)} for this case and mesh")
                n = math.prod(got_shape) * want.itemsize
                if info.file_size > n + 4096:
                    self.fail(f"{key!r}: {info.file_size:,} bytes for a {got_shape} array")
                data = f.read(n)
        except CaseError:
            raise
        except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as exc:
            self.fail(f"{key!r}: corrupt or truncated ({exc})")
        if len(data) != n:
            self.fail(f"{key!r}: truncated ({len(data):,} of {n:,} bytes)")
        return np.frombuffer(data, dtype=want).reshape(got_shape).copy()


def read_header(r):
    """The JSON header (member "meta") of a checkpoint or part, as a dict (CaseError otherwise)."""
    try:
        raw = r.get("meta", np.uint8, (None,))
        if raw.size > META_MAX_BYTES:
            r.fail(f"a header of {raw.size:,} bytes; at most {META_MAX_BYTES:,}")
        meta = json.loads(raw.tobytes().decode("utf-8"))
        if not isinstance(meta, dict):
            raise ValueError("not a JSON object")
    except CaseError:
        raise
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        r.fail(f"the header is not valid JSON ({exc})")
    return meta


def read(path, c, sim, rec, columns):
    """Check the checkpoint at `path` against the case and the solver built from it, load its
    state into sim (and the wave recorder) and return the runner's state (the `loop` of
    write, with the output's entries, manifest list, PNG error and history rows)."""
    import constitutive
    if Path(path).suffix == ".json" or PART.fullmatch(Path(path).name):
        raise CaseError(f"--restart {str(path)!r}: a checkpoint of a distributed (mpiexec) run continues only on "
                        "the rank count that wrote it: mpiexec -n N python -m continuum run ... --restart "
                        "NAME_STEP.json (gathering its parts into a serial run is not supported)")
    sim.state_arrays()                  # the solver's arrays made (Solver._prepare), to compare with
    r = _Reader(path)
    meta = read_header(r)
    _check_meta(r, meta, c, mesh_hash(sim), material_hash(sim), columns, constitutive.__version__)
    arrays, scalars = load_solver(r, meta["threads"], meta["rows"], c, sim)
    loop = load_runner(r, meta, sim.n_el, rec)
    sim.load_state(arrays, scalars)
    loop["threads_saved"] = meta["threads"]
    return loop


def _check_meta(r, meta, c, mesh_digest, material_digest, columns, version):
    if meta.get("format_version") != FORMAT_VERSION:
        r.fail(f"checkpoint format version {meta.get('format_version')!r}; this code reads {FORMAT_VERSION}")
    if meta.get("code_version") != version:
        r.fail(f"written by code version {meta.get('code_version')!r}; this is {version!r} "
               "(a checkpoint continues only the code that wrote it)")
    here = resolved_case(c)
    if meta.get("case_hash") != _digest(here):
        diff = _differences(meta.get("case"), here) if isinstance(meta.get("case"), dict) else ["its case is unreadable"]
        r.fail(f"written for another case ({len(diff)} differences: {'; '.join(diff[:5])}"
               f"{'; ...' if len(diff) > 5 else ''}); only [output] {', '.join(FREE_OUTPUT_KEYS)} may change")
    if meta.get("mesh_hash") != mesh_digest:
        r.fail("written for another mesh (its nodes or triangles differ: was the mesh file changed?)")
    if meta.get("material_hash") != material_digest:
        r.fail("written for another material (its fixed arrays differ: was the fabric_sample file changed?)")
    if meta.get("columns") != columns:
        r.fail(f"its history columns {meta.get('columns')!r} are not this run's {columns!r}")
    threads, rows = meta.get("threads"), meta.get("rows")
    if not (type(threads) is int and 1 <= threads <= MAX_CHUNKS and type(rows) is int and rows >= 1):
        r.fail(f"threads {threads!r} and rows {rows!r}: expected integers, 1 <= threads <= {MAX_CHUNKS}, rows >= 1")
    for k in ("entries", "written"):
        if not (isinstance(meta.get(k), list) and all(isinstance(x, str) for x in meta[k])):
            r.fail(f"{k!r}: expected a list of file names")
    if not (meta.get("png_error") is None or isinstance(meta["png_error"], str)):
        r.fail("'png_error': expected a string or null")


def load_solver(r, threads, n_rows, c, sim):
    """The solver's state in the checkpoint (or part) r, each member checked against sim's own
    arrays (fT: `threads` chunks, merged to sim's): (arrays, scalars) for Solver.load_state."""
    live = sim.state_arrays()
    arrays = {}
    for k, a in live.items():
        shape = (threads,) + a.shape[1:] if k == "fT" else a.shape
        arrays[k] = r.get(f"sim_{k}", a.dtype, shape)
    t, dt = r.get("sim_scalars", np.float64, (2,))
    step, since = (int(x) for x in r.get("sim_counters", np.int64, (2,)))
    sol = c["solver"]
    if not (math.isfinite(t) and 0 <= t < sol["t_end"] and math.isfinite(dt) and 0 < dt <= sim.dt
            and 0 <= step <= sol["max_steps"] and 0 <= since and n_rows <= step + 1):
        r.fail(f"t = {t!r}, dt = {dt!r}, step {step}, {n_rows} history rows: expected 0 <= t < t_end, "
               f"0 < dt <= the initial step {sim.dt:.6g}, 0 <= step <= max_steps, rows <= step + 1")
    arrays["fT"] = merge_chunks(arrays["fT"], sim.fT.shape[0])
    return arrays, {"t": float(t), "dt": float(dt), "step": step, "since_dt_check": since}


def load_runner(r, meta, n_el, rec, pieces=False):
    """The runner's state in the checkpoint r (header meta, checked by _check_meta): the loop of
    write with the series (.vtu snapshots, or .pvtu ones of `pieces` per rank), the files
    written, the PNG error and the history rows; the wave recorder's samples go into rec."""
    name, n_rows = meta["name"], meta["rows"]
    loop = dict(zip(("next_h", "next_o", "next_e", "next_r"), (float(x) for x in r.get("run_next", np.float64, (4,)))))
    loop["max_contact"] = float(r.get("run_max_contact", np.float64, (1,))[0])
    loop["contact_hist"] = r.get("run_contact_hist", np.float64, (n_rows,)).tolist()
    loop["damage0"] = r.get("run_damage0", np.float64, (n_el,))
    loop["e0"] = dict(zip(E0_KEYS, r.get("run_e0", np.float64, (len(E0_KEYS),)).tolist()))
    rows = r.get("out_history", np.uint8, (None,))
    if rows.size > n_rows * len(meta["columns"]) * CELL_MAX_BYTES:
        r.fail(f"{rows.size:,} bytes of history for {n_rows} rows")
    try:
        text = rows.tobytes().decode("ascii")
    except UnicodeDecodeError:
        r.fail("its history rows are not text")
    if text.count("\n") != n_rows or not text.endswith("\n"):
        r.fail(f"its history text has {text.count(chr(10))} lines, its header says {n_rows}")
    loop["history_rows"] = text
    times = r.get("out_entry_times", np.float64, (len(meta["entries"]),)).tolist()
    if len(times) > n_rows:
        r.fail(f"{len(times)} snapshots for {n_rows} history rows")
    ext = "pvtu" if pieces else "vtu"
    for k, f in enumerate(meta["entries"]):
        if f != f"vtu/{name}_{k:05d}.{ext}":
            r.fail(f"snapshot {k} is {f[:80]!r}; expected 'vtu/{name}_{k:05d}.{ext}'")
    snap = rf"vtu/{re.escape(name)}_\d{{5,}}" + (r"(_r\d{4,}\.vtu|\.pvtu)" if pieces else r"\.vtu")
    own = re.compile(rf"({snap}|png/{re.escape(name)}_\d{{5,}}\.png|{re.escape(name)}\.pvd)")
    bad = [f for f in meta["written"] if not own.fullmatch(f)]
    if bad:
        r.fail(f"lists {bad[0][:80]!r} among its files; expected the run's own output names")
    loop["entries"] = list(zip(times, meta["entries"]))
    loop["written"], loop["png_error"] = meta["written"], meta["png_error"]
    if "wave" in rec:
        w = rec["wave"]
        wt = r.get("wave_t", np.float64, (n_rows,))
        wr = r.get("wave_rows", np.float64, (n_rows, w.weight.size))
        w.t, w.rows = wt.tolist(), list(wr)
    return loop


def merge_chunks(fT, n_chunks):
    """The element chunks' nodal forces of a checkpoint for a run on n_chunks chunks (threads).
    The same count: as saved.  Another: their sum, in the node stage's order
    (kernels.node_stage_scatter adds fT[0] + fT[1] + ... left to right), in chunk 0 and zeros in
    the others: the next node stage then adds exactly the same numbers (x + 0.0 == x), so the
    first step after the restart is the one the saved run would have taken; the later element
    stages scatter into the new chunks, whose sums round differently, so the run from there on
    is not bitwise that of the saved thread count."""
    if fT.shape[0] == n_chunks:
        return fT
    total = fT[0].copy()
    for k in range(1, fT.shape[0]):
        total += fT[k]
    out = np.zeros((n_chunks,) + fT.shape[1:])
    out[0] = total
    return out


def check_outputs(out_dir, loop):
    """The VTU files a checkpoint's series lists must still be in the output folder."""
    for rel in loop["written"]:
        if rel.endswith((".vtu", ".pvtu")) and not (Path(out_dir) / rel).is_file():
            raise CaseError(f"--restart: {rel}, written before the checkpoint, is missing from {str(out_dir)!r}; "
                            "expected the output folder of the run that wrote the checkpoint")
