"""Distributed-run benchmark: strong and weak scaling from 1 to 2 ranks, the halo exchange's share
of a step, and a cost model for 100 and 1000 ranks.

    python bench/bench_mpi.py [--sizes 100000 1000000] [--laws elastic granular granular-nonlocal] [--repeats 3] [--steps 20]

Mesh: a rectangle of 1 mm squares, two triangles each, nx = 2 ny (about `size` triangles);
free boundaries; the left edge starts at 1 m/s (the same pulse as bench_fe.py).  Laws: elastic
(E = 20 GPa, nu = 0.25) and the cemented-granular law (36 bins, isotropic beta = 0.05, Griffith
on: the law's fast path); granular-nonlocal, the same with the nonlocal driving strain over 2.5 mm
(each step: every point's own strain, the screening, and on 2 ranks the ghost points' exchange).  1 rank is the ordinary serial run (Solver.advance of `steps` steps);
2 ranks are `mpiexec -n 2` (the venv's) of this script's --worker, built and stepped by
continuum.parallel exactly as `python -m continuum run` does.  Each figure is the median of
`repeats` timed calls after a warm-up call: ns per element-cycle = wall / (steps x elements).
A 2-rank step is the overlapped one (Solver.advance_split: the elements touching shared nodes,
post the halo messages, the interior elements, then wait); the plain step (advance(1), then the
whole exchange) is timed alternately with it on the same run, for the comparison.
Exchange share: the time spent in exchange.Halo.post and .finish (posting, waiting, summing)
over the wall time of the calls, the larger of the two ranks (waiting includes the other rank's
imbalance), and the share of it spent waiting (Waitall); and how often a rank's halo messages
had already arrived when it was about to wait (Testall of its receives, counted by this script).
Weak scaling: 1 rank at size / 2 against 2 ranks at size.
Cost model: t_step(P) = c_e N / P + c_h h(P) + c_0, with c_e the measured per-element cost of a
rank (the serial one), c_h the cost of an exchange alone (200 exchanges of a scratch force array,
the ranks started together) over its shared nodes, c_0 the rest of a 2-rank step (the one-step
call, waiting for the other rank); h(P) = 4 sqrt(N / (2 P)) the shared nodes of a square piece
of a square mesh.  The machine is shared: the load average is printed.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def case_dict(size, law):
    ny = max(2, int(round((size / 4) ** 0.5)))
    nx = 2 * ny
    h = 1e-3
    raw = {"mesh": {"kind": "rectangle", "x_max": nx * h, "y_max": ny * h, "nx": nx, "ny": ny},
           "sets": {"left": {"x_max": 0.0}},
           "solver": {"t_end": 1.0, "b1": 0.0, "b2": 0.0, "max_steps": 10 ** 9},
           "initial": [{"set": "left", "velocity": [1.0, 0.0]}],
           "output": {"vtu": False}}
    if law == "elastic":
        raw["material"] = {"model": "elastic", "density": 2300.0, "E": 20e9, "nu": 0.25}
    else:
        raw["material"] = {"model": "granular", "density": 2070.0, "alpha": 0.5, "delta": 0.1, "R": 0.5e-3,
                           "E_b": 5e9, "nu_b": 0.2, "coordination": 5.58, "solid_fraction": 0.78, "n_theta": 36,
                           "damage": {"kind": "isotropic", "beta0": 0.05},
                           "griffith": {"T": 0.5, "v_max": 300.0}}
        if law == "granular-nonlocal":      # the driving strain averaged over 2.5 elements (ghost points under MPI)
            raw["material"]["griffith"]["nonlocal_radius"] = 2.5 * h
    from continuum import case
    return case.from_dict(raw, base_dir=str(ROOT), name=f"bench_mpi[{law}, {2 * nx * ny} elements]")


def serial(size, law, steps, repeats):
    from continuum import runner
    sim, _ = runner.build(case_dict(size, law))
    sim._prepare()
    sim.advance(steps)
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.advance(steps)
        walls.append(time.perf_counter() - t0)
    return {"ranks": 1, "n_el": sim.n_el, "ns": 1e9 * statistics.median(walls) / steps / sim.n_el}


def exchange_only(rank, k):
    """k halo exchanges alone (a scratch force array, ranks started together): seconds per
    exchange on this rank, gathered on rank 0."""
    fT = np.zeros_like(rank.sim.fT)
    status = np.zeros(1, dtype=np.int64)
    rank.comm.Barrier()
    t0 = time.perf_counter()
    for _ in range(int(k)):
        rank.halo.sum_forces(fT, status)
    return rank.comm.gather((time.perf_counter() - t0) / int(k), root=0)


def count_arrivals(halo_class):
    """Halo.finish that first counts whether this rank's halo receives are already complete when
    it is about to wait (MPI Testall of the Irecv requests: in the overlapped step the partner
    sent before its interior elements; in the plain one after all of its elements)."""
    from mpi4py import MPI
    finish = halo_class.finish

    def counted(self, fT, status):
        if self._reqs is None:
            self.post(fT)
        if self.neighbours:
            self.tested = getattr(self, "tested", 0) + 1
            self.arrived = getattr(self, "arrived", 0) + int(MPI.Request.Testall(self._reqs[:len(self.neighbours)]))
        return finish(self, fT, status)
    halo_class.finish = counted


def arrivals(rank, _=None):
    """(finishes whose messages had arrived, finishes counted) of every rank, on rank 0."""
    return rank.comm.gather((getattr(rank.halo, "arrived", 0), getattr(rank.halo, "tested", 0)), root=0)


def set_overlap(rank, on):
    """The step of this rank: split and overlapped (on) or advance(1) then the whole exchange."""
    rank.overlap = bool(on)


def timed_call(run, steps):
    """One timed call of `steps` steps: (wall s, the larger rank's share of it in the exchange's
    calls (posting, waiting, summing), the larger rank's share spent waiting, the fraction of the
    ranks' waits whose halo messages had already arrived)."""
    before, got = run.command("exchange_seconds"), run.command("arrivals")
    t0 = time.perf_counter()
    run.advance(steps)
    wall = time.perf_counter() - t0
    after, got_after = run.command("exchange_seconds"), run.command("arrivals")
    arrived = sum(a[0] - b[0] for a, b in zip(got_after, got)) / max(sum(a[1] - b[1] for a, b in zip(got_after, got)), 1)
    return (wall, max(a[0] - b[0] for a, b in zip(after, before)) / wall,
            max(a[2] - b[2] for a, b in zip(after, before)) / wall, arrived)


def worker(size, law, steps, repeats):
    """Under mpiexec: every rank; rank 0 prints one JSON line.  The two steps (overlapped, and
    plain: advance(1) then the whole exchange) are timed alternately on the same run, so that
    both see the same machine load."""
    from mpi4py import MPI
    from continuum.parallel import distributed
    distributed.Rank.exchange_only = exchange_only       # benchmark commands, on every rank
    distributed.Rank.set_overlap = set_overlap
    distributed.Rank.arrivals = arrivals
    count_arrivals(distributed.Halo)
    comm = MPI.COMM_WORLD
    if comm.Get_rank() != 0:
        distributed.follow(comm)
        return
    run, _ = distributed.build(case_dict(size, law), comm)
    run._prepare()
    modes = {"plain": False, "overlap": True}
    calls = {m: [] for m in modes}
    for m, on in modes.items():                          # warm-up of both
        run.command("set_overlap", on)
        run.advance(steps)
    for _ in range(repeats):
        for m, on in modes.items():
            run.command("set_overlap", on)
            calls[m].append(timed_call(run, steps))
    exchange_s = max(run.command("exchange_only", 200))
    comm.bcast(("stop", 0), root=0)
    shared = run.info["shared_nodes_per_rank"]
    out = {"ranks": comm.Get_size(), "n_el": run.n_el, "shared_nodes": max(shared), "exchange_alone_s": exchange_s,
           "elements_per_rank": run.info["elements_per_rank"], "partition": run.info["partition"],
           "boundary_elements_per_rank": run.info["boundary_elements_per_rank"]}
    for m in modes:
        suffix = "" if m == "overlap" else "_plain"
        walls, shares, waits, arrived = zip(*calls[m])
        out.update({"ns" + suffix: 1e9 * statistics.median(walls) / steps / run.n_el,
                    "exchange_share" + suffix: statistics.median(shares), "wait_share" + suffix: statistics.median(waits),
                    "arrived" + suffix: statistics.median(arrived)})
    print(json.dumps(out), flush=True)


def two_ranks(size, law, steps, repeats):
    mpiexec = Path(sys.executable).parent / "mpiexec"
    cmd = [str(mpiexec), "-n", "2", sys.executable, __file__, "--worker", "--sizes", str(size), "--laws", law,
           "--steps", str(steps), "--repeats", str(repeats)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [x for x in r.stdout.splitlines() if x.startswith("{")]
    if r.returncode != 0 or not lines:
        raise SystemExit(f"mpiexec failed ({r.returncode}): {r.stderr[-2000:]}")
    return json.loads(lines[-1])


def cost_model(one, two, n_el):
    """Per-element cost c_e (ns), per shared node c_h (ns, the exchange alone over its shared
    nodes: latency included) and the rest of a 2-rank step c_0 (us: the one-step call, waiting
    for the other rank), from the 1- and 2-rank figures; predicted speedup at 100 and 1000 ranks
    for n_el elements."""
    t1 = one["ns"] * one["n_el"] * 1e-9                   # s per step, 1 rank
    t2 = two["ns"] * two["n_el"] * 1e-9
    c_e = t1 / one["n_el"]
    c_h = two["exchange_alone_s"] / max(two["shared_nodes"], 1)
    c_0 = max(t2 - c_e * two["n_el"] / 2 - two["exchange_alone_s"], 0.0)
    out = {"c_e_ns": c_e * 1e9, "c_h_ns": c_h * 1e9, "c_0_us": c_0 * 1e6,
           "exchange_alone_us": two["exchange_alone_s"] * 1e6}
    for p in (100, 1000):
        tp = c_e * n_el / p + c_h * 4 * (n_el / (2 * p)) ** 0.5 + c_0
        out[f"speedup_{p}"] = t1 * n_el / one["n_el"] / tp
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    ap.add_argument("--laws", nargs="+", default=["elastic", "granular"])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--worker", action="store_true")
    a = ap.parse_args()
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    if a.worker:
        return worker(a.sizes[0], a.laws[0], a.steps, a.repeats)
    print(f"load average before: {os.getloadavg()}")
    for law in a.laws:
        for size in a.sizes:
            one = serial(size, law, a.steps, a.repeats)
            half = serial(size // 2, law, a.steps, a.repeats)
            two = two_ranks(size, law, a.steps, a.repeats)
            t1, t2, th = (r["ns"] * r["n_el"] for r in (one, two, half))
            print(f"{law:9s} {one['n_el']:>9,} el: 1 rank {one['ns']:.2f} ns/el-cycle, 2 ranks {two['ns']:.2f} "
                  f"({two['partition']}, {two['elements_per_rank']} el, {two['shared_nodes']} shared nodes): "
                  f"strong {t1 / t2:.2f}x; weak (1 rank at {half['n_el']:,}) efficiency {th / t2:.2f}; "
                  f"exchange {100 * two['exchange_share']:.1f} % of a step")
            m = cost_model(one, two, one["n_el"])
            print(f"          cost model: c_e {m['c_e_ns']:.2f} ns/element, exchange alone "
                  f"{m['exchange_alone_us']:.0f} us = c_h {m['c_h_ns']:.0f} ns/shared node, "
                  f"c_0 {m['c_0_us']:.0f} us/step -> speedup at 100 ranks {m['speedup_100']:.1f}x, "
                  f"at 1000 ranks {m['speedup_1000']:.1f}x")
            print(f"          overlapped step ({two['boundary_elements_per_rank']} boundary elements first): "
                  f"{two['ns']:.2f} ns/el-cycle, exchange {100 * two['exchange_share']:.1f} %, of which waiting "
                  f"{100 * two['wait_share']:.1f} %, messages in before the wait {100 * two['arrived']:.0f} %; "
                  f"plain step (advance(1), then the exchange): {two['ns_plain']:.2f} ns/el-cycle, exchange "
                  f"{100 * two['exchange_share_plain']:.1f} %, waiting {100 * two['wait_share_plain']:.1f} %, "
                  f"messages in before the wait {100 * two['arrived_plain']:.0f} %")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
