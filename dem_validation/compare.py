"""The continuum against the DEM on identical damage patterns (docs/validation.md),
`python -m dem_validation compare`.

For every pattern and wave (vertical propagation, the paper's), on one saved sample:
    dem_m_s            the DEM's long-wave speed: the band's secant moduli by statics
                       (`longwave.long_wave_moduli`, docs/dem.md section 10), sqrt(C / rho)
    theory_paper_m_s   the paper's theory: Eq. 8 linear, isotropic fabric, c = K sqrt(I) with the
                       angular integral I (a1)/(a2) and ONE K fitted over all rows, as the paper did
    theory_sample_m_s  Eq. 8 informed by the sample, nothing fitted: its measured fabric, exact
                       Eq. 1, bond shear (`longwave.eq8_moduli`)
    law_m_s            the non-affine law (constitutive.nonaffine) with tensors measured on the
                       same sample at seeded random reference patterns (never a validation one)
    continuum_m_s      the continuum code: a meshed block with the same pattern in every element,
                       `[material] stiffness_model = "relaxed"` with the law's tensor file, driven
                       and picked by the shared protocol (continuum.picking)
    paper_m_s          the paper's measured speed where it has the row

Outputs in --out: compare.csv (those columns), summary.json (per method the mean absolute
relative error and the spread std(c_method / c_dem) in %, against the DEM; with several seeds
their means and 95 % confidence intervals and the paired differences between methods), the
law's tensor file of each sample, fig_compare.png (the paper's Figure 7 with every method:
predicted against measured speed).
"""
import csv
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from constitutive import damage, theory

from .errors import DEMInputError
from .longwave import (bulk_density, eq8_moduli, long_wave_moduli, measure_tensors, random_patterns, sample_reference,
                       vertical_speeds)
from .materials import Material
from .waves import WaveSettings

COLUMNS = ["pattern", "wave", "dem_m_s", "theory_paper_m_s", "theory_sample_m_s", "law_m_s", "continuum_m_s",
           "paper_m_s"]
METHODS = ("theory_paper", "theory_sample", "law", "continuum")
N_BINS = 36
MAX_PATTERNS = 200            # a patterns file: each pattern costs two continuum runs
MAX_PATTERN_BYTES = 1 << 20


@dataclass(frozen=True)
class Row:
    """One (pattern, wave) of the comparison; paper_m_s None where the paper has no row."""
    name: str
    pattern: object
    wave: str
    paper_m_s: float = None


# --- the patterns ---------------------------------------------------------------------------

def paper_patterns():
    """The 42 rows of the paper's Tables 1-2 (21 patterns, p and s)."""
    from .tables import paper_rows, row_pattern
    return [Row(row_pattern(r).name, row_pattern(r), r["wave"], r["paper_speed_m_s"]) for r in paper_rows()]


def file_patterns(path, alpha):
    """A TOML file of [[pattern]] tables, each a `name` plus the keys of a case's damage table
    (docs/continuum.md); every pattern gives a p and an s row.  DEMInputError naming the file,
    the table and the key for anything wrong."""
    from continuum.case import NAME_PATTERN, CaseError, check_damage, read_case_text
    path = Path(path)
    try:
        raw = tomllib.loads(read_case_text(path))
    except CaseError as exc:
        raise DEMInputError(str(exc).replace("case file", "patterns file")) from None
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise DEMInputError(f"{path}: not valid TOML: {exc}") from None
    extra = sorted(set(raw) - {"pattern"})
    if extra:
        raise DEMInputError(f"{path}: unknown top-level key(s) {extra}; expected only [[pattern]] tables")
    pats = raw.get("pattern")
    if not isinstance(pats, list) or not pats or not all(isinstance(p, dict) for p in pats):
        raise DEMInputError(f"{path}: expected one or more [[pattern]] tables (name plus damage keys)")
    if len(pats) > MAX_PATTERNS:
        raise DEMInputError(f"{path}: {len(pats)} patterns; at most {MAX_PATTERNS}")
    rows, names = [], set()
    for k, p in enumerate(pats):
        where = f"pattern[{k}]"
        p = dict(p)
        name = p.pop("name", None)
        if not isinstance(name, str) or not re.fullmatch(NAME_PATTERN, name):
            raise DEMInputError(f"{path}: [{where}] key 'name': expected a name of letters, digits, _ . - "
                                f"(at most 64), got {name!r}")
        if name in names:
            raise DEMInputError(f"{path}: [{where}] key 'name': {name!r} given twice")
        names.add(name)
        try:
            spec = check_damage(p, where, str(path), alpha)
        except CaseError as exc:
            raise DEMInputError(str(exc)) from None
        pat = damage.from_spec(spec)
        rows += [Row(name, pat, w) for w in ("p", "s")]
    return rows


