"""Blocks of docs/validation.md (the comparison against the DEM's long-wave reference)."""
from .fmt import provenance, table
from .p_compare import BEYOND
from .registry import block

NAMES = {"theory_paper": "the paper's theory (Eq. 8 linear, isotropic fabric, one K fitted)",
         "theory_sample": "Eq. 8 from the sample (its fabric, exact Eq. 1, bond shear; nothing fitted)",
         "law": "the non-affine law (tensors measured on the sample at random patterns)",
         "continuum": "the continuum code running the law"}
METHODS = tuple(NAMES)


def _ci(c):
    return f"{c['mean']:.2f} +- {c['ci95']:.2f} %" if c.get("ci95") is not None else f"{c['mean']:.2f} %"


@block("compare_summary", "dem_compare")
def compare_summary(e):
    v = e["values"]
    s, s270 = v["1042"]["summary"], v["270"]["summary"]
    ens = s["ensemble"]
    rows = []
    for m in METHODS:
        if m not in s:
            continue
        em = ens["methods"].get(m) if ens else None
        rows.append((NAMES[m], f"{s[m]['mean_abs_rel_err_pct']:.2f} %", f"{s[m]['spread_pct']:.2f} %",
                     _ci(em["mean_abs_rel_err_pct"]) if em else "", _ci(em["spread_pct"]) if em else "",
                     f"{s270[m]['mean_abs_rel_err_pct']:.2f} % / {s270[m]['spread_pct']:.2f} %" if m in s270 else ""))
    n = len(s["per_sample"])
    out = table(("method", "mean abs. error, seed 1", "spread, seed 1", f"mean abs. error, {n} seeds (95 %)",
                 f"spread, {n} seeds (95 %)", "270 sample: error / spread"), rows)
    return (out + f"\n\n({s['rows']} rows, the paper's patterns, vertical p and s waves; error = mean |c / c_DEM - 1|, "
            f"spread = std(c / c_DEM); the law's tensors from {s['refs']} random reference patterns (seed "
            f"{s['ref_seed']}); the paper's K fitted to these DEM speeds: {s['K_fitted_m_s']:.1f} m/s; "
            f"the continuum's largest |difference| from the law it runs: {s['continuum_vs_law_max_abs_pct']:.2f} % "
            f"(seed 1), {s270['continuum_vs_law_max_abs_pct']:.2f} % (270); {provenance(e)}.)")


@block("compare_differences", "dem_compare")
def compare_differences(e):
    ens = e["values"]["1042"]["summary"]["ensemble"]
    rows = []
    for pair, d in ens["differences"].items():
        a, b = pair.split("-")
        if "law" not in (a, b) and "continuum" not in (a, b):
            continue
        ma, sp = d["mean_abs_rel_err_pct"], d["spread_pct"]
        sig = lambda c: "yes" if c["ci95"] is not None and abs(c["mean"]) > c["ci95"] else "no"
        rows.append((f"{a} minus {b}", _ci(ma), sig(ma), _ci(sp), sig(sp)))
    return (table(("difference (per seed, paired)", "mean abs. error", "beyond the noise", "spread",
                   "beyond the noise"), rows) + f"\n\n({provenance(e)}.)")


@block("compare_rows", "dem_compare")
def compare_rows(e):
    rows = e["values"]["1042"]["rows"]
    out = []
    for r in rows:
        d = r["dem_m_s"]
        out.append((r["pattern"], r["wave"], f"{d:.0f}", *(f"{r[f'{m}_m_s'] / d:.3f}" if r.get(f"{m}_m_s") else ""
                                                           for m in METHODS),
                    f"{r['paper_m_s']:.0f}" if r.get("paper_m_s") else ""))
    return (table(("pattern", "wave", "DEM long-wave (m/s)", "paper's theory / DEM", "Eq. 8 sample / DEM", "law / DEM",
                   "continuum / DEM", "paper's DEM (m/s)"), out) + f"\n\n(seed 1, 1042 sample; {provenance(e)}.)")


@block("readme_compare", "dem_compare")
def readme_compare(e):
    v = e["values"]
    s, s270 = v["1042"]["summary"], v["270"]["summary"]
    ens = s["ensemble"]["methods"]
    n = len(s["per_sample"])
    law, cont, tp, ts = (ens[m] for m in ("law", "continuum", "theory_paper", "theory_sample"))
    f = lambda c: f"{c['mean']:.2f} +- {c['ci95']:.2f} %"
    return (f"**The continuum against the DEM on identical damage patterns** (`docs/validation.md`; "
            f"{provenance(e)}). On the paper's {s['rows']} rows, against the DEM's long-wave speed, over {n} seeded "
            f"1042-disk samples (95 % intervals): the non-affine law's mean error is {f(law['mean_abs_rel_err_pct'])} "
            f"and its spread {f(law['spread_pct'])} (seed 1: {s['law']['mean_abs_rel_err_pct']:.2f} % and "
            f"{s['law']['spread_pct']:.2f} %); the continuum running it {f(cont['mean_abs_rel_err_pct'])} and "
            f"{f(cont['spread_pct'])}, within {s['continuum_vs_law_max_abs_pct']:.2f} % of the law on every row "
            f"(seed 1); the paper's theory with its one fitted K {f(tp['mean_abs_rel_err_pct'])} and "
            f"{f(tp['spread_pct'])}; Eq. 8 from the sample with nothing fitted {f(ts['mean_abs_rel_err_pct'])} and "
            f"{f(ts['spread_pct'])}. The law is calibrated on random damage patterns of the same sample only. "
            f"The 270-disk sample: law {s270['law']['mean_abs_rel_err_pct']:.2f} % / "
            f"{s270['law']['spread_pct']:.2f} %. Wall time of the five-seed comparison (the statics and "
            f"{n * s['rows']} continuum runs on 2 workers; the samples and the law's tensors "
            f"{'measured' if min(p['wall_s']['tensors'] for p in s['per_sample']) > 1.0 else 'reloaded from its output folder'}"
            f"): {v['timing']['1042']:.0f} s; one sample stage by stage: `python bench/bench_compare.py`.")


@block("compare_beyond", "dem_compare_beyond")
def compare_beyond(e):
    v = e["values"]
    out = []
    for r in v["rows"]:
        d = r["dem_m_s"]
        out.append((r["pattern"], r["wave"], f"{d:.0f}", *(f"{r[f'{m}_m_s'] / d:.3f}" for m in METHODS)))
    s = v["summary"]
    return (table(("pattern", "wave", "DEM long-wave (m/s)", "paper's theory / DEM", "Eq. 8 sample / DEM",
                   "law / DEM", "continuum / DEM"), out)
            + f"\n\n(seed-1 1042 sample, `{BEYOND}`; the paper's K refitted to these six rows; law: mean error "
              f"{s['law']['mean_abs_rel_err_pct']:.2f} %, spread {s['law']['spread_pct']:.2f} %; {provenance(e)}.)")

