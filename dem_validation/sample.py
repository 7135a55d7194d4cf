"""Sample preparation (docs/model.md section 7): seeded random placement, gravity deposition
on a bottom wall with periodic sides, bonding of every pair with delta <= delta_max, sample
statistics, npz save/load.

    smp = build_sample(preset=1042, seed=1)       # or SampleSettings(...)
    smp.save("out/sample.npz"); smp = Sample.load("out/sample.npz")
    dem = smp.to_dem(material)                    # a DEM with the bonds, stress-free

Deposition uses soft linear contacts (stiffness ratio k R / (m g) = `settle_stiffness_ratio`,
so overlaps stay ~ rows / ratio of a radius) with friction 0.5 and Cundall local damping 0.7,
and stops when the kinetic energy per particle is below `ke_tol` x m g R and the mean
unbalanced force below `force_tol` x the mean weight.
"""
import json
import math
import zipfile
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree

from . import kernels as dem_k
from .dem import DEM
from .errors import DEMInputError
from .materials import Material

PRESETS = {
    # paper's Fig. 3 sample: 1042 disks, 2906 bonds (coordination 5.58)
    1042: dict(n=1042, width_diameters=32.0, delta_max=0.5),
    # paper's smaller sample: 270 disks, 610 bonds (coordination 4.5); delta_max from docs/model.md section 7
    270: dict(n=270, width_diameters=16.0, delta_max=0.25),
}


@dataclass(frozen=True)
class SampleSettings:
    n: int = 1042
    width_diameters: float = 32.0     # periodic width over the mean diameter
    radius_spread: float = 0.2        # radii uniform in (1 -/+ spread) r_mean
    delta_max: float = 0.5            # bond pairs with delta = gap / (2 r_min) <= delta_max
    friction: float = 0.5             # deposition friction
    local_damping: float = 0.7        # Cundall local damping during deposition
    gravity: float = 9.81
    settle_stiffness_ratio: float = 2.0e4   # k R / (m g) of the deposition contacts
    initial_packing: float = 0.35     # area fraction of the random initial placement
    ke_tol: float = 1.0e-8            # kinetic energy per particle / (m g R)
    force_tol: float = 1.0e-3         # mean unbalanced force / mean weight
    max_steps: int = 400_000
    seed: int = 1

    @classmethod
    def preset(cls, preset, **over):
        if int(preset) not in PRESETS:
            raise DEMInputError(f"sample preset: expected one of {sorted(PRESETS)}, got {preset!r}")
        return replace(cls(**PRESETS[int(preset)]), **over)


@dataclass
class Sample:
    """A settled, bonded assembly: positions, radii, periodic width and bonds (i < j)."""
    pos: np.ndarray
    rad: np.ndarray
    width: float
    bonds: np.ndarray                 # (2, nb) int64
    settings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    @property
    def n(self):
        return self.rad.size

    @property
    def n_bonds(self):
        return self.bonds.shape[1]

    def to_dem(self, material: Material, beta=0.0):
        dem = DEM(self.pos, self.rad, material, width=self.width)
        dem.add_bonds(self.bonds[0], self.bonds[1], beta=beta)
        return dem

    def save(self, path):
        np.savez(path, pos=self.pos, rad=self.rad, width=self.width, bonds=self.bonds,
                 settings=json.dumps(self.settings), info=json.dumps(self.info))

    @classmethod
    def load(cls, path):
        try:
            z = np.load(path, allow_pickle=False)
            s = cls(pos=z["pos"], rad=z["rad"], width=float(z["width"]), bonds=z["bonds"].astype(np.int64),
                    settings=json.loads(str(z["settings"])), info=json.loads(str(z["info"])))
        except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise DEMInputError(f"{path}: not a sample file (expected npz with pos, rad, width, bonds, "
                                f"settings, info): {exc}") from None
        if s.pos.shape != (2, s.n) or s.bonds.shape[0] != 2 or (s.n_bonds and s.bonds.max() >= s.n):
            raise DEMInputError(f"{path}: inconsistent sample arrays pos {s.pos.shape}, rad {s.rad.shape}, "
                                f"bonds {s.bonds.shape}")
        return s

    def tiled(self, nx):
        """The sample repeated nx times along its periodic x direction (bonds across the
        seam join neighbouring copies), for benchmarks on large assemblies."""
        n = self.n
        pos = np.concatenate([self.pos + np.array([[k * self.width], [0.0]]) for k in range(nx)], axis=1)
        rad = np.tile(self.rad, nx)
        W = nx * self.width
        i, j = self.bonds
        dx = self.pos[0, j] - self.pos[0, i]
        shift = np.rint(dx / self.width).astype(np.int64)   # -1, 0, +1: the bond crosses the seam
        bi, bj = [], []
        for k in range(nx):
            bi.append(i + k * n)
            bj.append(j + ((k - shift) % nx) * n)
        bi, bj = np.concatenate(bi), np.concatenate(bj)
        lo, hi = np.minimum(bi, bj), np.maximum(bi, bj)
        order = np.lexsort((hi, lo))
        return Sample(pos, rad, W, np.stack([lo[order], hi[order]]),
                      dict(self.settings, tiled=nx), {})