EXAMPLE_FILE = Path(__file__).with_name("beyond_paper.toml")


def example_patterns(seed=7, n_modes=3, amplitude=0.08, beta_mean=0.2):
    """The text of the shipped patterns file `beyond_paper.toml`: three patterns the paper has
    not, for `--patterns`: a smooth random beta(theta) (a Fourier series of n_modes harmonics in
    2 theta with seeded amplitudes and phases about beta_mean, tabulated every 5 degrees), a
    two-cone pattern (cracks in two cones about +-45 degrees) and case 2 turned by 30 degrees."""
    rng = np.random.default_rng(seed)
    th = np.arange(-90.0, 90.1, 5.0)
    beta = np.full(th.shape, beta_mean)
    for m in range(1, n_modes + 1):
        beta += rng.uniform(0.0, amplitude) / m * np.cos(2 * m * np.deg2rad(th) - rng.uniform(0.0, 2 * np.pi))
    beta = np.clip(beta, 0.0, 0.45)
    fmt = lambda v: "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return (f"# Damage patterns beyond the paper's tables, for python -m dem_validation compare --patterns FILE.\n"
            f"# Written by dem_validation.compare.example_patterns(seed={seed}); each [[pattern]] is a name plus\n"
            f"# the keys of a case's damage table (docs/continuum.md).\n\n"
            f"[[pattern]]\nname = \"smooth_random_{seed}\"\nkind = \"tabulated\"\ntheta_deg = {fmt(th)}\n"
            f"beta = {fmt(np.round(beta, 4))}\n\n"
            "[[pattern]]\nname = \"two_cone\"\nkind = \"tabulated\"\n"
            "theta_deg = [-90, -65, -60, -30, -25, 25, 30, 60, 65, 90]\n"
            "beta = [0.05, 0.05, 0.4, 0.4, 0.05, 0.05, 0.4, 0.4, 0.05, 0.05]\n\n"
            "[[pattern]]\nname = \"case2_turned_30\"\nkind = \"rotated\"\npsi_deg = 30.0\n"
            "of = { kind = \"case2\", beta0 = 0.05, beta1 = 0.4, phi_deg = 45.0 }\n")


def load_patterns(text, alpha):
    """--patterns: "paper" or a patterns file."""
    return paper_patterns() if text == "paper" else file_patterns(text, alpha)


# --- the methods ----------------------------------------------------------------------------

def law_tensors(smp, material, out, refs, ref_seed, ws=WaveSettings()):
    """The non-affine law's tensors of `smp`: loaded from out/nonaffine_tensors.npz if it was
    measured on the same sample with the same references, else measured (band secant reading,
    `refs` random patterns of seed ref_seed) and saved there."""
    from constitutive.nonaffine import NonAffineFileError, load_tensors, save_tensors
    path = out / "nonaffine_tensors.npz"
    want = {"refs": refs, "ref_seed": ref_seed, "bonds": int(smp.n_bonds), "particles": int(smp.n),
            "sample_seed": smp.settings.get("seed")}
    if path.exists():
        try:
            t = load_tensors(path)
            if t.info.get("compare") == want and t.info.get("reading") == "secant":
                return t, path
        except NonAffineFileError:
            pass
    t = measure_tensors(smp, material, random_patterns(ref_seed, refs, N_BINS, material.alpha), N_BINS,
                        ws=ws, reading="secant")
    t.info["compare"] = want
    save_tensors(path, t)
    return t, path


