"""Blocks from the DEM producers (README, docs/dem.md, docs/model.md)."""
import math

from .fmt import compare, pm, provenance, span, table, thousands
from .registry import block

# The paper's stated sample figures (Trent & Margolin 1994: the text and Figs. 3, 4 and 7), shown
# beside ours; they are the reference, not measurements of this project.
PAPER = {"1042": {"delta_max": "0.4 (stated)", "bonds": "2906", "coordination": "5.58", "bins": "161.4, ~10 %",
                  "porosity": "26 %"},
         "270": {"bonds": "610", "coordination": "4.5", "bins": "> 20 %", "porosity": "38 %"}}

THEORY_ROWS = (
    ("eq8_linear_central_iso", "Eq. 8 linear (alpha - beta), central, isotropic (= the paper's K)"),
    ("eq8_linear_central_fabric", "+ the sample's orientation weights"),
    ("eq8_exact_central_iso", "exact Eq. 1 k_n(beta), central, isotropic"),
    ("eq8_exact_central_fabric", "exact, central, fabric"),
    ("eq8_exact_shear_iso", "exact, with bond shear k_s, isotropic"),
    ("eq8_exact_shear_fabric", "exact, shear, fabric"),
    ("affine_bonds", "affine sum over the actual bonds (exact k_n, k_s, each bond's delta)"),
    ("relaxed_bonds", "**relaxed static modulus of the actual bonds**"),
)


def _tc(e, name):
    return e["values"]["theory_comparison"][name]


def _seed(st, preset, key):
    a = st["values"][str(preset)]["over_seeds"][key]
    return a["mean"], a["std"]


def _dm_row(dm, x):
    return next(r for r in dm["values"]["rows"] if abs(r["delta_min"] - x) < 1e-12)


# --- README --------------------------------------------------------------------------------

@block("readme_dem", "dem_tables", "dem_study", "dem_tables_270")
def readme_dem(t, st, t270):
    v = t["values"]
    ff, pp = v["form_factor"], t["values"]["paper_form_factor"]
    rows = [("form factor K, ours: mean (spread)",) + tuple(f"{ff[k]['mean']:.1f} ({ff[k]['percent']:.2f} %)"
                                                         for k in ("p", "s", "all")),
            ("paper",) + tuple(f"{pp[k]['mean']:.2f} ({pp[k]['percent']:.2f} %)" for k in ("p", "s", "all"))]
    sm, ss = _seed(st, 1042, "K_percent")
    f270 = t270["values"]["form_factor"]["all"]["percent"]
    p270 = t270["values"]["paper_form_factor_270"]["all"]["percent"]
    tc = v["theory_comparison"]
    lin, fab = tc["eq8_linear_central_iso"]["std_percent"], tc["eq8_linear_central_fabric"]["std_percent"]
    exact = tc["eq8_exact_central_iso"]["std_percent"]
    relaxed = tc["relaxed_bonds"]["std_percent"]
    ratio = v["isotropic_cp_over_cs"]
    paper_ratio = v["paper_isotropic_cp_over_cs"]
    por = 100 * v["sample"]["porosity"]
    s = v["sample"]
    return (f"\n**The paper's DEM experiment, regenerated** (`python -m dem_validation tables`, {s['particles']} disks, "
            f"{s['bonds']} bonds, seed {v['seed']}, {t['date']}; outputs `tables.csv`, `summary.json`, Figures 3-7 "
            "as PNG, and Figure 8 with `--sample 270`):\n\n"
            + table(("", "p", "s", "all"), rows)
            + f"\n\nOur spread is {compare(ff['all']['percent'], pp['all']['percent'])} the paper's "
            f"{pp['all']['percent']:.2f} % (six seeds: {pm(sm, ss)} %, `python -m dem_validation study --seeds "
            f"{','.join(map(str, st['values']['1042']['seeds']))}`, {st['date']}); the 270-disk preset gives "
            f"{f270:.2f} % (paper {p270:g} %, {t270['date']}). Where the spread comes from (`docs/dem.md` section 5): "
            f"the sample's fabric accounts for {lin - fab:.1f} % of it, Eq. 1's nonlinearity in beta for "
            f"{lin - exact:.1f} %, and the affine assumption of Eq. 8 for most of the rest: speeds predicted from the "
            f"relaxed (non-affine) modulus of the same bonds leave {relaxed:.1f} %. Not reproduced: the paper's "
            f"porosities (ours {por:.1f} %, `docs/dem.md` section 3) and its c_p/c_s of "
            f"{span(paper_ratio.values())} (ours {span(ratio.values())}: the fibre bond's shear stiffness G_b cannot be "
            "made soft enough, section 2 there).\n")


