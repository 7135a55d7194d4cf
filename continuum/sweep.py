"""Parameter sweeps of a case, and the one executor of the project's independent jobs.

    python -m continuum sweep CASE_DIR --vary section.key=v1,v2,... [--vary ...] [--set ...]
                              [--executor local|mpi] [--workers N] [--out DIR]

Every point of the cartesian product of the --vary values (each value a --set override, read
as TOML) is an independent run in DIR/<name>_<k>/ (k from 0, the first --vary varying slowest);
DIR/sweep.csv holds each point's overrides, status, message and key figures from its
summary.json.  `executor(kind, workers)` is also what dem_validation's tables and study run their
rows on.
"""
import csv
import itertools
import math
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .case import CaseError

EXECUTORS = ("local", "mpi")
MAX_POINTS = 256            # runs per sweep: each is a full case run
MAX_WORKERS = os.cpu_count() or 1
# the summary figures sweep.csv carries (those present in at least one run)
KEY_FIGURES = ("steps", "t_final_s", "dt_s", "max_damage", "damaged_elements", "damaged_fraction",
               "measured_speed_m_s", "theory_speed_m_s", "measured_over_theory", "max_contact_stress_Pa",
               "contact_stress_median_Pa", "contact_stress_theory_Pa", "spall_elements", "energy_balance_error")
MPI_HINT = 'mpi4py is not installed; install the extra: pip install -e ".[mpi]"'


def mpi_available():
    try:
        import mpi4py.futures  # noqa: F401
    except ImportError:
        return False
    return True


def check_executor(kind):
    """CaseError unless `kind` is an executor this machine can start."""
    if kind not in EXECUTORS:
        raise CaseError(f"--executor {kind!r}: expected one of {list(EXECUTORS)}")
    if kind == "mpi" and not mpi_available():
        raise CaseError(f"--executor mpi: {MPI_HINT}")


def executor(kind, workers, start="spawn", initializer=None, initargs=()):
    """A concurrent.futures executor of `workers` processes: "local" a ProcessPoolExecutor whose
    workers start by `start` ("spawn" by default: the jobs must be importable functions and
    picklable arguments; "fork" lets the workers inherit the parent's memory, e.g. a DEM
    sample), "mpi" an mpi4py.futures.MPIPoolExecutor (the workers are MPI processes: under
    `mpiexec -n N python -m mpi4py.futures ...`, or spawned if the MPI allows it; initargs are
    then pickled to each worker once).  initializer(*initargs) runs once in each worker."""
    check_executor(kind)
    if kind == "mpi":
        from mpi4py.futures import MPIPoolExecutor
        return MPIPoolExecutor(max_workers=workers, initializer=initializer, initargs=initargs)
    return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(start), initializer=initializer,
                               initargs=initargs)


def split_values(text):
    """'a,[1, 2],"x,y"' -> ['a', '[1, 2]', '"x,y"']: commas inside brackets, braces or quotes
    belong to the value."""
    out, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


def parse_vary(items):
    """--vary texts -> [(key, [value texts])], refused (CaseError naming the --vary) when a key is
    missing or given twice, a value is empty, or the product has more than MAX_POINTS points."""
    axes = []
    for text in items:
        where = f"--vary {text[:200]!r}"
        key, eq, values = text.partition("=")
        key = key.strip()
        if not eq or len([p for p in key.split(".") if p]) < 2:
            raise CaseError(f"{where}: expected section.key=v1,v2,...")
        if any(key == k for k, _ in axes):
            raise CaseError(f"{where}: {key} is varied twice; give all its values in one --vary")
        vals = split_values(values)
        if any(v == "" for v in vals):
            raise CaseError(f"{where}: an empty value; expected a comma-separated list of values, e.g. "
                            f"{key}=1.0,2.0")
        if len(vals) > MAX_POINTS:
            raise CaseError(f"{where}: {len(vals)} values, more than a sweep's {MAX_POINTS} points")
        axes.append((key, vals))
    if not axes:
        raise CaseError("--vary: expected at least one section.key=v1,v2,...")
    n = math.prod(len(v) for _, v in axes)
    if n > MAX_POINTS:
        raise CaseError(f"--vary: {' x '.join(str(len(v)) for _, v in axes)} = {n:,} points, more than "
                        f"MAX_POINTS = {MAX_POINTS} (each point is a full run); split the sweep")
    return axes


def points(axes):
    """The cartesian product as lists of --set overrides, the first axis varying slowest."""
    return [[f"{k}={v}" for (k, _), v in zip(axes, combo)] for combo in itertools.product(*(v for _, v in axes))]


def run_point(case_dir, overrides, out_dir):
    """One sweep point in a worker: the run's status, message and key figures (a failure of any
    kind comes back as status "error" with its message, never as an exception)."""
    from . import case, runner
    try:
        s = runner.run(case.load(case_dir, overrides), out_dir, progress=False)
    except CaseError as exc:
        return {"status": "error", "message": str(exc)}
    except Exception as exc:  # noqa: BLE001 -- one point's failure is a row of sweep.csv
        return {"status": "error", "message": f"{type(exc).__name__}: {exc}"}
    return {"status": s["status"], "message": s.get("message", ""), **{k: s[k] for k in KEY_FIGURES if k in s}}


def sweep(case_dir, vary, base=(), kind="local", workers=1, out=None, progress=None):
    """Run every point (CaseError before anything runs if a point's case is invalid); returns
    (rows, path of sweep.csv)."""
    from . import case, runner
    axes = parse_vary(vary)
    pts = points(axes)
    check_executor(kind)
    if not 1 <= int(workers) <= (MAX_WORKERS if kind == "local" else 4096):
        raise CaseError(f"--workers {workers}: expected 1..{MAX_WORKERS} (this machine's cores)")
    cases = []
    for k, p in enumerate(pts):
        try:
            cases.append(case.load(case_dir, list(base) + p))
        except CaseError as exc:
            raise CaseError(f"--vary point {k} ({', '.join(p)}): {exc}") from None
    name = case.run_name(cases[0])
    out = runner.prepare_out_dir(out if out else Path(cases[0]["_dir"]) / "sweep")
    rows = [{"k": k, "dir": f"{name}_{k}", **dict(zip((a for a, _ in axes), (q.partition("=")[2] for q in p))),
             "status": "not run", "message": ""} for k, p in enumerate(pts)]
    path = out / "sweep.csv"
    with executor(kind, workers) as ex:
        futures = {ex.submit(run_point, case_dir, list(base) + p, str(out / f"{name}_{k}")): k
                   for k, p in enumerate(pts)}
        try:
            for f in as_completed(futures):
                rows[futures[f]].update(f.result())
                write_csv(path, rows, [a for a, _ in axes])
                if progress:
                    progress(1)
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            write_csv(path, rows, [a for a, _ in axes])
            raise
    write_csv(path, rows, [a for a, _ in axes])
    return rows, path


def write_csv(path, rows, keys):
    figures = [k for k in KEY_FIGURES if any(k in r for r in rows)]
    cols = ["k", "dir", *keys, "status", "message", *figures]
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(c, "")) for c in cols])
    os.replace(tmp, path)


def _cell(x):
    return repr(x) if isinstance(x, float) else x
