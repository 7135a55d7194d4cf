"""Blocks of docs/fracture.md section 6: the DEM against the continuum, test by test."""
from .fmt import provenance, table
from .p_fracture import figure_name, run_key
from .registry import block

AIMS = {"strength": 0.15, "energy": 0.25, "rose_r": 0.9}


def _mpa(x):
    return "" if x is None else f"{x / 1e6:.3g}"


def _g3(x):
    return f"{x:.3g}"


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


def _concentration(e):
    cs = {r["continuum"].get("concentration") for r in e["values"]["runs"]}
    return " / ".join(f"{c:.3f}" for c in sorted(x for x in cs if x is not None)) or "1"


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
                     f"{_mpa(d['first_peak_pa']) or '-'} / {_mpa(c['first_peak_pa']) or '-'}", _ratio(q["first_peak_pa"]),
                     f"{_bins(d['first_growth_bins'])} / {_bins(c['first_growth_bins'])}",
                     "" if r["rose_r"] is None else f"{r['rose_r']:.2f}",
                     " ".join(k for k, ok in met.items() if ok) or "none"))
    t = e["values"]["timing"]
    return ("\n" + table(("test", "rate (1/s)", "strength DEM / continuum (MPa)", "ratio", "strain at peak DEM / continuum",
                   "dissipated DEM / continuum (J/m)", "ratio", "first growth DEM / continuum (MPa)",
                   "first peak DEM / continuum (MPa)", "ratio",
                   "first bins DEM / continuum", "rose r", "aims met"), rows)
            + f"\n\n(270 preset, seed 1; the continuum's force concentration c = {_concentration(e)}; the DEM's "
              f"dissipation is its work balance, the continuum's its accumulated fracture energy in tension and, "
              f"with the contact closure, its work balance in the other tests; first peak: the "
              f"running maximum where the stress first falls 10 % below it after the first growth; spall: peak slab "
              f"stress; {len(t)} runs, {sum(t.values()):.0f} s on one "
              f"core; {provenance(e)}.)\n")


@block("fracture_closure", "fracture_compare")
def fracture_closure(e):
    """Seed 1's tests that compress bonds under the two crack closures: the continuum's strength,
    dissipation and end stress beside the DEM's."""
    contact = {(r["test"], r["rate_per_s"]): r for r in e["values"]["runs"]}
    rows = []
    for r in e["values"]["closure_runs"]:
        k = contact[(r["test"], r["rate_per_s"])]
        d, ci, cc = k["dem"], r["continuum"], k["continuum"]
        rows.append((r["test"], f"{r['rate_per_s']:g}",
                     f"{_mpa(d['strength_pa'])} / {_mpa(ci['strength_pa'])} / {_mpa(cc['strength_pa'])}",
                     f"{_ratio(ci['strength_pa'] / d['strength_pa'])} / {_ratio(cc['strength_pa'] / d['strength_pa'])}",
                     f"{d['dissipated_j_per_m']:.3g} / {ci['dissipated_j_per_m']:.3g} / {cc['dissipated_j_per_m']:.3g}",
                     f"{k['end_over_peak']['dem']:.2f} / {r['end_over_peak']['continuum']:.2f} / "
                     f"{k['end_over_peak']['continuum']:.2f}"))
    return ("\n" + table(("test", "rate (1/s)", "strength DEM / intact / contact (MPa)", "ratio intact / contact",
                          "dissipated DEM / intact / contact (J/m)", "end stress over peak, DEM / intact / contact"),
                         rows)
            + "\n\n(270 preset, seed 1, one c; intact: every compressed bin at the intact bond's normal stiffness, "
              "its dissipation the fracture release; contact: the default, its dissipation the work balance, as the "
              f"DEM's; a run ends at 1 % strain or when the stress falls below 0.2 of the peak; {provenance(e)}.)\n")


@block("fracture_contact", "fracture_compare")
def fracture_contact(e):
    c = e["values"]["contact"]
    return (f"on the 270 sample of seed 1 phi = {c['touching_fraction']:.2f}, with k_c = {c['kn']:.3g} N/m, "
            f"k_t = {c['kt']:.3g} N/m and mu = {c['friction']:g}")


@block("fracture_concentration", "fracture_compare")
def fracture_concentration(e):
    c = e["values"]["concentration"]
    run = next(r for r in e["values"]["runs"] if r["test"] == "tension" and r["rate_per_s"] == 1.0)
    fg = run["dem"]["first_growth_stress_pa"]
    return (f"c = {c['median']:.3f} (the median over the 18 directions; c ranges over {c['c_min']:.2f} .. "
            f"{c['c_max']:.2f}); the statics put the first crack of the tension test at strain "
            f"{c['statics_first_growth_strain']:.3g}, where the DEM run at 1/s first grew one at strain "
            f"{run['dem']['first_growth_strain']:.3g} ({_mpa(fg)} MPa; the continuum with c: "
            f"{run['continuum']['first_growth_strain']:.3g}, {_mpa(run['continuum']['first_growth_stress_pa'])} MPa). "
            f"Under the compression test's strain the same statics give c = {c['c_compression']:.2f}: the "
            f"concentration depends on the load, and the law's one c is the tensile one")


def _ensemble_rows(e):
    """Every run of an ensemble test (p_fracture.ENSEMBLE_TESTS): seed 1's and the other seeds'."""
    from .p_fracture import ENSEMBLE_TESTS
    v = e["values"]
    rows = [dict(r, seed=1) for r in v["runs"] if (r["test"], r["rate_per_s"]) in ENSEMBLE_TESTS]
    return rows + v.get("seed_runs", [])


def _pm(xs):
    """'mean +- sd' of ratios xs, two decimals."""
    return _ms(xs, _ratio)


def _ms(xs, f):
    """'mean +- sd' of xs, each written by f."""
    return "{} +- {}".format(*map(f, _mean_sd(xs)))


def _within(xs, aim):
    """How many ratios xs lie within the aim's tolerance of 1 (AIMS['strength'] or AIMS['energy'])."""
    return sum(abs(x - 1) <= AIMS[aim] for x in xs)


def _mean_sd(xs):
    import statistics
    xs = [x for x in xs if x is not None]
    return (statistics.mean(xs), statistics.stdev(xs)) if len(xs) > 1 else (None, None)


@block("fracture_compare_seeds", "fracture_compare")
def fracture_compare_seeds(e):
    """Per test and seed the two solvers' strength and dissipation, then per test the ensemble:
    mean +- standard deviation over the seeds of each solver's figure and of the ratios, and how
    many seeds meet each aim."""
    rows = _ensemble_rows(e)
    out, summary = [], []
    groups = {}
    for r in sorted(rows, key=lambda r: (r["test"], r["rate_per_s"], r["seed"])):
        groups.setdefault((r["test"], r["rate_per_s"]), []).append(r)
        d, c, q = r["dem"], r["continuum"], r["ratios"]
        out.append((r["test"], f"{r['rate_per_s']:g}", r["seed"], f"{_mpa(d['strength_pa'])} / {_mpa(c['strength_pa'])}",
                    _ratio(q["strength_pa"]), f"{d['dissipated_j_per_m']:.3g} / {c['dissipated_j_per_m']:.3g}",
                    _ratio(q["dissipated_j_per_m"]), "" if r["rose_r"] is None else f"{r['rose_r']:.2f}",
                    "-" if c["concentration"] is None else f"{c['concentration']:.3f}",
                    " ".join(k for k, ok in aims_met(r).items() if ok) or "none"))
    summary = [ensemble_summary(test, rate, rs) for (test, rate), rs in groups.items()]
    return ("\n" + table(("test", "rate (1/s)", "seed", "strength DEM / continuum (MPa)", "ratio",
                          "dissipated DEM / continuum (J/m)", "ratio", "rose r", "c", "aims met"), out)
            + "\n\nThe ensemble (mean +- standard deviation over the seeds):\n\n"
            + table(ENSEMBLE_HEAD, summary)
            + f"\n\n(270 preset; each seed its own sample, c measured on it; {provenance(e)}.)\n")


ENSEMBLE_HEAD = ("test", "rate (1/s)", "seeds", "strength DEM / continuum (MPa)", "ratio",
                 "dissipated DEM / continuum (J/m)", "ratio", "rose r", "seeds meeting each aim")


def ensemble_summary(label, rate, rs):
    """One row of ENSEMBLE_HEAD: mean +- standard deviation over the runs rs of one cell."""
    met = [aims_met(r) for r in rs]
    return (label, f"{rate:g}", len(rs),
            _ms([r["dem"]["strength_pa"] for r in rs], _mpa) + " / " + _ms([r["continuum"]["strength_pa"] for r in rs], _mpa),
            _pm([r["ratios"]["strength_pa"] for r in rs]),
            _ms([r["dem"]["dissipated_j_per_m"] for r in rs], _g3) + " / "
            + _ms([r["continuum"]["dissipated_j_per_m"] for r in rs], _g3),
            _pm([r["ratios"]["dissipated_j_per_m"] for r in rs]), _pm([r["rose_r"] for r in rs]),
            ", ".join(f"{k} {sum(m[k] for m in met)}" for k in AIMS))