def place_random(n, width, r_mean, spread, packing, rng):
    """Random sequential placement of n disks (radii uniform in (1 -/+ spread) r_mean) without
    overlap in a box periodic in x, of height set by the initial area fraction `packing`."""
    rad = r_mean * rng.uniform(1.0 - spread, 1.0 + spread, n)
    height = np.sum(np.pi * rad ** 2) / (packing * width)
    tree_pts = np.zeros((n, 2))
    placed = 0
    rmax = rad.max()
    cs = 2 * rmax
    ncx = max(int(width / cs), 1)
    grid = {}
    tries = 0
    while placed < n:
        tries += 1
        if tries > 2000 * n:
            raise DEMInputError(f"sample: could not place {n} disks at packing {packing}; lower initial_packing")
        r = rad[placed]
        x = rng.uniform(0.0, width)
        y = rng.uniform(r, height - r)
        cx, cy = int(x / width * ncx) % ncx, int(y / cs)
        ok = True
        for a in (cx - 1, cx, cx + 1):
            for b in (cy - 1, cy, cy + 1):
                for q in grid.get((a % ncx, b), ()):
                    dx = tree_pts[q, 0] - x
                    dx -= width * math.floor(dx / width + 0.5)
                    dy = tree_pts[q, 1] - y
                    if dx * dx + dy * dy < (r + rad[q]) ** 2:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            tree_pts[placed] = x, y
            grid.setdefault((cx, cy), []).append(placed)
            placed += 1
    return np.ascontiguousarray(tree_pts.T), rad


def settle(dem: DEM, s: SampleSettings, progress=None):
    """Gravity deposition to rest (Cundall local damping, KE and unbalanced-force tests).
    Returns a dict with the steps taken and the final ratios."""
    r0 = float(np.mean(dem.rad))
    m0 = float(np.mean(dem.mass))
    kn = s.settle_stiffness_ratio * m0 * s.gravity / r0
    dem.prm[dem_k.P_KCN], dem.prm[dem_k.P_KCT], dem.prm[dem_k.P_MU] = kn, 0.5 * kn, s.friction
    dem.set_gravity(-s.gravity)
    dem.set_damping(s.local_damping)
    dem.set_wall(True, 0.0)
    dem.set_griffith(False)
    # six contacts of the lightest disk bound the stiffness seen during deposition
    dem.prm[dem_k.P_DT] = 0.2 * math.sqrt(dem.mass.min() / kn)
    chunk = 2000
    steps = 0
    weight = m0 * s.gravity
    ke = fr = math.inf
    while steps < s.max_steps:
        dem.run(chunk)
        steps += chunk
        ke = dem.kinetic_energy() / (dem.n * weight * r0)
        fr = float(np.mean(np.hypot(dem.frc[0], dem.frc[1]))) / weight
        if progress is not None:
            progress(steps, ke, fr)
        if ke < s.ke_tol and fr < s.force_tol:
            break
    dem.vel[:] = 0.0
    dem.omg[:] = 0.0
    dem.rot[:] = 0.0
    return {"settle_steps": steps, "settle_ke_ratio": ke, "settle_force_ratio": fr,
            "settle_converged": bool(ke < s.ke_tol and fr < s.force_tol)}


