"""The long-wave study (docs/dem.md section 10), `python -m dem_validation.longwave`: tall
samples built with the sample tools, the long-wave reference of three damage patterns, wave
speeds against it as the pulse lengthens and the sample grows, and the non-affine law measured
on a sample and validated on held-out patterns (the paper's 42 rows and other named ones)
against Eq. 8, the affine bond sum and the relaxed moduli.
"""
import math
from dataclasses import replace

import numpy as np

from constitutive import damage

from .longwave import (affine_tensors, bulk_density, eq8_moduli, lattice_sample, long_wave_moduli, measure_tensors,
                       pulse_study, random_patterns, sample_reference, static_speeds, vertical_speeds)
from .materials import Material
from .sample import sample_window
from .waves import WaveSettings


# --- the non-affine law against the relaxed moduli on held-out patterns -----------------------------

def held_out_patterns():
    """The validation set: the 21 damage patterns of the paper's 42 rows (p and s each) and
    named patterns none of the calibration draws is: case 1 and case 2 turned by 30 and 45
    degrees, and isotropic beta0 = 0.4."""
    from .tables import paper_rows, row_pattern
    rows = [(row_pattern(r), r["wave"]) for r in paper_rows()]
    named = [damage.case1(0.05, 0.4, 0.0).rotated(30.0), damage.case1(0.05, 0.4, 0.0).rotated(45.0),
             damage.case2(0.05, 0.4, 45.0).rotated(30.0), damage.isotropic(0.4)]
    return rows, [(p, w) for p in named for w in ("p", "s")]


def law_errors(smp, material, laws, sets, n_bins=36, ws: WaveSettings = WaveSettings()):
    """For each named law (dict name -> function beta_bins -> Voigt C, or the string "eq8"),
    c_law / c_relaxed (vertical p or s, relaxed = `sample_reference`'s whole-sample relaxed
    moduli, the functional the tangents approximate) over each named set of (pattern, wave)
    pairs, also against the long-wave reference, and the bound's slack: the least eigenvalue of
    C_law - C_relaxed over C22 over the set's patterns (>= 0 for an upper bound).
    Returns {set: {law: stats}}."""
    rho = bulk_density(smp, material)
    cache = {}
    out = {}
    for set_name, pairs in sets.items():
        ratios = {name: [] for name in laws}
        lw_ratios = {name: [] for name in laws}
        slack = {name: np.inf for name in laws}
        for pat, wave in pairs:
            if pat.name not in cache:
                ref = sample_reference(smp, material, pat, ws)
                b = pat.bins(n_bins)[1]
                cache[pat.name] = (ref["relaxed"], long_wave_moduli(ref)[0],
                                   {n: (eq8_moduli(smp, material, pat, n_bins) if f == "eq8" else f(b))
                                    for n, f in laws.items()})
            C, Clw, Cl = cache[pat.name]
            w = 0 if wave == "p" else 1
            for name in laws:
                c = vertical_speeds(Cl[name], rho)[w]
                ratios[name].append(c / vertical_speeds(C, rho)[w])
                lw_ratios[name].append(c / vertical_speeds(Clw, rho)[w])
                slack[name] = min(slack[name], float(np.linalg.eigvalsh(Cl[name] - C).min() / C[1, 1]))
        out[set_name] = {name: {**ratio_stats(ratios[name]), "bound_slack": slack[name],
                                "vs_long_wave": ratio_stats(lw_ratios[name])} for name in laws}
    return out


def ratio_stats(v):
    """mean, mean |v - 1| (%), spread std/mean (%), largest |v - 1| (%) of speed ratios."""
    v = np.asarray(v, dtype=np.float64)
    return {"mean": float(v.mean()), "mae_percent": float(100 * np.mean(np.abs(v - 1))),
            "spread_percent": float(100 * v.std() / v.mean()), "max_percent": float(100 * np.max(np.abs(v - 1))),
            "n": int(v.size)}


# --- the study: python -m dem_validation.longwave ---------------------------------------------------

