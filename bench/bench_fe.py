"""Explicit FE benchmark: ns per element-cycle of continuum's compiled time loop.

    python bench/bench_fe.py [--sizes 71 224 708] [--threads 1 2] [--repeats 3] [--peer]

Mesh: the Akantu peer's (../shared/peers/akantu_explicit.py): NX x NY squares of 1 mm, each cut
into 2 triangles along the lower-left/upper-right diagonal; NX = NY = 71, 224, 708 give
10,082, 100,352 and 1,002,528 triangles.  Plane strain; free boundaries; 1 m/s initial velocity
in x on the left edge (the peer's p-wave pulse); no bulk viscosity (Akantu has none).
Laws:
    elastic        E = 20 GPa, nu = 0.25, rho = 2300 kg/m^3 (the peer's material)
    granular-36    the cemented-granular law, 36 bins, Griffith on; the elements stay below the
                   Griffith bound (the law's fast path: cached moduli and a bound check)
    granular-bins  the same with crack closure on: every element loops over its 36 bins every
                   step (what a compressed, closed-crack element costs)
    granular-growing  Griffith crack growth in every bin of every element in every timed step
                   (the subcycling path of a fracturing region): the body starts at a uniform
                   biaxial strain 1.5 x the Griffith threshold (f = 2.25 in every bin), its edge
                   nodes held there (the strain stays uniform as the cracks soften it), with
                   v_max = 1 m/s so that the cracks grow for the whole timed run (about 2e-4 of
                   beta a step) instead of severing within a few steps; its timed steps are
                   capped (GROWING_TIMED_STEPS over the repeats) so that none severs while timed
    granular-nonlocal  granular-growing with [material.griffith] nonlocal_radius = 3 mm (3 element
                   sides, about 57 neighbours per element): every element is above the screen, so
                   the bell average of the strain runs for every element every step (its worst case);
                   not run on a mesh whose neighbour lists would exceed the solver's cap
                   (nonlocal_strain.MAX_ENTRIES, which a case is refused above; a line says so)
Each figure is the median of `repeats` (>= 3) timed calls of the compiled loop (after a warm-up
call), wall time / (steps x elements); a timed call is Solver.advance, so it includes the
per-call dt update (kernels.critical_length).  --peer also runs the Akantu peer on one core
(../shared/peers/akantu_explicit.sh NX NY STEPS) on the same mesh sizes, `repeats` times, and
prints its median and the ratio of each law's one-thread figure to it, all from this session.
The machine is shared: the load average is printed before and after.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numba  # noqa: E402

from constitutive import damage, law, theory  # noqa: E402
from continuum import materials, mesh, nonlocal_strain, solver  # noqa: E402

PEER = Path(__file__).resolve().parents[2] / "shared" / "peers" / "akantu_explicit.sh"


PEER_H = 1e-3              # the peer's square side (m)


def peer_mesh(nx, ny, h=PEER_H):
    """The Akantu peer's grid: (a, b, c) and (a, c, d) per square, counter-clockwise."""
    ix, iy = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="xy")
    X = np.column_stack([ix.ravel() * h, iy.ravel() * h])
    nid = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b = nid[:-1, :-1].ravel(), nid[:-1, 1:].ravel()
    c, d = nid[1:, 1:].ravel(), nid[1:, :-1].ravel()
    tri = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return mesh.Mesh(X, tri)


GROWING_STRAIN = 1.5       # granular-growing: the initial strain over the Griffith threshold strain
GROWING = ("granular-growing", "granular-nonlocal")
# the growing regimes' timed steps over all repeats, at most: the warm-up and probe (4 steps) and
# these end before the first bin severs (measured at about step 1650 on the 12 x 12 and 71 x 71
# meshes), so every timed step grows cracks (tests/test_bench_regimes.py)
GROWING_TIMED_STEPS = 1200
NONLOCAL_RADIUS = 3e-3     # granular-nonlocal: 3 element sides


def make_material(kind, n_el):
    if kind == "elastic":
        return materials.Elastic(20e9, 0.25, 2300.0)
    fab = theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2,
                            bond_density=5.58 * 0.78 / (2 * np.pi * 0.5e-3 ** 2))
    g = law.GriffithParams(T=0.5, v_max=1.0 if kind in GROWING else 300.0,
                           nonlocal_radius=NONLOCAL_RADIUS if kind == "granular-nonlocal" else None)
    m = law.GranularLaw(fab, n_el, damage.isotropic(0.05), n_theta=36, griffith=g,
                        crack_closure=(kind == "granular-bins"))
    return materials.Granular(m, 2070.0)