@block("fracture_compare_relaxed", "fracture_compare")
def fracture_compare_relaxed(e):
    """The ensemble of every relaxed cell with the affine moduli (the default) and with the sample's relaxed ones."""
    v = e["values"]
    affine, relaxed, contacts = _ensemble_rows(e), v["relaxed_runs"], v.get("relaxed_contact_runs", [])
    rows = []
    for test, rate in sorted({(r["test"], r["rate_per_s"]) for r in relaxed}):
        for label, rs in (("affine", affine), ("relaxed", relaxed), ("relaxed, relaxed contacts", contacts)):
            cell = [r for r in rs if (r["test"], r["rate_per_s"]) == (test, rate)]
            if cell:
                rows.append(ensemble_summary(f"{test}, {label}", rate, cell))
    return ("\n" + table(ENSEMBLE_HEAD, rows)
            + f"\n\n(270 preset, seeds 1 to {max(r['seed'] for r in v['relaxed_runs'])}, the same DEM runs "
              f"under all; relaxed: `--stiffness-model relaxed`; relaxed contacts: `--contacts relaxed` too, the "
              f"contact closure's springs scaled by the contact network's relaxation; {provenance(e)}.)\n")


def _rose_agreement(runs):
    """ensemble_rose_agreement of one cell's runs (the DEM's and the continuum's roses, seed by seed)."""
    from dem_validation.fracture_compare import ensemble_rose_agreement
    rs = sorted(runs, key=lambda r: r["seed"])
    return ensemble_rose_agreement([r["dem"]["damage_rose"] for r in rs], [r["continuum"]["damage_rose"] for r in rs])


def _rose_cells(e):
    """Per ensemble cell (test, rate, its runs, ensemble_rose_agreement of the default runs, of the relaxed ones)."""
    def agreement(runs, test, rate):
        rs = sorted((r for r in runs if (r["test"], r["rate_per_s"]) == (test, rate)), key=lambda r: r["seed"])
        return rs, _rose_agreement(rs)
    out = []
    for test, rate in sorted({(r["test"], r["rate_per_s"]) for r in _ensemble_rows(e)}):
        rs, a = agreement(_ensemble_rows(e), test, rate)
        out.append((test, rate, rs, a, agreement(e["values"]["relaxed_runs"], test, rate)[1]))
    return out


def _rose_cells_met(cells, which=3):
    """'test R/s' of the cells whose seed-mean roses meet the rose aim (which: 3 affine, 4 relaxed)."""
    return [f"{c[0]} {c[1]:g}/s" for c in cells if c[which]["mean_r"] >= AIMS["rose_r"]]


@block("fracture_rose_ensemble", "fracture_compare")
def fracture_rose_ensemble(e):
    """The damage roses judged over the seeds (dem_validation.fracture_compare.ensemble_rose_agreement):
    one sample's r, two DEM samples' r, and the r of the seed-mean roses against its ceiling."""
    rows = []
    cells = _rose_cells(e)
    for test, rate, rs, a, rel in cells:
        rows.append((test, f"{rate:g}", len(rs), _pm([r["rose_r"] for r in rs]), _ratio(a["dem_pairwise_r"]),
                     _ratio(a["mean_r"]), _ratio(rel["mean_r"]), _ratio(a["dem_reliability"]),
                     _ratio(a["mean_r_ceiling"])))
    met = _rose_cells_met(cells)
    return ("\n" + table(("test", "rate (1/s)", "seeds", "r, one sample (mean +- sd)", "r, two DEM samples",
                          "r of the seed-mean roses, affine", "relaxed", "DEM mean rose's reliability",
                          "ceiling of the mean roses' r"), rows)
            + f"\n\nThe seed-mean roses meet the aim r >= {AIMS['rose_r']:g} in " + (", ".join(met) or "no cell")
            + f" ({len(met)} of {len(cells)} cells).\n\n(270 preset, the ensemble's runs; r, two DEM samples: the "
              "mean over every pair of seeds; reliability: split-half, Spearman-Brown; ceiling: its square root, "
              f"what a noiseless model rose would reach; {provenance(e)}.)\n")


@block("fracture_refinement_table", "fracture_refinement")
def fracture_refinement_table(e):
    """Per regularisation the element sizes side by side and the change between the two finest."""
    groups = {}
    for r in e["values"]["rows"]:
        groups.setdefault(r["regularisation"], []).append(r)
    out = []
    for label, rs in groups.items():
        rs = sorted(rs, key=lambda r: -r["element_diameters"])
        fine = [100 * (rs[-1][k] / rs[-2][k] - 1) for k in ("strength_pa", "dissipated_j_per_m")]
        out.append((label, " / ".join(f"{r['element_diameters']:g}" for r in rs),
                    " / ".join(_mpa(r["strength_pa"]) for r in rs),
                    " / ".join(f"{r['dissipated_j_per_m']:.3g}" for r in rs), f"{fine[0]:+.1f} % / {fine[1]:+.1f} %",
                    " / ".join(f"{r['band_width_diameters']:g}" for r in rs)))
    return ("\n" + table(("regularisation", "element size (diameters)", "strength (MPa)", "dissipated (J/m)",
                          "two finest: strength / dissipated", "band width (diameters)"), out)
            + f"\n\n(the continuum's tension test, 1/s, seed 1; band width in slabs of one diameter; {provenance(e)}.)\n")


@block("fracture_compare_figures", "fracture_compare")
def fracture_compare_figures(e):
    return "\n" + "\n".join(f"![{r['test']}, {r['rate_per_s']:g}/s](docs/figures/{figure_name(r['test'], r['rate_per_s'])})"
                            for r in e["values"]["runs"] if r["rate_per_s"] in (1.0, 200.0)) + "\n"


# --- sections 1-5: the DEM alone (producer fracture_dem) ----------------------------------------------

def _runs(e):
    return e["values"]["runs"]


def _tension(e, rate, seed=1, vmf=None):
    return _runs(e)[run_key("tension", rate, seed, vmf)]


def _deg(bins):
    """Bins as degree ranges from the horizontal: bin k is (-90 + 10 k, -80 + 10 k]."""
    return ", ".join(f"{k} ({-90 + 10 * k}..{-80 + 10 * k} deg)" for k in bins)


def _mm(x):
    return f"{x * 1e3:.1f} mm"


def _span(xs, fmt="{:.2f}"):
    xs = [x for x in xs if x is not None]
    lo, hi = min(xs), max(xs)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)} .. {fmt.format(hi)}"


def _books(r):
    return r["dissipation_j_per_m"]


TENSION_RATES = (0.1, 1.0, 10.0, 100.0)


@block("fracture_dem_runs", "fracture_dem")
def fracture_dem_runs(e):
    t = e["values"]["timing"]
    slow, r1 = _tension(e, 0.1), _tension(e, 1.0)
    per_step = (slow["wall_s"] - r1["wall_s"]) / (slow["steps"] - r1["steps"])
    return (f"{len(_runs(e))} runs of the command, two Brazilian disks and a logged tension run from Python, "
            f"{sum(t.values()):.0f} s on one core of a shared machine; the step costs about {1e6 * per_step:.0f} us "
            f"on the 270-disk sample (tension at 0.1/s against 1/s: {slow['steps']:,} against {r1['steps']:,} steps "
            f"in {slow['wall_s']:.1f} against {r1['wall_s']:.1f} s, process start included); {provenance(e)}")


@block("fracture_tension_table", "fracture_dem")
def fracture_tension_table(e):
    rows = []
    for rate in TENSION_RATES:
        r = _tension(e, rate)
        b = _books(r)
        fg = r["first_growth"]
        rows.append((f"{rate:g}", _mpa(r["strength_pa"]), f"{r['strain_at_peak']:.3g}", _mpa(fg["stress_pa"]),
                     f"{b['work_balance']:.3g}", f"{b['surface_energy']:.3g}",
                     f"{b['work_balance'] / b['surface_energy']:.2g}", r["severed_bonds"],
                     f"{r['band_width_diameters']:g}"))
    return "\n" + table(("rate (1/s)", "peak (MPa)", "strain at peak", "stress at first growth (MPa)",
                         "work balance (J/m)", "2T x crack length (J/m)", "ratio", "severed bonds",
                         "band (diameters)"), rows) + "\n"


def _rise(e, lo, hi):
    return 100.0 * (_tension(e, hi)["strength_pa"] / _tension(e, lo)["strength_pa"] - 1.0)


def _above_bottom(r):
    return _mm(r["band_position_m"] - r["profile_lo_m"])


@block("fracture_tension_notes", "fracture_dem")
def fracture_tension_notes(e):
    s2, s3 = (_tension(e, 1.0, s) for s in (2, 3))
    r100, r1 = _tension(e, 100.0), _tension(e, 1.0)
    v1, v100 = _tension(e, 1.0, 1, 3.0), _tension(e, 100.0, 1, 3.0)
    rise = r100["strength_pa"] - r1["strength_pa"]
    speed = rise - (v100["strength_pa"] - v1["strength_pa"])
    early = [f"{rate:g}/s" for rate in TENSION_RATES
             if _tension(e, rate)["first_growth"]["strain"] > _tension(e, rate)["strain_at_peak"]]
    text = (f"Seeds 2 and 3 at 1/s (`--seed 2|3`): peaks {_mpa(s2['strength_pa'])} and {_mpa(s3['strength_pa'])} MPa "
            f"at strains {s2['strain_at_peak']:.3g} and {s3['strain_at_peak']:.3g}, bands "
            f"{s2['band_width_diameters']:g} and {s3['band_width_diameters']:g} diameters. The strength rises by "
            f"{_rise(e, 0.1, 1.0):.0f} % from 0.1 to 1/s, {_rise(e, 1.0, 10.0):.0f} % from 1 to 10/s and "
            f"{_rise(e, 10.0, 100.0):.0f} % from 10 to 100/s, where the time to the peak "
            f"({1e6 * r100['time_at_peak_s']:.0f} us) is {r100['time_at_peak_s'] * r100['c_p'] / r100['height_m']:.1f} "
            f"p-wave transits of the sample. **What the crack speed contributes**: with v_max ten times higher "
            f"(`--v-max-fraction 3`) the peaks are {_mpa(v1['strength_pa'])} (1/s) and {_mpa(v100['strength_pa'])} MPa "
            f"(100/s), so of the {rise / 1e6:.2f} MPa rise from 1 to 100/s, {speed / 1e6:.2f} MPa "
            f"({100 * speed / rise:.0f} %) is the finite crack speed and the rest the inertia of a sample loaded "
            f"within a few transits. The band's centre is {_above_bottom(r100)} above the held bottom at 100/s and "
            + ", ".join(f"{_above_bottom(_tension(e, rate))} at {rate:g}/s" for rate in (0.1, 1.0, 10.0)) + ".")
    if early:
        text += (f" At {', '.join(early)} the window-mean peak comes before the first growth (the ringing of the "
                 f"sample is larger than the rise per window there), so that run's peak rose is empty.")
    return "\n" + text + "\n"


