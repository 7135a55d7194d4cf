"""Bond-orientation fabric of an assembly: bond angles and the per-bin weights p_k of Eq. 8.

The continuum law and the theory take the fraction of bonds in each of N_theta equal bins of
(-pi/2, pi/2] (`theory.BondFabric.weights`); these functions measure it from a bonded-disk
sample, so that the continuum can run with the very fabric of a DEM sample.

The DEM sample file (`dem_validation` writes it, `sample.npz`) holds `pos` (2, n) centre
positions, `bonds` (2, n_bonds) particle indices and `width` (the periodic width in x, <= 0
if not periodic); only these keys are read here, so constitutive/ stays independent of the DEM.
"""
from pathlib import Path

import numpy as np

from .damage import bin_edges, wrap_angle


def bond_angles(pos, bonds, width=0.0):
    """Bond angles theta (from the x axis, in (-pi/2, pi/2]) with the minimum image in x."""
    pos = np.asarray(pos, dtype=np.float64)
    i, j = np.asarray(bonds)
    dx = pos[0, j] - pos[0, i]
    if width > 0:
        dx = dx - width * np.round(dx / width)
    dy = pos[1, j] - pos[1, i]
    return wrap_angle(np.arctan2(dy, dx))


def orientation_weights(theta, n_theta):
    """Fraction of bonds in each of n_theta equal bins of (-pi/2, pi/2] (sums to 1)."""
    t = wrap_angle(theta)
    counts, _ = np.histogram(t, bins=bin_edges(n_theta))
    # the histogram's last bin is closed: pi/2 lands there, as (-pi/2, pi/2] wants
    if counts.sum() == 0:
        raise ValueError("orientation_weights: no bonds")
    return counts / counts.sum()


def weights_from_sample_file(path, n_theta):
    """Orientation weights of a DEM sample file (sample.npz); errors name the file and the key."""
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read a DEM sample file ({exc})") from None
    with data:
        for key in ("pos", "bonds"):
            if key not in data.files:
                raise ValueError(f"{path}: not a DEM sample file: key {key!r} missing (has {sorted(data.files)})")
        pos, bonds = data["pos"], data["bonds"]
        width = float(data["width"]) if "width" in data.files else 0.0
    if pos.ndim != 2 or pos.shape[0] != 2 or bonds.ndim != 2 or bonds.shape[0] != 2:
        raise ValueError(f"{path}: expected pos of shape (2, n) and bonds of shape (2, n_bonds), "
                         f"got {pos.shape} and {bonds.shape}")
    return orientation_weights(bond_angles(pos, bonds, width), n_theta)
