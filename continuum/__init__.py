"""continuum: explicit 2D finite-element solid dynamics (total Lagrangian P1 triangles, lumped
mass, central difference) running case directories, with the cemented-granular law of
constitutive/ in every element (Trent & Margolin 1994).

    python -m continuum run CASE_DIR [--out DIR] [--set section.key=value ...]

Modules: mesh (generation, reading, sets), kernels (the numba cycle), solver (assembly, time
loop), materials, bcs (time functions), case (case.toml schema), output (VTK, history,
summary), runner (case -> run), picking (wave arrival picking shared with the DEM).
"""
