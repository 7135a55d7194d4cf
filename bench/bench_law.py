"""Benchmark of the per-element granular law kernel (constitutive.law), N_theta = 36.

Prints element-updates per second on 1 and 2 threads for three regimes:
  fast      Griffith on, strains below the bound: one cached 3x3 product per element (the
            common case in a wave run)
  bins      crack closure on: the 36-bin stress sum every update (the law's full cost)
  contact   the contact closure, half the bins (seeded) severed and compressed with shear: the
            bin sum with each severed bin's frictional contact, its slip and its energy account
  growing   Griffith on with strains above threshold in every element: bins + subcycled
            growth + moduli refresh (the worst case, a fracturing region)
and, on one thread, the moduli refresh of an element (its bin stiffnesses, moduli and Griffith
bound, law._refresh_all) with the affine moduli (Eq. 8) and with relaxed moduli
(stiffness_model = "relaxed", seeded random tensors, n_refs = 1, 16, 64 references, 3 basis
bonds), beside the fixed-damage stress update ("fast") of each, which is the same code:
  law refresh model=... refs=... ns_per_refresh=... fast_ns_per_update=...
Usage: python bench/bench_law.py [--elements N] [--repeats R]
"""
import argparse
import os
import statistics
import subprocess
import sys
import time


def run_one(n_el, repeats, regime):
    import numpy as np
    import numba
    from constitutive import damage, law, theory

    fab = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                            stiffness="exact", shear=True)
    gp = law.GriffithParams(T=5.0, v_max=300.0, dbeta_max=0.01)
    rng = np.random.default_rng(0)
    if regime == "contact":
        beta = np.where(rng.random((n_el, 36)) < 0.5, fab.alpha, 0.05)
        mat = law.GranularLaw(fab, n_el, beta, n_theta=36, griffith=gp, crack_closure=True,
                              contact=law.ContactParams(2e9, 1e9, 0.5, 0.7))
    else:
        mat = law.GranularLaw(fab, n_el, damage.case1(0.05, 0.3, 0.0), n_theta=36, griffith=gp,
                              crack_closure=(regime == "bins"))
    scale = 2e-3 if regime == "growing" else 1e-6
    E = np.ascontiguousarray(rng.normal(scale=scale, size=(n_el, 3)))
    if regime == "contact":
        E[:, :2] -= 2e-6                       # compressed, so that the severed bins' contacts act
    S = np.zeros((n_el, 3))
    args = (mat.beta, mat.voigt, mat.bound, mat.params, mat.cos, mat.sin, mat.weights, S)
    law.granular_stress_many(E, 1e-9, *args)  # compile / warm
    times = []
    for _ in range(repeats):
        if regime == "growing":   # fresh, undamaged state each repeat so every element grows
            mat = law.GranularLaw(fab, n_el, damage.case1(0.05, 0.3, 0.0), n_theta=36, griffith=gp)
            args = (mat.beta, mat.voigt, mat.bound, mat.params, mat.cos, mat.sin, mat.weights, S)
        t0 = time.perf_counter()
        law.granular_stress_many(E, 1e-9, *args)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    print(f"law regime={regime:8s} threads={numba.get_num_threads()} elements={n_el} "
          f"median_s={med:.4f} element_updates_per_s={n_el / med:.3e} ns_per_update={1e9 * med / n_el:.1f}")


def relaxed_tensors(n_refs, n_bins=36, n_basis=3, seed=0):
    """Seeded random tensors of the law's shape (symmetric positive, Pa) for the timing."""
    import numpy as np
    from constitutive.nonaffine import NonAffineTensors
    X = np.random.default_rng(seed).normal(size=(n_refs, n_bins, n_basis, 3, 3, 3))
    return NonAffineTensors(1e8 * np.einsum("...ij,...kj->...ik", X, X), np.zeros((n_refs, n_bins)), 0.5,
                            np.array([0.1, 0.2, 0.4])[:n_basis], "exact", seed)


def run_refresh(n_el, repeats, n_refs):
    """ns per element of a full moduli refresh and of the fixed-damage stress update, affine
    (n_refs = 0) or relaxed with n_refs references; min over the repeats."""
    import numpy as np
    import numba
    from constitutive import damage, law, theory

    fab = theory.BondFabric(alpha=0.5, delta=0.1, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                            stiffness="exact", shear=True)
    mat = law.GranularLaw(fab, n_el, damage.case1(0.05, 0.3, 0.0), n_theta=36,
                          griffith=law.GriffithParams(T=5.0, v_max=300.0),
                          relaxed=relaxed_tensors(n_refs) if n_refs else None)
    arrays = (mat.beta, mat.voigt, mat.bound, mat.params, mat.cos, mat.sin, mat.weights)
    E = np.ascontiguousarray(np.random.default_rng(0).normal(scale=1e-6, size=(n_el, 3)))
    S = np.zeros((n_el, 3))

    def best(f):
        f()
        out = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            f()
            out.append(time.perf_counter() - t0)
        return 1e9 * min(out) / n_el
    refresh = best(lambda: law._refresh_all(*arrays))
    fast = best(lambda: law.granular_stress_many(E, 1e-9, *arrays, S))
    print(f"law refresh model={'relaxed' if n_refs else 'affine':7s} refs={n_refs:<3d} threads={numba.get_num_threads()} "
          f"elements={n_el} ns_per_refresh={refresh:.1f} fast_ns_per_update={fast:.1f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--child", nargs=2, metavar=("REGIME", "N"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        if a.child[0].startswith("refresh"):
            run_refresh(int(a.child[1]), a.repeats, int(a.child[0][len("refresh"):]))
        else:
            run_one(int(a.child[1]), a.repeats, a.child[0])
        return
    for regime, n in (("fast", a.elements), ("bins", a.elements), ("contact", a.elements), ("growing", a.elements // 20)):
        for threads in (1, 2):
            env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
            subprocess.run([sys.executable, __file__, "--child", regime, str(n), "--repeats", str(a.repeats)],
                           env=env, check=True)
    for n_refs in (0, 1, 16, 64):
        env = dict(os.environ, NUMBA_NUM_THREADS="1")
        subprocess.run([sys.executable, __file__, "--child", f"refresh{n_refs}", str(a.elements // 20), "--repeats",
                        str(a.repeats)], env=env, check=True)


if __name__ == "__main__":
    main()
