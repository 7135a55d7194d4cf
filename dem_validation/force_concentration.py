"""The force concentration of a bonded sample: how much more than the continuum law's mean-field
bond the most loaded bond of the DEM network is driven by Eq. 2, from linear statics alone
(no fracture run, nothing fitted; docs/fracture.md section 6, docs/model.md section 6).

The continuum law loads every bond of an orientation bin with the element's mean strain, so its
first crack grows when the worst bin's Eq.-2 ratio reaches 1 (`constitutive.law.griffith_bound`).
In the DEM the force chains of the network load some bonds well above the mean, and the first
crack grows at the largest bond ratio.  Under a uniaxial unit strain along a direction phi the
sample's relaxed bond deformations (`statics.relax`, the tension test's platen layers held at
the affine field) give every bond its ratio f_b = GN_b (max(k_n u_n, 0)^2 + s (k_s u_s)^2) (Eq. 2 in
the bond's forces, the DEM's own coefficients); the law's worst-bin ratio at the same strain is
its bound.  Both scale with the strain squared, so

    c^2(phi) = max_b f_b(phi) / bound(phi)

is the factor by which the DEM's first crack is ahead of the law's, and c the factor on the bond
force that the law's Eq. 2 takes (`GriffithParams.concentration`).  It is a property of the
sample's network (an extreme value over its bonds: a larger sample has a larger maximum, a size
effect the continuum does not model).  The concentration is the median of c over directions
phi at the law's bin centres; the per-direction values are returned beside it.
"""
from dataclasses import dataclass

import numpy as np

from constitutive import law
from constitutive.damage import bin_centres
from constitutive.griffith import griffith_constants

from . import kernels as K
from .fracture import FractureSettings, layered_setup
from .fracture_run import N_BINS
from .materials import Material
from .sample import Sample, continuum_material, sample_window
from .statics import BondNetwork, relax


@dataclass(frozen=True)
class ForceConcentration:
    concentration: float        # median of c(phi) over the directions
    phi_deg: np.ndarray         # directions of the uniaxial unit strains (degrees from x)
    c: np.ndarray               # c(phi) = sqrt(max bond ratio / the law's bound)
    worst_bond: np.ndarray      # index (into the intact bonds) of the most loaded bond per direction


def uniaxial_voigt(phi):
    """(n, 3) Voigt strains (e11, e22, 2 e12) of unit uniaxial strains along the angles phi (rad)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * c, s * s, 2.0 * c * s], axis=1)


def bond_ratios(dem, deformations, strains):
    """(n_strains, n_intact) Eq. 2's ratio of every intact bond under each Voigt strain, from the
    relaxed deformations (3 kinds, n_intact, 3 unit strains) and the bonds' own GN, k_n, k_s."""
    f = dem.bflt[:, dem.intact]
    shear = griffith_constants(1.0, dem.material.E_b, dem.material.nu_b, dem.material.T)[1]
    u_n = strains @ deformations[0].T
    u_s = strains @ deformations[1].T
    return f[K.B_GN] * (np.maximum(f[K.B_KN] * u_n, 0.0) ** 2 + shear * (f[K.B_KS] * u_s) ** 2)


def law_bounds(smp: Sample, material: Material, beta0, strains):
    """The continuum law's worst-bin Eq.-2 ratio (`law.griffith_bound`) under each Voigt strain,
    for the sample's constants (`sample.continuum_material`) at isotropic beta0, c = 1."""
    from continuum.materials import granular_from_spec
    spec = dict(continuum_material(smp, material, 1.0, N_BINS), griffith={"T": material.T, "v_max": material.v_max})
    g = granular_from_spec(spec, 1, np.full((1, N_BINS), float(beta0)))
    return np.array([law.griffith_bound(g.voigt, 0, *map(float, e)) for e in strains])


def relaxed_bond_ratios(smp: Sample, material: Material, strains, beta0=FractureSettings.beta0,
                        settings: FractureSettings = FractureSettings()):
    """(n_strains, n_intact) Eq. 2's ratio of every bond of the sample (every bond at crack beta0)
    under each Voigt strain, relaxed with the bottom and top layers of the uniaxial tests
    (`fracture.uniaxial`'s platens) held at the affine field.  1 / sqrt of the largest is the
    strain at which linear statics puts the DEM's first crack growth."""
    return _relaxed_ratios(smp, material, strains, beta0, settings)[1]


def _relaxed_ratios(smp, material, strains, beta0, settings):
    """(dem, ratios) of `relaxed_bond_ratios`: the prepared DEM whose intact bonds the ratios are of."""
    settings = FractureSettings(**{**settings.__dict__, "beta0": float(beta0)})
    area, dem, r0, surface, y, bottom, _ = layered_setup(smp, material, settings)
    top = y > surface - r0 - settings.layer * r0
    deformations, _ = relax(BondNetwork.from_dem(dem, area), held=bottom | top)
    return dem, bond_ratios(dem, deformations, np.atleast_2d(strains))