# disks per mean diameter squared of a settled sample: seed-1 builds 32 mean diameters wide of
# 3200 and 6400 disks stand 100.4 and 200.3 diameters tall; sets n for a requested height
DISKS_PER_D2 = 1.0
STUDY_PATTERNS = (damage.isotropic(0.05), damage.case1(0.05, 0.4, 0.0), damage.case2(0.05, 0.4, 60.0))


def tall_sample(out, height, width, seed):
    """Load out/sample_h{H}_w{W}_seed{S}.npz or build it (the sample tools, SampleSettings with
    n for `height` mean diameters, the 1042 preset's delta_max) and save it; build time in
    info['build_wall_s']."""
    import time

    from .errors import DEMInputError
    from .sample import Sample, SampleSettings, build_sample
    n = int(math.ceil(DISKS_PER_D2 * width * height))
    path = out / f"sample_h{height}_w{width}_seed{seed}.npz"
    want = {"n": n, "width_diameters": float(width), "seed": seed}
    if path.exists():
        smp = Sample.load(path)
        bad = {k: smp.settings.get(k) for k, v in want.items() if smp.settings.get(k) != v}
        if bad:
            raise DEMInputError(f"{path}: sample settings {bad} differ from {want}; use another --out or remove it")
        return smp
    t = time.perf_counter()
    smp = build_sample(SampleSettings(n=n, width_diameters=float(width), delta_max=0.5, seed=seed))
    smp.info["build_wall_s"] = time.perf_counter() - t
    smp.save(path)
    return smp


def sample_summary(smp, material, ws):
    """Size, build cost and the study patterns' tensors (GPa) and static speeds of a sample."""
    rho = bulk_density(smp, material)
    out = {"particles": int(smp.n), "bonds": int(smp.n_bonds),
           "height_diameters": float(sample_window(smp)[2] / (2 * material.r_mean)),
           "width_diameters": float(smp.width / (2 * material.r_mean)),
           "build_wall_s": smp.info.get("build_wall_s"), "settle_steps": smp.info.get("settle_steps"),
           "patterns": {}}
    for pat in STUDY_PATTERNS:
        ref = sample_reference(smp, material, pat, ws)
        C, asym = long_wave_moduli(ref)
        out["patterns"][pat.name] = {
            "long_wave_GPa": (C / 1e9).tolist(), "secant_asymmetry": asym,
            "relaxed_GPa": (ref["relaxed"] / 1e9).tolist(), "affine_GPa": (ref["affine"] / 1e9).tolist(),
            "virial_asymmetry": ref["virial_asym"], "window_strain_e22": float(ref["window_strain"][1, 1]),
            "static_speeds": static_speeds(ref, rho)}
    return out


def run_study(out, seed, heights, width, pulses, n_refs, ref_seed, material=Material(), ws=WaveSettings()):
    """Everything `python -m dem_validation.longwave` reports (a dict, also written to
    out/longwave.json; the law's tensors to out/nonaffine_tensors_SAMPLE.npz)."""
    from .__main__ import get_sample
    report = {"seed": seed, "pulses": list(pulses), "material": material.to_dict(), "wave_settings": ws.to_dict()}
    smp = get_sample(out / "sample_1042.npz", 1042, seed, {"preset": True, "seed": True})
    samples = [("1042", smp)] + [(f"h{h}", tall_sample(out, h, width, seed)) for h in heights]
    report["samples"] = {name: sample_summary(s, material, ws) for name, s in samples}
    report["pulses_by_sample"] = {name: [row for pat in STUDY_PATTERNS
                                         for row in pulse_study(s, material, pat, pulses, ws=ws)]
                                  for name, s in samples}
    # the pick's own bias: lattice columns, perfect (static = affine, exactly) and jittered
    report["lattice_columns"] = {str(j): pulse_study(lattice_sample(j), material, STUDY_PATTERNS[0], (20,), ws=ws)
                                 for j in (0.0, 0.1)}
    report["law"] = {name: law_study(s, material, n_refs, ref_seed, seed, ws,
                                     out / f"nonaffine_tensors_{name}.npz")
                     for name, s in (samples[0], samples[-1])}
    return report


