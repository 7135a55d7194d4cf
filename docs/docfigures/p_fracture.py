"""Producer for docs/fracture.md: every fracture test at two rates in both solvers
(`python -m dem_validation fracture`, the 270 preset, seed 1)."""
import shutil
import time

from .registry import producer

RUNS = (("tension", 1.0), ("tension", 100.0), ("compression", 1.0), ("compression", 100.0),
        ("brazilian", 1.0), ("brazilian", 100.0), ("spall", 200.0), ("spall", 600.0))
# the seed ensemble: every (test, rate) but the 600/s spall (a crushing, not a spall), on seven
# more seeded samples
ENSEMBLE_TESTS = tuple(x for x in RUNS if x != ("spall", 600.0))
ENSEMBLE_SEEDS = tuple(range(2, 9))
SEED_RUNS = tuple((t, r, n) for n in ENSEMBLE_SEEDS for t, r in ENSEMBLE_TESTS)
# the ensemble again with the sample's relaxed (non-affine) moduli, seeds 1 to 8 (under the
# contact closure where bonds are compressed)
RELAXED_TESTS = ENSEMBLE_TESTS
RELAXED_RUNS = tuple((t, r, n) for n in (1,) + ENSEMBLE_SEEDS for t, r in RELAXED_TESTS)
# the relaxed moduli's runs of the tests that compress bonds again with the relaxed contacts too
# (--contacts relaxed: the contact springs scaled by the contact network's relaxation, by statics)
RELAXED_CONTACT_TESTS = tuple(x for x in RELAXED_TESTS if x[0] != "tension")
RELAXED_CONTACT_RUNS = tuple((t, r, n) for n in (1,) + ENSEMBLE_SEEDS for t, r in RELAXED_CONTACT_TESTS)
RELAXED_CONTACTS = ["--stiffness-model", "relaxed", "--contacts", "relaxed"]
# the tests that compress bonds again with the intact closure, continuum only (what the contact closure changed)
CLOSURE_RUNS = tuple(x for x in RUNS if x[0] != "tension" and x != ("spall", 600.0))
INTACT = ["--closure", "intact", "--solvers", "continuum"]
COMMAND = ("python -m dem_validation fracture --test TEST --rate R --seed N --preset 270 [--stiffness-model relaxed] "
           "--out DIR (TEST, R: " + ", ".join(f"{t} {r:g}" for t, r in RUNS) + ", seed 1; "
           + ", ".join(f"{t} {r:g}" for t, r in ENSEMBLE_TESTS)
           + f", seeds {ENSEMBLE_SEEDS[0]} to {ENSEMBLE_SEEDS[-1]}; --stiffness-model relaxed: "
           + ", ".join(f"{t} {r:g}" for t, r in RELAXED_TESTS) + f", seeds 1 to {ENSEMBLE_SEEDS[-1]}; "
           + " ".join(RELAXED_CONTACTS) + ": " + ", ".join(f"{t} {r:g}" for t, r in RELAXED_CONTACT_TESTS)
           + f", seeds 1 to {ENSEMBLE_SEEDS[-1]}; " + " ".join(INTACT) + ": " + ", ".join(f"{t} {r:g}" for t, r in CLOSURE_RUNS) + ", seed 1)")
FIG = "docs/figures"
BLOCK_KEYS = ("strength_pa", "strain_at_peak", "dissipated_j_per_m", "dissipated_from", "first_growth_bins",
              "first_growth_stress_pa", "first_growth_strain", "first_peak_pa", "concentration",
              "band_width_diameters", "band_height_m", "damage_rose", "energies_j_per_m")


def figure_name(test, rate):
    return f"fracture_{test}_{rate:g}.png"


@producer("fracture_compare", COMMAND, expensive=True)
def fracture_compare(ctx):
    """Run every (test, rate) of RUNS on the seeded 270 sample in both solvers; keep each
    comparison's figures and copy its comparison.png into docs/figures."""
    smp = ctx.dem_sample(270, 1)
    runs, timing = [], {}
    for test, rate in RUNS:
        d, doc = _compare(ctx, test, rate, 1, smp, timing)
        runs.append(dict(_row(test, rate, doc), end=run_end(d)))
        shutil.copy(d / "comparison.png", f"{FIG}/{figure_name(test, rate)}")
    seeds = []
    for test, rate, seed in SEED_RUNS:
        d, doc = _compare(ctx, test, rate, seed, ctx.dem_sample(270, seed), timing)
        seeds.append(dict(_row(test, rate, doc), seed=seed, end=run_end(d)))
    relaxed = []
    for test, rate, seed in RELAXED_RUNS:
        d, doc = _compare(ctx, test, rate, seed, ctx.dem_sample(270, seed), timing, ["--stiffness-model", "relaxed"])
        relaxed.append(dict(_row(test, rate, doc), seed=seed, end=run_end(d)))
    relaxed_contacts = []
    for test, rate, seed in RELAXED_CONTACT_RUNS:
        d, doc = _compare(ctx, test, rate, seed, ctx.dem_sample(270, seed), timing, RELAXED_CONTACTS)
        relaxed_contacts.append(dict(_row(test, rate, doc), seed=seed, end=run_end(d)))
    closure = []
    for test, rate in CLOSURE_RUNS:
        d, doc = _compare(ctx, test, rate, 1, smp, timing, INTACT)
        closure.append({"test": test, "rate_per_s": rate, "closure": "intact",
                        "continuum": {k: doc["continuum"][k] for k in BLOCK_KEYS}, "end_over_peak": end_over_peak(d)})
    for r in runs:
        r["end_over_peak"] = {k: v["over_peak"] for k, v in r["end"].items()}
    from dem_validation.fracture_continuum import contact_closure
    from dem_validation.materials import Material
    return {"runs": runs, "seed_runs": seeds, "relaxed_runs": relaxed, "relaxed_contact_runs": relaxed_contacts,
            "closure_runs": closure, "timing": timing,
            "concentration": _concentration(smp), "contact": contact_closure(smp, Material())}


