"""python -m constitutive tables [--csv] [--n-theta N]: the paper's Tables 1-2 recomputed.
python -m constitutive clear-cache: delete the numba caches of the compiled kernels (constitutive.numba_cache).

Bad options print one line naming the option and what was expected, and exit 2."""
import sys

from . import tables
from .cli import OneLineParser, bounded_int


def _too_many_bins(n_theta):
    return (f"{tables.bin_average_count(n_theta):.3g} bin averages; {tables.MAX_N_THETA} bins already "
            f"give the quadrature's integrals to 1e-7")


def main(argv=None):
    ap = OneLineParser(prog="python -m constitutive")
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("tables", help="Tables 1 and 2: angular integrals and form factors, ours beside the paper's")
    t.add_argument("--csv", action="store_true", help="write CSV to stdout instead of a readable table")
    t.add_argument("--n-theta", type=bounded_int(4, tables.MAX_N_THETA, _too_many_bins), default=360,
                   metavar="N", help=f"bins for the discretised bin-sum column, 4..{tables.MAX_N_THETA} (default 360)")
    sub.add_parser("clear-cache", help="delete the numba caches of the compiled kernels (after editing constitutive/)")
    a = ap.parse_args(argv)
    if a.cmd == "clear-cache":
        from .numba_cache import clear
        print(f"deleted {clear()} cached kernel files; the next run recompiles")
        return 0
    rows = tables.recompute(a.n_theta)
    if a.csv:
        tables.write_csv(rows, sys.stdout)
    else:
        print(tables.format_table(rows, a.n_theta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