def paper_theory(rows, dem, alpha):
    """The paper's theory for every row: K sqrt(I) with I the isotropic angular integral (a1)
    or (a2) of the row's pattern and wave and K = mean(c_dem / sqrt(I)) over all rows (one K for
    p and s, as the paper fitted its form factor).  Returns (speeds, K)."""
    root = np.array([math.sqrt(theory.angular_integral(r.pattern, r.wave, alpha)) for r in rows])
    K = float(np.mean(np.asarray(dem) / root))
    return K * root, K


def static_rows(smp, material, rows, tensors, ws=WaveSettings()):
    """DEM long-wave, sample-informed Eq. 8 and law speeds of every row (dicts, no continuum)."""
    rho = bulk_density(smp, material)
    cache = {}
    out = []
    for r in rows:
        if r.name not in cache:
            ref = sample_reference(smp, material, r.pattern, ws)
            beta_bins = r.pattern.bins(N_BINS)[1]
            cache[r.name] = {"dem": long_wave_moduli(ref)[0], "theory_sample": eq8_moduli(smp, material, r.pattern, N_BINS),
                             "law": tensors.moduli(beta_bins)}
        w = 0 if r.wave == "p" else 1
        C = cache[r.name]
        out.append({"pattern": r.name, "wave": r.wave, "paper_m_s": r.paper_m_s, "law_moduli": C["law"],
                    **{f"{k}_m_s": vertical_speeds(C[k], rho)[w] for k in ("dem", "theory_sample", "law")}})
    paper, K = paper_theory(rows, [o["dem_m_s"] for o in out], material.alpha)
    for o, c in zip(out, paper):
        o["theory_paper_m_s"] = float(c)
    return out, K, rho


# --- the continuum column -------------------------------------------------------------------

def continuum_case(smp, material, rho, pattern_spec, wave, law_speed, tensor_file, height_m=0.5, n_cells=200):
    """A plane-wave block (docs/continuum.md; the shipped plane_wave_p/s cases' protocol): the
    pattern in every element, the relaxed law from `tensor_file`, the sample's bulk density;
    the pulse spans about 30 elements and the run lasts until the wave has crossed the block."""
    from .sample import continuum_material
    h = height_m / n_cells
    duration = 30.0 * h / law_speed
    return {
        "case": {"name": f"compare_{wave}", "description": "dem_validation compare: one pattern, one wave"},
        "mesh": {"kind": "rectangle", "x_max": 4 * h, "y_max": height_m, "nx": 4, "ny": n_cells},
        "sets": {"bottom": {"y_max": 0.0}, "top": {"y_min": height_m}},
        "material": {**continuum_material(smp, material, rho, N_BINS), "damage": pattern_spec, "griffith": "off",
                     "stiffness_model": "relaxed", "relaxed_tensors": str(tensor_file)},
        "solver": {"t_end": 1.05 * height_m / law_speed + duration, "b1": 0.0, "b2": 0.0, "periodic": True},
        "bc": [{"set": "bottom", "type": "velocity", "component": "y" if wave == "p" else "x",
                "function": {"kind": "pulse", "value": -0.01, "duration": duration, "rise": 0.34 * duration}},
               {"set": "bottom", "type": "fixed", "component": "x" if wave == "p" else "y"},
               {"set": "top", "type": "nonreflecting"}],
        "output": {"every": 1.0, "history_every": h / law_speed / 4},
        "wave": {"type": wave, "n_slabs": 40, "fraction": 0.5, "interior": [0.2, 0.8], "direction_deg": 90.0},
    }


