"""The paper's Tables 1 and 2: angular integrals and form factors recomputed by this code.

The measured speeds are the paper's (its DEM); everything else is recomputed: the angular
integral (a1)/(a2) by quadrature, by the appendix's closed form ((a7) corrected) and by the
N_theta bin sum, the form factor K = speed / sqrt(integral), and the "Form Factor Summary"
(mean, population standard deviation, percent of the mean).
"""
import csv
from importlib import resources

import numpy as np

from . import damage, theory

ALPHA = 0.5  # "alpha = 0.50 for all cases"

# The bin-sum column averages beta over every bin of every row with 8-point Gauss sums in
# Python (damage.DamagePattern.bins): about 0.15 ms per bin and row on a 2-core machine of
# 2026, so 42 rows x 7200 bins take under a minute.  7200 bins are ten times the README's 720;
# the N^-2 error is 100 times smaller there (largest relative error 6e-6 at 720 bins, 6e-8
# at 7200): more bins only wait.
MAX_N_THETA = 7200


def bin_average_count(n_theta):
    """How many bin averages the bin-sum column of `recompute(n_theta)` evaluates."""
    return len(paper_rows()) * int(n_theta)


def paper_rows():
    """Tables 1-2 as published (constitutive/paper_tables.csv), numbers as floats."""
    with resources.files(__package__).joinpath("paper_tables.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        out.append({"table": int(r["table"]), "wave": r["wave"], "beta0": float(r["beta0"]),
                    "beta1": float(r["beta1"]), "phi_deg": float(r["phi_deg"]) if r["phi_deg"] else None,
                    "mean_beta_over_alpha": float(r["mean_beta_over_alpha"]), "speed_m_s": float(r["speed_m_s"]),
                    "angular_integral": float(r["angular_integral"]), "form_factor": float(r["form_factor"])})
    return out


def row_pattern(row):
    """The damage pattern of a table row: Table 1 is case 1 (Eq. 9; no phi = isotropic), Table 2 case 2 (Eq. 10)."""
    if row["table"] == 1:
        return damage.case1(row["beta0"], row["beta1"], row["phi_deg"] or 0.0)
    return damage.case2(row["beta0"], row["beta1"], row["phi_deg"])


def form_factor_summary(K, waves):
    """The paper's "Form Factor Summary": mean, population std and percent, for p, s and all."""
    K, waves = np.asarray(K, dtype=float), np.asarray(waves)
    out = {}
    for name, sel in (("p", waves == "p"), ("s", waves == "s"), ("all", np.ones(K.size, bool))):
        m, sd = float(K[sel].mean()), float(K[sel].std())
        out[name] = {"mean": m, "std": sd, "percent": 100.0 * sd / m}
    return out


def recompute(n_theta=360):
    """Every row with our integrals and form factors beside the paper's."""
    rows = []
    for r in paper_rows():
        pat = row_pattern(r)
        quad = theory.angular_integral(pat, r["wave"], ALPHA)
        closed = theory.angular_integral_closed(pat, r["wave"], ALPHA)
        bins = theory.angular_integral_bins(pat.bins(n_theta)[1], r["wave"], ALPHA)
        rows.append({**r, "integral_quad": quad, "integral_closed": closed, f"integral_bins{n_theta}": bins,
                     "form_factor_recomputed": float(theory.form_factor(r["speed_m_s"], quad))})
    return rows


def format_table(rows, n_theta=360):
    head = (f"{'tab':>3} {'wave':>4} {'beta0':>5} {'beta1':>5} {'phi':>5} | {'paper I':>8} {'quad':>8} {'closed':>8} "
            f"{'bins' + str(n_theta):>8} | {'paper K':>8} {'ours K':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        phi = "" if r["phi_deg"] is None else f"{r['phi_deg']:.1f}"
        lines.append(f"{r['table']:>3} {r['wave']:>4} {r['beta0']:5.2f} {r['beta1']:5.2f} {phi:>5} | "
                     f"{r['angular_integral']:8.4f} {r['integral_quad']:8.4f} {r['integral_closed']:8.4f} "
                     f"{r[f'integral_bins{n_theta}']:8.4f} | {r['form_factor']:8.2f} {r['form_factor_recomputed']:8.2f}")
    ours = form_factor_summary([r["form_factor_recomputed"] for r in rows], [r["wave"] for r in rows])
    lines.append("")
    lines.append("Form Factor Summary (recomputed from the paper's speeds; paper: mean 3345.49/3403.38/3374.43, "
                 "percent 5.83/8.30/7.24)")
    for k in ("p", "s", "all"):
        lines.append(f"  {k:>3}: mean {ours[k]['mean']:8.2f}  std {ours[k]['std']:7.2f}  percent {ours[k]['percent']:5.2f}")
    return "\n".join(lines)


def write_csv(rows, fh):
    keys = list(rows[0].keys())
    w = csv.DictWriter(fh, fieldnames=keys)
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r[k] is None else r[k]) for k in keys})