@block("readme_calibration", "dem_tables", "dem_delta_min")
def readme_calibration(t, dm):
    v = t["values"]
    c = v["calibration_row"]
    d = dm["values"]
    lo, hi = d["rows"][0], d["rows"][-1]
    ours, paper = v["iso_K_ratio"], v["paper_iso_K_ratio"]
    return (f"\n- **Calibrated**: the cement modulus E_b = {v['material']['E_b'] / 1e9:.1f} GPa, on one number, the p "
            f"speed of Table 1's first row (isotropic beta0 = 0.05): ours {c['speed']:.1f} m/s, the paper's "
            f"{c['paper_speed']:.1f} m/s. E_b scales all 42 speeds together (as sqrt(E_b)) and leaves every ratio "
            "and the form factor's spread unchanged.\n"
            f"- **Chosen**: the stiffness floor of touching pairs, delta_min = {d['default']:g}, from the isotropic "
            f"rows: K(beta0 = 0.25)/K(0.05) is {ours['p']:.3f} (p) / {ours['s']:.3f} (s) here and {paper['p']:.3f} / "
            f"{paper['s']:.3f} in the paper. The spread depends on this choice: it goes from "
            f"{lo['percent_all']:.1f} % to {hi['percent_all']:.1f} % as delta_min goes from {lo['delta_min']:g} to "
            f"{hi['delta_min']:g} ({provenance(dm)}; `docs/dem.md` section 5).\n"
            "- **Predicted**, with nothing fitted to them: the other 41 rows, the spread at the chosen delta_min, "
            "c_p/c_s, the sample statistics, and every continuum figure below (docs/model.md section 8).\n")


# --- docs/dem.md section 1 ----------------------------------------------------------------

@block("dem_gaps", "dem_tables")
def dem_gaps(t):
    v = t["values"]
    g = v["gaps"]
    return (f"After settling, {100 * g['touching_fraction']:.0f} % of the {v['sample']['bonds']} bonds join "
            f"touching disks (delta < 0.05; the median delta is {g['median_delta']:.1e})")


@block("dem_delta_min_choice", "dem_tables", "dem_delta_min")
def dem_delta_min_choice(t, dm):
    v = t["values"]
    o, p = v["iso_K_ratio"], v["paper_iso_K_ratio"]
    r05 = _dm_row(dm, 0.05)["iso_K_ratio"] if any(abs(r["delta_min"] - 0.05) < 1e-12 for r in dm["values"]["rows"]) \
        else None
    alt = f" ({r05['p']:.3f} / {r05['s']:.3f} with delta_min = 0.05)" if r05 else ""
    return (f"{p['p']:.3f} (p) / {p['s']:.3f} (s) in the paper and {o['p']:.3f} / {o['s']:.3f} here{alt}; "
            f"{provenance(t, dm)}")


# --- section 2 -------------------------------------------------------------------------------

@block("dem_material_table", "dem_material", "dem_tables")
def dem_material_table(m, t):
    v = m["values"]
    M = v["material"]
    c = t["values"]["calibration_row"]
    spread = v["sample_settings"]["radius_spread"]
    rows = [
        ("grain density", f"{M['rho_grain']:g} kg/m^3", "quartz"),
        ("mean radius", f"{1e3 * M['r_mean']:g} mm, radii uniform {1 - spread:g}..{1 + spread:g} of it",
         "a spread keeps the packing disordered (docs/model.md section 7)"),
        ("cement E_b", f"**{M['E_b'] / 1e9:.1f} GPa**",
         f"calibrated: isotropic beta0 = 0.05 p speed {c['speed']:.1f} m/s (paper {c['paper_speed']:.1f})"),
        ("cement nu_b", f"{M['nu_b']:g}", f"k_s/k_n = G_b/E_b = {1 / (2 * (1 + M['nu_b'])):.2f}"),
        ("alpha", f"{M['alpha']:g}", "paper"),
        ("delta_min", f"{M['delta_min']:g}", "chosen, section 1"),
        ("surface energy T", f"{M['T']:g} J/m^2", "sandstone cement order of magnitude"),
        ("crack speed v_max", f"{M['v_max_fraction']:g} x cement shear speed sqrt(G_b/rho_b), rho_b = "
                              f"{M['rho_b']:g} kg/m^3: {v['v_max']:.0f} m/s", "a fraction of the Rayleigh speed "
                                                                          "(docs/model.md section 3)"),
        ("Griffith sub-step", f"dbeta_max = {M['dbeta_max']:g}", ""),
        ("contact k_n, k_t", f"{M['contact_kn']:.3g} N/m per m, {M['contact_kt_ratio']:g} k_n, friction "
                             f"{M['friction']:g}", ""),
    ]
    return "\n" + table(("quantity", "value", "why"), rows) + f"\n\n(`{m['command']}`; {provenance(t)}.)\n"


