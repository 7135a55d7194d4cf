"""`python -m dem_validation fracture`: one fracture test in both solvers, side by side
(docs/fracture.md section 6).

    python -m dem_validation fracture --test tension|compression|brazilian|spall [--rate R] [--seed N]
        [--preset 1042|270] [--beta0 B] [--v-max-fraction F] [--solvers dem,continuum]
        [--element-diameters H] [--band-diameters L | --nonlocal-diameters R] [--concentration measured|none|profile]
        [--closure contact|intact] [--contacts affine|relaxed] [--caps held|sliding]
        [--stiffness-model affine|relaxed] [--out DIR]

runs the DEM test (`fracture.run_test`) and its continuum counterpart
(`fracture_continuum.run_test`) on the same seeded sample and writes
    DIR/comparison.json  a `dem` and a `continuum` block (strength_pa, strain_at_peak,
                         dissipated_j_per_m, damage_rose over the 18 bins, rate_per_s, the first
                         growth's bins, stress and strain, first_peak_pa, ...), the ratios
                         continuum / dem and the rose correlation r
    DIR/curves.csv       solver, time_s, strain, stress_pa of both curves
    DIR/comparison.png   the curves and the roses side by side
Exit status: 0 done; 2 a bad option (one line); 3 a run went unstable.
"""
import csv
import json
import math
import sys
from dataclasses import replace

import numpy as np

from constitutive.cli import number_option

from .__main__ import _atomic, _jsonable
from .errors import DEMInputError, UnstableRunError
from .fracture import run_test as dem_run_test
from .fracture_cli import bounded_float, build_parser, prepare_run
from .fracture_continuum import CAPS, CLOSURES, CONTACTS, ContinuumSettings, measure_relaxed_tensors
from .fracture_continuum import run_test as continuum_run_test
from .fracture_run import bin_centres_deg

SOLVERS = ("dem", "continuum")
KEYS = ("strength_pa", "strain_at_peak", "dissipated_j_per_m", "damage_rose", "rate_per_s")
RATIO_KEYS = ("strength_pa", "strain_at_peak", "dissipated_j_per_m", "first_growth_stress_pa", "first_peak_pa")
FIRST_DROP = 0.1        # the first peak: where the stress first falls this fraction below its running maximum


def first_peak(res, drop=FIRST_DROP):
    """The splitting strength of a load-controlled test (tension, compression, Brazilian): the
    running maximum of the curve where, after the first crack growth, the stress first falls by
    `drop` below it (the load drop of the first fracture, as a laboratory test reads its failure
    load); the curve's maximum if it never does; None for spall or a run without growth."""
    fg = res.extra.get("first_growth")
    if res.test == "spall" or fg is None:
        return None
    s = np.asarray(res.stress, float)
    run_max = np.maximum.accumulate(s)
    after = np.asarray(res.time) >= fg["time"]
    hit = np.flatnonzero(after & (s < (1.0 - drop) * run_max))
    return float(run_max[hit[0]] if hit.size else s.max())


def solver_list(text):
    """argparse type of --solvers: a comma-separated, non-empty list of distinct names from SOLVERS."""
    import argparse
    items = [x.strip() for x in text.split(",")]
    if not items or any(x not in SOLVERS for x in items) or len(set(items)) != len(items):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of distinct names from "
                                         f"{','.join(SOLVERS)}, got {text[:80]!r}")
    return items


def rose_correlation(a, b):
    """Pearson correlation r of two roses over the bins finite in both (None if either is flat
    or fewer than 3 bins are common)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return None
    x, y = a[ok] - a[ok].mean(), b[ok] - b[ok].mean()
    den = math.sqrt(float(x @ x) * float(y @ y))
    return float(x @ y) / den if den > 0 else None


def ensemble_rose_agreement(dem, continuum):
    """The damage roses of one (test, rate) cell over seeded samples, dem and continuum
    (n_seeds, n_bins) each, compared as ensembles: {mean_r: `rose_correlation` of the two
    seed-mean roses; dem_pairwise_r: the mean r between two DEM samples' roses, over all pairs (a
    second DEM sample, compared with the first, gets about this: the reach of a one-sample
    comparison); dem_reliability: the split-half reliability of the DEM's seed-mean rose, the r
    of the first and second halves' means h made whole by Spearman-Brown, 2 h / (1 + h); about
    S / (S + N / n) for a rose of variance S over the bins read with noise of variance N in each
    of n samples; a noiseless model rose correlates with the DEM's mean at about its square root,
    `mean_r_ceiling`}."""
    dem, continuum = np.asarray(dem, float), np.asarray(continuum, float)
    n = dem.shape[0]
    if n < 4 or continuum.shape != dem.shape:
        raise ValueError(f"ensemble roses: need the same >= 4 seeds in both solvers, got {dem.shape} and "
                         f"{continuum.shape}")
    pairs = [rose_correlation(dem[i], dem[j]) for i in range(n) for j in range(i + 1, n)]
    pairs = [r for r in pairs if r is not None]
    h = rose_correlation(dem[: n // 2].mean(0), dem[n // 2:].mean(0))
    rel = None if h is None or h <= -1.0 else 2.0 * h / (1.0 + h)
    return {"n_seeds": n, "mean_r": rose_correlation(dem.mean(0), continuum.mean(0)),
            "dem_pairwise_r": float(np.mean(pairs)) if pairs else None, "dem_reliability": rel,
            "mean_r_ceiling": math.sqrt(rel) if rel is not None and rel > 0 else None}


def first_growth_bins(res):
    """The bins grown at the first growth (indices), or [] if nothing grew."""
    first = next((r for r in res.roses if r["label"] == "first growth"), None)
    return [] if first is None else np.flatnonzero(np.nan_to_num(np.asarray(first["grown_fraction"])) > 0).tolist()


def solver_block(res):
    """The documented keys of one solver's result (plus a few readings that explain them)."""
    fg = res.extra.get("first_growth")
    return {"strength_pa": res.strength_pa, "strain_at_peak": res.strain_at_peak,
            "dissipated_j_per_m": res.dissipated_j_per_m, "dissipated_from": res.dissipated_key,
            "damage_rose": res.roses[-1]["rose"], "rate_per_s": res.rate_per_s,
            "first_growth_bins": first_growth_bins(res),
            "first_growth_stress_pa": None if fg is None else fg["stress"],
            "first_growth_strain": None if fg is None else fg["strain"],
            "first_peak_pa": first_peak(res), "concentration": res.extra.get("concentration"),
            "grown_fraction_rose": res.roses[-1]["grown_fraction"],
            "band_width_diameters": res.extra.get("band_width_diameters"),
            "band_height_m": res.extra.get("band_height_m"),
            "concentration_profile": res.extra.get("concentration_profile"),
            "energies_j_per_m": res.energies}


