"""Materials of the explicit solver: isotropic linear elastic (St Venant-Kirchhoff in the total
Lagrangian form, for verification) and the cemented-granular law of constitutive.law.

Both give the 2nd Piola-Kirchhoff stress from the Green-Lagrange strain through a Voigt
matrix [S11, S22, S12] = C [E11, E22, 2 E12]; the granular law carries its own per-element C
(Eq. 8 on N_theta bins) and updates it as the bonds crack (Eq. 2).
"""
import math
from dataclasses import dataclass

import numpy as np

from constitutive import damage, law, theory

from . import kernels


def voigt6(C):
    """3x3 Voigt matrix -> the law's packed (C11, C22, C33, C12, C13, C23)."""
    C = np.asarray(C, dtype=np.float64)
    return np.array([C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2]])


def christoffel(C, direction_rad):
    """Acoustic tensor A_ik = C_ijkl n_j n_l of a 2D Voigt matrix (engineering shear)."""
    C = np.asarray(C, dtype=np.float64)
    A11, A22, A12 = kernels.acoustic_tensor(C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2],
                                            math.cos(direction_rad), math.sin(direction_rad))
    return np.array([[A11, A12], [A12, A22]])


def wave_moduli(C, direction_rad):
    """(rho c_qp^2, rho c_qs^2) for plane waves travelling along direction_rad."""
    lam = np.linalg.eigvalsh(christoffel(C, direction_rad))
    return float(lam[1]), float(max(lam[0], 0.0))


def max_p_modulus(C, n_dir=360):
    """Largest rho c^2 over all propagation directions (it sets the stable time step)."""
    return max(wave_moduli(C, a)[0] for a in np.linspace(0.0, np.pi, n_dir, endpoint=False))


@dataclass
class Elastic:
    """Isotropic linear elastic, plane strain."""
    E: float
    nu: float
    density: float
    kind = 0

    @property
    def C(self):
        return law.elastic_voigt(self.E, self.nu)

    def voigt_max(self):
        return self.C

    def kernel_arrays(self, n_el):
        z2 = np.zeros((1, 1))
        return (voigt6(self.C)[None, :].copy(), z2, np.zeros((1, 6)), z2.copy(), np.zeros(law.N_PARAMS),
                np.zeros(1), np.zeros(1), np.zeros(1))

    def fields(self, n_el):
        """Cell fields for output: damage, damage direction, effective moduli (n_el, 6)."""
        return np.zeros(n_el), np.zeros(n_el), np.tile(voigt6(self.C), (n_el, 1))

    def damage(self, elements):
        """The damage scalar of the given elements (none: elastic)."""
        return np.zeros(len(elements))


@dataclass
class Granular:
    """The cemented-granular law (constitutive.law.GranularLaw) and the grains' mass density."""
    law: law.GranularLaw
    density: float
    kind = 1

    def voigt_max(self):
        """The intact moduli that set the time step: the law's intact moduli (affine), or of the
        relaxed tensors' intact tangents the one with the largest p-wave modulus (each bounds the
        moduli of any damage whose least-trace tangent it is)."""
        return max(self.law.intact_tangents, key=max_p_modulus)

    def kernel_arrays(self, n_el):
        m = self.law
        if m.n_elements != n_el:
            raise ValueError(f"granular law has {m.n_elements} elements, the mesh {n_el}")
        return (np.zeros((1, 6)), m.beta, m.voigt, m.bound, m.params, m.cos, m.sin, m.weights)

    def fields(self, n_el):
        return law.damage_scalar(self.law), law.damage_direction(self.law), self.law.voigt[:, :6].copy()

    def damage(self, elements):
        """The damage scalar (constitutive.law.damage_scalar) of the given elements only."""
        return law.damage_scalar(self.law, elements)


def granular_from_spec(spec, n_el, beta_init, relaxed=None):
    """Build the GranularLaw from a validated [material] table (see docs/continuum.md); with
    stiffness_model = "relaxed", `relaxed` is its file's NonAffineTensors (case.relaxed_tensors)."""
    if (spec.get("stiffness_model", "affine") == "relaxed") != (relaxed is not None):
        raise ValueError(f"stiffness_model = {spec.get('stiffness_model', 'affine')!r} needs relaxed tensors "
                         "exactly when it is \"relaxed\"")
    g = spec.get("griffith", "off")
    griffith = None if g == "off" else law.GriffithParams(g["T"], g["v_max"], g.get("dbeta_max", 0.01),
                                                          g.get("band_length"), g.get("band_tail", 0.25),
                                                          g.get("concentration", 1.0), g.get("nonlocal_radius"))
    fabric = theory.BondFabric(alpha=spec["alpha"], delta=spec["delta"], R=spec["R"], E_b=spec["E_b"],
                               nu_b=spec["nu_b"], bond_density=bond_density(spec),
                               weights=tuple(spec["fabric_weights"]) if spec.get("fabric_weights") else None,
                               stiffness=spec.get("stiffness", "linear"), shear=spec.get("shear", False))
    ct = spec.get("contact")
    contact = None if ct is None else law.ContactParams(ct["kn"], ct["kt"], ct["friction"],
                                                          ct.get("touching_fraction", 1.0))
    return law.GranularLaw(fabric, n_el, beta_init, n_theta=spec.get("n_theta", 36), griffith=griffith,
                           crack_closure=spec.get("crack_closure", False), relaxed=relaxed, contact=contact)


def bond_density(spec):
    return theory.bond_density(spec["R"], *map(spec.get, ("coordination", "solid_fraction", "bond_density")))


def damage_pattern(spec):
    return damage.from_spec(spec)
