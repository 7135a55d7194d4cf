"""Producers for constitutive/: the paper's tables recomputed, and the bond-geometry figures
docs/theory.md quotes."""
import csv
import io
import re

from .registry import producer

SUMMARY_RE = re.compile(r"^\s*(p|s|all): mean\s+([\d.]+)\s+std\s+([\d.]+)\s+percent\s+([\d.]+)", re.M)
PAPER_RE = re.compile(r"paper: mean ([\d.]+)/([\d.]+)/([\d.]+), percent ([\d.]+)/([\d.]+)/([\d.]+)")


@producer("constitutive_tables", "python -m constitutive tables; python -m constitutive tables --csv", retest=True)
def constitutive_tables(ctx):
    """The 42 angular integrals by quadrature, closed form and bin sum against the paper's
    4-decimal entries; the form-factor summary from the paper's speeds."""
    text = ctx.run(["-m", "constitutive", "tables"])
    rows = list(csv.DictReader(io.StringIO(ctx.run(["-m", "constitutive", "tables", "--csv"]))))
    bins_key = next(k for k in rows[0] if k.startswith("integral_bins"))
    dev, hits = {}, {}
    for key, name in (("integral_quad", "quad"), ("integral_closed", "closed"), (bins_key, "bins")):
        d = [abs(float(r[key]) - float(r["angular_integral"])) for r in rows]
        dev[name] = max(d)
        hits[name] = sum(x < 0.5e-4 for x in d)    # the 4-decimal entry is reproduced: |dev| < half a unit
    pm = PAPER_RE.search(text)
    if not pm:
        raise ValueError("python -m constitutive tables: no paper summary line in its output")
    paper = {"mean": [float(x) for x in pm.groups()[:3]], "percent": [float(x) for x in pm.groups()[3:]]}
    summary = {m.group(1): {"mean": float(m.group(2)), "std": float(m.group(3)), "percent": float(m.group(4))}
               for m in SUMMARY_RE.finditer(text)}
    if set(summary) != {"p", "s", "all"}:
        raise ValueError(f"python -m constitutive tables: no form factor summary in its output:\n{text[-500:]}")
    v = {"rows": len(rows), "n_theta": int(bins_key[len("integral_bins"):]),
         "max_deviation": dev, "reproduced_to_4_decimals": hits, "summary": summary, "paper_summary": paper}
    print(f"  {v['rows']} rows, bins {v['n_theta']}, max deviations {dev}; summary {summary}")
    return v


@producer("theory_numbers", "python docs/regenerate.py --only theory_numbers", retest=True)
def theory_numbers(ctx):
    """constitutive.bond.bond_normal_stiffness (Eq. 1) at alpha = 0.5 against its small-alpha
    limit E_b alpha / delta, and the Eq. 3 / Love-Weber factor (1 + delta) / (2 delta)."""
    from constitutive import bond
    out = {"eq1_over_small_alpha_limit": [], "eq3_factor": []}
    for delta in (0.05, 0.1, 0.2):
        k = bond.bond_normal_stiffness(0.5, 0.0, delta, 1.0)
        out["eq1_over_small_alpha_limit"].append({"alpha": 0.5, "delta": delta, "ratio": float(k / (0.5 / delta))})
        out["eq3_factor"].append({"delta": delta, "factor": (1 + delta) / (2 * delta)})
    print(f"  {out}")
    return out
