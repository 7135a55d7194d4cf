"""Command line: build/export a sample, or regenerate the paper's Tables 1-2 and Figures 3-8.

    python -m dem_validation sample [--preset 1042|270] [--out DIR] [--seed N]
    python -m dem_validation tables [--sample 1042|270] [--out DIR] [--seed N] [--workers 2]
    python -m dem_validation study [--sample 1042|270] [--seeds 1,2,3] [--out DIR]   (spread over samples)

`tables` loads DIR/sample.npz if present (its preset and seed must match the options given),
otherwise builds the sample and saves it there; then runs the 42 rows and writes tables.csv,
rows.json, summary.json and the PNG figures into DIR.  Bad input prints one line and exits 2.
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import code_version
from .errors import DEMInputError, UnstableRunError
from .materials import Material
from .sample import PRESETS, Sample, SampleSettings, build_sample


def _settle_progress():
    from tqdm import tqdm
    bar = tqdm(desc="settling", unit="step", leave=False, mininterval=1.0)

    def cb(steps, ke, fr):
        bar.n = steps
        bar.set_postfix(ke=f"{ke:.1e}", force=f"{fr:.1e}", refresh=False)
        bar.update(0)
    return bar, cb


def get_sample(out: Path, preset, seed, explicit):
    """Load out/sample.npz (checking it matches the options given) or build and save it."""
    path = out / "sample.npz"
    if path.exists():
        smp = Sample.load(path)
        for key, want in (("n", PRESETS[preset]["n"] if explicit.get("preset") else None),
                          ("seed", seed if explicit.get("seed") else None)):
            if want is not None and smp.settings.get(key) != want:
                raise DEMInputError(f"{path}: sample has {key} = {smp.settings.get(key)!r}, the command asks for "
                                    f"{want!r}; use another --out or remove the file")
        print(f"loaded {path}: {smp.n} particles, {smp.n_bonds} bonds")
        return smp
    bar, cb = _settle_progress()
    t = time.perf_counter()
    smp = build_sample(SampleSettings.preset(preset, seed=seed), progress=cb)
    bar.close()
    smp.info["build_wall_s"] = time.perf_counter() - t
    smp.save(path)
    print(f"built {path}: {smp.n} particles, {smp.n_bonds} bonds, coordination {smp.info['coordination']:.2f}, "
          f"porosity {100 * smp.info['porosity']:.1f} %, bins {smp.info['bin_mean']:.1f} +- "
          f"{smp.info['bin_std_percent']:.1f} %  ({smp.info['build_wall_s']:.1f} s)")
    return smp


def export_sample(smp, out: Path, material: Material):
    from .lammps_io import write_lammps_data
    from .vtk_io import write_state
    write_lammps_data(smp, out / "sample.data", rho=material.rho_grain)
    write_lammps_data(smp, out / "sample_lj.data", rho=1.0, scale=0.5 / float(np.mean(smp.rad)))
    write_state(smp.to_dem(material), str(out / "sample"))


def cmd_sample(args, explicit):
    out = Path(args.out or f"out/dem_sample_{args.preset}")
    out.mkdir(parents=True, exist_ok=True)
    material = Material()
    smp = get_sample(out, args.preset, args.seed, explicit)
    export_sample(smp, out, material)
    info = {k: v for k, v in smp.info.items()}
    (out / "sample.json").write_text(json.dumps({"settings": smp.settings, "info": info,
                                                 "material": material.to_dict(),
                                                 "code_version": code_version()}, indent=1))
    print(f"wrote {out}/sample.npz, sample.data (SI), sample_lj.data (unit mean diameter), "
          f"sample_particles.vtu, sample_bonds.vtu, sample.json")


def cmd_tables(args, explicit):
    from tqdm import tqdm

    from constitutive import damage
    from . import figures, tables
    from .waves import WaveSettings

    out = Path(args.out or f"out/dem_tables_{args.sample}")
    out.mkdir(parents=True, exist_ok=True)
    material = Material()
    ws = WaveSettings()
    smp = get_sample(out, args.sample, args.seed, explicit)
    rows = tables.paper_rows()
    t = time.perf_counter()
    with tqdm(total=len(rows), desc="wave runs", unit="run") as bar:
        res = tables.run_tables(smp, material, ws, workers=args.workers, progress=bar.update)
    wall = time.perf_counter() - t
    tables.write_tables_csv(res, out / "tables.csv")
    (out / "rows.json").write_text(json.dumps(res, indent=1, default=_jsonable))
    summary = make_summary(smp, material, ws, res, wall, args)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_jsonable))
    figures.fig3_sample(smp, out / "fig3_sample.png")
    figures.fig4_orientation(smp, out / "fig4_orientation.png")
    figures.fig_damage(smp, damage.case1(0.05, 0.40, 0.0), material.alpha, out / "fig5_case1_phi0.png",
                       "Case 1, beta0 = 0.05, beta1 = 0.40, phi = 0: intact bonds near vertical")
    figures.fig_damage(smp, damage.case1(0.05, 0.40, 90.0), material.alpha, out / "fig6_case1_phi90.png",
                       "Case 1, beta0 = 0.05, beta1 = 0.40, phi = 90: intact bonds near horizontal")
    ff = summary["form_factor"]["all"]
    # Fig. 7 is the paper's 1042 sample, Fig. 8 its 270 sample: the 270 run writes both names
    for name in ("fig7_form_factors",) + (("fig8_form_factors",) if smp.n == 270 else ()):
        figures.fig7_form_factors(res, out / f"{name}.png",
                                  f"Form factors, {smp.n} particles / {smp.n_bonds} bonds: mean {ff['mean']:.1f}, "
                                  f"std {ff['percent']:.2f} %")
    s = summary["form_factor"]
    print(f"42 wave runs in {wall:.1f} s; form factor mean {s['all']['mean']:.1f}, std {s['all']['percent']:.2f} % "
          f"(p {s['p']['percent']:.2f} %, s {s['s']['percent']:.2f} %); paper "
          + ("3477.9, 8.8 % (270 disks)" if smp.n == 270 else "3374.4, 7.24 % (1042 disks)"))
    print(f"wrote {out}/tables.csv, rows.json, summary.json, fig3..fig7 PNG")
    failed = [r["error"] for r in res if r.get("error")]
    if failed:
        raise UnstableRunError(f"{len(failed)} of {len(res)} rows failed (NaN in tables.csv): " + "; ".join(failed))


def cmd_study(args, explicit):
    """The form-factor spread and its theory comparison over several seeded samples."""
    from tqdm import tqdm

    from . import tables
    from .waves import WaveSettings
    try:
        seeds = [int(x) for x in args.seeds.split(",") if x.strip()]
    except ValueError:
        raise DEMInputError(f"--seeds: expected comma-separated integers, got {args.seeds!r}") from None
    out = Path(args.out or f"out/dem_study_{args.sample}")
    material, ws = Material(), WaveSettings()
    per_seed = []
    for seed in tqdm(seeds, desc="samples", unit="sample"):
        d = out / f"seed_{seed}"
        d.mkdir(parents=True, exist_ok=True)
        smp = get_sample(d, args.sample, seed, {"preset": True, "seed": True})
        res = tables.run_tables(smp, material, ws, workers=args.workers)
        tables.write_tables_csv(res, d / "tables.csv")
        ff = tables.form_factor_summary(res)
        cmp = tables.theory_comparison(smp, material, res)
        i = smp.info
        per_seed.append({"seed": seed, "bonds": i["bonds"], "coordination": i["coordination"],
                         "porosity": i["porosity"], "bin_std_percent": i["bin_std_percent"],
                         "fabric_a2": i["fabric_a2"], "fabric_a4": i["fabric_a4"],
                         "K_mean": ff["all"]["mean"], "K_percent": ff["all"]["percent"],
                         "K_p_percent": ff["p"]["percent"], "K_s_percent": ff["s"]["percent"],
                         **{f"std_percent_vs_{k}": v["std_percent"] for k, v in cmp.items()},
                         **{f"mean_ratio_vs_{k}": v["mean_ratio"] for k, v in cmp.items()}})
    keys = [k for k in per_seed[0] if k != "seed"]
    agg = {k: {"mean": float(np.mean([p[k] for p in per_seed])), "std": float(np.std([p[k] for p in per_seed]))}
           for k in keys}
    (out / "study.json").write_text(json.dumps({"per_seed": per_seed, "over_seeds": agg, "preset": args.sample,
                                                "seeds": seeds, "material": material.to_dict(),
                                                "wave_settings": ws.to_dict(),
                                                "sample_settings": SampleSettings.preset(args.sample).__dict__,
                                                "code_version": code_version()}, indent=1))
    print(f"{'seed':>5} {'bonds':>6} {'bin std %':>9} {'K mean':>8} {'K std %':>8} {'vs exact+fabric %':>17} "
          f"{'vs affine bonds %':>17} {'vs relaxed %':>12}")
    for p in per_seed:
        print(f"{p['seed']:>5} {p['bonds']:>6} {p['bin_std_percent']:>9.1f} {p['K_mean']:>8.1f} {p['K_percent']:>8.2f} "
              f"{p['std_percent_vs_eq8_exact_central_fabric']:>17.2f} {p['std_percent_vs_affine_bonds']:>17.2f} "
              f"{p['std_percent_vs_relaxed_bonds']:>12.2f}")
    print(f"over {len(seeds)} samples: K std {agg['K_percent']['mean']:.2f} +- {agg['K_percent']['std']:.2f} %; "
          f"wrote {out}/study.json")


def make_summary(smp, material, ws, res, wall, args):
    from . import tables
    iso = [r for r in res if r["table"] == 1 and r["phi_deg"] is None]
    ratios = {f"beta0={p['beta0']:.2f}": p["speed"] / s["speed"]
              for p, s in zip(iso[0::2], iso[1::2])}
    paper_ratios = {f"beta0={p['beta0']:.2f}": p["paper_speed_m_s"] / s["paper_speed_m_s"]
                    for p, s in zip(iso[0::2], iso[1::2])}
    paper = {"p": {"mean": 3345.49, "std": 195.22, "percent": 5.83},
             "s": {"mean": 3403.38, "std": 282.42, "percent": 8.30},
             "all": {"mean": 3374.43, "std": 244.49, "percent": 7.24}}
    return {
        "form_factor": tables.form_factor_summary(res),
        "paper_form_factor": paper,
        "paper_form_factor_270": {"all": {"mean": 3477.9, "percent": 8.8}},
        "form_factor_at_pick_fraction": {
            str(fr): tables.form_factor_summary(
                [dict(r, ff=float(r["speed_at_fraction"][fr] / np.sqrt(r["angular_integral"]))) for r in res],
                key="ff")["all"] for fr in (0.2, 0.35, 0.65)},
        "isotropic_cp_over_cs": ratios, "paper_isotropic_cp_over_cs": paper_ratios,
        "max_bonds_with_changed_beta": int(max(r["beta_changed"] for r in res)),
        "failed_rows": [r["error"] for r in res if r.get("error")],
        "theory_comparison": tables.theory_comparison(smp, material, res),
        "sample": {k: v for k, v in smp.info.items()},
        "sample_settings": smp.settings,
        "material": material.to_dict(),
        "wave_settings": ws.to_dict(),
        "seed": smp.settings.get("seed"),
        "workers": args.workers,
        "wave_runs_wall_s": wall,
        "code_version": code_version(),
    }


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(type(x))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m dem_validation", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("sample", help="build (or load) and export a sample")
    a.add_argument("--preset", type=int, choices=sorted(PRESETS), default=1042)
    a.add_argument("--out")
    a.add_argument("--seed", type=int, default=1)
    b = sub.add_parser("tables", help="regenerate Tables 1-2 and Figures 3-8")
    b.add_argument("--sample", type=int, choices=sorted(PRESETS), default=1042)
    b.add_argument("--out")
    b.add_argument("--seed", type=int, default=1)
    b.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    c = sub.add_parser("study", help="form-factor spread over several seeded samples")
    c.add_argument("--sample", type=int, choices=sorted(PRESETS), default=1042)
    c.add_argument("--seeds", default="1,2,3,4,5")
    c.add_argument("--out")
    c.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    args = ap.parse_args(argv)
    given = set(a.lstrip("-").split("=")[0] for a in (argv if argv is not None else sys.argv[1:]) if a.startswith("--"))
    explicit = {"preset": bool(given & {"preset", "sample"}), "seed": "seed" in given}
    if args.cmd != "sample":
        args.preset = args.sample
    try:
        {"sample": cmd_sample, "tables": cmd_tables, "study": cmd_study}[args.cmd](args, explicit)
    except (DEMInputError, UnstableRunError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
