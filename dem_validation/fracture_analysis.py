"""Readings of a fracture run's damage (docs/fracture.md): the damage profile along the load axis
and the localisation band's width, and Eq. 2's critical cone for a macroscopic stress.

The cone: a macroscopic stress sigma is carried, on average, by bond forces
    F_n(theta) = a sigma:nn,   F_s(theta) = a sigma:nt,   a = 2 A / (N d)
(the static hypothesis of a 2D isotropic bond network: N intact bonds of mean length d in the area
A; summing (F_n n + F_s t) (x) d n over an isotropic fabric gives back sigma, Rothenburg & Bathurst
1989).  A bond of the mean radius with the initial crack beta0 then carries the ligament stresses of
`constitutive.griffith.ligament_stresses`, and Eq. 2 (`griffith_ratio`) says whether its crack can
grow: the orientations with f >= 1 are the critical cone.
"""
import numpy as np

from constitutive.griffith import griffith_ratio, ligament_stresses

from .fracture_run import bin_centres_deg


def eq2_ratio_by_orientation(sigma, theta, a, alpha, beta0, R, material):
    """Eq. 2's ratio f(theta) of a bond (alpha, beta0, radius R) under the macroscopic stress
    sigma = (sxx, syy, sxy) carried by the static hypothesis with force factor a (m)."""
    sxx, syy, sxy = sigma
    c, s = np.cos(theta), np.sin(theta)
    s_nn = sxx * c * c + syy * s * s + 2.0 * sxy * s * c
    s_nt = (syy - sxx) * s * c + sxy * (c * c - s * s)
    out = np.empty(np.size(theta))
    for k, (fn, fs) in enumerate(zip(np.atleast_1d(a * s_nn), np.atleast_1d(a * s_nt))):
        sn, ss = ligament_stresses(fn, fs, alpha, beta0, R)
        out[k] = griffith_ratio(sn, ss, beta0 * R, material.E_b, material.nu_b, material.T)
    return out


def static_force_factor(area, n_bonds, mean_length):
    """a = 2 A / (N d): the mean bond force per unit macroscopic stress of an isotropic network."""
    return 2.0 * area / (n_bonds * mean_length)


def critical_cone(sigma, area, n_bonds, mean_length, alpha, beta0, R, material):
    """Boolean per orientation bin (18 bins on (-90, 90] deg): Eq. 2's ratio at the bin centre >= 1."""
    a = static_force_factor(area, n_bonds, mean_length)
    f = eq2_ratio_by_orientation(sigma, np.deg2rad(bin_centres_deg()), a, alpha, beta0, R, material)
    return f >= 1.0, f


def damage_profile(coord, severed, lo, hi, slab):
    """Fraction of severed bonds per slab of thickness `slab` along one axis (bond midpoints
    `coord`), and the slab centres."""
    n = max(int(np.floor((hi - lo) / slab)), 1)
    k = np.clip(((coord - lo) / slab).astype(np.int64), 0, n - 1)
    cnt = np.bincount(k, minlength=n).astype(float)
    sev = np.bincount(k, weights=severed.astype(float), minlength=n)
    frac = np.where(cnt > 0, sev / np.maximum(cnt, 1.0), 0.0)
    return frac, lo + slab * (np.arange(n) + 0.5)


def band_width(frac, slab):
    """Width of the localisation band: the contiguous run of slabs around the most damaged one
    whose severed fraction is at least half the maximum (0 if nothing severed)."""
    if frac.size == 0 or frac.max() <= 0.0:
        return 0.0, None
    k = int(np.argmax(frac))
    half = 0.5 * frac[k]
    lo = k
    while lo > 0 and frac[lo - 1] >= half:
        lo -= 1
    hi = k
    while hi < frac.size - 1 and frac[hi + 1] >= half:
        hi += 1
    return (hi - lo + 1) * slab, k


def rose_peak_bins(rose):
    """Indices of the bins holding the rose's maximum (NaN bins ignored)."""
    r = np.nan_to_num(np.asarray(rose, float), nan=-np.inf)
    return np.flatnonzero(r == r.max())