def bonded_pairs(pos, rad, width, delta_max):
    """All pairs i < j with delta = gap / (2 min(R_i, R_j)) <= delta_max (minimum image in x)."""
    x = np.mod(pos[0], width)
    ext = pos[1].max() - pos[1].min() + 10 * rad.max()
    pts = np.stack([x, pos[1] - pos[1].min()], axis=1)
    tree = cKDTree(pts, boxsize=[width, 4 * ext])
    pairs = tree.query_pairs(2 * rad.max() * (1 + delta_max), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = pos[0, j] - pos[0, i]
    dx -= width * np.floor(dx / width + 0.5)
    d = np.hypot(dx, pos[1, j] - pos[1, i])
    delta = 0.5 * (d - rad[i] - rad[j]) / np.minimum(rad[i], rad[j])
    keep = delta <= delta_max
    i, j = i[keep], j[keep]
    order = np.lexsort((np.maximum(i, j), np.minimum(i, j)))
    return np.stack([np.minimum(i, j)[order], np.maximum(i, j)[order]]).astype(np.int64)


def build_sample(settings: SampleSettings = SampleSettings(), material: Material = Material(), progress=None):
    """Place, settle and bond a sample (deterministic for a given seed)."""
    s = settings
    if s.n < 10:
        raise DEMInputError(f"sample: n must be >= 10, got {s.n}")
    rng = np.random.default_rng(s.seed)
    width = 2.0 * material.r_mean * s.width_diameters
    pos, rad = place_random(s.n, width, material.r_mean, s.radius_spread, s.initial_packing, rng)
    dem = DEM(pos, rad, material, width=width)
    info = settle(dem, s, progress)
    bonds = bonded_pairs(dem.pos, dem.rad, width, s.delta_max)
    smp = Sample(dem.pos.copy(), dem.rad.copy(), width, bonds, asdict(s), info)
    smp.info.update(sample_statistics(smp))
    return smp


# --- statistics ------------------------------------------------------------------------------

def bond_geometry(smp: Sample):
    """(theta, d, delta) of every bond: angle in (-pi/2, pi/2], centre distance, delta."""
    i, j = smp.bonds
    dx = smp.pos[0, j] - smp.pos[0, i]
    dx -= smp.width * np.floor(dx / smp.width + 0.5)
    dy = smp.pos[1, j] - smp.pos[1, i]
    d = np.hypot(dx, dy)
    t = np.arctan2(dy, dx)
    t = np.where(t > 0.5 * np.pi, t - np.pi, t)
    t = np.where(t <= -0.5 * np.pi, t + np.pi, t)
    delta = 0.5 * (d - smp.rad[i] - smp.rad[j]) / np.minimum(smp.rad[i], smp.rad[j])
    return t, d, delta


def orientation_histogram(theta, n_bins=18):
    """Bond counts in n_bins equal bins of orientation 0..180 degrees (the paper's Fig. 4)."""
    deg = np.mod(np.rad2deg(theta), 180.0)
    counts, edges = np.histogram(deg, bins=n_bins, range=(0.0, 180.0))
    return counts, edges


def fabric_anisotropy(theta):
    """Deviatoric parts of the second- and fourth-order fabric: |<cos 2t, sin 2t>| and
    |<cos 4t, sin 4t>| (zero for an isotropic fabric; counting noise ~ 1/sqrt(n_bonds))."""
    a2 = np.hypot(np.mean(np.cos(2 * theta)), np.mean(np.sin(2 * theta)))
    a4 = np.hypot(np.mean(np.cos(4 * theta)), np.mean(np.sin(4 * theta)))
    return float(a2), float(a4), float(np.mean(np.cos(2 * theta))), float(np.mean(np.cos(4 * theta)))


def sample_window(smp: Sample):
    """Vertical extent (y_lo, y_hi) of the sample's bulk: 2 mean radii from the bottom and
    from the top surface (the mean top of the highest disk per 2-diameter column)."""
    r0 = float(np.mean(smp.rad))
    top = smp.pos[1] + smp.rad
    cols = np.floor(np.mod(smp.pos[0], smp.width) / (4 * r0)).astype(int)
    surface = float(np.mean([top[cols == c].max() for c in np.unique(cols)]))
    return 2.0 * r0, surface - 2.0 * r0, surface


def porosity(smp: Sample, y_lo, y_hi, n_grid=600):
    """Void fraction of the disk packing in the window y_lo..y_hi (grid rasterisation)."""
    xs = (np.arange(n_grid) + 0.5) / n_grid * smp.width
    ny = max(int(n_grid * (y_hi - y_lo) / smp.width), 10)
    ys = y_lo + (np.arange(ny) + 0.5) / ny * (y_hi - y_lo)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel()], axis=1)
    cen = np.stack([np.mod(smp.pos[0], smp.width), smp.pos[1]], axis=1)
    tree = cKDTree(cen, boxsize=[smp.width, 10 * (smp.pos[1].max() + smp.rad.max())])
    dist, idx = tree.query(pts, k=4)
    inside = np.any(dist < smp.rad[idx], axis=1)
    return 1.0 - float(inside.mean())


