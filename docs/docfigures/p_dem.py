"""Producers for dem_validation/: the paper's Tables 1-2 regenerated on the seeded samples
(`python -m dem_validation tables`), the study over seeds, and the sweeps of the DEM's two
chosen constants (delta_min, nu_b) and of the wave protocol, by the package's public functions."""
import shutil

import numpy as np

from .registry import producer

FIG = "docs/figures"
SAMPLE_KEYS = ("particles", "bonds", "coordination", "porosity", "bin_mean", "bin_std_percent", "fabric_a2",
               "fabric_a4", "bond_density", "settle_steps", "settle_converged")


def _iso(rows, wave, beta0):
    """The isotropic row of Table 1 with this wave and beta0."""
    return next(r for r in rows if r["table"] == 1 and r["phi_deg"] is None and r["wave"] == wave
                and abs(r["beta0"] - beta0) < 1e-12)


def _row(rows, table, wave, beta0, beta1, phi):
    return next(r for r in rows if r["table"] == table and r["wave"] == wave and abs(r["beta0"] - beta0) < 1e-12
                and abs(r["beta1"] - beta1) < 1e-12 and r["phi_deg"] == phi)


def iso_ratios(rows, key):
    """K(beta0 = 0.25) / K(beta0 = 0.05) of the isotropic rows, p and s (key: ours or the paper's)."""
    return {w: _iso(rows, w, 0.25)[key] / _iso(rows, w, 0.05)[key] for w in ("p", "s")}


def row_statistics(rows):
    """Our rows against the paper's rows: speed ratios, correlation of the form factors."""
    sp = np.array([r["speed"] / r["paper_speed_m_s"] for r in rows])
    K = np.array([r["form_factor"] for r in rows])
    Kp = np.array([r["paper_form_factor"] for r in rows])
    wp = np.array([r["wave"] == "p" for r in rows])
    relaxed = np.array([r["relaxed_ratio"] for r in rows])
    aff = np.array([r["speed"] / (r["affine_c_p"] if r["wave"] == "p" else r["affine_c_s"]) for r in rows])
    iso = np.array([r["table"] == 1 and r["phi_deg"] is None for r in rows])
    return {
        "speed_over_paper": {"mean": float(sp.mean()), "std_percent": float(100 * sp.std() / sp.mean()),
                             "min": float(sp.min()), "max": float(sp.max()),
                             "p_mean": float(sp[wp].mean()), "s_mean": float(sp[~wp].mean())},
        "pearson_form_factor": {"all": float(np.corrcoef(K, Kp)[0, 1]), "p": float(np.corrcoef(K[wp], Kp[wp])[0, 1]),
                                "s": float(np.corrcoef(K[~wp], Kp[~wp])[0, 1])},
        "relaxed_over_affine": {"min": float(relaxed.min()), "max": float(relaxed.max()),
                                "sqrt_iso_p": float(np.sqrt(relaxed[iso & wp]).mean()),
                                "sqrt_iso_s": float(np.sqrt(relaxed[iso & ~wp]).mean()),
                                "sqrt_min": float(np.sqrt(relaxed.min()))},
        "dem_over_affine": {"iso": float(aff[iso].mean()), "min": float(aff.min()), "max": float(aff.max())},
        "steps": {"min": int(min(r["steps"] for r in rows)), "max": int(max(r["steps"] for r in rows))},
    }


def bond_gaps(smp, delta_min):
    """Touching pairs (delta < 0.05), median delta, and the mean floored delta the theory uses."""
    from dem_validation.sample import bond_geometry
    _, _, delta = bond_geometry(smp)
    return {"touching_fraction": float(np.mean(delta < 0.05)), "median_delta": float(np.median(delta)),
            "mean_floored_delta": float(np.mean(np.maximum(delta, delta_min)))}


