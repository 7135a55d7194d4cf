"""The DEM's long-wave reference (docs/dem.md section 10): the relaxed (non-affine) moduli
tensor of a sample under a damage pattern, by statics (`statics.relaxed_moduli`), and the
wave speeds of the dynamic DEM as the pulse lengthens and the sample grows, against the static
limit sqrt(C_relaxed / rho).

    net = lattice_network(16, 16, jitter=0.05, seed=3)          # a periodic test network
    ref = sample_reference(smp, material, pattern)               # a DEM sample's relaxed tensor
    python -m dem_validation longwave [--heights 100,200] [--pulses 5,10,20,40,80] [--out DIR]

A DEM sample is periodic in x and has a bottom wall and a free top: the statics holds its
bottom layer (the wave experiments' driven layer) and a top layer of two mean radii at the
affine displacement, and the long-wave reference is averaged over the band the wave picking
uses (the interior 0.2..0.8 of the height above the driven layer), away from both.
"""
import math

import numpy as np

from constitutive import theory
from constitutive.bond import pair_stiffnesses_array

from .dem import stiffness_distance
from .materials import Material
from .sample import sample_statistics, sample_window
from .statics import BondNetwork, relaxed_moduli
from .waves import WaveSettings


def lattice_network(nx, ny, R=1.0e-3, delta=0.2, beta=0.0, jitter=0.0, seed=0, material=Material(),
                    periodic_y=True):
    """A triangular lattice of equal disks, periodic in x and y (ny even), spacing
    a = 2R(1 + delta), every nearest-neighbour pair bonded (3 bonds per disk, at 0 and +/-60
    degrees), as a `BondNetwork` over the cell's area.  `jitter` moves every disk by up to
    jitter x a in x and y (seeded) before bonding, stress-free; each bond's stiffness is the
    material's (`pair_stiffnesses_array`) at its own length (floored at delta_min) and crack
    half-width beta (a number or a function of the bond angle).  periodic_y=False drops the
    bonds from the top row to the bottom one (a strip periodic in x only, rows at y = 0..(ny-1) h)."""
    if ny % 2 or nx < 2 or ny < 2:
        raise ValueError(f"lattice_network: need nx >= 2 and an even ny >= 2, got {nx} x {ny}")
    a = 2.0 * R * (1.0 + delta)
    h = a * math.sqrt(3.0) / 2.0
    row, col = np.divmod(np.arange(nx * ny), nx)
    pos = np.stack([(col + 0.5 * (row % 2)) * a, row * h])
    jit = jitter * a * np.random.default_rng(seed).uniform(-1.0, 1.0, pos.shape)
    odd = row % 2
    node = lambda c, r: np.mod(r, ny) * nx + np.mod(c, nx)  # noqa: E731
    # right neighbour, upper right, upper left (the row above is shifted by a/2 on odd rows)
    nbrs = [(node(col + 1, row), (a, 0.0)), (node(col + odd, row + 1), (0.5 * a, h)),
            (node(col + odd - 1, row + 1), (-0.5 * a, h))]
    i = np.tile(np.arange(nx * ny), 3)
    j = np.concatenate([q for q, _ in nbrs])
    off = np.concatenate([np.broadcast_to(np.array(o)[:, None], (2, nx * ny)) for _, o in nbrs], axis=1)
    crosses = np.concatenate([np.zeros(nx * ny, bool), np.tile(row == ny - 1, 2)])   # top row -> row 0
    keep = np.ones(i.size, bool) if periodic_y else ~crosses
    i, j, off = i[keep], j[keep], off[:, keep]
    r = off + jit[:, j] - jit[:, i]
    d = np.hypot(*r)
    theta = np.arctan2(r[1], r[0])
    b = beta(theta) if callable(beta) else np.full(d.size, float(beta))
    d_eff = stiffness_distance(np.full(d.size, R), np.full(d.size, R), d, material.delta_min)
    k = np.stack(pair_stiffnesses_array(material.alpha, b, R, R, d_eff, material.E_b, material.nu_b,
                                        material.stiffness))
    return BondNetwork(pos + jit, i, j, r, k, nx * a * ny * h, nx * a)


def lattice_moduli(kn, ks):
    """Analytic Voigt moduli of the perfect triangular lattice (3 bonds per disk of area
    sqrt(3)/2 a^2, affine = relaxed): C11 = C22 = sqrt3/4 (3 kn + ks), C12 = sqrt3/4 (kn - ks),
    C33 = sqrt3/4 (kn + ks), independent of the spacing."""
    q = math.sqrt(3.0) / 4.0
    return q * np.array([[3 * kn + ks, kn - ks, 0.0], [kn - ks, 3 * kn + ks, 0.0], [0.0, 0.0, kn + ks]])
