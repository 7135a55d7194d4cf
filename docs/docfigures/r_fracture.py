"""Blocks of docs/fracture.md section 6: the DEM against the continuum, test by test."""
from .fmt import provenance, table
from .p_fracture import figure_name
from .registry import block

AIMS = {"strength": 0.15, "energy": 0.25, "rose_r": 0.9}


def _mpa(x):
    return "" if x is None else f"{x / 1e6:.3g}"


def _ratio(x):
    return "" if x is None else f"{x:.2f}"


def _bins(b):
    return ",".join(str(k) for k in b) if b else "-"


def aims_met(run):
    """Which aims a run meets: strength within 15 %, energy within 25 %, rose r >= 0.9."""
    q = run["ratios"]
    within = lambda x, tol: x is not None and abs(x - 1.0) <= tol
    return {"strength": within(q["strength_pa"], AIMS["strength"]),
            "energy": within(q["dissipated_j_per_m"], AIMS["energy"]),
            "rose_r": run["rose_r"] is not None and run["rose_r"] >= AIMS["rose_r"]}


@block("fracture_compare_table", "fracture_compare")
def fracture_compare_table(e):
    rows = []
    for r in e["values"]["runs"]:
        d, c, q = r["dem"], r["continuum"], r["ratios"]
        met = aims_met(r)
        rows.append((r["test"], f"{r['rate_per_s']:g}",
                     f"{_mpa(d['strength_pa'])} / {_mpa(c['strength_pa'])}", _ratio(q["strength_pa"]),
                     f"{d['strain_at_peak']:.3g} / {c['strain_at_peak']:.3g}",
                     f"{d['dissipated_j_per_m']:.3g} / {c['dissipated_j_per_m']:.3g}", _ratio(q["dissipated_j_per_m"]),
                     f"{_mpa(d['first_growth_stress_pa']) or '-'} / {_mpa(c['first_growth_stress_pa']) or '-'}",
                     f"{_bins(d['first_growth_bins'])} / {_bins(c['first_growth_bins'])}",
                     "" if r["rose_r"] is None else f"{r['rose_r']:.2f}",
                     " ".join(k for k, ok in met.items() if ok) or "none"))
    t = e["values"]["timing"]
    return ("\n" + table(("test", "rate (1/s)", "strength DEM / continuum (MPa)", "ratio", "strain at peak DEM / continuum",
                   "dissipated DEM / continuum (J/m)", "ratio", "first growth DEM / continuum (MPa)",
                   "first bins DEM / continuum", "rose r", "aims met"), rows)
            + f"\n\n(270 preset, seed 1; the DEM's dissipation is its work balance, the continuum's its accumulated "
              f"fracture energy; spall: peak slab stress; {len(t)} runs, {sum(t.values()) / 60:.0f} minutes on one "
              f"core; {provenance(e)}.)\n")


@block("fracture_compare_figures", "fracture_compare")
def fracture_compare_figures(e):
    return "\n" + "\n".join(f"![{r['test']}, {r['rate_per_s']:g}/s](docs/figures/{figure_name(r['test'], r['rate_per_s'])})"
                            for r in e["values"]["runs"] if r["rate_per_s"] in (1.0, 200.0)) + "\n"