@block("dem_cp_cs", "dem_tables", "dem_sweeps")
def dem_cp_cs(t, sw):
    v = t["values"]
    ours = v["isotropic_cp_over_cs"]
    paper = v["paper_isotropic_cp_over_cs"]
    keys = sorted(ours)
    nu = sw["values"]["nu_b"]
    q = min(paper.values())
    r_needed = (3 - q * q) / (q * q - 1)                  # c_p^2/c_s^2 = (3 + r)/(1 + r), docs/model.md section 4
    nu_b = v["material"]["nu_b"]
    r_fibre = 1 / (2 * (1 + nu_b))
    return (f"the isotropic rows ({', '.join(k.replace('beta0=', 'beta0 = ') for k in keys)}) give "
            + " / ".join(f"{ours[k]:.3f}" for k in keys) + "; the paper " + " / ".join(f"{paper[k]:.3f}" for k in keys)
            + ". The cement's own shear modulus cannot close the gap: nu_b = " + ", ".join(f"{x['nu_b']:g}" for x in nu)
            + " give " + ", ".join(f"{x['cp_over_cs']:.3f}" for x in nu) + " (affine estimates "
            + ", ".join(f"{x['affine_cp_over_cs']:.3f}" for x in nu) + f"; {provenance(t, sw)}). For an isotropic "
            f"fabric the affine moduli give c_p^2/c_s^2 = (3 + r)/(1 + r) with r = k_s/k_n (docs/model.md section 4): "
            f"the fibre bond has r = G_b/E_b = {r_fibre:.2f}, while the paper's lowest ratio, {q:.3f}, needs "
            f"r = {r_needed:.2f}, softer in shear than a fibre model with G_b can be")


# --- section 3 -------------------------------------------------------------------------------

@block("dem_deposition", "dem_material", "dem_tables")
def dem_deposition(m, t):
    s = m["values"]["sample_settings"]
    steps = t["values"]["sample"]["settle_steps"]
    conv = "both reached" if t["values"]["sample"]["settle_converged"] else "NOT reached"
    return (f"random sequential placement at area fraction {s['initial_packing']:g} in a box "
            f"{s['width_diameters']:g} mean diameters wide, periodic in x; gravity {s['gravity']:g} m/s^2 onto a bottom "
            f"wall; soft contacts with k R/(m g) = {s['settle_stiffness_ratio']:g}, friction {s['friction']:g}, "
            f"local damping {s['local_damping']:g}; stop when the kinetic energy per disk is below {s['ke_tol']:g} m g R "
            f"and the mean unbalanced force below {s['force_tol']:g} of the mean weight ({conv} after {thousands(steps)} "
            f"steps for the seed-1 1042 sample)")


