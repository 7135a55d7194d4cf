"""constitutive: the physics of the cement bond and the damage law (Trent & Margolin 1994).

Modules: bond (Eq. 1 and its shear/bending analogues), griffith (Eq. 2 and subcycled growth),
damage (beta(theta) patterns, Eqs. 9-10), theory (Eq. 8 moduli, appendix integrals, wave
speeds), fabric (bond-orientation weights of a sample), law (the per-element kernel of the
continuum), tables (the paper's Tables 1-2).  docs/api.md shows the entry points at work.

The main entry points, importable from here (no numba compilation happens at import; the
compiled functions compile, or load from the cache, at their first call):

    damage.isotropic, case1, case2, tabulated, from_function, from_spec   beta(theta) patterns
    theory.BondFabric, moduli_tensor, wave_speeds, angular_integral, form_factor
    law.GranularLaw, GriffithParams                                       the continuum's law
"""
from . import bond, damage, fabric, griffith, theory  # noqa: F401
from .damage import DamagePattern, case1, case2, from_function, from_spec, isotropic, tabulated  # noqa: F401
from .law import GranularLaw, GriffithParams  # noqa: F401
from .theory import BondFabric, angular_integral, form_factor, moduli_tensor, wave_speeds  # noqa: F401

__version__ = "0.1.0"