def sample_statistics(smp: Sample):
    """The paper's sample facts: particles, bonds, coordination, bond porosity, histogram."""
    theta, d, delta = bond_geometry(smp)
    counts, _ = orientation_histogram(theta)
    y_lo, y_hi, surface = sample_window(smp)
    a2, a4, c2, c4 = fabric_anisotropy(theta)
    phi = porosity(smp, y_lo, y_hi)
    area = float(np.sum(np.pi * smp.rad ** 2)) / (1.0 - phi)
    return {
        "particles": int(smp.n), "bonds": int(smp.n_bonds),
        "coordination": 2.0 * smp.n_bonds / smp.n,
        "porosity": phi, "height": surface, "width": smp.width, "area": area,
        "bond_density": smp.n_bonds / area,
        "bin_counts": counts.tolist(), "bin_mean": float(counts.mean()),
        "bin_std": float(counts.std()), "bin_std_percent": float(100 * counts.std() / counts.mean()),
        "fabric_a2": a2, "fabric_a4": a4, "fabric_cos2": c2, "fabric_cos4": c4,
        "mean_delta": float(np.mean(delta)),
        "min_delta": float(delta.min()), "mean_radius": float(np.mean(smp.rad)),
        "mean_centre_distance": float(np.mean(d)),
    }



def continuum_material(smp: Sample, material: Material, rho, n_theta):
    """A continuum case's granular [material] constants taken from a sample and the DEM's
    material, nothing fitted: bulk density rho, alpha, the mean half-gap over R (floored at
    delta_min, as the DEM's stiffnesses), the mean radius, E_b, nu_b, the bond density, the
    measured orientation fabric on n_theta bins, the stiffness model, bond shear on.  Callers add
    the damage and the crack growth (dem_validation.compare, dem_validation.fracture_continuum)."""
    from constitutive.fabric import bond_angles, orientation_weights
    _, _, delta = bond_geometry(smp)
    weights = orientation_weights(bond_angles(smp.pos, smp.bonds, smp.width), n_theta)
    return {"model": "granular", "density": float(rho), "alpha": material.alpha,
            "delta": float(np.mean(np.maximum(delta, material.delta_min))), "R": float(np.mean(smp.rad)),
            "E_b": material.E_b, "nu_b": material.nu_b, "bond_density": float(smp.info["bond_density"]),
            "fabric_weights": weights.tolist(), "n_theta": int(n_theta), "stiffness": material.stiffness,
            "shear": True}
