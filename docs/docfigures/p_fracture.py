"""Producer for docs/fracture.md: every fracture test at two rates in both solvers
(`python -m dem_validation fracture`, the 270 preset, seed 1)."""
import shutil
import time

from .registry import producer

RUNS = (("tension", 1.0), ("tension", 100.0), ("compression", 1.0), ("compression", 100.0),
        ("brazilian", 1.0), ("brazilian", 100.0), ("spall", 200.0), ("spall", 600.0))
COMMAND = ("python -m dem_validation fracture --test TEST --rate R --seed 1 --preset 270 --out DIR "
           "(TEST, R: " + ", ".join(f"{t} {r:g}" for t, r in RUNS) + ")")
FIG = "docs/figures"
BLOCK_KEYS = ("strength_pa", "strain_at_peak", "dissipated_j_per_m", "dissipated_from", "first_growth_bins",
              "first_growth_stress_pa", "band_width_diameters", "damage_rose")


def figure_name(test, rate):
    return f"fracture_{test}_{rate:g}.png"


@producer("fracture_compare", COMMAND, expensive=True)
def fracture_compare(ctx):
    """Run every (test, rate) of RUNS on the seeded 270 sample in both solvers; keep each
    comparison's figures and copy its comparison.png into docs/figures."""
    smp = ctx.dem_sample(270, 1)
    runs, timing = [], {}
    for test, rate in RUNS:
        d = ctx.out(f"fracture_{test}_{rate:g}")
        if not (d / "sample.npz").exists():
            smp.save(d / "sample.npz")
        t0 = time.perf_counter()
        ctx.run(["-m", "dem_validation", "fracture", "--test", test, "--rate", rate, "--seed", 1, "--preset", 270,
                 "--out", d])
        timing[f"{test}_{rate:g}"] = time.perf_counter() - t0
        doc = ctx.read_json(d / "comparison.json")
        runs.append({"test": test, "rate_per_s": rate, "rose_r": doc["rose_r"],
                     "ratios": doc["ratios_continuum_over_dem"], "bins_deg": doc["damage_rose_bins_deg"],
                     **{s: {k: doc[s][k] for k in BLOCK_KEYS} for s in ("dem", "continuum")}})
        shutil.copy(d / "comparison.png", f"{FIG}/{figure_name(test, rate)}")
        q = doc["ratios_continuum_over_dem"]
        print(f"  {test} {rate:g}/s: strength ratio {q['strength_pa']:.3f}, energy ratio "
              f"{q['dissipated_j_per_m']:.3f}, rose r {doc['rose_r']}")
    return {"runs": runs, "timing": timing}