def run_end(d):
    """Per solver of a comparison folder's curves.csv: {over_peak: the stress at the run's end over
    its peak, strain: the strain there}."""
    import csv
    curves = {}
    with open(d / "curves.csv") as f:
        for row in csv.DictReader(f):
            curves.setdefault(row["solver"], []).append((float(row["strain"]), float(row["stress_pa"])))
    return {k: {"over_peak": v[-1][1] / max(s for _, s in v), "strain": v[-1][0]} for k, v in curves.items()}


def end_over_peak(d):
    """Per solver of a comparison folder's curves.csv: the stress at the run's end over its peak."""
    return {k: v["over_peak"] for k, v in run_end(d).items()}


# the continuum's tension test at 1/s on seed 1 under refinement: (label, CLI options, element sizes)
REFINEMENT = (("none", ["--band-diameters", 0], (1.0, 0.5, 0.25, 0.125)),
              ("crack band L = 2 diameters", ["--band-diameters", 2], (1.0, 0.5, 0.25, 0.125)),
              ("nonlocal R_nl = 1 diameter", ["--nonlocal-diameters", 1], (0.5, 0.25, 0.125)))
REFINEMENT_COMMAND = ("python -m dem_validation fracture --test tension --rate 1 --seed 1 --preset 270 --solvers continuum "
                      "--element-diameters H [--band-diameters L | --nonlocal-diameters R] --out DIR ("
                      + "; ".join(f"{' '.join(map(str, o))}: H = " + ", ".join(f"{h:g}" for h in hs)
                                  for _, o, hs in REFINEMENT) + ")")


@producer("fracture_refinement", REFINEMENT_COMMAND, expensive=True)
def fracture_refinement(ctx):
    """The continuum half of the tension comparison (1/s, seed 1) on three element sizes per
    regularisation: strength, dissipated energy and the band's width, beside the DEM's."""
    smp = ctx.dem_sample(270, 1)
    rows = []
    t = time.perf_counter()
    for label, opts, sizes in REFINEMENT:
        for h in sizes:
            d = ctx.out(f"fracture_refine_{'_'.join(map(str, opts)).strip('-')}_{h:g}")
            if not (d / "sample.npz").exists():
                smp.save(d / "sample.npz")
            ctx.run(["-m", "dem_validation", "fracture", "--test", "tension", "--rate", 1, "--seed", 1, "--preset", 270,
                     "--solvers", "continuum", "--element-diameters", h, *opts, "--out", d])
            c = ctx.read_json(d / "comparison.json")["continuum"]
            rows.append({"regularisation": label, "element_diameters": h, "strength_pa": c["strength_pa"],
                         "dissipated_j_per_m": c["dissipated_j_per_m"], "band_width_diameters": c["band_width_diameters"]})
            print(f"  {label}, h = {h:g} diameters: strength {c['strength_pa'] / 1e6:.3f} MPa, dissipated "
                  f"{c['dissipated_j_per_m']:.3f} J/m, band {c['band_width_diameters']:g} diameters")
    return {"rows": rows, "timing": {"wall_s": time.perf_counter() - t}}


def _compare(ctx, test, rate, seed, smp, timing, options=()):
    """One `python -m dem_validation fracture` run on the seeded 270 sample: its folder and comparison.json."""
    key = f"{test}_{rate:g}" + (f"_seed{seed}" if seed != 1 else "") + "".join(f"_{str(o).lstrip('-')}" for o in options)
    d = ctx.out(f"fracture_{key}")
    if not (d / "sample.npz").exists():
        smp.save(d / "sample.npz")
    t0 = time.perf_counter()
    ctx.run(["-m", "dem_validation", "fracture", "--test", test, "--rate", rate, "--seed", seed, "--preset", 270,
             *options, "--out", d])
    timing[key] = time.perf_counter() - t0
    doc = ctx.read_json(d / "comparison.json")
    q = doc.get("ratios_continuum_over_dem")
    print(f"  {test} {rate:g}/s seed {seed}: " + (f"strength ratio {q['strength_pa']:.3f}, energy ratio "
          f"{q['dissipated_j_per_m']:.3f}, rose r {doc['rose_r']}" if q else
          f"continuum strength {doc['continuum']['strength_pa'] / 1e6:.3f} MPa"))
    return d, doc


def _row(test, rate, doc):
    return {"test": test, "rate_per_s": rate, "rose_r": doc["rose_r"], "ratios": doc["ratios_continuum_over_dem"],
            "bins_deg": doc["damage_rose_bins_deg"],
            **{s: {k: doc[s][k] for k in BLOCK_KEYS} for s in ("dem", "continuum")}}


def _concentration(smp):
    """The sample's force concentration (dem_validation.force_concentration) and the statics'
    first-crack strain under the tension test's uniaxial strain."""
    import numpy as np
    from dem_validation.force_concentration import (brazilian_first_crack, concentrations, force_concentration,
                                                    relaxed_bond_ratios)
    from dem_validation.materials import Material
    fc = force_concentration(smp)
    strain = 1.0 / float(np.sqrt(relaxed_bond_ratios(smp, Material(), [0.0, 1.0, 0.0]).max()))
    c_comp = float(concentrations(smp, Material(), [0.0, -1.0, 0.0])[0][0])    # the compression test's strain
    print(f"  force concentration {fc.concentration:.4f} (c from {fc.c.min():.3f} to {fc.c.max():.3f} over "
          f"directions); statics' first-crack strain in tension {strain:.4g}")
    return {"median": fc.concentration, "c_min": float(fc.c.min()), "c_max": float(fc.c.max()),
            "phi_deg": fc.phi_deg.tolist(), "c": fc.c.tolist(), "statics_first_growth_strain": strain,
            "c_compression": c_comp, "brazilian_statics": brazilian_first_crack(smp, Material())}


