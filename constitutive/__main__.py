"""python -m constitutive tables [--csv] [--n-theta N]: the paper's Tables 1-2 recomputed."""
import argparse
import sys

from . import tables


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m constitutive")
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("tables", help="Tables 1 and 2: angular integrals and form factors, ours beside the paper's")
    t.add_argument("--csv", action="store_true", help="write CSV to stdout instead of a readable table")
    t.add_argument("--n-theta", type=int, default=360, help="bins for the discretised bin-sum column (default 360)")
    a = ap.parse_args(argv)
    if a.n_theta < 4:
        ap.error(f"--n-theta must be >= 4, got {a.n_theta}")
    rows = tables.recompute(a.n_theta)
    if a.csv:
        tables.write_csv(rows, sys.stdout)
    else:
        print(tables.format_table(rows, a.n_theta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