def run_tables_cli(ctx, preset):
    """`python -m dem_validation tables --sample PRESET --seed 1 --out W`; the common figures."""
    from dem_validation.sample import Sample
    out = ctx.out(f"dem_tables_{preset}")
    ctx.run(["-m", "dem_validation", "tables", "--sample", preset, "--seed", 1, "--out", out])
    s = ctx.read_json(out / "summary.json")
    rows = ctx.read_json(out / "rows.json")
    smp = Sample.load(out / "sample.npz")
    v = {"form_factor": s["form_factor"], "sample": {k: s["sample"][k] for k in SAMPLE_KEYS},
         "delta_max": s["sample_settings"]["delta_max"], "seed": s["seed"],
         "theory_comparison": {k: {q: x for q, x in c.items() if q != "ratios"}
                               for k, c in s["theory_comparison"].items()},
         "isotropic_cp_over_cs": s["isotropic_cp_over_cs"], "paper_isotropic_cp_over_cs": s["paper_isotropic_cp_over_cs"],
         "form_factor_at_pick_fraction": s["form_factor_at_pick_fraction"],
         "max_bonds_with_changed_beta": s["max_bonds_with_changed_beta"], "failed_rows": s["failed_rows"],
         "iso_K_ratio": iso_ratios(rows, "form_factor"), "paper_iso_K_ratio": iso_ratios(rows, "paper_form_factor"),
         "rows": row_statistics(rows), "gaps": bond_gaps(smp, s["material"]["delta_min"]),
         "calibration_row": {"speed": _iso(rows, "p", 0.05)["speed"],
                             "paper_speed": _iso(rows, "p", 0.05)["paper_speed_m_s"]},
         "case1_phi0_mean_beta_over_alpha": {
             "ours": _row(rows, 1, "p", 0.05, 0.40, 0.0)["mean_beta_over_alpha"],
             "paper": _row(rows, 1, "p", 0.05, 0.40, 0.0)["paper_mean_beta_over_alpha"]},
         "timing": {"wave_runs_wall_s": s["wave_runs_wall_s"], "workers": s["workers"]}}
    return v, out


def copy_fig(out, src, dest):
    shutil.copyfile(out / src, f"{FIG}/{dest}")
    return f"{FIG}/{dest}"


@producer("dem_tables", "python -m dem_validation tables --sample 1042 --seed 1")
def dem_tables(ctx):
    v, out = run_tables_cli(ctx, 1042)
    s = ctx.read_json(out / "summary.json")
    v["paper_form_factor"] = s["paper_form_factor"]
    v["material"] = s["material"]
    v["figures"] = [copy_fig(out, "fig7_form_factors.png", "dem_fig7_form_factors.png"),
                    copy_fig(out, "fig4_orientation.png", "dem_fig4_orientation.png")]
    ff = v["form_factor"]["all"]
    print(f"  form factor {ff['mean']:.1f}, spread {ff['percent']:.2f} %")
    return v


@producer("dem_tables_270", "python -m dem_validation tables --sample 270 --seed 1")
def dem_tables_270(ctx):
    v, out = run_tables_cli(ctx, 270)
    s = ctx.read_json(out / "summary.json")
    v["paper_form_factor_270"] = s["paper_form_factor_270"]
    if (out / "fig8_form_factors.png").exists():
        v["figures"] = [copy_fig(out, "fig8_form_factors.png", "dem_fig8_form_factors_270.png")]
    ff = v["form_factor"]["all"]
    print(f"  form factor {ff['mean']:.1f}, spread {ff['percent']:.2f} %")
    return v


STUDY_KEYS = ("bonds", "coordination", "porosity", "bin_std_percent", "fabric_a2", "fabric_a4", "K_mean",
              "K_percent", "K_p_percent", "K_s_percent")
SEEDS = "1,2,3,4,5,6"


@producer("dem_study", f"python -m dem_validation study --sample 1042|270 --seeds {SEEDS}", expensive=True)
def dem_study(ctx):
    """The spread and its theory comparison over six seeded samples of each preset."""
    v = {}
    for preset in (1042, 270):
        out = ctx.out(f"dem_study_{preset}")
        ctx.run(["-m", "dem_validation", "study", "--sample", preset, "--seeds", SEEDS, "--out", out])
        st = ctx.read_json(out / "study.json")
        agg = st["over_seeds"]
        keep = {k: agg[k] for k in agg if k in STUDY_KEYS or k.startswith(("std_percent_vs_", "mean_ratio_vs_"))}
        per = st["per_seed"]
        v[str(preset)] = {"seeds": st["seeds"], "over_seeds": keep,
                          "range": {k: [min(p[k] for p in per), max(p[k] for p in per)]
                                    for k in ("bin_std_percent", "K_percent")}}
        print(f"  {preset}: K spread {agg['K_percent']['mean']:.2f} +- {agg['K_percent']['std']:.2f} %")
    return v


DELTA_MIN = (0.02, 0.05, 0.1, 0.2)