@block("dem_samples_table", "dem_tables", "dem_study", "dem_tables_270", "dem_material")
def dem_samples_table(t, st, t270, m):
    a, b = t["values"]["sample"], t270["values"]["sample"]
    pres = m["values"]["presets"]

    def seeds(preset, key, scale=1.0, nd=2):
        mu, sd = _seed(st, preset, key)
        return pm(scale * mu, scale * sd, nd)

    P, Q = PAPER["1042"], PAPER["270"]
    rows = [
        ("delta_max", f"{pres['1042']['delta_max']:g}", "", P["delta_max"], f"{pres['270']['delta_max']:g}", "", ""),
        ("bonds", a["bonds"], seeds(1042, "bonds", nd=0), P["bonds"], b["bonds"], seeds(270, "bonds", nd=0), Q["bonds"]),
        ("coordination", f"{a['coordination']:.2f}", seeds(1042, "coordination"), P["coordination"],
         f"{b['coordination']:.2f}", seeds(270, "coordination"), Q["coordination"]),
        ("bins (18 x 10 deg): mean, std", f"{a['bin_mean']:.1f}, {a['bin_std_percent']:.1f} %",
         f"std {seeds(1042, 'bin_std_percent', nd=1)} %", P["bins"], f"{b['bin_mean']:.1f}, "
         f"{b['bin_std_percent']:.1f} %", f"std {seeds(270, 'bin_std_percent', nd=0)} %", Q["bins"]),
        ("porosity", f"{100 * a['porosity']:.1f} %", f"{seeds(1042, 'porosity', 100, 1)} %", P["porosity"],
         f"{100 * b['porosity']:.1f} %", f"{seeds(270, 'porosity', 100, 1)} %", Q["porosity"]),
        ("fabric deviators a2, a4", f"{a['fabric_a2']:.3f}, {a['fabric_a4']:.3f}",
         f"{_seed(st, 1042, 'fabric_a2')[0]:.3f}, {_seed(st, 1042, 'fabric_a4')[0]:.3f}", "",
         f"{b['fabric_a2']:.3f}, {b['fabric_a4']:.3f}",
         f"{_seed(st, 270, 'fabric_a2')[0]:.3f}, {_seed(st, 270, 'fabric_a4')[0]:.3f}", ""),
    ]
    head = ("", "1042 preset, seed 1", f"1042, {len(st['values']['1042']['seeds'])} seeds", "paper",
            "270 preset, seed 1", f"270, {len(st['values']['270']['seeds'])} seeds", "paper")
    noise = 100 / math.sqrt(a["bin_mean"])
    cb = t["values"]["case1_phi0_mean_beta_over_alpha"]
    return ("\n" + table(head, rows) + f"\n\n({provenance(t, t270, st)}; the paper's columns are its stated "
            f"figures.) Poisson counting noise alone gives a bin std of 100/sqrt(mean count) = {noise:.1f} % for "
            f"{a['bonds']} bonds. The case-1 phi = 0 \"mean beta/alpha\" is {cb['ours']:.4f} here (paper "
            f"{cb['paper']:.4f}): the mean over the sample's own bonds, {compare(cb['ours'], 0.5, 'below', 'above')} "
            "the isotropic 0.5, i.e. a slight excess of near-" + ("horizontal" if cb["ours"] > 0.5 else "vertical")
            + " bonds.\n")


# --- section 4 -------------------------------------------------------------------------------

@block("dem_protocol", "dem_material")
def dem_protocol(m):
    w = m["values"]["wave_settings"]
    return (f"Bottom layer (centres below {w['drive_layer']:g} mean radii) driven at v0 = {w['v0']:g} m/s (down for "
            f"p, sideways for s) for t0 = {w['pulse_transits']:g} grain transit times (2R/c with c the affine speed "
            "of the row), then held at rest. No gravity, damping or wall; periodic sides; free top. Slabs one mean "
            "diameter thick; signal = mean vertical (p) or horizontal (s) velocity per slab, every step; "
            f"`measure_wave_speed` with fraction **{w['fraction']:g}** of the first peak over slabs in "
            f"{w['interior'][0]:g}..{w['interior'][1]:g} of the height. Run length t0 + {w['duration_factor']:g} H/c; "
            f"time step {w['safety']:g} x the stability bound")


@block("dem_protocol_checks", "dem_tables", "dem_sweeps")
def dem_protocol_checks(t, sw):
    v = t["values"]
    st = v["rows"]["steps"]
    ch = v["max_bonds_with_changed_beta"]
    dt = sw["values"]["half_dt"]
    worst = max(x["relative_change"] for x in dt)
    return (f"{span([st['min'], st['max']], 0)} steps per run. "
            + ("No bond changed beta in any of the 42 rows" if ch == 0 else
               f"Up to {ch} bonds changed beta in a row (the runs are meant to stay linear)")
            + " (`summary.json`: `max_bonds_with_changed_beta`). Halving the time step (safety "
            f"{dt[0]['safety'][1]:g} instead of {dt[0]['safety'][0]:g}) changes the speed of the {dt[0]['pattern']} p and s rows by at most "
            f"{worst:.1e} ({provenance(t, sw)})")