def concentrations(smp: Sample, material: Material, strains, beta0=FractureSettings.beta0,
                   settings: FractureSettings = FractureSettings()):
    """(c, worst bond) under each Voigt strain: c = sqrt(largest bond ratio / the law's bound)."""
    strains = np.atleast_2d(np.asarray(strains, dtype=np.float64))
    ratios = relaxed_bond_ratios(smp, material, strains, beta0, settings)
    return np.sqrt(ratios.max(axis=1) / law_bounds(smp, material, beta0, strains)), ratios.argmax(axis=1)


def force_concentration(smp: Sample, material: Material = Material(), beta0=FractureSettings.beta0,
                        settings: FractureSettings = FractureSettings()):
    """`ForceConcentration` of the sample at crack beta0 (module docstring)."""
    phi = bin_centres(N_BINS)
    c, worst = concentrations(smp, material, uniaxial_voigt(phi), beta0, settings)
    return ForceConcentration(float(np.median(c)), np.rad2deg(phi), c, worst)


@dataclass(frozen=True)
class ConcentrationProfile:
    edges_m: np.ndarray         # slab boundaries in the sample's heights (n_slabs + 1), from its lowest disk centre
    c: np.ndarray               # each slab's c: sqrt(its most loaded bond's ratio / the law's bound), at least 1
    bonds: np.ndarray           # the bonds per slab (by their midpoints)

    def at(self, heights):
        """c at sample heights (m): the slab's (the end slabs' beyond the ends)."""
        k = np.searchsorted(self.edges_m, np.asarray(heights, dtype=np.float64), side="right") - 1
        return self.c[np.clip(k, 0, self.c.size - 1)]


def concentration_profile(smp: Sample, material: Material, strain, slab, beta0=FractureSettings.beta0,
                          settings: FractureSettings = FractureSettings()):
    """`ConcentrationProfile`: the force concentration slab by slab (slabs `slab` thick across the
    sample's height), under one Voigt strain (a uniaxial test's own), from the same relaxed statics
    as `concentrations`: the largest Eq.-2 ratio of the bonds whose midpoints lie in a slab over
    the law's bound, c = sqrt of it, floored at 1 (the mean-field bond) as the sample's one c is.
    Where the whole sample's c says how far its weakest bond is ahead of the law, the profile says
    where along the load it lies and how much stronger the rest is: the heterogeneity that picks
    the DEM's band, which a homogeneous continuum can only be given by a seeded weak row."""
    strain = np.asarray(strain, dtype=np.float64).reshape(1, 3)
    dem, ratios = _relaxed_ratios(smp, material, strain, beta0, settings)
    bound = law_bounds(smp, material, beta0, strain)[0]
    i, j = dem.bidx[:, dem.intact]
    y = smp.pos[1]
    mid = 0.5 * (y[i] + y[j])
    _, _, surface = sample_window(smp)
    n = max(int(np.ceil((surface - y.min()) / slab)), 1)
    edges = float(y.min()) + slab * np.arange(n + 1)
    k = np.clip(np.searchsorted(edges, mid, side="right") - 1, 0, n - 1)
    worst = np.zeros(n)
    np.maximum.at(worst, k, ratios[0])
    return ConcentrationProfile(edges, np.maximum(np.sqrt(worst / bound), 1.0), np.bincount(k, minlength=n))


def brazilian_first_crack(smp: Sample, material: Material, beta0=FractureSettings.beta0,
                          settings: FractureSettings = FractureSettings()):
    """Where and when linear statics puts the Brazilian disk's first crack: the disk of
    `fracture.brazilian_disk` closed by its two caps, the rest relaxed, every bond's Eq.-2 ratio;
    returns {strain: the nominal strain closure / D at which the most
    loaded bond's ratio reaches 1, r_over_radius: that bond's midpoint distance from the disk's
    centre over D / 2}.  The caps are rigid, as the DEM's: each moves by its disks' mean affine
    displacement, without rotating."""
    from .fracture import brazilian_disk
    settings = FractureSettings(**{**settings.__dict__, "beta0": float(beta0)})
    dem, D, (xc, yc), top, bottom = brazilian_disk(smp, material, settings)
    y = dem.pos[1]
    held_v = np.zeros((3 * dem.n, 3))
    for cap in (top, bottom):          # unit e22: the affine u_y = y; a rigid cap moves by its mean
        held_v[3 * np.flatnonzero(cap) + 1, 1] = y[cap].mean() - y[cap]
    deformations, _ = relax(BondNetwork.from_dem(dem, float(np.pi * D * D / 4.0)), held=top | bottom, held_v=held_v)
    f = bond_ratios(dem, deformations, np.array([[0.0, -1.0, 0.0]]))[0]
    k = int(np.argmax(f))
    i, j = dem.bidx[:, dem.intact][:, k]
    mid = 0.5 * (dem.pos[:, i] + dem.pos[:, j])
    gap = float(dem.pos[1, top].mean() - dem.pos[1, bottom].mean())
    return {"strain": gap / D / float(np.sqrt(f[k])),
            "r_over_radius": float(np.hypot(mid[0] - xc, mid[1] - yc) / (0.5 * D))}
