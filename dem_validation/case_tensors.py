"""A small tensor file for a continuum case with stiffness_model = "relaxed" (docs/continuum.md):
the non-affine law's tensors (constitutive.nonaffine, docs/dem.md section 10) measured by
statics on a small seeded DEM sample, at the case's own damage pattern and a few seeded random
ones (so the law equals the sample's relaxed moduli at the case's pattern).

    python -m dem_validation.case_tensors --out cases/plane_wave_relaxed/relaxed_tensors.npz
        [--seed 3] [--n 300] [--width 14] [--refs 6] [--ref-seed 11] [--n-theta 36]

The shipped cases/plane_wave_relaxed/relaxed_tensors.npz is this command with its defaults.
Prints the moduli at the case pattern, the sample's bulk density and the vertical speeds.
"""
import sys
from pathlib import Path

import numpy as np

from constitutive import damage
from constitutive.cli import OneLineParser, bounded_int
from constitutive.nonaffine import save_tensors

from .errors import DEMInputError
from .longwave import bulk_density, measure_tensors, random_patterns, vertical_speeds
from .materials import Material
from .sample import SampleSettings, build_sample

# the damage of cases/plane_wave_relaxed (paper Table 1, case 1, phi = 0)
CASE_PATTERN = damage.case1(0.05, 0.40, 0.0)
MAX_SEED = 2 ** 63 - 1


def case_tensors(seed=3, n=300, width=14.0, refs=6, ref_seed=11, n_theta=36, material=Material()):
    """The NonAffineTensors of a seeded sample of n disks, `width` mean diameters wide: the
    first reference CASE_PATTERN, then refs - 1 `longwave.random_patterns(ref_seed)`; and the
    sample's bulk density (kg/m^3)."""
    smp = build_sample(SampleSettings(n=n, width_diameters=width, seed=seed), material)
    pats = [CASE_PATTERN] + random_patterns(ref_seed, refs - 1, n_theta, material.alpha)
    t = measure_tensors(smp, material, pats, n_theta, seed=seed)
    rho = bulk_density(smp, material)
    t.info.update(command="python -m dem_validation.case_tensors", ref_seed=ref_seed, bulk_density=rho)
    return t, rho


def main(argv=None):
    """Exit 0 done, 2 a bad option or output path."""
    ap = OneLineParser(prog="python -m dem_validation.case_tensors",
                       description="a small relaxed-tensor file for a continuum case (stiffness_model = relaxed)")
    ap.add_argument("--out", required=True, metavar="FILE.npz")
    ap.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=3, metavar="N", help="sample seed (3)")
    ap.add_argument("--n", type=bounded_int(50, 5000), default=300, metavar="N", help="disks (300)")
    ap.add_argument("--width", type=bounded_int(4, 64), default=14, metavar="W", help="mean diameters (14)")
    ap.add_argument("--refs", type=bounded_int(1, 64), default=6, metavar="N", help="reference patterns (6)")
    ap.add_argument("--ref-seed", type=bounded_int(0, MAX_SEED), default=11, metavar="N")
    ap.add_argument("--n-theta", type=bounded_int(4, 360), default=36, metavar="N", help="orientation bins (36)")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out)
    if out.suffix != ".npz" or not out.parent.is_dir():
        print(f"error: --out {str(out)!r}: expected FILE.npz in an existing folder", file=sys.stderr)
        return 2
    try:
        t, rho = case_tensors(args.seed, args.n, float(args.width), args.refs, args.ref_seed, args.n_theta)
    except DEMInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    save_tensors(out, t)
    C = t.moduli(CASE_PATTERN.bins(args.n_theta)[1])
    cp, cs = vertical_speeds(C, rho)
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB): {t.tensors.shape[0]} references, {t.n_bins} bins, "
          f"basis half-gaps {np.round(t.delta, 4).tolist()}, alpha {t.alpha}, stiffness {t.stiffness!r}")
    print(f"moduli at {CASE_PATTERN.name} (GPa, C11 C22 C33 C12 C13 C23): "
          + " ".join(f"{C[i, j] / 1e9:.4f}" for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))))
    print(f"bulk density {rho:.1f} kg/m^3; vertical c_qp {cp:.1f} m/s, c_qs {cs:.1f} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