@block("dem_pick_fraction", "dem_tables")
def dem_pick_fraction(t):
    v = t["values"]
    pf = v["form_factor_at_pick_fraction"]
    base = v["form_factor"]["all"]
    fr = sorted(pf, key=float)
    return ("Picking the same signals at other fractions shifts the mean K but hardly its spread: fractions "
            + " / ".join(fr) + " give means " + " / ".join(f"{pf[k]['mean']:.0f}" for k in fr) + " and spreads "
            + " / ".join(f"{pf[k]['percent']:.2f} %" for k in fr)
            + f", against {base['mean']:.0f} and {base['percent']:.2f} % at the default ({provenance(t)}, "
            "`summary.json`: `form_factor_at_pick_fraction`)")


@block("dem_pulse_length", "dem_sweeps")
def dem_pulse_length(sw):
    v = sw["values"]
    ts = ", ".join(f"{x:g}" for x in v["pulse_transits"])
    rows = [(f"{p['pattern']}, {p['wave']}",) + tuple(f"{r:.3f}" for r in p["speed_over_affine"]) for p in v["pulse"]]
    return ("\n" + table(("speed / affine speed", *[f"t0 = {x:g}" for x in v["pulse_transits"]]), rows)
            + f"\n\n(t0 in grain transit times: {ts}; {provenance(sw)}.)\n")


# --- section 5 -------------------------------------------------------------------------------

@block("dem_form_factor_table", "dem_tables")
def dem_form_factor_table(t):
    v = t["values"]
    ff, pp = v["form_factor"], v["paper_form_factor"]
    rows = [("ours, mean",) + tuple(f"{ff[k]['mean']:.1f}" for k in ("p", "s", "all")),
            ("ours, std (%)",) + tuple(f"{ff[k]['std']:.1f} ({ff[k]['percent']:.2f} %)" for k in ("p", "s", "all")),
            ("paper, mean",) + tuple(f"{pp[k]['mean']:.2f}" for k in ("p", "s", "all")),
            ("paper, std (%)",) + tuple(f"{pp[k]['std']:.2f} ({pp[k]['percent']:.2f} %)" for k in ("p", "s", "all"))]
    return ("\nForm factor summary (population std; " + provenance(t) + "):\n\n"
            + table(("", "p", "s", "all"), rows) + "\n")


@block("dem_spread_text", "dem_tables", "dem_study", "dem_tables_270")
def dem_spread_text(t, st, t270):
    v = t["values"]
    ff, pp = v["form_factor"]["all"], v["paper_form_factor"]["all"]
    m, s = _seed(st, 1042, "K_percent")
    mp, sp = _seed(st, 1042, "K_p_percent")
    ms, ss = _seed(st, 1042, "K_s_percent")
    v270 = t270["values"]
    f270 = v270["form_factor"]["all"]
    m270, s270 = _seed(st, 270, "K_percent")
    p270 = v270["paper_form_factor_270"]["all"]
    r = v["rows"]
    so = r["speed_over_paper"]
    pc = r["pearson_form_factor"]
    return (f"\nOur spread, **{ff['percent']:.2f} %**, is {compare(ff['percent'], pp['percent'])} the paper's "
            f"{pp['percent']:.2f} %; over {len(st['values']['1042']['seeds'])} seeds it is {pm(m, s)} % "
            f"(p {pm(mp, sp)} %, s {pm(ms, ss)} %). The 270 preset gives {f270['percent']:.2f} % "
            f"({len(st['values']['270']['seeds'])} seeds: {pm(m270, s270)} %; paper {p270['percent']:g} %) with a "
            f"{compare(f270['mean'], p270['mean'], 'lower', 'higher')} mean K, {f270['mean']:.0f} (paper "
            f"{p270['mean']:g}): its coordination is {v270['sample']['coordination']:.1f} against "
            f"{v['sample']['coordination']:.1f}. Row by row our speeds are {so['mean']:.3f} x the paper's (std "
            f"{so['std_percent']:.1f} %, {so['min']:.2f}..{so['max']:.2f}; p {so['p_mean']:.3f}, s {so['s_mean']:.3f}), "
            f"and our form factors correlate with the paper's (Pearson r = {pc['all']:.2f} over the 42 rows, "
            f"{pc['p']:.2f} for the p rows, {pc['s']:.2f} for the s rows). ({provenance(t, st, t270)}.)\n")