def law_study(smp, material, n_refs, ref_seed, seed, ws, path, n_bins=36):
    """Measure the law's tensors on `smp` (n_refs random references), save them to `path`, and
    the errors of Eq. 8, the affine bond sum and the law with the first 1, 4, 16, n_refs
    references on the held-out sets and on unseen random patterns."""
    from constitutive.nonaffine import save_tensors
    tensors = measure_tensors(smp, material, random_patterns(ref_seed, n_refs, n_bins, material.alpha), n_bins,
                              seed=seed, ws=ws)
    save_tensors(path, tensors)
    laws = {"eq8": "eq8", "affine_bonds": affine_tensors(smp, material, n_bins).moduli}
    for r in sorted({1, 4, 16, n_refs}):
        if r <= n_refs:
            laws[f"nonaffine_{r}"] = replace(tensors, tensors=tensors.tensors[:r], beta_ref=tensors.beta_ref[:r]).moduli
    rows, named = held_out_patterns()
    unseen = [(p, w) for p in random_patterns(ref_seed + 1000, 8, n_bins, material.alpha) for w in ("p", "s")]
    return {"n_refs": n_refs, "ref_seed": ref_seed, "n_bins": n_bins, "basis_deltas": tensors.delta.tolist(),
            "file": str(path), "errors": law_errors(smp, material, laws, {"paper_rows": rows, "named": named,
                                                                          "random_unseen": unseen}, n_bins, ws)}


def pulse_rows(rep):
    """The pulse study by sample, pattern and wave: (sample, pattern, wave, [(measured / static,
    clean) per pulse], the sub-window ratios of the longest clean pulse)."""
    out = []
    for name, rows in rep["pulses_by_sample"].items():
        for pat in dict.fromkeys(r["pattern"] for r in rows):
            for wave in ("p", "s"):
                sel = [r for r in rows if r["pattern"] == pat and r["wave"] == wave]
                clean = [r for r in sel if r["clean"]] or sel[:1]
                out.append((name, pat, wave, [(r["over_static"], r["clean"]) for r in sel],
                            list(clean[-1]["over_static_windows"].values())))
    return out


def print_report(rep):
    """The study's figures as the tables of docs/dem.md section 10."""
    print("samples (seed %d): particles, bonds, height / width in mean diameters, build wall time" % rep["seed"])
    for name, s in rep["samples"].items():
        cost = "loaded" if s["build_wall_s"] is None else f"{s['build_wall_s']:.0f} s, {s['settle_steps']} settle steps"
        print(f"  {name:6s} {s['particles']:6d} {s['bonds']:6d}  {s['height_diameters']:6.1f} x "
              f"{s['width_diameters']:.0f}  ({cost})")
    print("long-wave reference (window secant, GPa: C11 C22 C33 C12 C13 C23), static speeds p / s (m/s): "
          "long-wave, window energy, whole-sample relaxed, affine")
    for name, s in rep["samples"].items():
        for pat, v in s["patterns"].items():
            C = np.array(v["long_wave_GPa"])
            sp = v["static_speeds"]
            print(f"  {name:6s} {pat:38s} " + " ".join(f"{x:6.3f}" for x in (C[0, 0], C[1, 1], C[2, 2], C[0, 1],
                                                                             C[0, 2], C[1, 2]))
                  + f"  asym {v['secant_asymmetry']:.3f}  e22 share {v['window_strain_e22']:.3f}  "
                  + "  ".join(f"{sp[k][0]:.0f}/{sp[k][1]:.0f}" for k in ("relaxed", "relaxed_energy", "relaxed_all",
                                                                        "affine")))
    pulses = rep["pulses"]
    print("measured speed / long-wave static speed, pulse t0 (grain transit times) = "
          + ", ".join(f"{p:g}" for p in pulses) + "   [sub-windows 0.2-0.5 | 0.5-0.8 at the longest clean pulse]")
    for name, pat, wave, ratios, sub in pulse_rows(rep):
        print(f"  {name:6s} {pat:38s} {wave}  " + " ".join(f"{x:.3f}" + (" " if ok else "*") for x, ok in ratios)
              + "   [" + " | ".join(f"{x:.3f}" for x in sub) + "]")
    print("  (* the free top's reflection reaches the fit window before the pulse's plateau ends)")
    for jitter, rows in rep["lattice_columns"].items():
        print(f"  lattice column, jitter {jitter}, t0 = 20: measured / static " + ", ".join(
            f"{r['wave']} {r['over_static']:.3f} (over affine {r['over_affine']:.3f})" for r in rows))
    for sample, law in rep["law"].items():
        print(f"non-affine law on sample {sample}: {law['n_refs']} random reference patterns (seed {law['ref_seed']}), "
              f"{law['n_bins']} bins, stiffness basis at half-gaps {', '.join(f'{d:.3f}' for d in law['basis_deltas'])}; "
              f"c_law / c_relaxed: mean, mean |err| %, spread %, max |err| %  (mean |err| %, spread % against the "
              f"long-wave reference)")
        for set_name, laws in law["errors"].items():
            for name, st in laws.items():
                lwr = st["vs_long_wave"]
                print(f"  {set_name:14s} {name:14s} {st['mean']:.4f} {st['mae_percent']:6.2f} "
                      f"{st['spread_percent']:6.2f} {st['max_percent']:6.2f}  slack {st['bound_slack']:+.4f}  "
                      f"({lwr['mae_percent']:.2f}, {lwr['spread_percent']:.2f})")


