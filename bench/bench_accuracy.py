"""Time to accuracy on Lamb's problem (cases/lamb_line_load against continuum.lamb's exact
solution): wall time against the relative L2 error of the surface velocities.

    python bench/bench_accuracy.py [--orders 1 2] [--sizes 260 390 520] [--sizes-2 65 130 195]
                                   [--repeats 3] [--peer] [--peer-sizes-1 390 520] [--peer-sizes-2 65 130 195]

For each element order (2 only where continuum.mesh.to_quadratic exists, `[mesh] order = 2`;
otherwise it says so and skips it) and each mesh (NX x NX*5/13 squares of the case's 130 x 50
mm rectangle: NX = 130 is 1 mm; every NX listed is a multiple of 13 whose element size divides
the receivers' 10 mm), the case runs to its end (runner.run, one thread, no .vtu) `repeats`
times after one warm-up run of the first mesh (the kernels compiled or loaded); the figure is
the median of the timed runs' time loops (every compiled call and the history rows: summary
loop_s + first_call_s).  The error is continuum.lamb.l2_error: all four receivers and both
velocity components together over the window.  The time to reach 2 % is interpolated
log-log between the two meshes that bracket it.

--peer runs bench/peers/akantu_lamb.py (Akantu 5.0.7 from the peer venv
${XDG_CACHE_HOME:-$HOME/.cache}/peers/akantu-venv, installed once by the shared peer script
akantu_explicit.sh) on the same case, meshes and receivers with _triangle_3 (--peer-sizes-1) and
_triangle_6 (--peer-sizes-2), `repeats` timed runs after one warm-up on the first mesh, and
prints its time to 2 % for both and the ratios to this code's, all in this session.  The
machine is shared: the load average is printed before and after.
"""
import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ["NUMBA_NUM_THREADS"] = "1"          # one thread, before numba is imported
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from continuum import case, lamb, mesh, runner  # noqa: E402

CASE = ROOT / "cases" / "lamb_line_load"
HARNESS = ROOT / "bench" / "peers" / "akantu_lamb.py"
PEER_PY = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "peers" / "akantu-venv" / "bin" / "python"
TARGET = 0.02


def ny_of(nx):
    if nx % 13:
        raise SystemExit(f"bench_accuracy: NX must be a multiple of 13 (square elements on 130 x 50 mm), got {nx}")
    return nx * 5 // 13


def load_average():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def ours(order, nx, runs, tmp):
    """(loop times, error, elements, nodes, steps) of `runs` runs of the case at NX."""
    sets = [f"mesh.nx={nx}", f"mesh.ny={ny_of(nx)}", "output.vtu=false"] + (["mesh.order=2"] if order == 2 else [])
    times, out = [], Path(tmp) / f"p{order}_{nx}"
    for _ in range(runs):
        s = runner.run(case.load(CASE, sets), out_dir=out, progress=False)
        if s["status"] != "ok":
            raise SystemExit(f"bench_accuracy: order {order} NX {nx}: {s['status']}: {s['message']}")
        times.append(s["loop_s"] + s["first_call_s"])
    return times, lamb.compare(out)[-1], s["n_elements"], s["n_nodes"], s["steps"]


def peer(order, nx, runs, warmup, tmp):
    out = Path(tmp) / f"akantu_{order}_{nx}.npz"
    cmd = [str(PEER_PY), str(HARNESS), str(CASE / "case.toml"), "--nx", str(nx), "--ny", str(ny_of(nx)),
           "--order", str(order), "--repeats", str(runs), "--warmup", str(int(warmup)), "--out", str(out)]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode:
        raise SystemExit(f"bench_accuracy: the Akantu harness failed ({' '.join(cmd)}):\n{r.stderr[-2000:]}")
    d = np.load(out)
    c = case.load(CASE)
    m, f0 = c["material"], -c["bc"][0]["vector"][1]
    T = lamb.pulse_duration(c["bc"][0]["function"]["t"], c["bc"][0]["function"]["values"], "case.toml")
    xs = d["x_probe"][:, 0] - d["x_load"][0]
    v_ex = np.array([lamb.surface_velocity(x, d["t"], f0, T, m["E"], m["nu"], m["density"]) for x in xs])
    return list(d["wall_s"]), lamb.l2_error(d["t"], d["v"], v_ex), int(d["elements"]), int(d["nodes"]), int(d["steps"])