OTHER = (("compression", 1.0), ("brazilian", 1.0), ("spall", 200.0))


def _other(e, test, rate):
    return _runs(e)[run_key(test, rate, 1, None)]


@block("fracture_other_table", "fracture_dem")
def fracture_other_table(e):
    rows = []
    for test, rate in OTHER:
        r = _other(e, test, rate)
        b, fg = _books(r), r["first_growth"]
        label = {"compression": f"compression, {rate:g}/s",
                 "brazilian": (f"Brazilian, {rate:g}/s (D = {_mm(r['diameter_m'] or 0)}, {r['particles']} disks, "
                               f"{r['bonds_kept']} bonds, caps of {r['n_top']} and {r['n_bottom']} disks)"),
                 "spall": f"spall, {rate:g}/s (v0 = {r['v0_m_per_s'] or 0:.2g} m/s)"}[test]
        peak = _mpa(r["strength_pa"]) + {"compression": "", "brazilian": " (2P/(pi D))", "spall": " (slab syy)"}[test]
        first = "" if fg is None or test == "spall" else f"{_mpa(fg['stress_pa'])} MPa, bins {_deg(fg['bins'])}"
        rows.append((label, peak, f"{abs(r['strain_at_peak']):.3g}", first,
                     f"{b['work_balance']:.3g} / {b['surface_energy']:.3g}", f"{r['severed_bonds']} of {r['bonds']}"))
    return "\n" + table(("test", "peak (MPa)", "strain at peak", "first growth", "work balance / 2T x crack (J/m)",
                         "severed bonds"), rows) + "\n"


@block("fracture_other_notes_compression", "fracture_dem")
def fracture_other_notes_compression(e):
    c, t = _other(e, "compression", 1.0), _tension(e, 1.0)
    return (f"Compression is {c['strength_pa'] / t['strength_pa']:.1f}x the tensile strength (1/s)")


@block("fracture_other_notes_post_peak", "fracture_dem")
def fracture_other_notes_post_peak(e):
    c = _other(e, "compression", 1.0)
    return (f"after the peak the stress falls only to {100 * c['post_peak_min_fraction']:.0f} % of it and is at "
            f"{100 * c['end_fraction']:.0f} % at the run's end (the 1 % strain limit), carried by the contacts, "
            f"damage is diffuse (a {c['band_width_diameters']:g}-diameter band)")


@block("fracture_brazilian_caps", "fracture_dem")
def fracture_brazilian_caps(e):
    caps = e["values"]["brazilian_caps"]
    b = _other(e, "brazilian", 1.0)
    return ("with caps " + " / ".join(f"{c['cap_radii']:g}" for c in caps) + " / 3 mean radii deep ("
            + " / ".join(f"{c['n_top']}+{c['n_bottom']}" for c in caps) + f" / {b['n_top']}+{b['n_bottom']} disks) "
            "the same disk gave " + " / ".join(_mpa(c["strength_pa"]) for c in caps) + f" / {_mpa(b['strength_pa'])} MPa "
            "(`FractureSettings.brazilian_cap`, from Python; 3 is the default), and the first crack was at "
            + " / ".join(f"{c['first_growth_r_over_radius']:.2f}" for c in caps)
            + f" / {b['first_growth_r_over_radius']:.2f} of the disk's radius from its centre")


@block("fracture_spall_notes", "fracture_dem")
def fracture_spall_notes(e):
    s = _other(e, "spall", 200.0)
    return (f"the most damaged slab is {_mm(s['spall_depth_m'])} below the free top (severed fraction "
            f"{s['spall_severed_fraction']:.2f}) where half the pulse length c_p t0 / 2 is {_mm(s['expected_depth_m'])}")


@block("fracture_cone", "fracture_dem")
def fracture_cone(e):
    runs = [_tension(e, r) for r in TENSION_RATES]
    cones = [r["cone"] for r in runs]
    near_horizontal = sorted({k for c in cones for k in c["peak_bins"] if 5 <= k <= 12})
    f = [c["f_max"] for c in cones]
    comp = _other(e, "compression", 1.0)["cone"]
    lines = [table(("rate (1/s)", "first bins", "sxx / syy", "f_max", "1 / sqrt(f_max)", "min f / f_max, bins grown by the peak",
                    "f >= 0.5 f_max from (deg)"),
                   [(f"{r['rate_per_s']:g}", ",".join(map(str, c["first_bins"])), f"{c['sxx_over_syy']:.2f}",
                     f"{c['f_max']:.2f}", f"{c['f_max'] ** -0.5:.2f}",
                     "-" if c["f_over_fmax_grown_min"] is None else f"{c['f_over_fmax_grown_min']:.2f}",
                     f"{c['half_fmax_from_deg']:.0f}") for r, c in zip(runs, cones)]),
             "",
             (f"Tension, seed 1: the first growth's stress gives sxx / syy = {_span(c['sxx_over_syy'] for c in cones)}, "
              f"Eq. 2's mean-field ratio at its maximum f_max = {_span(f)}, so the first bond to crack carries "
              f"{_span([x ** -0.5 for x in f], '{:.1f}')} times the mean-field force; every bin grown by the peak has "
              f"f / f_max >= {min(c['f_over_fmax_grown_min'] for c in cones if c['f_over_fmax_grown_min'] is not None):.2f}; "
              + ("no bin within 40 degrees of the horizontal (bins 5 .. 12) grows by the peak"
                 if not near_horizontal else f"bins {near_horizontal}, within 40 degrees of the horizontal, grow by the peak")
              + f". Compression, 1/s: first growth in bins {_deg(comp['first_bins'])}, f_max in bin {comp['f_max_bin']}.")]
    return "\n" + "\n".join(lines) + "\n"


def _pct_of_release(r):
    b = _books(r)
    pct = lambda x, sign="+": f"{100 * x / b['stiffness_drop_release']:{sign}.1f} %"      # noqa: E731
    return (pct(b["balance_minus_release"])
            + (f" (friction {pct(b['friction'], '')}, less a switch-on gain of {pct(b['switch_on'], '')})"
               if "friction" in b else ""))


@block("fracture_energy_friction", "fracture_dem")
def fracture_energy_friction(e):
    return (", ".join(f"{_pct_of_release(_tension(e, rate))} ({rate:g}/s)" for rate in TENSION_RATES)
            + f" in tension, {_pct_of_release(_other(e, 'brazilian', 1.0))} in the Brazilian disk")


def _ratio_ws(r):
    b = _books(r)
    return b["work_balance"] / b["surface_energy"]


@block("fracture_energy_ratio", "fracture_dem")
def fracture_energy_ratio(e):
    return f"{_span((_ratio_ws(_tension(e, r)) for r in TENSION_RATES), '{:.1f}')} times"


@block("fracture_energy_threshold", "fracture_dem")
def fracture_energy_threshold(e):
    v = e["values"]
    return (f"{v['threshold_energy_over_charge_median']:.2f} times that charge (median over the "
            f"{_tension(e, 1.0)['bonds']} bonds of seed 1, from the bonds' GN and k_n: 1/2 F^2 / k_n at f = 1 against "
            f"4 T (alpha - beta0) R, `fracture_analysis.threshold_energy_over_charge`)")


@block("fracture_energy_vmax", "fracture_dem")
def fracture_energy_vmax(e):
    return (f"with v_max ten times higher the ratio falls to {_ratio_ws(_tension(e, 1.0, 1, 3.0)):.1f} (1/s) and "
            f"{_ratio_ws(_tension(e, 100.0, 1, 3.0)):.1f} (100/s). The kinetic energy radiated by the snapping bonds "
            f"is not in either route (it is K: {_tension(e, 1.0)['kinetic_j_per_m']:.2f} J/m at the end of the 1/s run)")


@block("fracture_bands", "fracture_dem")
def fracture_bands(e):
    w = lambda r: f"{r['band_width_diameters']:g}"
    ten = [w(_tension(e, r)) for r in TENSION_RATES] + [w(_tension(e, 1.0, s)) for s in (2, 3)]
    allw = [_tension(e, r)["band_width_diameters"] for r in TENSION_RATES] + \
        [_tension(e, 1.0, s)["band_width_diameters"] for s in (2, 3)]
    return (f"Tension, preset 270: **{min(allw):g} to {max(allw):g} grain diameters** ({', '.join(ten[:4])} over the "
            f"four rates, {ten[4]} and {ten[5]} on seeds 2 and 3), the slab size being the resolution: the tensile "
            f"fracture is one rough crack across the width. Compression {w(_other(e, 'compression', 1.0))}, "
            f"Brazilian {w(_other(e, 'brazilian', 1.0))}, spall {w(_other(e, 'spall', 200.0))} diameters "
            f"(diffuse damage)")


