"""Command line: build/export a sample, or regenerate the paper's Tables 1-2 and Figures 3-8.

    python -m dem_validation sample [--preset 1042|270] [--out DIR] [--seed N]
    python -m dem_validation tables [--sample 1042|270] [--out DIR] [--seed N] [--workers N] [--executor local|mpi]
    python -m dem_validation study [--sample 1042|270] [--seeds 1,2,3] [--out DIR] [--workers N] [--executor local|mpi]
    python -m dem_validation compare [--sample 1042|270|FILE] [--patterns paper|FILE] [--seeds 1,2,3] [--refs N]
                                     [--no-continuum] [--out DIR] [--workers N] [--executor local|mpi]
    python -m dem_validation fracture --test tension|compression|brazilian|spall [--rate R] [--seed N]
                                      [--preset 1042|270] [--solvers dem,continuum] [--out DIR]
                                      (dem_validation/fracture_compare.py, docs/fracture.md)

`tables` loads DIR/sample.npz if present (its preset and seed must match the options given),
otherwise builds the sample and saves it there; then runs the 42 rows and writes tables.csv,
rows.json, summary.json and Figures 3-8 (PNG) into DIR.  Figs. 3-7 are the chosen sample's;
Fig. 8 is the paper's 270-disk experiment, so a 1042 run also builds (or loads)
DIR/sample_270.npz with the same seed and runs its 42 rows (tables_270.csv).

Exit status: 0 done; 2 a bad option or sample file (one line naming the option or file and
what was expected, nothing written); 3 a run went unstable (everything else is written; the
unstable run's particle/bond state is kept in DIR/unstable_row_K.npz, named in the message).
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from constitutive.cli import OneLineParser, bounded_int, shown
from continuum.sweep import EXECUTORS

from . import code_version
from .errors import DEMInputError, UnstableRunError
from .materials import Material
from .sample import PRESETS, Sample, SampleSettings, build_sample

MAX_SEED = 2 ** 63 - 1
MAX_SEEDS = 100        # a 1042 sample settles in ~10 s: 100 seeds are already ~20 minutes
MAX_WORKERS = os.cpu_count() or 1   # the runs are CPU-bound: more processes than cores only wait


def seed_list(text):
    """argparse type of --seeds: comma-separated distinct integers 0..MAX_SEED, at most MAX_SEEDS."""
    expected = (f"expected comma-separated distinct integers from 0 to {MAX_SEED}, "
                f"at most {MAX_SEEDS} of them, got {shown(text)}")
    items = text.split(",")
    if len(items) > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"{expected}: {len(items)} items")
    try:
        seeds = [int(x) for x in items]
    except ValueError:
        raise argparse.ArgumentTypeError(expected) from None
    if min(seeds) < 0 or max(seeds) > MAX_SEED or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(expected)
    return seeds


def prepare_out(text):
    """The --out directory: created if needed and checked writable, else DEMInputError (and
    any directory created here is removed again)."""
    if not text.strip():
        raise DEMInputError(f"--out: expected a directory path, got {text!r}")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise DEMInputError(f"--out {out}: expected a directory, but it is a file")
    created = [p for p in (out, *out.parents) if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        for p in created:
            try:
                p.rmdir()
            except OSError:
                pass
        raise DEMInputError(f"--out {out}: expected a writable directory ({exc.strerror or exc})") from None
    return out


def _atomic(path, write):
    """write(tmp) to a hidden name with the same suffix, then rename: never half-written."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.part{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _settle_progress():
    from tqdm import tqdm
    bar = tqdm(desc="settling", unit="step", leave=False, mininterval=1.0)

    def cb(steps, ke, fr):
        bar.n = steps
        bar.set_postfix(ke=f"{ke:.1e}", force=f"{fr:.1e}", refresh=False)
        bar.update(0)
    return bar, cb


def get_sample(path: Path, preset, seed, explicit):
    """Load the sample file `path` (checking it matches the options given) or build and save it."""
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
    _atomic(path, smp.save)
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


def _write_json(path, obj):
    _atomic(path, lambda p: p.write_text(json.dumps(obj, indent=1, default=_jsonable)))


def cmd_sample(args, explicit):
    out = args.out
    material = Material()
    smp = get_sample(out / "sample.npz", args.preset, args.seed, explicit)
    export_sample(smp, out, material)
    _write_json(out / "sample.json", {"settings": smp.settings, "info": dict(smp.info),
                                      "material": material.to_dict(), "code_version": code_version()})
    print(f"wrote {out}/sample.npz, sample.data (SI), sample_lj.data (unit mean diameter), "
          f"sample_particles.vtu, sample_bonds.vtu, sample.json")


def _run_rows(smp, material, ws, args, prefix, desc):
    from tqdm import tqdm

    from . import tables
    with tqdm(total=len(tables.paper_rows()), desc=desc, unit="run") as bar:
        return tables.run_tables(smp, material, ws, workers=args.workers, progress=bar.update,
                                 state_prefix=str(args.out / prefix), executor=args.executor)


