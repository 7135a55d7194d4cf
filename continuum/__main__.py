"""python -m continuum run CASE_DIR [--out DIR] [--set section.key=value ...] [--quiet]

Exit status: 0 done, 2 bad case file (the message names the file, the key and what was
expected), 3 the run went unstable (the output written so far is kept)."""
import argparse
import sys

from .case import CaseError


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m continuum", description="explicit 2D FE runs of case directories")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run CASE_DIR/case.toml")
    r.add_argument("case_dir")
    r.add_argument("--out", default=None, help="output directory (default CASE_DIR/results)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case key (value read as TOML), repeatable")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    from . import case, runner
    try:
        c = case.load(a.case_dir, a.overrides)
        s = runner.run(c, a.out, progress=not a.quiet)
    except CaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = a.out or f"{c['_dir']}/results"
    rate = s["ns_per_element_cycle"]
    rate = "" if rate is None else f", {rate:.1f} ns per element-cycle after the first (compiling) call"
    line = (f"{s['case']}: {s['status']}, {s['steps']} steps, t = {s['t_final_s']:.4g} s, "
            f"{s['n_elements']} elements{rate}; output in {out}")
    print(line)
    if "measured_speed_m_s" in s:
        print(f"  measured speed {s['measured_speed_m_s']:.2f} m/s, theory {s['theory_speed_m_s']:.2f} m/s")
    if s["status"] != "ok":
        print(f"error: {s['message']}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
