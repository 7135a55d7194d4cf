"""Producer for docs/dem.md section 10: the DEM's long-wave reference, wave speeds against it
and the non-affine law (`python -m dem_validation.longwave`)."""
from .registry import producer

COMMAND = "python -m dem_validation.longwave --seed 1 --heights 100,200"
PATTERN_KEYS = ("long_wave_GPa", "secant_asymmetry", "window_strain_e22", "static_speeds")
RUN_KEYS = ("pattern", "wave", "pulse_transits", "speed", "over_static", "over_affine", "over_static_windows",
            "static_relaxed_energy", "clean", "beta_changed")


def trimmed(rep):
    """What the blocks show, out of the study's report."""
    samples = {n: {**{k: v for k, v in s.items() if k != "patterns"},
                   "patterns": {p: {k: x[k] for k in PATTERN_KEYS} for p, x in s["patterns"].items()}}
               for n, s in rep["samples"].items()}
    runs = {n: [{k: r[k] for k in RUN_KEYS} for r in rows] for n, rows in rep["pulses_by_sample"].items()}
    lattice = {j: [{k: r[k] for k in RUN_KEYS} for r in rows] for j, rows in rep["lattice_columns"].items()}
    return {"seed": rep["seed"], "pulses": rep["pulses"], "samples": samples, "pulses_by_sample": runs,
            "lattice_columns": lattice, "law": rep["law"]}


@producer("dem_longwave", COMMAND, expensive=True)
def dem_longwave(ctx):
    """Run the study in the work folder (samples there are reused, with their recorded build
    time) and keep its report."""
    out = ctx.out("dem_longwave")
    ctx.run(["-m", "dem_validation.longwave", "--seed", 1, "--heights", "100,200", "--out", out])
    rep = ctx.read_json(out / "longwave.json")
    for name, law in rep["law"].items():
        e = law["errors"]["paper_rows"]
        best = f"nonaffine_{law['n_refs']}"
        print(f"  {name}: paper rows mean |err| affine {e['affine_bonds']['mae_percent']:.2f} %, "
              f"law {e[best]['mae_percent']:.2f} %")
    return trimmed(rep)