def build_case(msh, kind, threads):
    """The solver of one law on the peer's mesh, started as the module docstring says."""
    mat = make_material(kind, msh.n_elements)
    sim = solver.Solver(msh, mat, threads=threads)
    left = msh.X[:, 0] < 1e-12
    sim.v[left, 0] = 1.0
    if kind in GROWING:      # every bin of every element above Eq. 2's threshold, held there
        eps = GROWING_STRAIN / np.sqrt(mat.law.voigt[0, 6])
        sim.u[:] = eps * (msh.X - msh.X.mean(axis=0))
        lo, hi = msh.X.min(axis=0), msh.X.max(axis=0)
        edge = np.flatnonzero(np.any((msh.X <= lo + 1e-12) | (msh.X >= hi - 1e-12), axis=1))
        sim.v[:] = 0.0
        sim.fixed(edge, "x")
        sim.fixed(edge, "y")
    return sim


def time_case(msh, kind, threads, repeats, target_s=1.0):
    sim = build_case(msh, kind, threads)
    sim.advance(2)                                   # compile / warm up
    t0 = time.perf_counter()
    sim.advance(2)
    per_step = max((time.perf_counter() - t0) / 2, 1e-7)
    steps = max(5, int(target_s / per_step))
    if kind in GROWING:
        steps = max(1, min(steps, GROWING_TIMED_STEPS // repeats))
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.advance(steps)
        out.append((time.perf_counter() - t0) / (steps * msh.n_elements) * 1e9)
    return statistics.median(out), steps, out


def peer_steps(n_el):
    """Akantu steps for a run of ~20 s at its ~250 ns per element-cycle (8000 at 1e4 elements)."""
    return max(20, int(round(8e7 / n_el)))


def run_peer(n, steps):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    r = subprocess.run([str(PEER), str(n), str(n), str(steps)], capture_output=True, text=True, env=env, timeout=1800)
    for tok in r.stdout.split():
        if tok.startswith("ns_per_element_cycle="):
            return float(tok.split("=")[1])
    raise RuntimeError(f"peer failed: {r.stdout} {r.stderr[-500:]}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[71, 224, 708])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--laws", nargs="+", default=["elastic", "granular-36", "granular-bins", "granular-growing",
                                                      "granular-nonlocal"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=1.0, help="target time of one timed call")
    ap.add_argument("--peer", action="store_true", help="also run the Akantu peer (one core)")
    a = ap.parse_args()
    if a.repeats < 3:
        ap.error(f"--repeats must be >= 3 (the figures are medians), got {a.repeats}")
    print(f"numba {numba.__version__}, NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}, medians of {a.repeats}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'law':<16} {'NX':>5} {'elements':>10} {'threads':>7} {'steps':>6} {'ns/el-cycle':>12}  runs")
    results = {}
    for n in a.sizes:
        msh = peer_mesh(n, n)
        for kind in a.laws:
            if kind == "granular-nonlocal":
                need = nonlocal_strain.estimate_entries(np.full(msh.n_elements, 0.5 * PEER_H ** 2), NONLOCAL_RADIUS)
                if need > nonlocal_strain.MAX_ENTRIES:
                    print(f"{kind:<16} {n:>5} {msh.n_elements:>10} not run: its neighbour lists need about {need:.3g} "
                          f"entries, more than the solver's cap of {nonlocal_strain.MAX_ENTRIES:.3g}", flush=True)
                    continue
            for th in a.threads:
                if th > numba.config.NUMBA_NUM_THREADS:
                    continue
                med, steps, runs = time_case(msh, kind, th, a.repeats, a.seconds)
                results[(kind, n, th)] = med
                print(f"{kind:<16} {n:>5} {msh.n_elements:>10} {th:>7} {steps:>6} {med:>12.1f}  "
                      + " ".join(f"{r:.1f}" for r in runs), flush=True)
    if a.peer:
        for n in a.sizes:
            n_el = 2 * n * n
            steps = peer_steps(n_el)
            runs = [run_peer(n, steps) for _ in range(a.repeats)]
            ak = statistics.median(runs)
            print(f"akantu_explicit {n}x{n} ({n_el} triangles, {steps} steps), 1 core: {ak:.1f} ns per element-cycle "
                  f"(median; runs " + " ".join(f"{r:.1f}" for r in runs) + ")", flush=True)
            for kind in a.laws:
                if (kind, n, 1) in results:
                    print(f"  {kind:<16} 1 thread: {results[(kind, n, 1)]:.1f} ns = "
                          f"{results[(kind, n, 1)] / ak:.3f} x Akantu")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
