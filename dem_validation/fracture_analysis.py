"""Readings of a fracture run's damage (docs/fracture.md): the damage profile along the load axis
and the localisation band's width, and Eq. 2's critical cone for a macroscopic stress.

The cone: a macroscopic stress sigma is carried, on average, by bond forces
    F_n(theta) = a sigma:nn,   F_s(theta) = a sigma:nt,   a = 2 A / (N d)
(the static hypothesis of a 2D isotropic bond network: N intact bonds of mean length d in the area
A; summing (F_n n + F_s t) (x) d n over an isotropic fabric gives back sigma, Rothenburg & Bathurst
1989).  A bond of the mean radius with the initial crack beta0 then carries the ligament stresses of
`constitutive.griffith.ligament_stresses`, and Eq. 2 (`griffith_ratio`) says whether its crack can
grow: the orientations with f >= 1 are the critical cone.

Bending (docs/model.md section 3): `GrowthLoadsRun` keeps the normal force and moment each growing
bond carried when Eq. 2 let it grow, and `bending_over_tension` compares a parallel bond's bending
term with the tensile term Eq. 2 uses.
"""
import numpy as np

from constitutive.griffith import griffith_ratio, ligament_stresses

from . import kernels as K
from .fracture_run import LoadedRun, bin_centres_deg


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



