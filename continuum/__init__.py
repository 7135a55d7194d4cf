"""continuum: explicit 2D finite-element solid dynamics (total Lagrangian P1 triangles, lumped
mass, central difference) running case directories, with the cemented-granular law of
constitutive/ in every element (Trent & Margolin 1994).

    python -m continuum run CASE_DIR [--out DIR] [--set section.key=value ...]

Modules: mesh (generation, reading, sets), kernels (the numba cycle), solver (assembly, time
loop), materials, bcs (time functions), case (case.toml schema), output (VTK, history,
summary), runner (case -> run), picking (wave arrival picking shared with the DEM).

The main entry points, importable from here (docs/api.md has a worked example):

    load(case_dir, overrides=())        a validated case from CASE_DIR/case.toml
    from_dict(raw, base_dir=".")        the same from a Python dict
    run(case, out_dir=None)             run it; returns the summary dict (also summary.json)
    CaseError                           what bad input raises (the message names file and key)
    Solver, InstabilityError            the solver itself, for scripted runs
"""
from .case import CaseError, from_dict, load  # noqa: F401
from .runner import run  # noqa: F401
from .solver import InstabilityError, Solver  # noqa: F401
