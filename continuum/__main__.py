"""python -m continuum run CASE_DIR [--out DIR] [--set section.key=value ...] [--quiet] [--restart FILE]
   python -m continuum sweep CASE_DIR --vary section.key=v1,v2,... [--vary ...] [--set ...]
                             [--executor local|mpi] [--workers N] [--out DIR]

Exit status: 0 done, 2 bad case file or option (the message names the file, the key and what
was expected), 3 the run went unstable or could not write its results (the output written so
far is kept), 128 + the signal's number (130 for SIGINT, 143 for SIGTERM) when interrupted:
summary.json then says "interrupted"."""
import argparse
import signal
import sys

from .case import CaseError


def key_figures(s):
    """The case's key figures, from its summary: wave speed against theory, contact stress
    against rho c v / 2 and the spall band, damaged elements."""
    lines = []
    if "theory_speed_m_s" in s:
        if s.get("measured_speed_m_s") is not None:
            lines.append(f"  measured speed {s['measured_speed_m_s']:.2f} m/s, theory {s['theory_speed_m_s']:.2f} m/s "
                         f"(ratio {s['measured_over_theory']:.4f})")
        else:
            lines.append(f"  wave speed not measured ({s.get('pick_error', 'no arrival')}); "
                         f"theory {s['theory_speed_m_s']:.2f} m/s")
    if "contact_stress_theory_Pa" in s and "contact_stress_median_Pa" in s:
        med, th = s["contact_stress_median_Pa"], s["contact_stress_theory_Pa"]
        ratio = f" (ratio {med / th:.4f})" if th > 0 else ""
        lines.append(f"  contact stress {med / 1e6:.4g} MPa (median while closed), theory rho c v / 2 = "
                     f"{th / 1e6:.4g} MPa{ratio}")
    if "spall_theory_m" in s:
        band = s.get("spall_band_m")
        where = (f"{band[0] * 1e3:.2f}-{band[1] * 1e3:.2f} mm from the target's back ({s['spall_elements']} elements)"
                 if band else "none")
        lines.append(f"  spall band {where}; theory {s['spall_theory_m'] * 1e3:.2f} mm (the flyer's thickness)")
    if s.get("damaged_elements"):
        lines.append(f"  damaged elements {s['damaged_elements']} of {s['n_elements']} "
                     f"({100 * s['damaged_fraction']:.2f} %), max damage {s['max_damage']:.3f}")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m continuum", description="explicit 2D FE runs of case directories")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run CASE_DIR/case.toml")
    r.add_argument("case_dir")
    r.add_argument("--out", default=None, help="output directory (default CASE_DIR/results)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case key (value read as TOML), repeatable")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--restart", default=None, metavar="FILE",
                   help="continue from a checkpoint in OUT/restart/ ([output] restart_every, or an interrupted run)")
    w = sub.add_parser("sweep", help="independent runs of CASE_DIR over the product of --vary values")
    w.add_argument("case_dir")
    w.add_argument("--vary", action="append", default=[], metavar="SECTION.KEY=V1,V2,...",
                   help="values of one key (each read as TOML, like --set), repeatable: their cartesian product")
    w.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case key in every point, repeatable")
    w.add_argument("--executor", default="local", help="local (processes on this machine) | mpi (mpi4py)")
    w.add_argument("--workers", type=int, default=1, help="processes running points at once")
    w.add_argument("--out", default=None, help="output directory (default CASE_DIR/sweep)")
    a = ap.parse_args(argv)
    if a.cmd == "sweep":
        return sweep_main(a)
    from . import parallel
    if parallel.launched_ranks() > 1:           # mpiexec -n N with N > 1: a distributed run
        return parallel.main(a, report)
    from . import case, runner

    def load_and_run():
        c = case.load(a.case_dir, a.overrides)
        return c, runner.run(c, a.out, progress=not a.quiet, restart=a.restart)
    done, code = _attempt(load_and_run, "interrupted before the run started")
    if code is not None:
        return code
    c, s = done
    return report(a, c, s)


def report(a, c, s):
    """The run's closing lines and its exit status."""
    out = a.out or f"{c['_dir']}/results"
    rate = s["ns_per_element_cycle"]
    rate = "" if rate is None else f", {rate:.1f} ns per element-cycle after the first (compiling) call"
    print(f"{s['case']}: {s['status']}, {s['steps']} steps, t = {s['t_final_s']:.4g} s, "
          f"{s['n_elements']} elements, {s['threads']} thread{'s' * (s['threads'] > 1)}{rate}; output in {out}")
    for line in key_figures(s):
        print(line)
    if s["status"] == "interrupted":
        print(f"{s['message']}; summary.json says \"interrupted\"", file=sys.stderr)
        return 128 + s.get("signal", signal.SIGINT)
    if s["status"] != "ok":
        print(f"error: {s['message']}", file=sys.stderr)
        return 3
    return 0


def _attempt(fn, interrupted):
    """(fn(), None), or (None, the exit code) after printing a bad-input error (2) or an interrupt."""
    try:
        return fn(), None
    except CaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None, 2
    except KeyboardInterrupt:
        print(interrupted, file=sys.stderr)
        return None, 128 + signal.SIGINT


def sweep_main(a):
    from . import sweep
    done, code = _attempt(lambda: sweep.sweep(a.case_dir, a.vary, a.overrides, a.executor, a.workers, a.out),
                          "sweep interrupted; sweep.csv has the points done")
    if code is not None:
        return code
    rows, path = done
    bad = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} runs, {len(rows) - len(bad)} ok; {path}")
    for r in bad:
        print(f"  point {r['k']} ({r['dir']}): {r['status']}: {r['message']}", file=sys.stderr)
    return 3 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