def comparison(results, test, rate):
    """The comparison document of {solver: FractureResult}."""
    doc = {"test": test, "rate_per_s": rate, "damage_rose_bins_deg": bin_centres_deg().tolist(),
           **{k: solver_block(r) for k, r in results.items()}}
    if len(results) == 2:
        d, c = doc["dem"], doc["continuum"]
        doc["ratios_continuum_over_dem"] = {k: (c[k] / d[k] if d[k] and c[k] is not None else None)
                                            for k in RATIO_KEYS}
        doc["rose_r"] = rose_correlation(d["damage_rose"], c["damage_rose"])
    return doc


def write_curves(results, path):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["solver", "time_s", "strain", "stress_pa"])
        for name, r in results.items():
            for row in zip(r.time, r.strain, r.stress):
                w.writerow([name] + [f"{x:.9g}" for x in row])


def figure(results, doc, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for name, r in results.items():
        a.plot(r.strain, r.stress / 1e6, label=f"{name}: peak {r.strength_pa / 1e6:.3g} MPa")
        b.plot(bin_centres_deg(), r.roses[-1]["rose"], marker=".", label=name)
    a.set_xlabel("strain" if doc["test"] != "spall" else "slab strain")
    a.set_ylabel("stress (MPa)")
    a.set_title(f"{doc['test']}, rate {doc['rate_per_s']:g}/s", fontsize=9)
    a.legend(fontsize=8)
    b.set_xlabel("bond orientation (deg from horizontal)")
    b.set_ylabel("mean beta per bin (end)")
    r = doc.get("rose_r")
    b.set_title("damage roses" + (f", r = {r:.3f}" if r is not None else ""), fontsize=9)
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)