@block("dem_theory_table", "dem_tables")
def dem_theory_table(t):
    v = t["values"]
    rows = []
    for key, label in THEORY_ROWS:
        c = v["theory_comparison"][key]
        pct = f"{c['std_percent']:.2f} %"
        rows.append((label, f"{c['mean_ratio']:.3f}", f"**{pct}**" if key == "relaxed_bonds" else pct,
                     f"{c['p_std_percent']:.2f} %", f"{c['s_std_percent']:.2f} %"))
    g = v["gaps"]
    return (f"(the sample's mean floored delta {g['mean_floored_delta']:.3f}, mean R, bond density "
            f"{v['sample']['bond_density']:.3g} /m^2; {provenance(t)})\n\n"
            + table(("theory for c", "mean c_DEM/c_theory", "spread all", "p", "s"), rows) + "\n")


@block("dem_theory_seeds", "dem_study")
def dem_theory_seeds(st):
    items = (("eq8_linear_central_iso", "linear isotropic"), ("eq8_exact_central_fabric", "exact + fabric"),
             ("affine_bonds", "affine bonds"), ("relaxed_bonds", "relaxed"))
    n = len(st["values"]["1042"]["seeds"])
    return (f"Over {n} seeds: " + ", ".join(f"{name} {pm(*_seed(st, 1042, 'std_percent_vs_' + k))} %"
                                             for k, name in items) + f" ({provenance(st)}).")


@block("dem_fabric_term", "dem_tables", "dem_study")
def dem_fabric_term(t, st):
    tc = t["values"]["theory_comparison"]
    lin, fab = tc["eq8_linear_central_iso"]["std_percent"], tc["eq8_linear_central_fabric"]["std_percent"]
    rng = st["values"]["1042"]["range"]
    return (f"the sample's own orientation weights remove {lin - fab:.1f} % of the {lin:.1f} %; the seeds' bin std "
            f"ranges {rng['bin_std_percent'][0]:.1f}..{rng['bin_std_percent'][1]:.1f} % while their K spread stays at "
            f"{rng['K_percent'][0]:.1f}..{rng['K_percent'][1]:.1f} %")


@block("dem_eq1_term", "dem_tables", "dem_delta_min")
def dem_eq1_term(t, dm):
    tc = t["values"]["theory_comparison"]
    li, lf = tc["eq8_linear_central_iso"]["std_percent"], tc["eq8_linear_central_fabric"]["std_percent"]
    ei, ef = tc["eq8_exact_central_iso"]["std_percent"], tc["eq8_exact_central_fabric"]["std_percent"]
    return (f"the exact stiffness removes {li - ei:.1f} % ({li:.2f} -> {ei:.2f} % isotropic, {lf:.2f} -> {ef:.2f} % "
            "with the fabric); the size of this term is set by delta, hence by delta_min")


@block("dem_delta_min_table", "dem_delta_min")
def dem_delta_min_table(dm):
    d = dm["values"]
    rows = [(f"{r['delta_min']:g}" + (" (default)" if abs(r["delta_min"] - d["default"]) < 1e-12 else ""),
             f"{r['K_mean']:.0f}", f"{r['percent_all']:.2f} %", f"{r['percent_p']:.2f} %", f"{r['percent_s']:.2f} %",
             f"{r['iso_K_ratio']['p']:.3f}", f"{r['iso_K_ratio']['s']:.3f}") for r in d["rows"]]
    rows.append(("paper", "", "", "", "", f"{d['paper_iso_K_ratio']['p']:.3f}", f"{d['paper_iso_K_ratio']['s']:.3f}"))
    return ("\n" + table(("delta_min", "mean K", "spread all", "p", "s", "K(0.25)/K(0.05) p", "s"), rows)
            + f"\n\n({provenance(dm)}: `dem_validation.tables.run_tables` with `Material(delta_min=...)`.)\n")