BRAZILIAN_STATICS_COMMAND = ("from Python: force_concentration.brazilian_first_crack of the 270 preset's Brazilian "
                             "disk, seeds 1 to " + str(ENSEMBLE_SEEDS[-1]) + " (linear statics, the default caps)")


@producer("fracture_brazilian_statics", BRAZILIAN_STATICS_COMMAND, expensive=True)
def fracture_brazilian_statics(ctx):
    """Where linear statics puts each seeded disk's first crack (its strain and place), to read
    beside the ensemble's Brazilian runs."""
    from dem_validation.force_concentration import brazilian_first_crack
    from dem_validation.materials import Material
    return {"seeds": [dict(brazilian_first_crack(ctx.dem_sample(270, n), Material()), seed=n)
                      for n in (1,) + ENSEMBLE_SEEDS]}


# the continuum's Brazilian disk again under other caps (--caps sliding: free in x, a frictionless
# platen), continuum only: the DEM runs are the ensemble's
CAP_MODELS = ("sliding",)
CAP_RATES = (1.0, 100.0)
CAP_SEEDS = (1,) + ENSEMBLE_SEEDS
CAP_MODULI = ("affine", "relaxed")
CAP_COMMAND = ("python -m dem_validation fracture --test brazilian --rate R --seed N --preset 270 --solvers continuum "
               "--caps C [--stiffness-model relaxed] --out DIR (C " + ", ".join(CAP_MODELS) + "; R "
               + ", ".join(f"{r:g}" for r in CAP_RATES) + f"; seeds 1 to {CAP_SEEDS[-1]}; affine and relaxed moduli)")


@producer("fracture_brazilian_caps_models", CAP_COMMAND, expensive=True)
def fracture_brazilian_caps_models(ctx):
    """The continuum's Brazilian disks under the other cap models: each run's block and where it ended."""
    timing, rows = {}, []
    for n in CAP_SEEDS:
        smp = ctx.dem_sample(270, n)
        for caps in CAP_MODELS:
            for rate in CAP_RATES:
                for moduli in CAP_MODULI:
                    opts = ["--solvers", "continuum", "--caps", caps] + (["--stiffness-model", "relaxed"]
                                                                         if moduli == "relaxed" else [])
                    d, doc = _compare(ctx, "brazilian", rate, n, smp, timing, opts)
                    rows.append({"seed": n, "rate_per_s": rate, "moduli": moduli, "caps": caps,
                                 "end": run_end(d)["continuum"],
                                 "continuum": {k: doc["continuum"][k] for k in BLOCK_KEYS}})
    return {"runs": rows, "timing": timing}


DEM_CAPS_COMMAND = ("from Python: fracture.run_test('brazilian', ...) on the 270 preset's seeds 1 to "
                    f"{CAP_SEEDS[-1]} at " + ", ".join(f"{r:g}" for r in CAP_RATES) + "/s, its extra 'caps_at_end' "
                    "(fracture_analysis.cap_bond_readings) and severed bonds")


@producer("fracture_brazilian_dem_caps", DEM_CAPS_COMMAND, expensive=True)
def fracture_brazilian_dem_caps(ctx):
    """The DEM's Brazilian disks at their runs' end: the cap links severed against all bonds, the
    share of the caps' load the links carry, the end stress over the peak."""
    from dem_validation.fracture import FractureSettings, run_test
    rows = []
    for n in CAP_SEEDS:
        smp = ctx.dem_sample(270, n)
        for rate in CAP_RATES:
            res = run_test("brazilian", smp, settings=FractureSettings(rate=rate))
            c = res.extra["caps_at_end"]
            rows.append(dict(c, seed=n, rate_per_s=rate, severed_fraction=res.extra["severed_bonds"] / res.extra["bonds"],
                             end_over_peak=float(res.stress[-1] / res.strength_pa)))
            print(f"  seed {n}, {rate:g}/s: cap links severed {c['cap_bonds_severed_fraction']:.2f}, all bonds "
                  f"{rows[-1]['severed_fraction']:.2f}; the links carry {c['cap_load_share_bonds']:.2f} of the caps' load")
    return {"runs": rows}


LOAD_PATH_COMMAND = ("from Python: fracture.run_test('brazilian', ...) and fracture_continuum.run_test('brazilian', ...) "
                     f"on the 270 preset's seeds 1 to {CAP_SEEDS[-1]} at " + ", ".join(f"{r:g}" for r in CAP_RATES)
                     + "/s, their extra 'section_at_end' (fracture_analysis.section_load, "
                     "fracture_continuum.section_load); the continuum again with ContinuumSettings(relaxed_tensors=the "
                     "sample's own, contacts='relaxed'); fracture_continuum.contact_relaxation of each sample")
LOAD_PATH_SOLVERS = ("dem", "continuum", "continuum, relaxed, relaxed contacts")