def _bend_row(label, b):
    fmt = lambda x: "-" if x is None else f"{x:.2f}"
    return (label, b["bonds"], fmt(b["median"]), fmt(b["max"]),
            "-" if b["share_above_1"] is None else f"{100 * b['share_above_1']:.0f} %", b["tension_free"])


@block("fracture_bending", "fracture_dem")
def fracture_bending(e):
    b = e["values"]["bending"]
    rows = [_bend_row("the window of the first growth", b["first_growth"]), _bend_row("the window of the peak", b["peak"]),
            _bend_row("every bond grown by the peak, at its onset", b["onset_by_peak"]),
            _bend_row("every bond grown in the run, at its onset", b["onset_whole_run"])]
    return ("\n" + table(("growing bonds in", "bonds", "median ratio", "largest", "share with ratio > 1",
                          "F_n <= 0"), rows)
            + f"\n\n(ratio = |M| (a/2) / I over F_n / a, a = 2 (alpha - beta) R_min, I = a^3 / 12, at the step whose "
              f"loads Eq. 2 let grow, `fracture_analysis.bending_at_first_growth_and_peak`: uniaxial tension at 1/s, "
              f"preset 270, seed 1, peak {_mpa(b['strength_pa'])} MPa; `python docs/regenerate.py --only fracture_dem`, "
              f"{e['date']}.)\n")


@block("fracture_bending_effect", "fracture_dem")
def fracture_bending_effect(e):
    b = e["values"]["bending"]
    r = b["onset_whole_run"]["median"]
    return (f"entered as measured, at the median growing bond (ratio {r:.2f}) the edge stress would be {1 + r:.2f} times the mean, "
            f"Eq. 2's normal term {(1 + r) ** 2:.2f} times larger and the bond's tensile threshold force "
            f"{1 / (1 + r):.2f} of today's; but with the crack in the middle of the cement (|y| < beta R) the intact "
            f"fibres' second moment is 2 R^3 (alpha^3 - beta^3) / 3 and the bending stress at the crack's tip, "
            f"where Eq. 2 acts, is {b['crack_tip_over_edge']:.3f} of the solid ligament's edge value above "
            f"(alpha = {b['alpha']:g}, beta = beta0 = {b['beta0']:g})")


@block("fracture_sample", "fracture_dem")
def fracture_sample(e):
    r = _tension(e, 1.0)
    return f"{r['bonds']} bonds, platen to platen H = {_mm(r['height_m'])}"


@block("readme_fracture", "fracture_compare", "fracture_profile")
def readme_fracture(e, e_prof):
    v = e["values"]
    runs = {(r["test"], r["rate_per_s"]): r for r in v["runs"]}
    cells = _rose_cells(e)
    t1, t100, sp = runs[("tension", 1.0)], runs[("tension", 100.0)], runs[("spall", 200.0)]
    seeds = [r["ratios"]["strength_pa"] for r in _ensemble_rows(e) if (r["test"], r["rate_per_s"]) == ("tension", 1.0)]
    met = [k for k, r in runs.items() if all(aims_met(r)[a] for a in ("strength", "energy"))]
    return (f"**Fracture, the continuum against the DEM** (`docs/fracture.md`; {provenance(e)}). Same seeded "
            f"270-disk sample, nothing fitted: the continuum takes the sample's fabric and bond constants, a crack "
            f"band of two grain diameters (the DEM's tensile band) and the force concentration "
            f"c = {v['concentration']['median']:.3f} measured on the sample by statics. Tension at 1/s: strength "
            f"{_mpa(t1['continuum']['strength_pa'])} against {_mpa(t1['dem']['strength_pa'])} MPa "
            f"({_ratio(t1['ratios']['strength_pa'])}x), dissipated {t1['continuum']['dissipated_j_per_m']:.3g} "
            f"against {t1['dem']['dissipated_j_per_m']:.3g} J/m ({_ratio(t1['ratios']['dissipated_j_per_m'])}x); "
            f"at 100/s {_ratio(t100['ratios']['strength_pa'])}x and {_ratio(t100['ratios']['dissipated_j_per_m'])}x; "
            f"the 1/s strength ratio over {len(seeds)} seeded samples "
            + _pm(seeds) + f" ({_ratio(min(seeds))} to {_ratio(max(seeds))})"
            + "; with the sample's relaxed moduli instead "
            + "; ".join(f"{rate:g}/s " + _pm(rel) + f" (within 15 % on "
                        f"{_within(rel, 'strength')} of {len(rel)})"
                        for rate, rel in ((rate, [r["ratios"]["strength_pa"] for r in v["relaxed_runs"]
                                                  if (r["test"], r["rate_per_s"]) == ("tension", rate)])
                                          for rate in (1.0, 100.0)))
            + f"; spall at 200/s {_ratio(sp['ratios']['strength_pa'])}x and "
              f"{_ratio(sp['ratios']['dissipated_j_per_m'])}x. Strength and energy within 15 % / 25 % in "
              f"{len(met)} of {len(runs)} (test, rate) cells on seed 1 ("
            + ", ".join(f"{t} {r:g}/s" for t, r in met) + "). Where bonds are compressed, a severed bin carries "
              "the DEM's frictional grain contact (the contact closure): compression at 1/s with each element row's "
              "c, over " + _compression_seeds(e_prof, 1.0) + "; the Brazilian disk's strength "
            + " and ".join(f"{_ratio(runs[('brazilian', r)]['ratios']['strength_pa'])}x at {r:g}/s" for r in (1.0, 100.0))
            + " on seed 1 (the excess of its first crack's stress); over the " + _cell_seeds(e, "brazilian", 1.0)
            + " at 1/s. With the sample's relaxed moduli under the contact closure, over the seeds at 1/s: the "
              "Brazilian disk's " + _cell_seeds(e, "brazilian", 1.0, "relaxed_runs") + "; compression with the "
              "sample's one c " + _cell_seeds(e, "compression", 1.0, "relaxed_runs") + ", with each row's c "
            + _compression_seeds(e_prof, 1.0, "relaxed")
            + ("; with the contacts relaxed too (`--contacts relaxed`), the Brazilian disk's "
               + _cell_seeds(e, "brazilian", 1.0, "relaxed_contact_runs") if e["values"].get("relaxed_contact_runs")
               else "")
            + ". The damage roses: two DEM samples' roses correlate at "
            + _pm([c[3]["dem_pairwise_r"] for c in cells]) + " over the cells (one sample's rose is noisy); the "
              f"seed-mean roses meet r >= {AIMS['rose_r']:g} in {len(_rose_cells_met(cells))} of {len(cells)} cells "
              f"with the affine moduli, {len(_rose_cells_met(cells, 4))} with the relaxed.")


def _cell_seeds(e, test, rate, runs=None):
    """'N seeds, strength r +- s (within 15 % on k), energy ...' of one ensemble cell (of the
    default runs, or of e's values[runs], e.g. "relaxed_runs")."""
    rs = _ensemble_rows(e) if runs is None else e["values"][runs]
    return _ratio_summary([r for r in rs if (r["test"], r["rate_per_s"]) == (test, rate)])


def _compression_seeds(e_prof, rate, moduli="affine"):
    return _ratio_summary(_compression_runs(e_prof, moduli, rate))


def _compression_runs(e_prof, moduli, rate=None):
    """fracture_profile's compression runs (each row's c) under one moduli model, at one rate or all."""
    return [r for r in e_prof["values"]["compression"]
            if r["moduli"] == moduli and rate in (None, r["rate_per_s"])]


def _ratio_summary(rs):
    """'N seeds strength r +- s x (within 15 % on k), energy ...' over the runs rs of one cell."""
    q = [r["ratios"]["strength_pa"] for r in rs]
    w = [r["ratios"]["dissipated_j_per_m"] for r in rs]
    return (f"{len(rs)} seeds strength " + _pm(q)
            + f"x (within 15 % on {_within(q, 'strength')}), energy "
            + _pm(w) + f"x (within 25 % on {_within(w, 'energy')})")


# --- the force concentration row by row (--concentration profile) ------------------------------

def _profile_cells(e_prof, e_cmp):
    """{(rate, label): runs}: the tension ensemble under the sample's one c (fracture_compare) and
    under each row's own (fracture_profile), with each moduli."""
    cmp_v = e_cmp["values"]
    cells = {}
    for r in _ensemble_rows(e_cmp):
        if r["test"] == "tension":
            cells.setdefault((r["rate_per_s"], "c uniform, affine"), []).append(r)
    for r in cmp_v["relaxed_runs"]:
        if r["test"] == "tension":
            cells.setdefault((r["rate_per_s"], "c uniform, relaxed"), []).append(r)
    for r in e_prof["values"]["ensemble"]:
        cells.setdefault((r["rate_per_s"], f"c per row, {r['moduli']}"), []).append(r)
    return cells


PROFILE_LABELS = ("c uniform, affine", "c uniform, relaxed", "c per row, affine", "c per row, relaxed")