def build_compare_parser():
    ap = build_parser("python -m dem_validation fracture", "a fracture test in the DEM and the continuum, compared")
    ap.add_argument("--solvers", type=solver_list, default=list(SOLVERS), metavar="LIST",
                    help="comma-separated: dem, continuum (default both)")
    ap.add_argument("--element-diameters", type=bounded_float(8.0, "8"), default=ContinuumSettings.element_diameters,
                    metavar="H", help="continuum element size in mean grain diameters (default 1)")
    ap.add_argument("--band-diameters", type=number_option(float, "expected a number >= 0 and <= 20",
                                                           lambda v: math.isfinite(v) and 0.0 <= v <= 20.0),
                    default=None, metavar="L",
                    help="the continuum's crack band length in mean grain diameters, 0 for none (default 2: the DEM's "
                         "tensile band; 0 with --nonlocal-diameters)")
    ap.add_argument("--nonlocal-diameters", type=number_option(float, "expected a number > 0 and <= 20",
                                                               lambda v: math.isfinite(v) and 0.0 < v <= 20.0),
                    default=0.0, metavar="R",
                    help="instead of the crack band, the continuum's nonlocal driving strain over this radius in mean "
                         "grain diameters ([material.griffith] nonlocal_radius; 1: half the DEM's tensile band)")
    ap.add_argument("--stiffness-model", choices=("affine", "relaxed"), default="affine",
                    help="the continuum's moduli: affine (the kinematic constraint, the default) or relaxed (the "
                         "sample's own non-affine tangents by statics, written to DIR/relaxed_tensors.npz; not with --closure intact)")
    ap.add_argument("--concentration", choices=("measured", "none", "profile"), default="measured",
                    help="the continuum's Eq. 2 on the sample's force concentration from its statics (measured, the "
                         "default), on the mean-field bond force (none), or, tension and compression only, on each "
                         "element row's own: the concentration of the sample's slab one grain diameter thick at its "
                         "height, with no seeded weak row (profile)")
    ap.add_argument("--closure", choices=CLOSURES, default=ContinuumSettings.closure,
                    help="compression, Brazilian and spall: what the continuum's compressed cracks carry: contact (the "
                         "default: a severed bin carries the DEM's frictional grain contact on its touching pairs, a "
                         "cracked one its bond, as in the DEM) or intact (every compressed bin the intact bond's "
                         "normal stiffness)")
    ap.add_argument("--contacts", choices=CONTACTS, default=ContinuumSettings.contacts,
                    help="with the contact closure: the continuum's contact springs, the DEM's own strained with the "
                         "element (affine, the default: an upper bound) or scaled by the touching pairs' contact "
                         "network's relaxed stiffness over its affine one, by statics on the sample (relaxed)")
    ap.add_argument("--caps", choices=CAPS, default=ContinuumSettings.caps,
                    help="Brazilian only: the continuum's caps held in x, as the DEM's rigid cap disks (held, the "
                         "default), or free in x, a frictionless platen with the disk's centre node held in x (sliding)")
    return ap


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_compare_parser().parse_args(argv)
    try:
        band = args.band_diameters
        if band is None:
            band = 0.0 if args.nonlocal_diameters > 0 else ContinuumSettings.band_diameters
        cs = ContinuumSettings(element_diameters=args.element_diameters, band_diameters=band,
                               nonlocal_diameters=args.nonlocal_diameters, concentration=args.concentration != "none",
                               concentration_profile=args.concentration == "profile", closure=args.closure,
                               caps=args.caps, contacts=args.contacts)
        cs.check()                    # before prepare_run makes the output folder
        if cs.concentration_profile and args.test not in ("tension", "compression"):
            raise DEMInputError(f"fracture: --concentration profile: slab by slab along the load of a uniaxial test; "
                                f"tension or compression, not {args.test}")
        if cs.contacts != ContinuumSettings.contacts and args.test == "tension":
            raise DEMInputError(f"fracture: --contacts {cs.contacts}: the contact closure's springs; the tension "
                                "test compresses no crack")
        if cs.caps != ContinuumSettings.caps and args.test != "brazilian":
            raise DEMInputError(f"fracture: --caps {cs.caps}: the Brazilian disk's caps; the {args.test} test has none")
        if args.stiffness_model == "relaxed" and args.test != "tension" and args.closure == "intact":
            raise DEMInputError(f"fracture: --stiffness-model relaxed: the {args.test} test's intact crack closure "
                                "(--closure intact) is the affine bin sum, which the relaxed moduli cannot take; the "
                                "contact closure (the default) can")
        out, smp, material, settings = prepare_run(args, argv, f"out/fracture_{args.test}")
        if args.stiffness_model == "relaxed" and "continuum" in args.solvers:
            path = measure_relaxed_tensors(smp, material, settings.beta0, out / "relaxed_tensors.npz")
            cs = replace(cs, relaxed_tensors=str(path))
        results = {}
        for name in SOLVERS:
            if name in args.solvers:
                results[name] = (dem_run_test(args.test, smp, material, settings) if name == "dem"
                                 else continuum_run_test(args.test, smp, material, settings, cs))
        doc = comparison(results, args.test, settings.rate)
        doc.update(preset=args.preset, seed=args.seed, beta0=settings.beta0, element_diameters=cs.element_diameters,
                   band_diameters=cs.band_diameters, nonlocal_diameters=cs.nonlocal_diameters,
                   stiffness_model=args.stiffness_model,
                   concentration=args.concentration, closure=args.closure if args.test != "tension" else None,
                   caps=cs.caps if args.test == "brazilian" else None,
                   contacts=cs.contacts if args.test != "tension" and args.closure == "contact" else None,
                   v_max_m_per_s=material.v_max)
        _atomic(out / "comparison.json", lambda p: p.write_text(json.dumps(doc, indent=1, default=_jsonable)))
        _atomic(out / "curves.csv", lambda p: write_curves(results, p))
        _atomic(out / "comparison.png", lambda p: figure(results, doc, p))
    except (DEMInputError, UnstableRunError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3 if isinstance(exc, UnstableRunError) else 2
    for name, r in results.items():
        print(f"{name}: {args.test} rate {settings.rate:g}/s: peak {r.strength_pa:.4g} Pa at strain "
              f"{r.strain_at_peak:.4g}; dissipated {r.dissipated_j_per_m:.4g} J/m ({r.dissipated_key})")
    if "ratios_continuum_over_dem" in doc:
        q = doc["ratios_continuum_over_dem"]
        r = doc["rose_r"]
        print(f"continuum / dem: strength {q['strength_pa']:.3f}, energy {q['dissipated_j_per_m']:.3f}; rose r "
              f"{'n/a' if r is None else f'{r:.3f}'}")
    print(f"written {out}/comparison.json, curves.csv, comparison.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