@producer("fracture_brazilian_load_path", LOAD_PATH_COMMAND, expensive=True)
def fracture_brazilian_load_path(ctx):
    """The Brazilian disks at their runs' end, both solvers: the load through the disk's
    horizontal mid-section, the share of it the bonds carry (the rest: contacts), against the
    peak load; the DEM's section load against its caps' (how far from quasi-static the end is)."""
    import math
    from dem_validation.fracture import FractureSettings, run_test
    from dem_validation.fracture_continuum import (ContinuumSettings, contact_closure, contact_relaxation,
                                                   measure_relaxed_tensors)
    from dem_validation.fracture_continuum import run_test as continuum_test
    from dem_validation.materials import Material
    rows, relaxation = [], {}
    for n in CAP_SEEDS:
        smp = ctx.dem_sample(270, n)
        relaxation[str(n)] = contact_relaxation(smp, Material())
        tensors = measure_relaxed_tensors(smp, Material(), FractureSettings().beta0,
                                          ctx.out(f"fracture_load_path_seed{n}") / "relaxed_tensors.npz")
        relaxed = ContinuumSettings(relaxed_tensors=str(tensors), contacts="relaxed")
        runs = dict(zip(LOAD_PATH_SOLVERS, (lambda st: run_test("brazilian", smp, settings=st),
                                            lambda st: continuum_test("brazilian", smp, settings=st),
                                            lambda st: continuum_test("brazilian", smp, settings=st, cs=relaxed))))
        for rate in CAP_RATES:
            for solver, fn in runs.items():
                res = fn(FractureSettings(rate=rate))
                s = res.extra["section_at_end"]
                peak_load = 0.5 * math.pi * res.extra["diameter_m"] * res.strength_pa     # P = pi D sigma / 2
                rows.append(dict(s, seed=n, rate_per_s=rate, solver=solver, peak_load_n_per_m=peak_load,
                                 touching_fraction=contact_closure(smp, Material())["touching_fraction"],
                                 end_over_peak=float(res.stress[-1] / res.strength_pa)))
                print(f"  seed {n}, {rate:g}/s, {solver}: mid-section load {s['section_load_n_per_m'] / peak_load:.2f} "
                      f"of the peak load, bonds' share {s['section_share_bonds']:.2f}")
    return {"runs": rows, "contact_relaxation": relaxation}


# the spall test over two decades of pulse velocity, seed 1, both solvers (the comparison's rates are
# 200 and 600/s, where this sample spalls and is crushed)
SPALL_DECADES = (20.0, 200.0, 2000.0)
SPALL_CHECK_RATES = (200.0, 600.0, 1000.0, 2000.0)     # the continuum's energy books under both closures, safety 0.5
# the contact closure's books at the crushing rates again with smaller time steps (their first-order terms)
SPALL_CONVERGENCE = ((1000.0, 2000.0), (0.25, 0.125))
SPALL_COMMAND = ("from Python: fracture.run_test('spall', ...) and fracture_continuum.run_test('spall', ...) on the "
                 "270 preset's seed 1 at " + ", ".join(f"{r:g}" for r in SPALL_DECADES) + f"/s; the continuum at "
                 f"{SPALL_DECADES[-1]:g}/s again with ContinuumSettings(safety=0.5); its energy books at "
                 + ", ".join(f"{r:g}" for r in SPALL_CHECK_RATES) + "/s with safety 0.5 under both closures, at "
                 + ", ".join(f"{r:g}" for r in SPALL_CONVERGENCE[0]) + "/s also with safety "
                 + ", ".join(f"{x:g}" for x in SPALL_CONVERGENCE[1]) + " under the contact closure")


@producer("fracture_spall_decades", SPALL_COMMAND, expensive=True)
def fracture_spall_decades(ctx):
    """Spall at three rates a decade apart in both solvers: peak slab tension, dissipation, the
    damage of the most damaged slab (DEM: its severed bonds' fraction; continuum: its mean damage
    grown), or why a run stopped."""
    from dem_validation.errors import UnstableRunError
    from dem_validation.fracture import FractureSettings, run_test
    from dem_validation.fracture_continuum import CLOSURES, ContinuumSettings, run_test as continuum_test
    smp = ctx.dem_sample(270, 1)
    checks, crushed = [], None
    variants = [(rate, closure, 0.5) for rate in SPALL_CHECK_RATES for closure in CLOSURES]
    variants += [(rate, "contact", s) for rate in SPALL_CONVERGENCE[0] for s in SPALL_CONVERGENCE[1]]
    for rate, closure, safety in variants:
        res = continuum_test("spall", smp, settings=FractureSettings(rate=rate),
                             cs=ContinuumSettings(safety=safety, closure=closure))
        e = res.energies
        if (rate, closure, safety) == (SPALL_DECADES[-1], ContinuumSettings.closure, 0.5):
            crushed = res                    # the decades' last rate again with the smaller time step
        checks.append({"rate_per_s": rate, "closure": closure, "safety": safety, "work": e["work"],
                       "kinetic": e["kinetic"],
                       "dissipated_balance": e["dissipated_balance"], "fracture": e["fracture"],
                       "friction": e["friction"], "switch_on": e["switch_on"], "balance_error": e["balance_error"]})
        print(f"  spall {rate:g}/s, {closure} closure, safety {safety:g}: work {e['work']:.4g} J/m, kinetic "
              f"{e['kinetic']:.4g}, solver's energy residual {e['balance_error']:.4g}")
    rows = []
    for rate in SPALL_DECADES:
        st = FractureSettings(rate=rate)
        row = {"rate_per_s": rate}
        solvers = [("dem", run_test), ("continuum", continuum_test)]
        if rate == SPALL_DECADES[-1]:
            solvers.append(("continuum_safety_0.5", lambda *_, **__: crushed))
        for name, fn in solvers:
            try:
                res = fn("spall", smp, settings=st)
            except UnstableRunError as exc:
                row[name] = {"stopped": str(exc)}
                print(f"  spall {rate:g}/s, {name}: {exc}")
                continue
            row[name] = {"strength_pa": res.strength_pa, "strain_at_peak": res.strain_at_peak,
                         "dissipated_j_per_m": res.dissipated_j_per_m, "worst_slab_damage": max(res.extra["damage_profile"]),
                         "stopped": res.extra.get("stop")}
            print(f"  spall {rate:g}/s, {name}: peak {res.strength_pa / 1e6:.3g} MPa at strain {res.strain_at_peak:.3g}, "
                  f"dissipated {res.dissipated_j_per_m:.3g} J/m, most damaged slab {row[name]['worst_slab_damage']:.2f}")
        rows.append(row)
    return {"runs": rows, "energy_checks": checks}


