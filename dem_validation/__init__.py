"""dem_validation: the bonded-disk DEM numerical laboratory of Trent & Margolin (1994).

Modules: kernels (numba time loop), dem (state and driver), sample (preparation and
statistics), waves (p/s wave experiments), tables (Tables 1-2, form factors, theory
comparison), figures (Figs. 3-8), lammps_io and vtk_io (exports); `python -m dem_validation`.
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
