"""dem_validation: the bonded-disk DEM numerical laboratory of Trent & Margolin (1994).

Modules: kernels (numba time loop), dem (state and driver), sample (preparation and
statistics), waves (p/s wave experiments), tables (Tables 1-2, form factors, theory
comparison), figures (Figs. 3-8), lammps_io and vtk_io (exports); `python -m dem_validation`.

The main entry points, importable from here (no numba compilation happens at import):

    Material                          the DEM's constants (docs/dem.md section 2)
    SampleSettings, build_sample      a seeded, settled, bonded sample; Sample.load / save
    DEM                               the particle state and its time loop
    WaveSettings, wave_run            one p- or s-wave experiment on a sample
    run_tables, form_factor_summary   the paper's 42 rows and their Form Factor Summary
"""
import hashlib
from pathlib import Path

__version__ = "0.1.0"


def code_version():
    """Package version plus a hash of the DEM and constitutive sources (no git needed)."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for p in sorted(list(root.glob("*.py")) + list(root.parent.joinpath("constitutive").glob("*.py"))
                    + list(root.parent.joinpath("continuum").glob("picking.py"))):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return f"{__version__}+src.{h.hexdigest()[:12]}"


from .dem import DEM  # noqa: E402,F401
from .materials import Material  # noqa: E402,F401
from .sample import PRESETS, Sample, SampleSettings, build_sample  # noqa: E402,F401
from .tables import form_factor_summary, run_tables  # noqa: E402,F401
from .waves import WaveSettings, wave_run  # noqa: E402,F401