def _int_list(lo, hi):
    import argparse

    def parse(text):
        try:
            vals = [int(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected comma-separated integers from {lo} to {hi}, got {text!r}") from None
        if not vals or min(vals) < lo or max(vals) > hi or len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"expected distinct integers from {lo} to {hi}, got {text!r}")
        return vals
    return parse


def main(argv=None):
    """python -m dem_validation.longwave [--out DIR] [--seed N] [--heights 100,200] [--width W]
    [--pulses 5,10,20,40] [--refs N] [--ref-seed N]; exit 0 done, 2 bad option or file, 3 a run
    went unstable."""
    import json
    import sys

    from constitutive.cli import OneLineParser, bounded_int

    from .__main__ import MAX_SEED, _jsonable, prepare_out
    from .errors import DEMInputError, UnstableRunError
    ap = OneLineParser(prog="python -m dem_validation.longwave",
                       description="relaxed long-wave moduli, wave speeds against them, the non-affine law")
    ap.add_argument("--out", default="out/dem_longwave", metavar="DIR")
    ap.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1, metavar="N")
    ap.add_argument("--heights", type=_int_list(40, 400), default=[100, 200], metavar="LIST",
                    help="tall samples, in mean diameters (default 100,200)")
    ap.add_argument("--width", type=bounded_int(8, 64), default=32, metavar="W", help="in mean diameters (32)")
    ap.add_argument("--pulses", type=_int_list(1, 200), default=[5, 10, 20, 40, 80], metavar="LIST",
                    help="pulse lengths t0 in grain transit times (default 5,10,20,40,80)")
    ap.add_argument("--refs", type=bounded_int(1, 256), default=64, metavar="N", help="reference patterns (64)")
    ap.add_argument("--ref-seed", type=bounded_int(0, MAX_SEED), default=11, metavar="N")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        out = prepare_out(args.out)
        rep = run_study(out, args.seed, args.heights, args.width, args.pulses, args.refs, args.ref_seed)
        (out / "longwave.json").write_text(json.dumps(rep, indent=1, default=_jsonable))
    except (DEMInputError, UnstableRunError) as exc:      # a bad option or file: 2; a run went unstable: 3
        print(f"error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, DEMInputError) else 3
    print_report(rep)
    print(f"wrote {out}/longwave.json, nonaffine_tensors_*.npz")
    return 0