def cmd_tables(args, explicit):
    from constitutive import damage
    from . import figures, tables
    from .waves import WaveSettings

    out = args.out
    material = Material()
    ws = WaveSettings()
    smp = get_sample(out / "sample.npz", args.sample, args.seed, explicit)
    t = time.perf_counter()
    res = _run_rows(smp, material, ws, args, "unstable_row_", "wave runs")
    wall = time.perf_counter() - t
    _atomic(out / "tables.csv", lambda p: tables.write_tables_csv(res, p))
    _write_json(out / "rows.json", res)
    if smp.settings.get("n") == 270:
        smp270, res270 = smp, res
    else:   # Fig. 8 is the paper's 270-disk sample: the same experiment on the 270 preset
        smp270 = get_sample(out / "sample_270.npz", 270, smp.settings.get("seed", args.seed),
                            {"preset": True, "seed": True})
        res270 = _run_rows(smp270, material, ws, args, "unstable_270_row_", "wave runs, 270 disks")
        _atomic(out / "tables_270.csv", lambda p: tables.write_tables_csv(res270, p))
    summary = make_summary(smp, material, ws, res, wall, args)
    summary["sample_270"] = {"particles": smp270.n, "bonds": smp270.n_bonds, "seed": smp270.settings.get("seed"),
                             "form_factor": tables.form_factor_summary(res270)}
    _write_json(out / "summary.json", summary)
    figs = [(figures.fig3_sample, (smp,), "fig3_sample"),
            (figures.fig4_orientation, (smp,), "fig4_orientation"),
            (figures.fig_damage, (smp, damage.case1(0.05, 0.40, 0.0), material.alpha), "fig5_case1_phi0",
             "Case 1, beta0 = 0.05, beta1 = 0.40, phi = 0: intact bonds near vertical"),
            (figures.fig_damage, (smp, damage.case1(0.05, 0.40, 90.0), material.alpha), "fig6_case1_phi90",
             "Case 1, beta0 = 0.05, beta1 = 0.40, phi = 90: intact bonds near horizontal"),
            (figures.fig7_form_factors, (res,), "fig7_form_factors", _ff_title(smp, res)),
            (figures.fig8_form_factors, (res270,), "fig8_form_factors", _ff_title(smp270, res270),
             tables.PAPER_FORM_FACTOR[270]["all"])]
    for fn, lead, name, *rest in figs:
        _atomic(out / f"{name}.png", lambda p: fn(*lead, p, *rest))
    s, s270 = summary["form_factor"], summary["sample_270"]["form_factor"]["all"]
    key = 270 if smp270 is smp else 1042
    paper, p270 = tables.PAPER_FORM_FACTOR[key]["all"], tables.PAPER_FORM_FACTOR[270]["all"]
    print(f"42 wave runs in {wall:.1f} s; form factor mean {s['all']['mean']:.1f}, std {s['all']['percent']:.2f} % "
          f"(p {s['p']['percent']:.2f} %, s {s['s']['percent']:.2f} %); paper {paper['mean']:.1f}, "
          f"{paper['percent']:.2f} % ({key} disks)")
    print(f"Fig. 8, {smp270.n} disks: form factor mean {s270['mean']:.1f}, std {s270['percent']:.2f} %; paper "
          f"{p270['mean']:.1f}, {p270['percent']:.1f} %")
    print(f"wrote {out}/tables.csv, rows.json, summary.json, fig3..fig8 PNG")
    failed = [r["error"] for r in res + (res270 if res270 is not res else []) if r.get("error")]
    if failed:
        raise UnstableRunError(f"{len(failed)} rows failed (NaN in the tables): " + "; ".join(failed))


def _ff_title(smp, res):
    from .tables import form_factor_summary
    ff = form_factor_summary(res)["all"]
    return (f"Form factors, {smp.n} particles / {smp.n_bonds} bonds: mean {ff['mean']:.1f} m/s, "
            f"std {ff['percent']:.2f} %")


def cmd_study(args, explicit):
    """The form-factor spread and its theory comparison over several seeded samples."""
    from tqdm import tqdm

    from . import tables
    from .waves import WaveSettings
    seeds, out = args.seeds, args.out
    material, ws = Material(), WaveSettings()
    per_seed, failed = [], []
    for seed in tqdm(seeds, desc="samples", unit="sample"):
        d = prepare_out(str(out / f"seed_{seed}"))
        smp = get_sample(d / "sample.npz", args.sample, seed, {"preset": True, "seed": True})
        res = tables.run_tables(smp, material, ws, workers=args.workers, state_prefix=str(d / "unstable_row_"),
                                executor=args.executor)
        failed += [f"seed {seed}: {r['error']}" for r in res if r.get("error")]
        _atomic(d / "tables.csv", lambda p: tables.write_tables_csv(res, p))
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
    _write_json(out / "study.json", {"per_seed": per_seed, "over_seeds": agg, "preset": args.sample,
                                     "seeds": seeds, "material": material.to_dict(), "wave_settings": ws.to_dict(),
                                     "sample_settings": SampleSettings.preset(args.sample).__dict__,
                                     "code_version": code_version()})
    print(f"{'seed':>5} {'bonds':>6} {'bin std %':>9} {'K mean':>8} {'K std %':>8} {'vs exact+fabric %':>17} "
          f"{'vs affine bonds %':>17} {'vs relaxed %':>12}")
    for p in per_seed:
        print(f"{p['seed']:>5} {p['bonds']:>6} {p['bin_std_percent']:>9.1f} {p['K_mean']:>8.1f} {p['K_percent']:>8.2f} "
              f"{p['std_percent_vs_eq8_exact_central_fabric']:>17.2f} {p['std_percent_vs_affine_bonds']:>17.2f} "
              f"{p['std_percent_vs_relaxed_bonds']:>12.2f}")
    print(f"over {len(seeds)} samples: K std {agg['K_percent']['mean']:.2f} +- {agg['K_percent']['std']:.2f} %; "
          f"wrote {out}/study.json")
    if failed:
        raise UnstableRunError(f"{len(failed)} rows failed (NaN in the tables): " + "; ".join(failed))


