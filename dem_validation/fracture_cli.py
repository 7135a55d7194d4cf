"""`python -m dem_validation.fracture`: options, the sample, the run, DIR/dem_fracture.json, .csv, .png
(docs/fracture.md).  Exit status: 0 done; 2 a bad option (one line); 3 the run went unstable."""
import json
import math
import sys
from dataclasses import replace

import numpy as np

from constitutive.cli import OneLineParser, bounded_int, number_option

from .__main__ import MAX_SEED, _atomic, _jsonable, get_sample, prepare_out
from .errors import DEMInputError, UnstableRunError
from .fracture import DEFAULT_RATE, TESTS, FractureSettings, run_test
from .fracture_run import bin_centres_deg
from .materials import Material
from .sample import PRESETS

MAX_RATE = 1.0e4      # 1/s: the drive moves a platen by < 0.1 grain diameters a step (H <= 70 mm)


def bounded_float(hi, what, closed=True):
    """argparse type: a finite number in (0, hi] (closed) or (0, hi); `what` names the bound."""
    return number_option(float, f"expected a number > 0 and {'<=' if closed else '<'} {what}",
                         lambda v: math.isfinite(v) and 0.0 < v and (v <= hi if closed else v < hi))


def build_parser(prog="python -m dem_validation.fracture", description="DEM fracture tests with Griffith crack growth"):
    ap = OneLineParser(prog=prog, description=description)
    ap.add_argument("--test", choices=TESTS, required=True)
    ap.add_argument("--rate", type=bounded_float(MAX_RATE, f"{MAX_RATE:g} (1/s)"), default=None, metavar="R",
                    help="strain rate 1/s (spall: pulse velocity / height); default " +
                    ", ".join(f"{k} {v:g}" for k, v in DEFAULT_RATE.items()))
    ap.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1, metavar="N")
    ap.add_argument("--preset", type=int, choices=sorted(PRESETS), default=270)
    ap.add_argument("--beta0", type=bounded_float(Material().alpha, f"alpha = {Material().alpha:g}", closed=False), default=FractureSettings.beta0, metavar="B",
                    help="initial crack of every bond (default 0.05)")
    ap.add_argument("--v-max-fraction", type=bounded_float(10.0, "10"), default=Material().v_max_fraction,
                    metavar="F", help="crack speed limit over the cement shear speed (default 0.3)")
    ap.add_argument("--out", metavar="DIR", default=None)
    return ap


def result_json(res):
    return {"test": res.test, "rate_per_s": res.rate_per_s, "strength_pa": res.strength_pa,
            "strain_at_peak": res.strain_at_peak, "dissipated_j_per_m": res.dissipated_j_per_m,
            "dissipation_j_per_m": {"work_balance": res.energies["dissipated_balance"],
                                    "surface_energy": res.energies["surface"],
                                    "difference": res.energies["dissipated_balance"] - res.energies["surface"],
                                    "stiffness_drop_release": res.energies["released"],
                                    "balance_minus_release": res.energies["balance_minus_released"],
                                    "friction": res.energies["friction"], "switch_on": res.energies["switch_on"]},
            "energies_j_per_m": res.energies,
            "damage_rose": res.roses[-1]["rose"], "damage_rose_bins_deg": bin_centres_deg().tolist(),
            "damage_roses": res.roses, "curve": {"time_s": res.time, "strain": res.strain, "stress_pa": res.stress},
            **{k: v for k, v in res.extra.items()}}


def write_outputs(res, out):
    doc = result_json(res)
    _atomic(out / "dem_fracture.json", lambda p: p.write_text(json.dumps(doc, indent=1, default=_jsonable)))
    curve = np.column_stack([res.time, res.strain, res.stress])
    _atomic(out / "dem_fracture.csv", lambda p: np.savetxt(p, curve, delimiter=",", header="time_s,strain,stress_pa",
                                                           comments=""))
    _atomic(out / "dem_fracture.png", lambda p: _figure(res, p))


def _figure(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(res.strain, res.stress / 1e6)
    a.set_xlabel("strain")
    a.set_ylabel("stress (MPa)")
    a.set_title(f"{res.test}, rate {res.rate_per_s:g}/s: peak {res.strength_pa / 1e6:.3g} MPa")
    for r in res.roses:
        b.plot(bin_centres_deg(), r["grown_fraction"], marker=".", label=f"{r['label']} e={r['strain']:.2e}")
    b.set_xlabel("bond orientation (deg from horizontal)")
    b.set_ylabel("fraction of bonds grown")
    b.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)


def prepare_run(args, argv, default_out):
    """(out folder, sample, material, settings) of parsed options; DEMInputError for a bad --out
    or a sample file that does not match the options."""
    given = set(a.lstrip("-").split("=")[0] for a in argv if a.startswith("--"))
    rate = DEFAULT_RATE[args.test] if args.rate is None else args.rate
    out = prepare_out(default_out if args.out is None else args.out)
    smp = get_sample(out / "sample.npz", args.preset, args.seed, {"preset": "preset" in given, "seed": "seed" in given})
    material = replace(Material(), v_max_fraction=args.v_max_fraction)
    return out, smp, material, FractureSettings(rate=rate, beta0=args.beta0)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    try:
        out, smp, material, settings = prepare_run(args, argv, f"out/dem_fracture_{args.test}")
        rate = settings.rate
        res = run_test(args.test, smp, material, settings)
        write_outputs(res, out)
    except (DEMInputError, UnstableRunError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3 if isinstance(exc, UnstableRunError) else 2
    e = res.energies
    print(f"{res.test} rate {rate:g}/s, v_max {material.v_max:.4g} m/s: peak {res.strength_pa:.4g} Pa at strain {res.strain_at_peak:.4g}; "
          f"dissipated {e['dissipated_balance']:.4g} J/m (work balance), {e['surface']:.4g} J/m (2T x crack length), "
          f"stiffness-drop release {e['released']:.4g} J/m; band {res.extra.get('band_width_diameters', 0):.3g} "
          f"diameters; written {out}/dem_fracture.json")
    return 0