# how the tensile band opens (fracture_cascade): seed 1, each row's c and the relaxed moduli, at
# these rates, and the last again with the crack ten times faster (v_max_fraction 3)
CASCADE_RATES = (1.0, 100.0, 1000.0)
CASCADE_COMMAND = ("from Python: fracture_cascade.tension_cascade on the 270 preset's seed 1, "
                   "ContinuumSettings(concentration_profile=True, relaxed_tensors=the sample's own), rates "
                   + ", ".join(f"{r:g}" for r in CASCADE_RATES) + f"/s; {CASCADE_RATES[-1]:g}/s again with "
                   "Material(v_max_fraction=3)")


@producer("fracture_cascade", CASCADE_COMMAND, expensive=True)
def fracture_cascade(ctx):
    """When each bond (DEM) and element (continuum) of the tensile band is cut, per rate."""
    from dataclasses import replace
    from dem_validation.fracture import FractureSettings
    from dem_validation.fracture_cascade import tension_cascade
    from dem_validation.fracture_continuum import ContinuumSettings, measure_relaxed_tensors
    from dem_validation.materials import Material
    smp = ctx.dem_sample(270, 1)
    st = FractureSettings()
    tensors = measure_relaxed_tensors(smp, Material(), st.beta0, ctx.out("fracture_cascade") / "relaxed_tensors.npz")
    cs = ContinuumSettings(concentration_profile=True, relaxed_tensors=str(tensors))
    rows = []
    for rate, vmf in [(r, None) for r in CASCADE_RATES] + [(CASCADE_RATES[-1], 3.0)]:
        mat = Material() if vmf is None else replace(Material(), v_max_fraction=vmf)
        t0 = time.perf_counter()
        out = tension_cascade(smp, mat, replace(st, rate=rate), cs)
        rows.append(dict(out, rate_per_s=rate, v_max_fraction=mat.v_max_fraction, v_max_m_per_s=mat.v_max,
                         wall_s=time.perf_counter() - t0))
        for k in ("dem", "continuum"):
            b = out[k]
            q = b["after_first_cut_s"] or {}
            print(f"  {rate:g}/s, v_max fraction {mat.v_max_fraction:g}, {k}: {b['cut']} of {b['members']} band members "
                  f"cut; after the first cut, median {q.get('0.5', float('nan')) * 1e6:.3g} us, 90 % "
                  f"{q.get('0.9', float('nan')) * 1e6:.3g} us; one crack's cut time "
                  f"{out['single_crack_cut_time_s'] * 1e6:.3g} us")
    return {"runs": rows}


# the tension test with each element row's own force concentration (--concentration profile): the
# ensemble of seeds 1 to 8 at two rates under both moduli, and seed 1 over four decades of rate
# beside the sample's one c
PROFILE_SEEDS = (1,) + ENSEMBLE_SEEDS
PROFILE_RATES = (1.0, 100.0)
MODULI = ("affine", "relaxed")
SWEEP_RATES = (0.1, 1.0, 10.0, 100.0, 1000.0)
SWEEP_VARIANTS = tuple((c, m) for c in ("measured", "profile") for m in MODULI)
SWEEP_VMAX_RATE = 1000.0             # the sweep's last rate again with a crack ten times faster (both solvers)
COMPRESSION_RATES = (1.0, 100.0)      # seeds 1 to 8, both moduli (the contact closure)
# the compression's rise from 1 to 100/s under seed 1's variants: no crack band, a crack speed ten times higher
COMPRESSION_VARIANTS = (("crack band L = 2 diameters (the default)", ()), ("no crack band", ("--band-diameters", 0)),
                        ("v_max x 10 (both solvers)", ("--v-max-fraction", 3)))
PROFILE_COMMAND = ("python -m dem_validation fracture --test TEST --rate R --seed N --preset 270 --concentration "
                   "C --stiffness-model M --out DIR (tension, C profile, M affine and relaxed: R " + ", ".join(
                       f"{r:g}" for r in PROFILE_RATES) + f", seeds 1 to {PROFILE_SEEDS[-1]}; tension, seed 1: R "
                   + ", ".join(f"{r:g}" for r in SWEEP_RATES) + f", C measured and profile; R {SWEEP_VMAX_RATE:g}, C "
                   "profile, M relaxed, --v-max-fraction 3; compression, C profile, "
                   f"M affine and relaxed: seeds 1 to {PROFILE_SEEDS[-1]}, R " + ", ".join(f"{r:g}" for r in COMPRESSION_RATES)
                   + "; the same with M affine, seed 1, with " + " and ".join(" ".join(map(str, o)) for _, o in COMPRESSION_VARIANTS if o)
                   + ")")


def _profile_options(conc, moduli):
    return ["--concentration", conc, "--stiffness-model", moduli]