def make_summary(smp, material, ws, res, wall, args):
    from . import tables
    iso = [r for r in res if r["table"] == 1 and r["phi_deg"] is None]
    ratios = {f"beta0={p['beta0']:.2f}": p["speed"] / s["speed"]
              for p, s in zip(iso[0::2], iso[1::2])}
    paper_ratios = {f"beta0={p['beta0']:.2f}": p["paper_speed_m_s"] / s["paper_speed_m_s"]
                    for p, s in zip(iso[0::2], iso[1::2])}
    return {
        "form_factor": tables.form_factor_summary(res),
        "paper_form_factor": tables.PAPER_FORM_FACTOR[1042],
        "paper_form_factor_270": tables.PAPER_FORM_FACTOR[270],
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


def _check_executor(kind):
    from continuum.case import CaseError
    from continuum.sweep import check_executor
    try:
        check_executor(kind)
    except CaseError as exc:
        raise DEMInputError(str(exc)) from None


def build_parser():
    ap = OneLineParser(prog="python -m dem_validation", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    seed = dict(type=bounded_int(0, MAX_SEED), default=1, metavar="N", help="sample seed (default 1)")
    workers = dict(type=bounded_int(1, MAX_WORKERS, lambda v: f"this machine has {MAX_WORKERS} cores"),
                   default=min(2, MAX_WORKERS), metavar="N", help=f"processes for the 42 wave runs, 1..{MAX_WORKERS} (this machine's cores)")
    out = dict(metavar="DIR", help="output directory (created; must be writable)")
    executor = dict(choices=EXECUTORS, default="local",
                    help="where the rows run: local (forked processes) | mpi (mpi4py.futures workers)")
    a = sub.add_parser("sample", help="build (or load) and export a sample")
    a.add_argument("--preset", type=int, choices=sorted(PRESETS), default=1042)
    a.add_argument("--out", **out)
    a.add_argument("--seed", **seed)
    b = sub.add_parser("tables", help="regenerate Tables 1-2 and Figures 3-8")
    b.add_argument("--sample", type=int, choices=sorted(PRESETS), default=1042)
    b.add_argument("--out", **out)
    b.add_argument("--seed", **seed)
    b.add_argument("--workers", **workers)
    b.add_argument("--executor", **executor)
    c = sub.add_parser("study", help="form-factor spread over several seeded samples")
    c.add_argument("--sample", type=int, choices=sorted(PRESETS), default=1042)
    c.add_argument("--seeds", type=seed_list, default=[1, 2, 3, 4, 5], metavar="LIST",
                   help=f"comma-separated distinct seeds, at most {MAX_SEEDS} (default 1,2,3,4,5)")
    c.add_argument("--out", **out)
    c.add_argument("--workers", **workers)
    c.add_argument("--executor", **executor)
    from .compare import add_parser
    add_parser(sub, seed_list, workers, executor, out)
    # listed for --help; its options are parsed by fracture_compare (main routes to it)
    sub.add_parser("fracture", help="a fracture test in the DEM and the continuum, compared "
                                    "(python -m dem_validation fracture --help)", add_help=False)
    return ap


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["fracture"]:
        from .fracture_compare import main as fracture_main
        return fracture_main(argv[1:])
    args = build_parser().parse_args(argv)      # a bad option: one line, exit 2
    given = set(a.lstrip("-").split("=")[0] for a in argv if a.startswith("--"))
    explicit = {"preset": bool(given & {"preset", "sample"}), "seed": "seed" in given, "seeds": "seeds" in given}
    if args.cmd != "sample":
        args.preset = args.sample
    default_out = {"sample": f"out/dem_sample_{args.preset}", "tables": f"out/dem_tables_{args.preset}",
                   "study": f"out/dem_study_{args.preset}", "compare": f"out/dem_compare_{args.preset if isinstance(args.preset, int) else Path(args.preset).stem}"}[args.cmd]
    try:
        if args.cmd != "sample":
            _check_executor(args.executor)
        args.out = prepare_out(default_out if args.out is None else args.out)
        from .compare import cmd_compare
        {"sample": cmd_sample, "tables": cmd_tables, "study": cmd_study, "compare": cmd_compare}[args.cmd](args, explicit)
    except DEMInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except UnstableRunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
