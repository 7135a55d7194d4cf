"""constitutive: the physics of the cement bond and the damage law (Trent & Margolin 1994).

Modules: bond (Eq. 1 and its shear/bending analogues), griffith (Eq. 2 and subcycled growth),
damage (beta(theta) patterns, Eqs. 9-10), theory (Eq. 8 moduli, appendix integrals, wave
speeds), fabric (bond-orientation weights of a sample), law (the per-element kernel of the
continuum), tables (the paper's Tables 1-2).
"""
from . import bond, damage, fabric, griffith, theory  # noqa: F401

__version__ = "0.1.0"