@producer("fracture_profile", PROFILE_COMMAND, expensive=True)
def fracture_profile(ctx):
    """Every run of PROFILE_COMMAND; the rate sweep's strength against rate as a figure."""
    timing, docs = {}, {}

    def run(rate, seed, conc, moduli, test="tension", extra=()):
        key = (test, rate, seed, conc, moduli, extra)
        if key not in docs:
            docs[key] = _compare(ctx, test, rate, seed, ctx.dem_sample(270, seed), timing,
                                 _profile_options(conc, moduli) + list(extra))[1]
        return dict(_row(test, rate, docs[key]), seed=seed, concentration_mode=conc, moduli=moduli,
                    profile=docs[key]["continuum"]["concentration_profile"])
    ensemble = [run(r, n, "profile", m) for n in PROFILE_SEEDS for r in PROFILE_RATES for m in MODULI]
    sweep = [run(r, 1, c, m) for r in SWEEP_RATES for c, m in SWEEP_VARIANTS]
    sweep_vmax = [run(SWEEP_VMAX_RATE, 1, "profile", "relaxed", "tension", ("--v-max-fraction", 3))]
    compression = [run(r, n, "profile", m, "compression") for n in PROFILE_SEEDS for r in COMPRESSION_RATES
                   for m in MODULI]
    variants = [dict(run(r, 1, "profile", "affine", "compression", o), variant=label)
                for label, o in COMPRESSION_VARIANTS for r in COMPRESSION_RATES]
    _sweep_figure(sweep, f"{FIG}/fracture_rate_sweep.png")
    return {"ensemble": ensemble, "sweep": sweep, "sweep_vmax": sweep_vmax, "compression": compression,
            "compression_variants": variants,
            "timing": timing}