@block("fracture_profile_table", "fracture_profile", "fracture_compare")
def fracture_profile_table(e_prof, e_cmp):
    """The tension ensemble under the four continuum variants at both rates, then the strength's
    rise from the lower rate to the higher one, seed by seed, in the DEM and each variant."""
    cells = _profile_cells(e_prof, e_cmp)
    rates = sorted({rate for rate, _ in cells})
    rows = [ensemble_summary(f"tension, {label}", rate, cells[(rate, label)]) for rate in rates for label in PROFILE_LABELS]
    lo, hi = rates[0], rates[-1]

    def rises(label, side):
        by_seed = {(rate, r["seed"]): r[side]["strength_pa"] for rate in (lo, hi) for r in cells[(rate, label)]}
        return [by_seed[(hi, s)] / by_seed[(lo, s)] for (rate, s) in by_seed if rate == lo]
    rise_rows = [("DEM", "{:.2f} +- {:.2f}".format(*_mean_sd(rises(PROFILE_LABELS[0], "dem"))))]
    rise_rows += [(f"continuum, {label}", "{:.2f} +- {:.2f}".format(*_mean_sd(rises(label, "continuum"))))
                  for label in PROFILE_LABELS]
    return ("\n" + table(ENSEMBLE_HEAD, rows)
            + f"\n\nThe strength at {hi:g}/s over that at {lo:g}/s, seed by seed (mean +- standard deviation):\n\n"
            + table(("solver", f"strength {hi:g}/s / {lo:g}/s"), rise_rows)
            + f"\n\n(270 preset, seeds 1 to {max(r['seed'] for r in e_prof['values']['ensemble'])}, the same DEM runs "
              f"under every variant; {provenance(e_prof, e_cmp)}.)\n")


def _depth_r(pairs):
    from dem_validation.fracture_compare import rose_correlation
    r = rose_correlation([p[0] for p in pairs], [p[1] for p in pairs]) if len(pairs) > 2 else None
    return "-" if r is None else f"{r:.2f}"


def _height(x):
    return "-" if x is None else f"{x * 1e3:.1f}"


@block("fracture_profile_bands", "fracture_profile")
def fracture_profile_bands(e):
    """Seed by seed: the most concentrated slab and the bands' heights in both solvers at both
    rates (the continuum's with each row's own c and the relaxed moduli)."""
    runs = [r for r in e["values"]["ensemble"] if r["moduli"] == "relaxed"]
    rates = sorted({r["rate_per_s"] for r in runs})
    rows, near, chance = [], {rate: 0 for rate in rates}, {rate: 0.0 for rate in rates}
    depth_energy = {(rate, side): [] for rate in rates for side in ("dem", "continuum")}
    for seed in sorted({r["seed"] for r in runs}):
        by_rate = {r["rate_per_s"]: r for r in runs if r["seed"] == seed}
        prof = by_rate[rates[0]]["profile"]
        slab = prof["slab_bottoms_m"][1] - prof["slab_bottoms_m"][0]
        c = prof["c"]
        k = max(range(len(c)), key=lambda i: c[i])
        cells = [seed, f"{_height((k + 0.5) * slab)} ({c[k]:.2f}; {min(c):.2f} .. {max(c):.2f})"]
        for rate in rates:
            d, q = by_rate[rate]["dem"]["band_height_m"], by_rate[rate]["continuum"]["band_height_m"]
            cells.append(f"{_height(d)} / {_height(q)}")
            near[rate] += d is not None and q is not None and abs(d - q) <= slab
            for side, h in (("dem", d), ("continuum", q)):      # the band's depth below the top slab's top
                if h is not None:
                    depth_energy[(rate, side)].append((len(c) * slab - h, by_rate[rate][side]["dissipated_j_per_m"]))
            # a band at a random height of the sample: the share of its height within one slab of the DEM's band
            top = len(c) * slab
            chance[rate] += 0.0 if d is None else (min(d + slab, top) - max(d - slab, 0.0)) / top
        rows.append(tuple(cells))
    return ("\n" + table(("seed", "most concentrated slab (mm; its c; c over the slabs)",
                          *(f"band {rate:g}/s DEM / continuum (mm)" for rate in rates)), rows)
            + "\n\n(heights of slab and band centres above the sample's lowest disk centre, slabs one mean grain "
              "diameter thick; the continuum's bands with c per row and the relaxed moduli; bands within one "
              "diameter of each other: " + ", ".join(f"{near[r]} of {len(rows)} seeds at {r:g}/s" for r in rates)
            + "; a band at a random height would be, on average: "
            + ", ".join(f"{chance[r]:.1f} of {len(rows)} at {r:g}/s" for r in rates)
            + "; Pearson r of the dissipation against the band's depth below the pulled top, over the seeds: "
            + ", ".join(f"{side} {_depth_r(depth_energy[(r, side)])} at {r:g}/s" for r in rates
                        for side in ("dem", "continuum"))
            + f"; {provenance(e)}.)\n")


@block("fracture_rate_sweep", "fracture_profile")
def fracture_rate_sweep(e):
    """Seed 1's tensile strength over four decades of rate: the DEM and each continuum variant."""
    from .p_fracture import SWEEP_VARIANTS
    sweep = e["values"]["sweep"]
    rows = []
    for rate in sorted({r["rate_per_s"] for r in sweep}):
        rs = {(r["concentration_mode"], r["moduli"]): r for r in sweep if r["rate_per_s"] == rate}
        dem = next(iter(rs.values()))["dem"]["strength_pa"]
        rows.append((f"{rate:g}", _mpa(dem), *(f"{_mpa(rs[v]['continuum']['strength_pa'])} "
                                              f"({_ratio(rs[v]['ratios']['strength_pa'])})" for v in SWEEP_VARIANTS)))
    head = ("rate (1/s)", "DEM (MPa)", *(f"c {'per row' if c == 'profile' else 'uniform'}, {m} (MPa; ratio)"
                                        for c, m in SWEEP_VARIANTS))
    return ("\n" + table(head, rows) + "\n\n![tensile strength against rate](docs/figures/fracture_rate_sweep.png)\n\n"
            + f"(270 preset, seed 1; {provenance(e)}.)\n")


@block("fracture_rate_sweep_growth", "fracture_profile")
def fracture_rate_sweep_growth(e):
    """Seed 1's rate sweep, each row's c and the relaxed moduli: where and when each solver first
    grows a crack and peaks, and where its band forms."""
    rows = []
    runs = sorted((r for r in e["values"]["sweep"] if (r["concentration_mode"], r["moduli"]) == ("profile", "relaxed")),
                  key=lambda r: r["rate_per_s"])
    for r, label in [(r, "") for r in runs] + [(r, ", v_max x 10") for r in e["values"].get("sweep_vmax", [])]:
        d, c = r["dem"], r["continuum"]
        rows.append((f"{r['rate_per_s']:g}{label}",
                     f"{_mpa(d['first_growth_stress_pa'])} at {d['first_growth_strain']:.3g} / "
                     f"{_mpa(c['first_growth_stress_pa'])} at {c['first_growth_strain']:.3g}",
                     f"{d['strain_at_peak'] / d['first_growth_strain']:.2f} / "
                     f"{c['strain_at_peak'] / c['first_growth_strain']:.2f}",
                     f"{_mpa(d['strength_pa'])} / {_mpa(c['strength_pa'])}",
                     f"{d['band_height_m'] * 1e3:.1f} / {c['band_height_m'] * 1e3:.1f}"))
    return ("\n" + table(("rate (1/s)", "first growth DEM / continuum (MPa at strain)",
                          "strain at peak over first growth's, DEM / continuum", "peak DEM / continuum (MPa)",
                          "band height DEM / continuum (mm)"), rows)
            + f"\n\n(270 preset, seed 1, each row's c and the relaxed moduli; band height above the sample's "
              f"lowest disk centre, the pulled top at the platen-to-platen H of section 2; {provenance(e)}.)\n")


@block("readme_fracture_profile", "fracture_profile", "fracture_compare")
def readme_fracture_profile(e_prof, e_cmp):
    cells = _profile_cells(e_prof, e_cmp)
    label = "c per row, relaxed"
    rates = sorted({rate for rate, _ in cells})
    parts = []
    for rate in rates:
        q = [r["ratios"]["strength_pa"] for r in cells[(rate, label)]]
        parts.append(f"{rate:g}/s " + _pm(q)
                     + f" (within 15 % on {_within(q, 'strength')} of {len(q)})")

    def rise(lab, side):
        s = {(rate, r["seed"]): r[side]["strength_pa"] for rate in rates for r in cells[(rate, lab)]}
        return _mean_sd([s[(rates[-1], n)] / s[(rates[0], n)] for (rate, n) in s if rate == rates[0]])[0]
    return (f"**The force concentration element row by element row** (`docs/fracture.md` section 6; "
            f"{provenance(e_prof)}): the same statics, slab by slab, give each row of the continuum's block "
            f"the c of the sample's slab at its height. With the relaxed moduli the tension strength ratio over "
            f"the 8 seeds is " + "; ".join(parts) + f"; from {rates[0]:g} to {rates[-1]:g}/s the strength rises "
            f"{rise(label, 'dem'):.2f}x in the DEM and {rise(label, 'continuum'):.2f}x in the continuum "
            f"({rise('c uniform, relaxed', 'continuum'):.2f}x with the sample's one c).")


@block("fracture_profile_compression", "fracture_profile", "fracture_compare")
def fracture_profile_compression(e_prof, e_cmp):
    """Seed 1's compression test: first growth and peak in the DEM and the continuum under the
    sample's one (tensile) c and under each row's c measured under the compression's own strain."""
    one = {r["rate_per_s"]: r for r in e_cmp["values"]["runs"] if r["test"] == "compression"}
    rows = []
    for r in (x for x in _compression_runs(e_prof, "affine") if x["seed"] == 1):
        u = one[r["rate_per_s"]]

        def growth(b):
            return f"{_mpa(b['first_growth_stress_pa'])} at {b['first_growth_strain']:.3g}"
        rows.append((f"{r['rate_per_s']:g}", growth(r["dem"]), growth(u["continuum"]), growth(r["continuum"]),
                     f"{_mpa(r['dem']['strength_pa'])} / {_mpa(u['continuum']['strength_pa'])} / "
                     f"{_mpa(r['continuum']['strength_pa'])}",
                     f"{max(r['profile']['c']):.2f}"))
    return ("\n" + table(("rate (1/s)", "first growth, DEM (MPa at strain)", "continuum, one c",
                          "continuum, c per row", "peak DEM / one c / c per row (MPa)", "largest row c"), rows)
            + f"\n\n(270 preset, seed 1, the affine moduli with the contact closure; {provenance(e_prof, e_cmp)}.)\n")


