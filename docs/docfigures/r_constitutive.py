"""Blocks from the constitutive producers (docs/theory.md, README)."""
from .fmt import f, provenance
from .registry import block


@block("theory_bins", "constitutive_tables")
def theory_bins(e):
    return f"{e['values']['n_theta']}-bin"


@block("theory_eq1_limit", "theory_numbers")
def theory_eq1_limit(e):
    r = e["values"]["eq1_over_small_alpha_limit"][0]
    return f"{100 * (1 - r['ratio']):.0f} % below it at delta = {r['delta']:g}"


@block("theory_eq3_factor", "theory_numbers")
def theory_eq3_factor(e):
    fs = e["values"]["eq3_factor"]
    parts = [f"{x['factor']:.1f} at delta = {x['delta']:g}" for x in fs]
    return "which is " + ", ".join(parts[:-1]) + " and " + parts[-1]


@block("theory_eq3_check", "dem_tables")
def theory_eq3_check(e):
    v = e["values"]
    r = v["theory_comparison"]["eq8_linear_central_iso"]["mean_ratio"]
    d = v["gaps"]["mean_floored_delta"]
    k = ((1 + d) / (2 * d)) ** 0.5
    return (f"\nover the 42 rows of the DEM experiment the measured speed is {f(r, 3)} of the speed the "
            f"linear, central Eq. 8 with (3') predicts, while with the printed Eq. 3 (moduli "
            f"(1 + delta)/(2 delta) times smaller, at the sample's mean floored delta {f(d, 3)}) it would be "
            f"{f(r * k, 2)} ({provenance(e)}; `docs/dem.md` section 5).\n")


@block("readme_constitutive_tables", "constitutive_tables")
def readme_constitutive_tables(e):
    v = e["values"]
    n = v["rows"]
    hits = v["reproduced_to_4_decimals"]
    methods = [("quad", "quadrature"), ("closed", "the appendix's closed forms"),
               ("bins", f"the {v['n_theta']}-bin sum")]
    if all(hits[k] == n for k, _ in methods):
        repro = (f"{methods[0][1]}, {methods[1][1]} and {methods[2][1]} reproduce all {n} \"Angular Integral\" "
                 f"entries to 4 decimals (largest deviation {max(v['max_deviation'].values()):.1e})")
    else:
        repro = "; ".join(f"{name} reproduces {hits[k]} of the {n} \"Angular Integral\" entries to 4 decimals"
                          for k, name in methods)
    s, p = v["summary"], v["paper_summary"]["percent"]
    return (f"\n**The paper's tables, by the theory** ({provenance(e)}). {repro[0].upper() + repro[1:]}; the "
            "appendix's (a7) as printed has two sign errors and misses Table 2, the corrected form hits it. The "
            "form factors recomputed from the paper's speeds give its \"Form Factor Summary\" "
            f"(p {f(s['p']['percent'], 2)} %, s {f(s['s']['percent'], 2)} %, all {f(s['all']['percent'], 2)} % of "
            f"the mean; the paper prints {p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f} and rounds unevenly). The bin sum "
            "converges as N^-2 (`tests/test_theory.py`).\n")