def _sweep_figure(sweep, path):
    """Strength against rate: the DEM and each continuum variant of the sweep."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    dem = {r["rate_per_s"]: r["dem"]["strength_pa"] for r in sweep}
    rates = sorted(dem)
    ax.plot(rates, [dem[r] / 1e6 for r in rates], "ko-", lw=2, label="DEM")
    for (c, m), style in zip(SWEEP_VARIANTS, ("C0s--", "C1s--", "C0^-", "C1^-")):
        rs = sorted((r for r in sweep if (r["concentration_mode"], r["moduli"]) == (c, m)), key=lambda r: r["rate_per_s"])
        ax.plot([r["rate_per_s"] for r in rs], [r["continuum"]["strength_pa"] / 1e6 for r in rs], style,
                label=f"continuum, c {'per row' if c == 'profile' else 'uniform'}, {m}")
    ax.set_xscale("log")
    ax.set_xlabel("strain rate (1/s)")
    ax.set_ylabel("tensile strength (MPa)")
    ax.set_title("tension, 270 preset, seed 1")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- sections 1-5: the DEM alone (`python -m dem_validation.fracture`) -------------------------------

DEM_RUNS = (("tension", 0.1, 1, None), ("tension", 1.0, 1, None), ("tension", 10.0, 1, None),
            ("tension", 100.0, 1, None), ("tension", 1.0, 2, None), ("tension", 1.0, 3, None),
            ("tension", 1.0, 1, 3.0), ("tension", 100.0, 1, 3.0),
            ("compression", 1.0, 1, None), ("brazilian", 1.0, 1, None), ("spall", 200.0, 1, None))
BRAZILIAN_CAPS = (1.2, 2.0)          # mean radii; 3 is the CLI's default (the run above)
DEM_COMMAND = ("python -m dem_validation.fracture --test TEST --rate R --seed N --preset 270 [--v-max-fraction F] "
               "--out DIR (" + ", ".join(f"{t} {r:g} seed {s}" + (f" F {v:g}" if v else "") for t, r, s, v in DEM_RUNS)
               + "); from Python: fracture.run_test('brazilian', ..., FractureSettings(brazilian_cap=C)), C = "
               + ", ".join(f"{c:g}" for c in BRAZILIAN_CAPS)
               + "; force_concentration.brazilian_first_crack and the continuum's fracture_continuum.run_test("
               "'brazilian', ...) at 1/s, C = " + ", ".join(f"{c:g}" for c in BRAZILIAN_CAPS) + ", 3"
               + "; fracture_analysis.bending_at_first_growth_and_peak (tension 1/s, seed 1)")


def run_key(test, rate, seed, vmf):
    return f"{test}_{rate:g}_s{seed}" + (f"_v{vmf:g}" if vmf else "")


def _grown_bins(rose):
    return [k for k, g in enumerate(rose["grown_fraction"]) if g is not None and g > 0]


def _cone(doc, smp, first):
    """Eq. 2's mean-field ratio over orientation at the first growth (fracture_analysis.critical_cone):
    its maximum, the smallest f / f_max over the bins grown by the peak, and the angle above the
    horizontal from which f >= 0.5 f_max."""
    import numpy as np
    from dem_validation.fracture_analysis import critical_cone, eq2_ratio_by_orientation, static_force_factor
    from dem_validation.materials import Material
    from dem_validation.sample import bond_geometry
    mat = Material()
    fg = doc["first_growth"]
    sign = 1.0 if doc["test"] == "tension" else -1.0
    sig = (fg["bond_stress"][0], sign * fg["stress"], fg["bond_stress"][2])
    _, d, _ = bond_geometry(smp)
    args = (doc["area_m2"], smp.n_bonds, float(d.mean()))
    _, f = critical_cone(sig, *args, mat.alpha, 0.05, float(smp.rad.mean()), mat)
    peak = next(r for r in doc["damage_roses"] if r["label"] == "peak")
    grown = _grown_bins(peak)
    theta = np.deg2rad(np.arange(0.0, 90.01, 0.25))
    ft = eq2_ratio_by_orientation(sig, theta, static_force_factor(*args), mat.alpha, 0.05, float(smp.rad.mean()), mat)
    edge = float(np.rad2deg(theta[np.argmax(ft >= 0.5 * ft.max())]))
    return {"sxx_over_syy": sig[0] / sig[1], "f_max": float(f.max()), "f_max_bin": int(np.argmax(f)),
            "f_over_fmax_grown_min": float(min(f[k] for k in grown) / f.max()) if grown else None,
            "half_fmax_from_deg": edge, "first_bins": _grown_bins(first), "peak_bins": grown}


def _dem_run(doc, smp, wall):
    first = next((r for r in doc["damage_roses"] if r["label"] == "first growth"), None)
    peak = next((r for r in doc["damage_roses"] if r["label"] == "peak"), None)
    c = doc["curve"]
    s = c["stress_pa"]
    ip = max(range(len(s)), key=lambda i: s[i])
    out = {k: doc.get(k) for k in ("test", "rate_per_s", "strength_pa", "strain_at_peak", "dissipation_j_per_m",
                                   "band_width_diameters", "band_position_m", "band_severed_fraction",
                                   "severed_bonds", "bonds", "c_p", "height_m", "diameter_m", "particles",
                                   "bonds_kept", "n_top", "n_bottom", "v0_m_per_s", "pulse_s", "expected_depth_m",
                                   "spall_depth_m", "spall_severed_fraction")}
    out.update(kinetic_j_per_m=doc["energies_j_per_m"]["kinetic"], steps=round(c["time_s"][-1] / doc["dt"]),
               wall_s=wall, time_at_peak_s=c["time_s"][ip],
               post_peak_min_fraction=min(s[ip:]) / s[ip], end_fraction=s[-1] / s[ip],
               profile_lo_m=doc["profile_centres_m"][0] - 0.5 * (doc["profile_centres_m"][1] - doc["profile_centres_m"][0]),
               first_growth=None if first is None else {"stress_pa": first["stress"], "strain": first["strain"],
                                                         "bins": _grown_bins(first)},
               peak_grown_bins=None if peak is None else _grown_bins(peak))
    if first is not None and doc["test"] in ("tension", "compression"):
        out["cone"] = _cone(doc, smp, first)
    if doc["test"] == "brazilian":
        out["first_growth_r_over_radius"] = _from_centre(doc, smp.width)
    return out


def _from_centre(doc, width):
    """The first growth's distance from the Brazilian disk's centre over D/2 (nearest grown bond)."""
    import numpy as np
    mid = np.asarray(doc["first_growth"]["bond_midpoints_m"])
    return float(np.min(np.hypot(mid[0] - 0.5 * width, mid[1] - doc["centre_y_m"])) / (0.5 * doc["diameter_m"]))


def _brazilian_caps(smp):
    """The Brazilian disk with shallower caps: peak, caps' disks, the first growth's distance from
    the centre over D/2 (nearest grown bond)."""
    from dem_validation.fracture import FractureSettings, run_test
    out = []
    for cap in BRAZILIAN_CAPS:
        res = run_test("brazilian", smp, settings=FractureSettings(brazilian_cap=cap))
        x = res.extra
        fg = x["first_growth"]
        out.append({"cap_radii": cap, "strength_pa": res.strength_pa, "n_top": x["n_top"], "n_bottom": x["n_bottom"],
                    "first_growth_r_over_radius": _from_centre(x, smp.width),
                    "first_growth": {"stress_pa": fg["stress"], "strain": fg["strain"]}})
    return out


def _brazilian_first_cracks(smp, dem_first_growths):
    """Per cap depth (BRAZILIAN_CAPS and the default 3): the first crack by the disk's statics
    (force_concentration.brazilian_first_crack), as the continuum (1/s) grows it, and beside them
    the DEM's runs' first growths ({cap: {stress_pa, strain}}, the runs above)."""
    from dem_validation.force_concentration import brazilian_first_crack
    from dem_validation.fracture import FractureSettings
    from dem_validation.fracture_continuum import run_test as continuum_test
    from dem_validation.materials import Material
    out = []
    for cap, dem in dem_first_growths.items():
        st = FractureSettings(rate=1.0, brazilian_cap=cap)
        fg = continuum_test("brazilian", smp, settings=st).extra["first_growth"]
        out.append({"cap_radii": cap, "statics": brazilian_first_crack(smp, Material(), settings=st),
                    "dem": {"strain": dem["strain"], "stress_pa": dem["stress_pa"]},
                    "continuum": {"strain": fg["strain"], "stress_pa": fg["stress"]}})
    return out


def _threshold_energy(smp):
    """Median over the bonds (crack beta0 = 0.05) of the threshold energy over Eq. 2's charge."""
    import numpy as np
    from dem_validation.fracture_analysis import threshold_energy_over_charge
    from dem_validation.materials import Material
    dem = smp.to_dem(Material())
    dem.set_beta(0.05)
    return float(np.median(threshold_energy_over_charge(dem)))


def _bending(smp):
    """The bending term over the tensile one of the growing bonds (tension 1/s, seed 1)."""
    from dem_validation.fracture import FractureSettings
    from dem_validation.fracture_analysis import bending_at_first_growth_and_peak
    from dem_validation.materials import Material
    settings, mat = FractureSettings(rate=1.0), Material()
    res, b = bending_at_first_growth_and_peak(smp, mat, settings)
    al, be = mat.alpha, settings.beta0
    # the crack is central (|y| < beta R): the intact fibres' I = 2 R^3 (alpha^3 - beta^3) / 3, and the
    # bending stress at the crack tip y = beta R over the edge stress of the brief's solid ligament
    tip = be * (al - be) ** 2 / (al ** 3 - be ** 3)
    return {"strength_pa": res.strength_pa, "alpha": al, "beta0": be, "crack_tip_over_edge": tip, **b}