@block("fracture_profile_compression_seeds", "fracture_profile")
def fracture_profile_compression_seeds(e):
    """The compression test with each row's c over the seeds, under each moduli: the ensemble's means."""
    runs = e["values"]["compression"]
    rates = sorted({r["rate_per_s"] for r in runs})
    models = [m for m in ("affine", "relaxed") if _compression_runs(e, m)]
    rows = [ensemble_summary(f"compression, c per row, {m}", rate, _compression_runs(e, m, rate))
            for m in models for rate in rates]

    def first_peak(m, rate):
        rs = _compression_runs(e, m, rate)
        q = [r["ratios"]["first_peak_pa"] for r in rs]
        at = [r["continuum"]["strain_at_peak"] / r["dem"]["strain_at_peak"] for r in rs]
        return (f"{m} {rate:g}/s " + _pm(q)
                + f" (within 15 % on {_within(q, 'strength')}; the maximum's strain over the "
                  f"DEM's " + _pm(at) + ")")
    return ("\n" + table(ENSEMBLE_HEAD, rows)
            + "\n\nThe first peak (the load where it first falls 10 % below its running maximum after the first "
              "growth) over the DEM's: " + "; ".join(first_peak(m, rate) for m in models for rate in rates)
            + f".\n\n(270 preset, seeds {min(r['seed'] for r in runs)} to {max(r['seed'] for r in runs)}, each its "
              f"own sample and profile, the contact closure; {provenance(e)}.)\n")


@block("fracture_compression_rate_variants", "fracture_profile")
def fracture_compression_rate_variants(e):
    """Seed 1's compression with each row's c at 1 and 100/s under the crack band, without it and
    with a ten times faster crack: each solver's strength and its rise from 1 to 100/s."""
    by = {}
    for r in e["values"]["compression_variants"]:
        by.setdefault(r["variant"], {})[r["rate_per_s"]] = r
    rows = []
    for label, runs in by.items():
        lo, hi = runs[1.0], runs[100.0]
        rows.append((label, f"{_mpa(lo['dem']['strength_pa'])} / {_mpa(hi['dem']['strength_pa'])}",
                     f"{_mpa(lo['continuum']['strength_pa'])} / {_mpa(hi['continuum']['strength_pa'])}",
                     f"{hi['dem']['strength_pa'] / lo['dem']['strength_pa']:.2f} / "
                     f"{hi['continuum']['strength_pa'] / lo['continuum']['strength_pa']:.2f}",
                     f"{_mpa(hi['continuum']['first_peak_pa'])}",
                     f"{hi['dem']['strain_at_peak']:.3g} / {hi['continuum']['strain_at_peak']:.3g}"))
    return ("\n" + table(("variant", "DEM 1 / 100/s (MPa)", "continuum 1 / 100/s (MPa)",
                          "rise 100/s over 1/s, DEM / continuum", "continuum's first peak at 100/s (MPa)",
                          "strain at the maximum at 100/s, DEM / continuum"), rows)
            + f"\n\n(270 preset, seed 1, each row's c, the affine moduli and the contact closure; {provenance(e)}.)\n")


@block("fracture_brazilian_first_crack", "fracture_compare", "fracture_dem")
def fracture_brazilian_first_crack(e_cmp, e_dem):
    """The Brazilian disk's first crack at 1/s: where the statics put it, where the DEM and the
    continuum grew it, and the two disks' secant stiffness there."""
    st = e_cmp["values"]["concentration"]["brazilian_statics"]
    run = next(r for r in e_cmp["values"]["runs"] if (r["test"], r["rate_per_s"]) == ("brazilian", 1.0))
    d, c = run["dem"], run["continuum"]
    r_dem = e_dem["values"]["runs"][run_key("brazilian", 1.0, 1, None)]["first_growth_r_over_radius"]
    k = lambda b: b["first_growth_stress_pa"] / b["first_growth_strain"] / 1e9   # noqa: E731
    return (f"linear statics of the disk between its two rigid caps put the first crack "
            f"at strain {st['strain']:.3g} in a bond {st['r_over_radius']:.2f} of the radius from the centre; the "
            f"DEM run grew it at strain {d['first_growth_strain']:.3g}, {r_dem:.2f} of the radius from the centre, "
            f"and the continuum at strain {c['first_growth_strain']:.3g} "
            f"({c['first_growth_strain'] / d['first_growth_strain']:.2f} of the DEM's), but at "
            f"{c['first_growth_stress_pa'] / d['first_growth_stress_pa']:.2f} times its stress: the continuum's disk is "
            f"stiffer between its caps (2P/(pi D) over closure / D at the first growth: {k(c):.2f} against "
            f"{k(d):.2f} GPa)")


@block("fracture_brazilian_seeds", "fracture_compare", "fracture_brazilian_statics")
def fracture_brazilian_seeds(e_cmp, e_st):
    """The Brazilian disk at 1/s seed by seed: the statics' first-crack strain, the DEM's and the
    continuum's first growth (affine and relaxed), the two disks' secant there, and the peaks."""
    statics = {r["seed"]: r for r in e_st["values"]["seeds"]}

    def cell(runs):
        return {r["seed"]: r for r in runs if (r["test"], r["rate_per_s"]) == ("brazilian", 1.0)}
    aff, rel = cell(_ensemble_rows(e_cmp)), cell(e_cmp["values"]["relaxed_runs"])
    k = lambda b: f"{b['first_growth_stress_pa'] / b['first_growth_strain'] / 1e9:.2f}"   # noqa: E731
    rows = []
    for n in sorted(aff):
        d, ca, cr = aff[n]["dem"], aff[n]["continuum"], rel[n]["continuum"]
        rows.append((n, f"{statics[n]['strain']:.3g}", f"{d['first_growth_strain']:.3g}",
                     f"{ca['first_growth_strain']:.3g} / {cr['first_growth_strain']:.3g}",
                     f"{k(d)} / {k(ca)} / {k(cr)}",
                     f"{_mpa(d['strength_pa'])} / {_mpa(ca['strength_pa'])} / {_mpa(cr['strength_pa'])}"))
    return ("\n" + table(("seed", "statics: first-crack strain", "DEM's first growth strain",
                          "continuum's, affine / relaxed", "secant at first growth, DEM / affine / relaxed (GPa)",
                          "peak DEM / affine / relaxed (MPa)"), rows)
            + f"\n\n(270 preset, 1/s, each seed its own disk; secant: 2P/(pi D) over closure / D; "
              f"{provenance(e_st)}; {provenance(e_cmp)}.)\n")


@block("fracture_brazilian_energy", "fracture_compare")
def fracture_brazilian_energy(e):
    """The Brazilian disk's energy books over the seeds: the caps' work, the energy stored at the
    run's end, the bonds' release, the work balance, and where each run ended."""
    v = e["values"]
    rows = []
    for rate in (1.0, 100.0):
        cell = lambda runs: [r for r in runs if (r["test"], r["rate_per_s"]) == ("brazilian", rate)]  # noqa: E731
        for label, runs, side in (("DEM", cell(_ensemble_rows(e)), "dem"),
                                  ("continuum, affine", cell(_ensemble_rows(e)), "continuum"),
                                  ("continuum, relaxed", cell(v["relaxed_runs"]), "continuum"),
                                  ("continuum, relaxed, relaxed contacts", cell(v.get("relaxed_contact_runs", [])),
                                   "continuum")):
            if not runs:
                continue
            en = [r[side]["energies_j_per_m"] for r in runs]
            rows.append((f"{rate:g}", label, len(runs), _ms([x["work"] for x in en], _g3),
                         _ms([x["stored"] for x in en], _g3),
                         _ms([x["released" if side == "dem" else "fracture"] for x in en], _g3),
                         _ms([x["dissipated_balance"] for x in en], _g3),
                         _ms([r["end"][side]["strain"] for r in runs], _g3),
                         _pm([r["end"][side]["over_peak"] for r in runs])))
    return ("\n" + table(("rate (1/s)", "solver", "seeds", "caps' work (J/m)", "stored at the end (J/m)",
                          "bonds' release (J/m)", "work balance (J/m)", "strain at the end", "end stress over peak"),
                          rows)
            + f"\n\n(270 preset, the ensemble's Brazilian runs, mean +- standard deviation over the seeds; a run ends "
              f"when its stress falls below 0.2 of the peak past 1.2 times the peak strain, or at 1 % strain; "
              f"{provenance(e)}.)\n")