@block("dem_shear_term", "dem_tables")
def dem_shear_term(t):
    v = t["values"]
    tc = v["theory_comparison"]
    ec, es = tc["eq8_exact_central_iso"], tc["eq8_exact_shear_iso"]
    r = v["isotropic_cp_over_cs"]
    return (f"c_p/c_s = {span(r.values())} instead of sqrt 3; in the theory it takes the p "
            f"spread from {ec['p_std_percent']:.2f} to {es['p_std_percent']:.2f} % and the s spread from "
            f"{ec['s_std_percent']:.2f} to {es['s_std_percent']:.2f} %")


@block("dem_relaxed_term", "dem_tables", "dem_study")
def dem_relaxed_term(t, st):
    v = t["values"]
    rr = v["rows"]["relaxed_over_affine"]
    da = v["rows"]["dem_over_affine"]
    tc = v["theory_comparison"]
    rel = tc["relaxed_bonds"]
    lin = tc["eq8_linear_central_iso"]["std_percent"]
    m, s = _seed(st, 1042, "mean_ratio_vs_relaxed_bonds")
    verdict = ("mostly a property of the theory (the affine assumption and the linearisation of Eq. 1), not of the "
               "sample's fabric" if rel["std_percent"] < 0.5 * lin else
               "only partly explained by the affine assumption")
    return (f"The relaxed modulus is {span([100 * rr['min'], 100 * rr['max']], 0)} % of the affine one and depends on "
            f"the damage pattern: sqrt(relaxed/affine) is {rr['sqrt_iso_p']:.2f} for the isotropic p rows and "
            f"{rr['sqrt_iso_s']:.2f} for the isotropic s rows, down to {rr['sqrt_min']:.2f} for the most damaged "
            f"pattern; the DEM/affine speed ratio follows it ({da['iso']:.2f} on the isotropic rows, "
            f"{da['min']:.2f}..{da['max']:.2f} over all). Predicting each row's speed from the relaxed modulus leaves "
            f"**{rel['std_percent']:.1f} %** spread. The DEM speeds stay {100 * (rel['mean_ratio'] - 1):.0f} % "
            f"{compare(rel['mean_ratio'], 1.0)} the static relaxed value (mean ratio {rel['mean_ratio']:.3f}; "
            f"{len(st['values']['1042']['seeds'])} seeds {pm(m, s, 3)}): the bias of this static reading, energy per "
            "imposed strain in a window of a short sample, whose band takes less than the imposed strain "
            "(section 10 measures the band's own secant moduli, which the speeds match to about 2 % on this sample "
            "and 1 % on taller ones).\n\n"
            f"So with this DEM the spread of the paper's form factor is {verdict}. A constitutive law that wants "
            "speeds within a few per cent needs a non-affine correction that depends on the damage pattern.")


@block("dem_size_term", "dem_study", "dem_tables_270")
def dem_size_term(st, t270):
    m, s = _seed(st, 270, "K_percent")
    mr, sr = _seed(st, 270, "std_percent_vs_relaxed_bonds")
    mb, sb = _seed(st, 270, "bin_std_percent")
    return (f"270 disks raise the spread to {pm(m, s, 1)} % (relaxed: {pm(mr, sr, 1)} %): more boundary per bulk "
            f"and a noisier fabric (bin std {mb:.0f} %)")


@block("dem_limits", "dem_tables")
def dem_limits(t):
    v = t["values"]
    r = v["isotropic_cp_over_cs"]
    rel = v["theory_comparison"]["relaxed_bonds"]["mean_ratio"]
    return (f"- The paper's porosity ({PAPER['1042']['porosity']} / {PAPER['270']['porosity']}) is not reproduced (ours {100 * v['sample']['porosity']:.1f} % for "
            "the 1042 sample); its 270-sample coordination needed a smaller delta_max (section 3).\n"
            f"- c_p/c_s = {span(r.values())} against the paper's larger ratios (section 2).\n"
            "- Waves are measured with a free top and a driven bottom layer; the relaxed-modulus analysis holds "
            f"both boundary layers. Speeds from the picking are {100 * (rel - 1):.0f} % "
            f"{compare(rel, 1.0)} the static relaxed value (section 5), a bias of that static reading (section 10).\n"
            "- Crack closure under compression is off (constitutive's default, as in the paper).")