@producer("fracture_dem", DEM_COMMAND, expensive=True)
def fracture_dem(ctx):
    """The DEM fracture runs sections 1-5 of docs/fracture.md quote (270 preset), the Brazilian caps
    study, the bonds' threshold energy and the bending measurement."""
    runs, timing = {}, {}
    for test, rate, seed, vmf in DEM_RUNS:
        key = run_key(test, rate, seed, vmf)
        smp = ctx.dem_sample(270, seed)
        d = ctx.out(f"dem_fracture_{key}")
        if not (d / "sample.npz").exists():
            smp.save(d / "sample.npz")
        t0 = time.perf_counter()
        ctx.run(["-m", "dem_validation.fracture", "--test", test, "--rate", rate, "--seed", seed, "--preset", 270,
                 *(["--v-max-fraction", vmf] if vmf else []), "--out", d])
        timing[key] = time.perf_counter() - t0
        runs[key] = _dem_run(ctx.read_json(d / "dem_fracture.json"), smp, timing[key])
        print(f"  {key}: peak {runs[key]['strength_pa'] / 1e6:.3g} MPa, {timing[key]:.0f} s")
    smp = ctx.dem_sample(270, 1)
    t0 = time.perf_counter()
    caps = _brazilian_caps(smp)
    timing["brazilian_caps"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    bending = _bending(smp)
    timing["bending"] = time.perf_counter() - t0
    print(f"  bending: share above 1 at first growth {bending['first_growth']['share_above_1']}, "
          f"at the peak {bending['peak']['share_above_1']}")
    t0 = time.perf_counter()
    from dem_validation.fracture import FractureSettings
    dem_growths = {c["cap_radii"]: c["first_growth"] for c in caps}
    dem_growths[FractureSettings.brazilian_cap] = runs[run_key("brazilian", 1.0, 1, None)]["first_growth"]
    first_cracks = _brazilian_first_cracks(smp, dem_growths)
    timing["brazilian_first_cracks"] = time.perf_counter() - t0
    return {"runs": runs, "brazilian_caps": caps, "brazilian_first_cracks": first_cracks,
            "threshold_energy_over_charge_median": _threshold_energy(smp),
            "bending": bending, "timing": timing}


# --- compile history: the same source compiled in another order ---------------------------------

HISTORIES = ("none", "law", "bins")     # what a fresh process compiles before the runs (HISTORY_SCRIPT)
HISTORY_TESTS = ("tension", "compression", "brazilian")
HISTORY_COMMAND = ("from Python, per history in a fresh copy of constitutive/, continuum/ and dem_validation/ "
                   "(no compiled cache): first " + " | ".join(HISTORIES) + " (nothing; a GranularLaw with the "
                   "contact closure; also one call of law.granular_stress_bins), then fracture.run_test and "
                   "fracture_continuum.run_test(TEST) at 1/s on the 270 preset's seed 1, TEST = "
                   + ", ".join(HISTORY_TESTS))
HISTORY_SCRIPT = """
import json, sys
import numpy as np
from constitutive import damage, law, theory
from dem_validation import fracture, fracture_continuum
from dem_validation.fracture import FractureSettings
from dem_validation.materials import Material
from dem_validation.sample import Sample
history, sample, tests = sys.argv[1], sys.argv[2], sys.argv[3].split(",")
if history != "none":
    fab = theory.BondFabric(alpha=0.5, delta=0.2, R=1e-3, E_b=10e9, nu_b=0.2, bond_density=2.0e5,
                            stiffness="exact", shear=True)
    gl = law.GranularLaw(fab, 1, damage.isotropic(0.05), griffith=law.GriffithParams(T=0.05, v_max=1e4),
                         crack_closure=True, contact=law.ContactParams(2.0e9, 1.0e9, 0.5, 0.7))
    if history == "bins":
        E = (-2e-3, -2e-3, 4e-3)
        law.granular_stress_bins(0, *E, *E, 1e-3, gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos, gl.sin, gl.weights)
smp = Sample.load(sample)
out = {}
for test in tests:
    d = fracture.run_test(test, smp, Material(), FractureSettings(rate=1.0))
    c = fracture_continuum.run_test(test, smp, Material(), FractureSettings(rate=1.0))
    out[test] = {"dem": [d.strength_pa, float(d.energies["dissipated_balance"])],
                 "continuum": [c.strength_pa, float(c.energies[c.dissipated_key])]}
print("RESULT " + json.dumps(out))
"""


@producer("fracture_compile_history", HISTORY_COMMAND, expensive=True)
def fracture_compile_history(ctx):
    """Each solver's strength and dissipation of seed 1's tests at 1/s under several compile
    histories of the same source (numba's cache links a function compiled earlier in another
    process as it was compiled there)."""
    import json
    import subprocess
    import sys
    import tempfile
    from pathlib import Path
    sample = ctx.out("compile_history") / "sample.npz"
    ctx.dem_sample(270, 1).save(sample)
    out = {}
    for h in HISTORIES:
        with tempfile.TemporaryDirectory(prefix="history_") as tmp:
            for pkg in ("constitutive", "continuum", "dem_validation"):
                shutil.copytree(ctx.root / pkg, Path(tmp) / pkg, ignore=shutil.ignore_patterns("__pycache__"))
            env = dict(ctx.env(threads=1), PYTHONPATH=tmp)
            r = subprocess.run([sys.executable, "-c", HISTORY_SCRIPT, h, str(sample), ",".join(HISTORY_TESTS)],
                               cwd=tmp, env=env, capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError(f"compile history {h!r} exited {r.returncode}: {r.stderr[-2000:]}")
            out[h] = json.loads(next(x for x in r.stdout.splitlines() if x.startswith("RESULT "))[7:])
            print(f"  {h}: {out[h]}")
    return {"histories": out}
