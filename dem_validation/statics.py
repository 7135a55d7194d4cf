"""Static (relaxed) stiffness of a bonded sample: how much of the affine (Voigt) modulus
survives when the disks are free to move non-affinely.  Used to explain the form-factor
spread (docs/dem.md): Eq. 8, like the affine bond sum, assumes every bond follows the mean
strain; the DEM's disks do not.

For a uniform strain (p: e_22 = e, s: 2 e_12 = g, rotation with the continuum), the bottom
and top layers are held at the affine displacement and the interior disks relax (linear
statics K_ff u_f = -K_fb u_b with the small-strain stiffness of every intact bond: normal,
shear at the midpoint, bending).  The ratio of relaxed to affine elastic energy of the bonds
in the interior window is the ratio of the relaxed to the affine modulus there.
"""
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.linalg import spsolve

from . import kernels as K


def bond_stiffness_matrix(dem):
    """Sparse (3n x 3n) small-strain stiffness of the intact bonds, dofs (x, y, rot) per disk:
    sum_b k_n a a^T + k_s b b^T + k_b c c^T with u_n = a.u, u_s = b.u, dtheta = c.u."""
    f = dem.bflt
    ok = dem.intact
    i, j = dem.bidx[0][ok], dem.bidx[1][ok]
    dx, dy, d = dem.pair_vectors(i, j)
    nx, ny = dx / d, dy / d
    tx, ty = -ny, nx
    z, one = np.zeros_like(d), np.ones_like(d)
    a = np.stack([-nx, -ny, z, nx, ny, z], axis=1)
    b = np.stack([-tx, -ty, -0.5 * d, tx, ty, -0.5 * d], axis=1)
    c = np.stack([z, z, -one, z, z, one], axis=1)
    kb = (f[K.B_KN][ok][:, None, None] * a[:, :, None] * a[:, None, :]
          + f[K.B_KS][ok][:, None, None] * b[:, :, None] * b[:, None, :]
          + f[K.B_KB][ok][:, None, None] * c[:, :, None] * c[:, None, :])
    dofs = np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2], axis=1)
    rows = np.broadcast_to(dofs[:, :, None], kb.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], kb.shape).ravel()
    n3 = 3 * dem.n
    return coo_matrix((kb.ravel(), (rows, cols)), shape=(n3, n3)).tocsr(), (a, b, c, dofs, ok)


def affine_field(pos, wave, strain=1e-6):
    """Displacements (x, y, rot) of the uniform strain a p (e_22) or s (2 e_12) wave imposes;
    disks rotate with the continuum (rotation -g/2 for u_x = g y)."""
    n = pos.shape[1]
    u = np.zeros((n, 3))
    if wave == "p":
        u[:, 1] = strain * pos[1]
    else:
        u[:, 0] = strain * pos[1]
        u[:, 2] = -0.5 * strain
    return u.ravel()


def relaxed_modulus_ratio(dem, wave, held, window):
    """Relaxed over affine modulus for the p or s strain: disks in `held` keep the affine
    displacement, the others relax; energies of the bonds with both ends in `window`
    (boolean per disk).  Rattlers (disks without stiffness) are held."""
    Kmat, (a, b, c, dofs, ok) = bond_stiffness_matrix(dem)
    u_aff = affine_field(dem.pos, wave)
    diag = Kmat.diagonal()
    held3 = np.repeat(held, 3) | (diag <= 1e-12 * diag.max())
    free = ~held3
    u = u_aff.copy()
    Kff = Kmat[free][:, free]
    rhs = -Kmat[free][:, held3] @ u_aff[held3]
    u[free] = spsolve(Kff.tocsc(), rhs)
    i, j = dem.bidx[0][ok], dem.bidx[1][ok]
    inw = window[i] & window[j]
    f = dem.bflt

    def energy(uu):
        ue = uu[dofs]
        un, us, th = (a * ue).sum(1), (b * ue).sum(1), (c * ue).sum(1)
        e = 0.5 * (f[K.B_KN][ok] * un ** 2 + f[K.B_KS][ok] * us ** 2 + f[K.B_KB][ok] * th ** 2)
        return e[inw].sum()

    return float(energy(u) / energy(u_aff))