def time_to(rows, target=TARGET):
    """Wall time at error = target, log-log between the first two consecutive meshes (coarse to
    fine) whose errors bracket it; None without a bracket."""
    for (t0, e0), (t1, e1) in zip(rows, rows[1:]):
        if e0 > target >= e1:
            return math.exp(math.log(t0) + (math.log(target) - math.log(e0)) * (math.log(t1) - math.log(t0))
                            / (math.log(e1) - math.log(e0)))
    return None


def series(label, sizes, run_one):
    """Run each mesh, print its row (with the observed order log(e_prev / e) / log(h_prev / h)
    against the previous mesh); returns the time to TARGET."""
    rows = []
    for k, nx in enumerate(sizes):
        times, err, n_el, n_nodes, steps = run_one(nx, k == 0)
        med = statistics.median(times)
        rate = f"{math.log(rows[-1][1] / err) / math.log(nx / sizes[k - 1]):5.2f}" if rows else "    -"
        rows.append((med, err))
        print(f"{label:<22} {nx:5d} {130 / nx:7.3f} {n_el:9d} {n_nodes:9d} {steps:6d} {med:9.3f}  {100 * err:7.3f} "
              f"{rate}  " + " ".join(f"{x:.3f}" for x in times), flush=True)
    return time_to(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description="time to 2 % L2 on Lamb's problem")
    ap.add_argument("--orders", type=int, nargs="+", default=[1, 2], choices=(1, 2))
    ap.add_argument("--sizes", type=int, nargs="+", default=[260, 390, 520], help="NX of this code's P1 meshes")
    ap.add_argument("--sizes-2", type=int, nargs="+", default=[65, 130, 195], help="NX of this code's T6 meshes")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--peer", action="store_true", help="also run the Akantu harness")
    ap.add_argument("--peer-sizes-1", type=int, nargs="+", default=[390, 520])
    ap.add_argument("--peer-sizes-2", type=int, nargs="+", default=[65, 130, 195])
    a = ap.parse_args(argv)
    if a.repeats < 3:
        raise SystemExit("bench_accuracy: --repeats must be >= 3 (a median of at least 3 timed runs)")
    for nx in a.sizes + a.sizes_2 + a.peer_sizes_1 + a.peer_sizes_2:
        ny_of(nx)
    if a.peer and not PEER_PY.exists():
        raise SystemExit(f"bench_accuracy: no Akantu venv at {PEER_PY}: run the shared peer script "
                         "akantu_explicit.sh once (it installs Akantu there)")
    print(f"load average before: {load_average()}  (cpus {os.cpu_count()}, NUMBA_NUM_THREADS=1, medians of "
          f"{a.repeats} timed runs after a warm-up)")
    print(f"{'code / element':<22} {'NX':>5} {'h_mm':>7} {'elements':>9} {'nodes':>9} {'steps':>6} {'wall_s':>9}  "
          f"{'L2_%':>7} order  runs")
    results = {}
    with tempfile.TemporaryDirectory(prefix="bench_accuracy.") as tmp:
        for order in a.orders:
            label = f"continuum P{order}"
            if order == 2 and not hasattr(mesh, "to_quadratic"):
                print(f"{label:<22} skipped: continuum.mesh.to_quadratic does not exist yet ([mesh] order = 2)")
                continue

            def run_one(nx, first, order=order):
                if first:
                    ours(order, nx, 1, tmp)                 # warm-up: compile or load the kernels
                return ours(order, nx, a.repeats, tmp)
            results[label] = series(label, a.sizes if order == 1 else a.sizes_2, run_one)
        if a.peer:
            for order, sizes in ((1, a.peer_sizes_1), (2, a.peer_sizes_2)):
                label = f"akantu _triangle_{3 * order}"
                results[label] = series(label, sizes, lambda nx, first, order=order: peer(order, nx, a.repeats,
                                                                                          first, tmp))
    print(f"load average after: {load_average()}")
    for label, t in results.items():
        print(f"time to {100 * TARGET:g} % L2, {label}: " + (f"{t:.3f} s" if t else "not bracketed by these meshes"))
    base = results.get("continuum P1")
    for label, t in results.items():
        if label != "continuum P1" and t and base:
            print(f"ratio {label} / continuum P1: {t / base:.2f}")
    peer6 = results.get("akantu _triangle_6")
    for label in ("continuum P1", "continuum P2"):
        if results.get(label) and peer6:
            print(f"ratio {label} / akantu _triangle_6: {results[label] / peer6:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
