"""Cost of history output: the same case run through the case format with four probes and a
history row every 2 us, and with a single history row at the end; prints both wall times and the
overhead (median of several runs, one thread).

    NUMBA_NUM_THREADS=1 python bench/bench_output.py [--nx 708] [--repeats 3]

The case: an elastic square (E 20 GPa, nu 0.25, rho 2300) of nx x nx cells (2 nx^2 triangles)
hit by a velocity pulse on its bottom edge; no VTU output, so only the solve and the history rows
are timed.
"""
import argparse
import statistics
import tempfile
import time

from continuum import case, runner


def case_dict(nx, t_end, history_every, probes):
    return {
        "case": {"name": "bench_output"},
        "mesh": {"kind": "rectangle", "x_max": 1.0, "y_max": 1.0, "nx": nx, "ny": nx},
        "sets": {"bottom": {"y_max": 0.0}},
        "material": {"model": "elastic", "E": 20e9, "nu": 0.25, "density": 2300.0},
        "solver": {"t_end": t_end, "b1": 0.0, "b2": 0.0},
        "bc": [{"set": "bottom", "type": "velocity", "component": "y",
                "function": {"kind": "pulse", "value": -0.01, "duration": 2e-5, "rise": 5e-6}}],
        "output": {"vtu": False, "every": t_end, "history_every": history_every, "probes": probes},
    }


def wall(raw):
    with tempfile.TemporaryDirectory() as out:
        c = case.from_dict(raw, base_dir=out)
        t0 = time.perf_counter()
        runner.run(c, out_dir=out, progress=False)
        return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, default=708)
    ap.add_argument("--t-end", type=float, default=4e-5)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    probes = [[0.25, 0.25], [0.5, 0.5], [0.75, 0.25], [0.5, 0.9]]
    quiet = case_dict(a.nx, a.t_end, a.t_end, [])
    loud = case_dict(a.nx, a.t_end, 2e-6, probes)
    wall(case_dict(a.nx, 2e-6, 2e-6, probes))           # compile / load the kernels once
    q, lo = [], []
    for _ in range(a.repeats):
        q.append(wall(quiet))
        lo.append(wall(loud))
    mq, ml = statistics.median(q), statistics.median(lo)
    print(f"elements {2 * a.nx * a.nx}, t_end {a.t_end:g} s, {a.repeats} runs each")
    print(f"no history rows       : {mq:.2f} s  ({' '.join(f'{x:.2f}' for x in q)})")
    print(f"4 probes every 2 us   : {ml:.2f} s  ({' '.join(f'{x:.2f}' for x in lo)})")
    print(f"history overhead      : {100 * (ml - mq) / mq:.1f} %")


if __name__ == "__main__":
    main()