def continuum_speed(raw, base_dir, out_dir):
    """Run one comparison block and return its picked speed (m/s)."""
    from continuum import case as case_mod
    from continuum import runner
    c = case_mod.from_dict(raw, base_dir=str(base_dir), name=f"{base_dir}/{raw['case']['name']}.toml")
    summary = runner.run(c, out_dir=str(out_dir), progress=False)
    return float(summary["measured_speed_m_s"])


def _continuum_job(job):
    raw, base_dir, out_dir = job
    return continuum_speed(raw, base_dir, out_dir)


def continuum_column(smp, material, rows, static, rho, tensor_file, out, workers=1, executor="local"):
    """The continuum's picked speed of every row (each an independent run in out/continuum/)."""
    from continuum.sweep import executor as make_executor
    jobs = []
    for k, (r, s) in enumerate(zip(rows, static)):
        raw = continuum_case(smp, material, rho, r.pattern.spec, r.wave, s["law_m_s"], tensor_file.name)
        jobs.append((raw, str(tensor_file.parent), str(out / "continuum" / f"row_{k:03d}_{r.wave}")))
    if workers <= 1:
        return [_continuum_job(j) for j in jobs]
    with make_executor(executor, workers) as ex:
        return list(ex.map(_continuum_job, jobs))


# --- the summary ----------------------------------------------------------------------------

def method_errors(rows):
    """Per method: mean |c / c_dem - 1| and std(c / c_dem) (both %), mean ratio, rows."""
    out = {}
    for m in METHODS:
        v = np.array([r[f"{m}_m_s"] / r["dem_m_s"] for r in rows if r.get(f"{m}_m_s") is not None])
        if v.size:
            out[m] = {"mean_abs_rel_err_pct": float(100 * np.mean(np.abs(v - 1))),
                      "spread_pct": float(100 * np.std(v)), "mean_ratio": float(v.mean()),
                      "max_abs_rel_err_pct": float(100 * np.max(np.abs(v - 1))), "rows": int(v.size)}
    return out


def confidence(values):
    """Mean and half-width of the 95 % confidence interval (Student t) of a list of figures."""
    v = np.asarray(values, dtype=np.float64)
    if v.size < 2:
        return {"mean": float(v.mean()), "ci95": None, "n": int(v.size)}
    from scipy.stats import t as student_t
    t = float(student_t.ppf(0.975, v.size - 1))
    return {"mean": float(v.mean()), "ci95": float(t * v.std(ddof=1) / math.sqrt(v.size)), "n": int(v.size)}


def ensemble(per_seed):
    """Over the samples: each method's figures with 95 % intervals, and the paired difference
    of every two methods (method a minus method b, per seed) with its interval: a difference
    whose interval excludes 0 is larger than the sample-to-sample noise."""
    out = {"methods": {}, "differences": {}}
    methods = [m for m in METHODS if all(m in s["errors"] for s in per_seed)]
    for m in methods:
        out["methods"][m] = {k: confidence([s["errors"][m][k] for s in per_seed])
                             for k in ("mean_abs_rel_err_pct", "spread_pct")}
    for i, a in enumerate(methods):
        for b in methods[i + 1:]:
            out["differences"][f"{a}-{b}"] = {
                k: confidence([s["errors"][a][k] - s["errors"][b][k] for s in per_seed])
                for k in ("mean_abs_rel_err_pct", "spread_pct")}
    return out


def write_csv(rows, path):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([r["pattern"], r["wave"]] + [("" if r.get(c) is None else f"{r[c]:.3f}") for c in COLUMNS[2:]])