@producer("dem_delta_min", "python docs/regenerate.py --only dem_delta_min")
def dem_delta_min(ctx):
    """dem_validation.tables.run_tables on the seed-1 1042 sample with Material(delta_min = each of
    DELTA_MIN): the form-factor spread and the isotropic rows' K ratio, the figure delta_min was
    chosen by."""
    from dem_validation import tables
    from dem_validation.materials import Material
    smp = ctx.dem_sample(1042, 1)
    rows = []
    for dm in DELTA_MIN:
        res = tables.run_tables(smp, Material(delta_min=dm), workers=2)
        ff = tables.form_factor_summary(res)
        rows.append({"delta_min": dm, "K_mean": ff["all"]["mean"],
                     **{f"percent_{w}": ff[w]["percent"] for w in ("all", "p", "s")},
                     "iso_K_ratio": iso_ratios(res, "form_factor")})
        print(f"  delta_min {dm}: spread {ff['all']['percent']:.2f} %, K(0.25)/K(0.05) "
              f"p {rows[-1]['iso_K_ratio']['p']:.3f} s {rows[-1]['iso_K_ratio']['s']:.3f}")
    return {"rows": rows, "default": Material().delta_min, "paper_iso_K_ratio": iso_ratios(res, "paper_form_factor")}


NU_B = (0.0, 0.25, 0.45)
TRANSITS = (5.0, 10.0, 20.0, 30.0)
PULSE_ROWS = (("isotropic", "p"), ("isotropic", "s"), ("case2", "p"), ("case2", "s"))


@producer("dem_sweeps", "python docs/regenerate.py --only dem_sweeps")
def dem_sweeps(ctx):
    """dem_validation.waves.wave_run on the seed-1 1042 sample: c_p/c_s against the cement's
    Poisson ratio (NU_B; isotropic beta0 = 0.05); speed over the affine speed against the pulse
    length (TRANSITS); the speed change when the time step halves."""
    from constitutive import damage
    from dem_validation.materials import Material
    from dem_validation.waves import WaveSettings, wave_run
    smp = ctx.dem_sample(1042, 1)
    iso = damage.isotropic(0.05)
    c2 = damage.case2(0.05, 0.40, 60.0)
    nu = []
    for nb in NU_B:
        m = Material(nu_b=nb)
        p, s = wave_run(smp, m, iso, "p"), wave_run(smp, m, iso, "s")
        nu.append({"nu_b": nb, "cp_over_cs": p["speed"] / s["speed"], "affine_cp_over_cs": p["affine_c_p"] / p["affine_c_s"]})
        print(f"  nu_b {nb}: c_p/c_s {nu[-1]['cp_over_cs']:.3f} (affine {nu[-1]['affine_cp_over_cs']:.3f})")
    pulse = []
    for name, w in PULSE_ROWS:
        pat = iso if name == "isotropic" else c2
        ratios = []
        for t0 in TRANSITS:
            r = wave_run(smp, Material(), pat, w, WaveSettings(pulse_transits=t0))
            ratios.append(r["speed"] / (r["affine_c_p"] if w == "p" else r["affine_c_s"]))
        pulse.append({"pattern": pat.name, "wave": w, "speed_over_affine": ratios})
        print(f"  {pat.name} {w}: speed/affine at t0 = {TRANSITS}: {np.round(ratios, 3).tolist()}")
    dt = []
    s0 = WaveSettings().safety
    for w in ("p", "s"):
        a = wave_run(smp, Material(), c2, w)["speed"]
        b = wave_run(smp, Material(), c2, w, WaveSettings(safety=0.5 * s0))["speed"]
        dt.append({"pattern": c2.name, "wave": w, "safety": [s0, 0.5 * s0], "relative_change": abs(b / a - 1)})
    print(f"  halving dt: {dt}")
    return {"nu_b": nu, "pulse_transits": list(TRANSITS), "pulse": pulse, "half_dt": dt,
            "default_transits": WaveSettings().pulse_transits}


@producer("dem_material", "python docs/regenerate.py --only dem_material", retest=True)
def dem_material(ctx):
    """The DEM's constants as the code holds them: materials.Material(), sample.PRESETS and
    SampleSettings(), waves.WaveSettings()."""
    from dem_validation.materials import Material
    from dem_validation.sample import PRESETS, SampleSettings
    from dem_validation.waves import WaveSettings
    m = Material()
    v = {"material": m.to_dict(), "v_max": m.v_max, "presets": {str(k): p for k, p in PRESETS.items()},
         "sample_settings": SampleSettings().__dict__, "wave_settings": WaveSettings().to_dict()}
    v["wave_settings"]["interior"] = list(v["wave_settings"]["interior"])
    print(f"  E_b {m.E_b:.3g} Pa, delta_min {m.delta_min}, v_max {m.v_max:.1f} m/s")
    return v