def bending_over_tension(F_n, M, alpha, beta, R):
    """The parallel-bond ligament stress sigma = F_n / a + M y / I (Potyondy & Cundall 2004) on a
    ligament of width a = 2 R (alpha - beta), I = a^3 / 12 per unit thickness: the ratio of its
    bending term at the edge, |M| (a / 2) / I, to the tensile term F_n / a that Eq. 2 uses,
    6 |M| / (a F_n); inf where F_n <= 0 (a bond grown by its shear alone)."""
    a = 2.0 * np.asarray(R, float) * (np.asarray(alpha, float) - np.asarray(beta, float))
    F_n, M = np.asarray(F_n, float), np.abs(np.asarray(M, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(F_n > 0.0, 6.0 * M / (a * np.where(F_n > 0.0, F_n, 1.0)), np.inf)


class GrowthLoadsRun(LoadedRun):
    """A LoadedRun that logs every step in which cracks grew: (time after the step, bonds grown,
    their F_n, M and beta before the step).  The kernel evaluates forces and Eq. 2 at the state the
    step starts from, so these are the loads that made the cracks grow."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.growth_log = []

    def step(self):
        dem = self.dem
        fn, _, m = dem.bond_loads()
        beta = dem.beta.copy()
        reactions = super().step()
        g = np.flatnonzero(dem.beta != beta)
        if g.size:
            self.growth_log.append((dem.time, g, fn[g], m[g], beta[g]))
        return reactions


def bending_in_window(run: GrowthLoadsRun, t0, t1):
    """`bending_over_tension` of each bond that grew in a step ending in (t0, t1], at its first such
    step: {bonds, ratios (sorted; None where F_n <= 0), median, max (of the finite ones),
    share_above_1 (F_n <= 0 counted above), tension_free (how many have F_n <= 0)}."""
    f = run.dem.bflt
    seen = {}
    for t, g, fn, m, beta in run.growth_log:
        if t0 < t <= t1:
            for b, x, y, z in zip(g, fn, m, beta):
                seen.setdefault(int(b), (x, y, z))
    b = np.array(sorted(seen), np.int64)
    if b.size == 0:
        return {"bonds": 0, "ratios": [], "median": None, "max": None, "share_above_1": None, "tension_free": 0}
    fn, m, beta = (np.array([seen[k][i] for k in b]) for i in range(3))
    r = np.sort(bending_over_tension(fn, m, f[K.B_ALPHA, b], beta, np.minimum(f[K.B_RI, b], f[K.B_RJ, b])))
    fin = np.isfinite(r)
    return {"bonds": int(b.size), "ratios": [float(x) if ok else None for x, ok in zip(r, fin)],
            "median": float(np.median(r)), "max": float(r[fin].max()) if fin.any() else None,
            "share_above_1": float(np.mean(r > 1.0)), "tension_free": int(np.count_nonzero(~fin))}


def bending_at_first_growth_and_peak(smp, material, settings):
    """Run uniaxial tension logging the growing bonds' loads; `bending_in_window` over the curve's
    window that holds the first growth and over the one of the peak, and for every bond that began
    to grow by the peak and over the whole run (at its onset).  Returns (FractureResult,
    {first_growth, peak, onset_by_peak, onset_whole_run})."""
    from .fracture import uniaxial
    runs = []

    def make(*args):
        runs.append(GrowthLoadsRun(*args))
        return runs[-1]

    res = uniaxial(smp, material, "tension", settings, run_class=make)
    w = float(res.time[1] - res.time[0])
    t_fg = res.extra["first_growth"]["time"]
    t_pk = next(r["time"] for r in res.roses if r["label"] == "peak")
    return res, {"first_growth": bending_in_window(runs[0], t_fg - w, t_fg),
                 "peak": bending_in_window(runs[0], t_pk - w, t_pk),
                 "onset_by_peak": bending_in_window(runs[0], -np.inf, t_pk),
                 "onset_whole_run": bending_in_window(runs[0], -np.inf, np.inf)}


def threshold_energy_over_charge(dem):
    """Per intact bond: the spring energy 1/2 F^2 / k_n it stores at Eq. 2's threshold in pure
    tension (f = GN F^2 = 1) over what Eq. 2 charges for cutting it from its crack beta, 2 T x the
    crack length 2 (alpha - beta) R_min."""
    f = dem.bflt
    ok = dem.intact & (f[K.B_GN] > 0.0)
    stored = 0.5 / (f[K.B_GN, ok] * f[K.B_KN, ok])
    charge = 4.0 * dem.material.T * (f[K.B_ALPHA, ok] - dem.beta[ok]) * np.minimum(f[K.B_RI, ok], f[K.B_RJ, ok])
    return stored / charge


def bond_y_forces(dem):
    """Each bond's y force on its disk i now (zero for a severed bond; `fracture_run.bond_virial_stress`'s
    convention, its normal force positive in tension) and the bond's length."""
    i, j = dem.bidx
    fn, fs, _ = dem.bond_loads()
    dx, dy, d = dem.pair_vectors(i, j)
    return (fn * dy + fs * dx) / d, d


def section_load(dem, y0):
    """The vertical load through the horizontal line y = y0 now: the y force that the disks above
    it put on those below through each pair whose centres lie on either side (compression > 0,
    N per m), and the part of it the intact bonds carry, the rest being grain contacts
    (`DEM.contact_loads`).  In a quasi-static disk it is the caps' load.  Also: of the bonds across
    the line, the fraction severed, and of those, the fraction whose disks touch now (the pairs
    whose contact can carry load)."""
    def crossing(i, j):
        upper = dem.pos[1, i] > y0
        return upper, upper != (dem.pos[1, j] > y0)

    def across(i, j, fy_i):
        upper, cross = crossing(i, j)
        return float(np.sum(np.where(upper, fy_i, -fy_i)[cross]))
    i, j = dem.bidx
    fy_i, d = bond_y_forces(dem)
    bonds = across(i, j, fy_i)
    ci, cj, _, cfy = dem.contact_loads()
    contacts = across(ci, cj, cfy)
    total = bonds + contacts
    cross = crossing(i, j)[1]
    severed = cross & ~dem.intact
    touching = d < dem.rad[i] + dem.rad[j]
    return {"section_load_n_per_m": total, "section_share_bonds": bonds / total if total > 0 else None,
            "severed_fraction": float(np.mean(severed[cross])) if cross.any() else None,
            "severed_touching_fraction": float(np.mean(touching[severed])) if severed.any() else None}


def cap_bond_readings(dem, caps):
    """Where a Brazilian disk's cap load goes now: the bonds that link a cap disk to a disk of the
    body, the fraction of them severed, and the share of the caps' load (the y force the body puts
    on their disks, compression > 0) that those bonds carry, the rest being grain contacts.
    caps: [(mask, s)], s = +1 for the top cap (pushed up by the body), -1 for the bottom one.
    Also the caps' mean load (N per m, compression > 0)."""
    cap = np.zeros(dem.n, bool)
    for m, _ in caps:
        cap |= m
    i, j = dem.bidx
    link = cap[i] != cap[j]
    fy_i = bond_y_forces(dem)[0]
    on_cap = np.where(cap[i], fy_i, -fy_i)          # the bond's y force on the link's cap disk
    total = bonds = 0.0
    for m, s in caps:
        total += s * float(dem.frc[1, m].sum())
        bonds += s * float(on_cap[link & (m[i] | m[j])].sum())
    return {"cap_bonds": int(link.sum()),
            "cap_bonds_severed_fraction": float(np.mean(~dem.intact[link])) if link.any() else None,
            "cap_load_share_bonds": bonds / total if total > 0 else None,
            "caps_load_n_per_m": total / len(caps)}