def figure(rows, path, title):
    """The paper's Figure 7 with every method: each method's speed against the DEM's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.0, 5.5))
    dem = np.array([r["dem_m_s"] for r in rows])
    marks = {"theory_paper": ("s", "paper's theory (Eq. 8, one K fitted)"),
             "theory_sample": ("^", "Eq. 8, sample fabric, exact Eq. 1, shear"),
             "law": ("o", "non-affine law"), "continuum": ("x", "continuum (runs the law)"),
             "paper": ("+", "the paper's DEM speed (its own sample), for scale")}
    for m, (mk, label) in marks.items():
        y = [r.get(f"{m}_m_s") for r in rows]
        ok = [i for i, v in enumerate(y) if v is not None]
        if ok:
            ax.plot(dem[ok], np.array([y[i] for i in ok]), mk, ms=5, mfc="none" if mk in "s^o" else None, label=label)
    lo, hi = 0.9 * dem.min(), 1.1 * dem.max()
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("DEM long-wave speed (m/s)")
    ax.set_ylabel("predicted speed (m/s)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def compare_sample(smp, material, rows, out, refs, ref_seed, continuum=True, workers=1, executor="local",
                   progress=print):
    """The comparison on one sample: the rows (dicts with every column), the errors, K."""
    import time
    t0 = time.perf_counter()
    tensors, tfile = law_tensors(smp, material, out, refs, ref_seed)
    t1 = time.perf_counter()
    static, K, rho = static_rows(smp, material, rows, tensors)
    t2 = time.perf_counter()
    progress(f"  law tensors ({refs} references) {t1 - t0:.1f} s; statics of {len({r.name for r in rows})} "
             f"patterns {t2 - t1:.1f} s")
    if continuum:
        speeds = continuum_column(smp, material, rows, static, rho, tfile, out, workers, executor)
        for s, c in zip(static, speeds):
            s["continuum_m_s"] = c
        progress(f"  {len(rows)} continuum runs {time.perf_counter() - t2:.1f} s")
    for s in static:
        s.pop("law_moduli")
    law_vs = [s["continuum_m_s"] / s["law_m_s"] - 1 for s in static] if continuum else []
    return {"rows": static, "errors": method_errors(static), "K_fitted_m_s": K, "rho_bulk": rho,
            "tensor_file": str(tfile), "continuum_vs_law_max_abs_pct": (float(100 * np.max(np.abs(law_vs)))
                                                                        if law_vs else None),
            "wall_s": {"tensors": t1 - t0, "statics": t2 - t1, "total": time.perf_counter() - t0}}


# --- the command ----------------------------------------------------------------------------

MAX_REFS = 4096


def sample_choice(text):
    """--sample: a preset (1042 | 270) or a saved sample file (.npz)."""
    return int(text) if text.strip() in ("1042", "270") else text


def samples_to_compare(args, explicit):
    """(label, sample, its output folder) for --sample FILE, or one per --seeds of a preset."""
    from .__main__ import get_sample, prepare_out
    from .sample import Sample
    if not isinstance(args.sample, int):
        if explicit.get("seeds"):
            raise DEMInputError(f"--seeds: a sample file ({args.sample}) is one sample; give --seeds with a preset "
                                "(1042 or 270) for an ensemble")
        p = Path(args.sample)
        if not p.is_file():
            raise DEMInputError(f"--sample {args.sample}: expected 1042, 270 or an existing sample file (.npz)")
        yield p.stem, Sample.load(p), prepare_out(str(args.out / f"sample_{p.stem}"))
        return
    for seed in args.seeds:
        d = prepare_out(str(args.out / f"seed_{seed}"))
        yield f"seed {seed}", get_sample(d / "sample.npz", args.sample, seed, {"preset": True, "seed": True}), d


def cmd_compare(args, explicit):
    """python -m dem_validation compare: see the module docstring."""
    import time

    from . import code_version
    from .__main__ import _atomic, _write_json
    material = Material()
    rows = load_patterns(args.patterns, material.alpha)
    t0 = time.perf_counter()
    per_seed = []
    for label, smp, d in samples_to_compare(args, explicit):
        print(f"{label}: {smp.n} particles, {smp.n_bonds} bonds")
        res = compare_sample(smp, material, rows, d, args.refs, args.ref_seed, continuum=not args.no_continuum,
                             workers=args.workers, executor=args.executor)
        res.update(label=label, seed=smp.settings.get("seed"), particles=int(smp.n), bonds=int(smp.n_bonds))
        _atomic(d / "compare.csv", lambda p: write_csv(res["rows"], p))
        per_seed.append(res)
        for m, e in res["errors"].items():
            print(f"  {m:<14} mean |err| {e['mean_abs_rel_err_pct']:6.2f} %  spread {e['spread_pct']:6.2f} %  "
                  f"(mean ratio {e['mean_ratio']:.3f})")
        if res["continuum_vs_law_max_abs_pct"] is not None:
            print(f"  continuum vs the law it runs: largest |difference| {res['continuum_vs_law_max_abs_pct']:.2f} %")
    first = per_seed[0]
    _atomic(args.out / "compare.csv", lambda p: write_csv(first["rows"], p))
    summary = {m: {k: e[k] for k in ("mean_abs_rel_err_pct", "spread_pct", "mean_ratio", "max_abs_rel_err_pct")}
               for m, e in first["errors"].items()}
    ens = ensemble(per_seed) if len(per_seed) > 1 else None
    out = {**summary, "reference": "dem long-wave (band secant moduli by statics)", "sample": first["label"],
           "patterns": args.patterns, "rows": len(rows), "refs": args.refs, "ref_seed": args.ref_seed,
           "K_fitted_m_s": first["K_fitted_m_s"], "continuum_vs_law_max_abs_pct": first["continuum_vs_law_max_abs_pct"],
           "per_sample": [{k: v for k, v in s.items() if k != "rows"} for s in per_seed], "ensemble": ens,
           "material": material.to_dict(), "wall_s": time.perf_counter() - t0, "code_version": code_version()}
    _write_json(args.out / "summary.json", out)
    _atomic(args.out / "fig_compare.png",
            lambda p: figure(first["rows"], p, f"{first['label']}: {first['particles']} disks, {first['bonds']} bonds; "
                                               f"{len(rows)} rows, {args.patterns}"))
    if ens:
        print(f"over {len(per_seed)} samples (95 % intervals):")
        for m, e in ens["methods"].items():
            a, b = e["mean_abs_rel_err_pct"], e["spread_pct"]
            print(f"  {m:<14} mean |err| {a['mean']:6.2f} +- {a['ci95']:.2f} %  spread {b['mean']:6.2f} +- {b['ci95']:.2f} %")
    print(f"wrote {args.out}/compare.csv, summary.json, fig_compare.png ({time.perf_counter() - t0:.0f} s)")


def add_parser(sub, seed_list, workers, executor, out):
    c = sub.add_parser("compare", help="the continuum, the law and the theories against the DEM, row by row")
    c.add_argument("--sample", type=sample_choice, default=1042, metavar="1042|270|FILE",
                   help="a preset (built or reloaded per seed in DIR/seed_N) or a saved sample file")
    c.add_argument("--patterns", default="paper", metavar="paper|FILE",
                   help="the paper's 42 rows, or a TOML file of [[pattern]] tables (name + damage keys)")
    c.add_argument("--seeds", type=seed_list, default=[1], metavar="LIST",
                   help="comma-separated sample seeds of the preset (several: an ensemble with 95 %% intervals)")
    c.add_argument("--refs", type=bounded_refs, default=256, metavar="N",
                   help=f"random reference patterns the law's tensors are measured at, 1..{MAX_REFS} (default 256)")
    c.add_argument("--ref-seed", type=int, default=11, metavar="N", help="seed of the reference patterns (default 11)")
    c.add_argument("--no-continuum", action="store_true", help="skip the continuum runs")
    c.add_argument("--out", **out)
    c.add_argument("--workers", **workers)
    c.add_argument("--executor", **executor)
    return c


def bounded_refs(text):
    from constitutive.cli import bounded_int
    return bounded_int(1, MAX_REFS)(text)