@block("fracture_brazilian_cap_stiffness", "fracture_dem")
def fracture_brazilian_cap_stiffness(e):
    """The Brazilian disk's first crack under three cap depths: the statics' strain and place, the
    DEM's and the continuum's strain and stress, and their secant stiffness there."""
    rows = []
    for r in e["values"]["brazilian_first_cracks"]:
        st, d, c = r["statics"], r["dem"], r["continuum"]
        k = lambda b: f"{b['stress_pa'] / b['strain'] / 1e9:.2f}"   # noqa: E731
        rows.append((f"{r['cap_radii']:g}", f"{st['strain']:.3g} ({st['r_over_radius']:.2f})",
                     f"{d['strain']:.3g} / {c['strain']:.3g}", f"{_mpa(d['stress_pa'])} / {_mpa(c['stress_pa'])}",
                     f"{k(d)} / {k(c)}"))
    return ("\n" + table(("cap depth (mean radii)", "statics: first-crack strain (r / R)",
                          "first growth strain DEM / continuum", "its stress DEM / continuum (MPa)",
                          "secant 2P/(pi D) over closure / D, DEM / continuum (GPa)"), rows)
            + f"\n\n(270 preset, seed 1, 1/s; {provenance(e)}.)\n")


@block("fracture_compile_history", "fracture_compile_history")
def fracture_compile_history(e):
    """Seed 1's tests at 1/s in both solvers under each compile history: strength and dissipation."""
    from .p_fracture import HISTORIES, HISTORY_TESTS
    hs = e["values"]["histories"]
    rows = []
    for test in HISTORY_TESTS:
        for side in ("dem", "continuum"):
            q = [hs[h][test][side][0] for h in HISTORIES]
            w = [hs[h][test][side][1] for h in HISTORIES]
            rows.append((test, side, " / ".join(_mpa(x) for x in q), f"{100 * (max(q) / min(q) - 1):.1f} %",
                         " / ".join(f"{x:.3g}" for x in w), f"{100 * (max(w) / min(w) - 1):.1f} %"))
    return ("\n" + table(("test (1/s)", "solver", "strength per history (MPa)", "spread",
                          "dissipated per history (J/m)", "spread"), rows)
            + f"\n\n(270 preset, seed 1, 1/s; histories {', '.join(HISTORIES)}; spread: largest over smallest, "
              f"less 1; {provenance(e)}.)\n")


@block("fracture_brazilian_caps_models", "fracture_compare", "fracture_brazilian_caps_models")
def fracture_brazilian_caps_models(e_cmp, e_caps):
    """The continuum's Brazilian disks under each cap model (held in x: the ensemble's; sliding),
    each against the same seed's DEM disk: strength and energy ratios, where the runs ended,
    the first growth's strain, the rose r."""
    from dem_validation.fracture_compare import rose_correlation
    from .p_fracture import CAP_MODELS, CAP_MODULI
    cells = [r for r in _ensemble_rows(e_cmp) if r["test"] == "brazilian"]
    dem = {(r["seed"], r["rate_per_s"]): r for r in cells}
    runs = {("held", "affine", r["seed"], r["rate_per_s"]): dict(r["continuum"], end=r["end"]["continuum"]) for r in cells}
    runs.update({("held", "relaxed", r["seed"], r["rate_per_s"]): dict(r["continuum"], end=r["end"]["continuum"])
                 for r in e_cmp["values"]["relaxed_runs"] if r["test"] == "brazilian"})
    runs.update({(r["caps"], r["moduli"], r["seed"], r["rate_per_s"]): dict(r["continuum"], end=r["end"])
                 for r in e_caps["values"]["runs"]})
    rows = []
    for rate in sorted({k[1] for k in dem}):
        seeds = sorted(n for n, q in dem if q == rate)
        ds = [dem[(n, rate)]["dem"] for n in seeds]
        ends = [dem[(n, rate)]["end"]["dem"] for n in seeds]
        rows.append((f"{rate:g}", "DEM", "", len(seeds), "", "", _ms([d["first_growth_strain"] for d in ds], _g3),
                     _ms([x["strain"] for x in ends], _g3), _pm([x["over_peak"] for x in ends]), ""))
        for moduli in CAP_MODULI:
            for caps in ("held",) + CAP_MODELS:
                cs = [runs[(caps, moduli, n, rate)] for n in seeds]
                q_s = [c["strength_pa"] / d["strength_pa"] for c, d in zip(cs, ds)]
                q_e = [c["dissipated_j_per_m"] / d["dissipated_j_per_m"] for c, d in zip(cs, ds)]
                r = [rose_correlation(d["damage_rose"], c["damage_rose"]) for c, d in zip(cs, ds)]
                rows.append((f"{rate:g}", f"continuum, {moduli}", caps, len(seeds),
                             f"{_pm(q_s)} ({_within(q_s, 'strength')})", f"{_pm(q_e)} ({_within(q_e, 'energy')})",
                             _ms([c["first_growth_strain"] for c in cs], _g3),
                             _ms([c["end"]["strain"] for c in cs], _g3), _pm([c["end"]["over_peak"] for c in cs]),
                             _pm(r)))
    return ("\n" + table(("rate (1/s)", "solver", "caps", "seeds", "strength over DEM (seeds within 15 %)",
                          "dissipated over DEM (within 25 %)", "first growth strain", "strain at the end",
                          "end stress over peak", "rose r"), rows)
            + f"\n\n(270 preset, seeds 1 to 8, mean +- standard deviation over the seeds; held: every cap node "
              f"held in x, the ensemble's runs; sliding: `--caps sliding`, the cap nodes free in x, the disk's "
              f"centre node held; {provenance(e_cmp)}; {provenance(e_caps)}.)\n")


@block("fracture_brazilian_dem_caps", "fracture_brazilian_dem_caps")
def fracture_brazilian_dem_caps(e):
    """The DEM disks at their runs' end, per rate over the seeds: cap links severed, all bonds
    severed, the links' share of the caps' load, the end stress over the peak."""
    rows = []
    runs = e["values"]["runs"]
    for rate in sorted({r["rate_per_s"] for r in runs}):
        rs = [r for r in runs if r["rate_per_s"] == rate]
        rows.append((f"{rate:g}", len(rs), _ms([r["cap_bonds"] for r in rs], lambda x: f"{x:.0f}"),
                     _pm([r["cap_bonds_severed_fraction"] for r in rs]), _pm([r["severed_fraction"] for r in rs]),
                     _pm([r["cap_load_share_bonds"] for r in rs]), _pm([r["end_over_peak"] for r in rs])))
    return ("\n" + table(("rate (1/s)", "seeds", "cap links (bonds from a cap disk to the body)", "cap links severed",
                          "all bonds severed", "the links' share of the caps' load", "end stress over peak"), rows)
            + f"\n\n(270 preset, the DEM's Brazilian runs at their end, mean +- standard deviation over the seeds; "
              f"{provenance(e)}.)\n")


@block("fracture_brazilian_load_path", "fracture_brazilian_load_path")
def fracture_brazilian_load_path(e):
    """Per rate and solver over the seeds, at the runs' end: the end stress over the peak, the
    mid-section's load over the peak load, the bonds' share of it, what the contacts carry over
    the peak load, and the DEM's section load over its caps'."""
    rows = []
    runs = e["values"]["runs"]
    from .p_fracture import LOAD_PATH_SOLVERS
    for rate in sorted({r["rate_per_s"] for r in runs}):
        for solver in LOAD_PATH_SOLVERS:
            rs = [r for r in runs if r["rate_per_s"] == rate and r["solver"] == solver]
            if not rs:
                continue
            load = [r["section_load_n_per_m"] / r["peak_load_n_per_m"] for r in rs]
            share = [r["section_share_bonds"] for r in rs]
            caps = (_pm([r["section_load_n_per_m"] / r["caps_load_n_per_m"] for r in rs]) if solver == "dem" else "")
            carrying = [r["severed_touching_fraction"] if solver == "dem"
                        else r["severed_compressed_fraction"] * r["touching_fraction"] for r in rs]
            rows.append((f"{rate:g}", "DEM" if solver == "dem" else solver, len(rs),
                         _pm([r["end_over_peak"] for r in rs]), _pm(load), _pm(share),
                         _pm([x * (1.0 - y) for x, y in zip(load, share)]), caps,
                         _pm([r["severed_fraction"] for r in rs]), _pm(carrying)))
    return ("\n" + table(("rate (1/s)", "solver", "seeds", "end stress over peak", "mid-section load over the peak load",
                          "the bonds' share of it", "the contacts' load over the peak load",
                          "mid-section load over the caps' (DEM)", "bonds across it severed",
                          "of those, pairs in contact"), rows)
            + f"\n\n(270 preset, the Brazilian runs at their end, mean +- standard deviation over the seeds; the "
              f"DEM's section load: the y forces of the bonds and contacts of the pairs across the horizontal line "
              f"through the disk's centre; the continuum's: the area-weighted mean S22 of the law points within one "
              f"grain radius of it times the diameter, its bonds' part through the cemented bins' moduli; bonds across "
              f"it: the DEM's crossing the line, the continuum's bins weighted by |sin theta|; pairs in contact: the "
              f"DEM's severed pairs whose disks touch, the continuum's compressed severed bins times phi; the peak load "
              f"pi D sigma_peak / 2; {provenance(e)}.)\n")


@block("fracture_contact_relaxation", "fracture_brazilian_load_path")
def fracture_contact_relaxation(e):
    """The contact networks' relaxation (fracture_continuum.contact_relaxation) over the seeds."""
    r = e["values"]["contact_relaxation"]
    return f"{min(r.values()):.2f} to {max(r.values()):.2f} on the {len(r)} seeded 270-disk samples"


