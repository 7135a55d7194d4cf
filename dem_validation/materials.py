"""Material constants of the DEM laboratory (sandstone-like; documented in docs/dem.md).

The paper gives none of its constants.  Grains: quartz density, 1 mm mean radius.  Cement:
E_b calibrated so that the isotropic beta0 = 0.05 p-wave runs near the paper's 1883 m/s on
the default 1042-particle sample (docs/dem.md gives the run), nu_b = 0.25.  delta_min = 0.1:
the floor reproduces the paper's isotropic-row ratio K(beta0=0.25)/K(beta0=0.05) (0.917 p,
0.902 s; ours 0.92, 0.92), the only trace of its bond geometry the paper leaves.  Griffith: surface
energy T and a growth speed v_max = 0.3 x the cement's shear speed (a fraction of the
Rayleigh speed, docs/model.md section 3).  Bond stiffness model: "exact" (the Eq.-1 fibre
integrals, the default) or "linear" (Eq. 8's (alpha - beta) scaling), the options of
constitutive.bond.model_stiffnesses that the continuum law offers too.  All values per unit
out-of-plane thickness, SI.
"""
import math
from dataclasses import asdict, dataclass, fields, replace

from constitutive.bond import STIFFNESS_MODELS

from .errors import DEMInputError


@dataclass(frozen=True)
class Material:
    rho_grain: float = 2650.0      # kg/m^3, quartz
    r_mean: float = 1.0e-3         # m, mean grain radius
    E_b: float = 2.1e9             # Pa, cement Young's modulus (calibrated, docs/dem.md)
    nu_b: float = 0.25             # cement Poisson ratio
    rho_b: float = 2200.0          # kg/m^3, cement density (only sets v_max)
    T: float = 5.0                 # J/m^2, surface energy of the cement (Eq. 2)
    v_max_fraction: float = 0.3    # crack speed limit over the cement shear speed
    dbeta_max: float = 0.01        # largest beta increment of one Griffith sub-step
    alpha: float = 0.5             # cement half-width over the smaller radius (paper)
    delta_min: float = 0.1         # floor of delta in the stiffness of touching pairs (docs/dem.md)
    contact_kn: float = 2.1e9      # N/m per m, grain contact normal stiffness (wave runs)
    contact_kt_ratio: float = 0.5  # tangential over normal contact stiffness
    friction: float = 0.5          # Coulomb friction of contacts (deposition and runs)
    stiffness: str = "exact"       # bond stiffness model: "exact" (Eq. 1) or "linear" (Eq. 8)

    @property
    def v_max(self):
        return self.v_max_fraction * math.sqrt(self.E_b / (2.0 * (1.0 + self.nu_b)) / self.rho_b)

    def to_dict(self):
        return asdict(self)

    @classmethod
    def from_dict(cls, d, source="material"):
        names = {f.name for f in fields(cls)}
        bad = sorted(set(d) - names)
        if bad:
            raise DEMInputError(f"{source}: unknown material key(s) {bad}; expected some of {sorted(names)}")
        vals = dict(d)
        stiffness = vals.pop("stiffness", cls.stiffness)
        if stiffness not in STIFFNESS_MODELS:
            raise DEMInputError(f"{source}: material key 'stiffness' must be one of {sorted(STIFFNESS_MODELS)}, "
                                f"got {stiffness!r}")
        try:
            vals = {k: float(v) for k, v in vals.items()}
        except (TypeError, ValueError):
            raise DEMInputError(f"{source}: material values must be numbers, got {d!r}") from None
        m = replace(cls(), stiffness=stiffness, **vals)
        for k in ("rho_grain", "r_mean", "E_b", "rho_b", "T", "v_max_fraction", "dbeta_max",
                  "alpha", "delta_min", "contact_kn"):
            if not getattr(m, k) > 0.0:
                raise DEMInputError(f"{source}: material key {k!r} must be > 0, got {getattr(m, k)!r}")
        if not 0.0 <= m.nu_b < 0.5:
            raise DEMInputError(f"{source}: material key 'nu_b' must be in [0, 0.5), got {m.nu_b!r}")
        return m
