"""Producer for docs/dem.md section 10: the DEM's long-wave reference, wave speeds against it
and the non-affine law (`python -m dem_validation.longwave`)."""
from .registry import producer

COMMAND = "python -m dem_validation.longwave --seed 1 --heights 100,200"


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
    return rep