@block("fracture_spall_decades", "fracture_spall_decades")
def fracture_spall_decades(e):
    """Spall at rates a decade apart: each solver's peak slab tension, its strain, the dissipation
    and the most damaged slab's damage, or why the run stopped."""
    rows = []
    for r in e["values"]["runs"]:
        for side, name in (("dem", "DEM"), ("continuum", "continuum"), ("continuum_safety_0.5", "continuum, safety 0.5")):
            if side not in r:
                continue
            b = r[side]
            if "strength_pa" not in b:
                rows.append((f"{r['rate_per_s']:g}", name, "stopped: " + b["stopped"], "", "", ""))
                continue
            rows.append((f"{r['rate_per_s']:g}", name, _mpa(b["strength_pa"]), f"{b['strain_at_peak']:.3g}",
                         f"{b['dissipated_j_per_m']:.3g}", f"{b['worst_slab_damage']:.2f}"))
    checks = [(f"{c['rate_per_s']:g}", c["closure"], f"{c.get('safety', 0.5):g}", f"{c['work']:.4g}", f"{c['kinetic']:.4g}",
               f"{c['dissipated_balance']:.4g}", f"{c['fracture']:.4g}", f"{c['friction']:.3g}", f"{c['switch_on']:.4g}",
               f"{100 * c['balance_error'] / c['work']:.1f} %")
              for c in sorted(e["values"].get("energy_checks", []),
                              key=lambda c: (c["rate_per_s"], c["closure"], -c.get("safety", 0.5)))]
    return ("\n" + table(("rate (1/s)", "solver", "peak slab tension (MPa)", "slab strain there", "dissipated (J/m)",
                          "most damaged slab"), rows)
            + ("\n\nThe continuum's energy books in the same test:\n\n"
               + table(("rate (1/s)", "closure", "time step safety", "work (J/m)", "kinetic at the end (J/m)", "work balance (J/m)",
                        "the law's release (J/m)", "contacts' friction (J/m)", "contacts' switch-on gain (J/m)",
                        "books' error, of the work"), checks) if checks else "")
            + f"\n\n(270 preset, seed 1, the comparison's default set-up (one c, the affine moduli, the contact "
              f"closure); most damaged slab: the DEM's fraction of severed bonds, the continuum's mean damage grown, in "
              f"slabs one grain diameter thick; {provenance(e)}.)\n")


@block("fracture_energy_residuals", "fracture_compare")
def fracture_energy_residuals(e):
    """Each solver's energy books in the ensemble's runs, per test and rate, as fractions of the
    work (mean +- sd over the seeds): the bonds' release, the contacts' friction and switch-on
    gain, the work balance, and what the books leave unexplained."""
    groups = {}
    for r in _ensemble_rows(e):
        for side in ("dem", "continuum"):
            en = r[side]["energies_j_per_m"]
            release = en["released"] if side == "dem" else en["fracture"]
            groups.setdefault((r["test"], r["rate_per_s"], side), []).append(
                [100.0 * x / en["work"] for x in (release, en["friction"], en["switch_on"], en["dissipated_balance"],
                                                   en["balance_error"])])
    pct = lambda x: f"{x:.1f}"                  # noqa: E731
    rows = [(t, f"{rate:g}", "DEM" if side == "dem" else "continuum", len(xs),
             *(_ms([x[k] for x in xs], pct) + " %" for k in range(5)))
            for (t, rate, side), xs in sorted(groups.items())]
    return ("\n" + table(("test", "rate (1/s)", "solver", "seeds", "bonds' release", "contacts' friction",
                          "contacts' switch-on gain", "work balance", "books' error"), rows)
            + f"\n\n(270 preset, the ensemble's runs, the continuum's with the affine moduli and, where bonds are "
              f"compressed, the contact closure; "
              f"each of the work; work balance: W - (K + U - K_0 - U_0), U the springs' own energy; books' error: "
              f"release + friction - switch-on - work balance; {provenance(e)}.)\n")


@block("fracture_cascade", "fracture_cascade")
def fracture_cascade(e):
    """How the tensile band opens: per rate and solver, the band's members cut, the first cut's
    delay after the first growth, and the spread of the others' cuts after it, in microseconds and
    in one crack's own cut time."""
    from dem_validation.fracture_cascade import BAND_WINDOW, CUT_LEVEL
    from dem_validation.materials import Material
    rows = []
    for r in e["values"]["runs"]:
        tc = r["single_crack_cut_time_s"]
        label = f"{r['rate_per_s']:g}" + (f", v_max x {r['v_max_fraction'] / Material().v_max_fraction:g}"
                                              if r["v_max_fraction"] != Material().v_max_fraction else "")
        for side, name in (("dem", "DEM"), ("continuum", "continuum")):
            b = r[side]
            q = b["after_first_cut_s"]
            rows.append((label, name, f"{b['cut']} of {b['members']}",
                         f"{b['first_cut_after_growth_s'] * 1e6:.3g}",
                         " / ".join(f"{q[k] * 1e6:.3g}" for k in ("0.1", "0.5", "0.9")),
                         f"{q['0.9'] / tc:.2g}"))
    tcs = sorted({f"{r['single_crack_cut_time_s'] * 1e6:.3g}" for r in e["values"]["runs"]}, key=float, reverse=True)
    return ("\n" + table(("rate (1/s)", "solver", "band members cut", "first cut after the first growth (us)",
                          "later cuts after the first: 10 / 50 / 90 % (us)", "90 % over one crack's cut time"),
                         rows)
            + f"\n\n(270 preset, seed 1, the continuum with each row's c and the relaxed moduli; a member (a DEM bond, "
              f"a continuum element's most grown bin) is cut when its crack has grown through {CUT_LEVEL:g} of its "
              f"ligament; the band: the members within {BAND_WINDOW:g} mean diameter of the run's band centre; one "
              f"crack's cut time {CUT_LEVEL:g} (alpha - beta0) R / v_max: {' and '.join(tcs)} us; {provenance(e)}.)\n")


# --- the summary: every cell under the three set-ups -------------------------------------------

# what holds each cell back, in a phrase; the bullets of "Where the aims are met and where not" say it at length
HELD_BACK = {
    ("tension", 1.0): "the affine modulus's excess (the relaxed moduli remove it); the rose: a band of "
                      "elements severs every bin but those near the crack plane, the DEM's crack the bonds "
                      "that cross it",
    ("tension", 100.0): "one c: no rate effect beyond the crack speed's (each row's c gives the DEM's)",
    ("compression", 1.0): "one c is the tensile one, so the first crack comes late (each row's c, measured "
                          "under compression, puts it at the DEM's strain); after the peak, the capped contact "
                          "springs of the severed bins (the energy)",
    ("compression", 100.0): "the block's uniaxial strain leaves the bins along the axes uncut, where the "
                            "DEM's bonds crack at every orientation (the rose); the near-vertical ones carry the late maximum",
    ("brazilian", 1.0): "the disk is stiffer between its caps (the first crack's stress); after the split "
                        "its contacts carry the compression affinely, several times the DEM's",
    ("brazilian", 100.0): "as at 1/s",
    ("spall", 200.0): "the DEM's slab strength scatters from seed to seed; the relaxed moduli cut the slab's "
                      "tension at the first crack's strain, a lower stress",
}


def _within_of(rs, key, aim):
    return _within([r["ratios"][key] for r in rs], aim)


@block("fracture_aims_summary", "fracture_compare", "fracture_profile")
def fracture_aims_summary(e_cmp, e_prof):
    """Per ensemble cell: the strength and energy ratios over the seeds (mean, and seeds within the
    aim) under the affine moduli with the sample's one c (the default), the relaxed moduli, and the
    relaxed moduli with each row's c (the uniaxial tests); the seed-mean roses' r against the DEM's
    ceiling; and what holds the cell back."""
    relaxed = e_cmp["values"]["relaxed_runs"]
    per_row = [r for r in e_prof["values"]["ensemble"] if r["moduli"] == "relaxed"] + _compression_runs(e_prof, "relaxed")
    roses = {(t, r): (a, rel) for t, r, _, a, rel in _rose_cells(e_cmp)}
    rows = []
    for test, rate in sorted({(r["test"], r["rate_per_s"]) for r in _ensemble_rows(e_cmp)}):
        sets = [[r for r in rs if (r["test"], r["rate_per_s"]) == (test, rate)]
                for rs in (_ensemble_rows(e_cmp), relaxed, per_row)]

        def cells(key, aim):
            return " / ".join("-" if not rs else
                              f"{_mean_sd([r['ratios'][key] for r in rs])[0]:.2f} ({_within_of(rs, key, aim)})"
                              for rs in sets)
        a, rel = roses[(test, rate)]
        row_r = "-" if not sets[2] else f"{_rose_agreement(sets[2])['mean_r']:.2f}"
        rows.append((test, f"{rate:g}", len(sets[0]), cells("strength_pa", "strength"),
                     cells("dissipated_j_per_m", "energy"),
                     f"{a['mean_r']:.2f} / {rel['mean_r']:.2f} / {row_r} ({a['mean_r_ceiling']:.2f})",
                     HELD_BACK[(test, rate)]))
    return ("\n" + table(("test", "rate (1/s)", "seeds", "strength over DEM: affine / relaxed / relaxed, c per row "
                          "(seeds within 15 %)", "dissipated over DEM, the same (seeds within 25 %)",
                          "seed-mean rose r, the same (ceiling)", "what holds it back"), rows)
            + f"\n\n(270 preset, seeds 1 to 8, the mean of each ratio over the seeds; affine: the comparison's default "
              "(the sample's one c, the crack band, the contact closure where bonds are compressed); relaxed: "
              "`--stiffness-model relaxed`; c per row: `--concentration profile` too, for the uniaxial tests only; "
              f"the ceiling: what a noiseless model rose would reach against the DEM's seed-mean rose; "
              f"{provenance(e_cmp, e_prof)}.)\n")
