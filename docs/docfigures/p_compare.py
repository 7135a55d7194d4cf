"""Producer for docs/validation.md: the continuum, the non-affine law and the theories against
the DEM's long-wave reference, row by row (`python -m dem_validation compare`)."""
import csv
import shutil

from .registry import producer

SEEDS = "1,2,3,4,5"
BEYOND = "dem_validation/beyond_paper.toml"
COMMAND = f"python -m dem_validation compare --seeds {SEEDS}; python -m dem_validation compare --sample 270"
FIG = "docs/figures"


def _rows(path):
    with open(path) as fh:
        return [{k: (v if k in ("pattern", "wave") else (float(v) if v != "" else None)) for k, v in r.items()}
                for r in csv.DictReader(fh)]


@producer("dem_compare", COMMAND, expensive=True)
def dem_compare(ctx):
    """Run the comparison on five seeded 1042 samples (an ensemble) and on the 270 sample; keep
    the summaries, the first sample's rows and its figure."""
    out = {}
    for key, args in (("1042", ["--seeds", SEEDS]), ("270", ["--sample", "270"])):
        d = ctx.out(f"dem_compare_{key}")
        ctx.run(["-m", "dem_validation", "compare", *args, "--out", d])
        s = ctx.read_json(d / "summary.json")
        out[key] = {"summary": {k: v for k, v in s.items() if k not in ("material", "code_version")},
                    "rows": _rows(d / "compare.csv")}
        shutil.copy(d / "fig_compare.png", f"{FIG}/compare_{key}.png")
        law = s["law"]
        print(f"  {key}: law mean |err| {law['mean_abs_rel_err_pct']:.2f} %, spread {law['spread_pct']:.2f} %; "
              f"continuum vs law {s['continuum_vs_law_max_abs_pct']}")
    out["timing"] = {k: out[k]["summary"].pop("wall_s") for k in ("1042", "270")}
    return out


@producer("dem_compare_beyond", f"python -m dem_validation compare --patterns {BEYOND}", expensive=True)
def dem_compare_beyond(ctx):
    """The shipped patterns beyond the paper on the seed-1 1042 sample."""
    d = ctx.out("dem_compare_beyond")
    ctx.run(["-m", "dem_validation", "compare", "--patterns", BEYOND, "--out", d])
    s = ctx.read_json(d / "summary.json")
    return {"summary": {k: v for k, v in s.items() if k not in ("material", "code_version", "wall_s")},
            "rows": _rows(d / "compare.csv"), "timing": {"wall_s": s["wall_s"]}}
