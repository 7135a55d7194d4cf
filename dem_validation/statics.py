"""Static (relaxed, non-affine) stiffness of a bonded sample: how much of the affine (Voigt)
modulus survives when the disks are free to move non-affinely.

Two uses:
  * `relaxed_modulus_ratio`: one number per wave (p: e_22, s: simple shear with the
    continuum's rotation), the bottom and top layers held at the uniform strain, the ratio of
    relaxed to affine bond energy in a window (docs/dem.md section 5, the spread analysis);
  * `relaxed_moduli`: the full relaxed Voigt tensor (s11, s22, s12 from e11, e22, 2 e12) of a
    `BondNetwork` (docs/dem.md section 10), periodic through its branch vectors (the DEM
    samples in x; lattices in x and y), with or without held disks.

Kinematics (linear statics, small strain): every disk moves by u_i = E.x_i + v_i and turns by
w_i (the continuum rotation of a symmetric strain is zero).  A bond i -> j with branch vector
r = x_j - x_i (the periodic image), unit vector n = r/d and tangent t = (-n_y, n_x) deforms by
    u_n = n.(E r + v_j - v_i),  u_s = t.(E r + v_j - v_i) - d/2 (w_i + w_j),  u_b = w_j - w_i
(normal stretch, shear at the midpoint, relative rotation; the DEM's bond, docs/dem.md
section 1), so periodicity enters through r alone.  The relaxed field minimises the bond
energy 1/2 sum_b (k_n u_n^2 + k_s u_s^2 + k_b u_b^2) over the fluctuations v, w of the free disks.
"""
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, diags
from scipy.sparse.linalg import splu, spsolve

from . import kernels as K

KINDS = ("normal", "shear", "bending")
# unit Voigt strains (e11, e22, 2 e12) as 2x2 strain tensors
UNIT_STRAINS = np.array([[[1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], [[0.0, 0.5], [0.5, 0.0]]])


def bond_rows(dx, dy, d):
    """Rows a, b, c (n_bonds, 6) over the dofs (x_i, y_i, w_i, x_j, y_j, w_j) of a bond:
    u_n = a.u, u_s = b.u (shear at the midpoint, lever arm d/2), u_b = c.u."""
    nx, ny = dx / d, dy / d
    tx, ty = -ny, nx
    z, one = np.zeros_like(d), np.ones_like(d)
    a = np.stack([-nx, -ny, z, nx, ny, z], axis=1)
    b = np.stack([-tx, -ty, -0.5 * d, tx, ty, -0.5 * d], axis=1)
    c = np.stack([z, z, -one, z, z, one], axis=1)
    return a, b, c


def bond_dofs(i, j):
    """Global dof indices (n_bonds, 6) of the bonds' two disks, 3 dofs (x, y, w) per disk."""
    return np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2], axis=1)


def bond_stiffness_matrix(dem):
    """Sparse (3n x 3n) small-strain stiffness of the intact bonds, dofs (x, y, rot) per disk:
    sum_b k_n a a^T + k_s b b^T + k_b c c^T with u_n = a.u, u_s = b.u, dtheta = c.u."""
    f = dem.bflt
    ok = dem.intact
    i, j = dem.bidx[0][ok], dem.bidx[1][ok]
    a, b, c = bond_rows(*dem.pair_vectors(i, j))
    kb = (f[K.B_KN][ok][:, None, None] * a[:, :, None] * a[:, None, :]
          + f[K.B_KS][ok][:, None, None] * b[:, :, None] * b[:, None, :]
          + f[K.B_KB][ok][:, None, None] * c[:, :, None] * c[:, None, :])
    dofs = bond_dofs(i, j)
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


# --- the full relaxed tensor of a bond network ---------------------------------------------------

@dataclass(frozen=True)
class BondNetwork:
    """What the statics needs of a bonded assembly (intact bonds only), SI units per thickness.

    pos (2, n) centres; i, j (n_bonds,) bond ends; r (2, n_bonds) branch vectors x_j - x_i of
    the periodic image the bond joins; k (3, n_bonds) normal, shear and bending stiffness;
    area the area the moduli are averaged over; width the periodic width in x (a window's
    area is width x its height)."""
    pos: np.ndarray
    i: np.ndarray
    j: np.ndarray
    r: np.ndarray
    k: np.ndarray
    area: float
    width: float

    @property
    def n(self):
        return self.pos.shape[1]

    @classmethod
    def from_dem(cls, dem, area):
        """The intact bonds of a DEM (periodic in x through its minimum image)."""
        ok = dem.intact
        i, j = dem.bidx[0][ok], dem.bidx[1][ok]
        dx, dy, _ = dem.pair_vectors(i, j)
        k = np.stack([dem.bflt[K.B_KN][ok], dem.bflt[K.B_KS][ok], dem.bflt[K.B_KB][ok]])
        return cls(dem.pos.copy(), i, j, np.stack([dx, dy]), k, float(area), float(dem.width))

    def with_stiffness(self, k):
        """The same bonds with other stiffnesses (3, n_bonds)."""
        return BondNetwork(self.pos, self.i, self.j, self.r, np.asarray(k, dtype=np.float64), self.area, self.width)


def bond_operators(net: BondNetwork):
    """(B, D): B (3, n_bonds, 3n) sparse-ready rows as a list of three CSR matrices mapping the
    disk fluctuations (x, y, w per disk) to (u_n, u_s, u_b); D (3, n_bonds, 3) the affine bond
    deformations of the three unit Voigt strains (u_b = 0)."""
    dx, dy = net.r
    d = np.hypot(dx, dy)
    rows = bond_rows(dx, dy, d)
    dofs = bond_dofs(net.i, net.j)
    nb, n3 = d.size, 3 * net.n
    ridx = np.broadcast_to(np.arange(nb)[:, None], dofs.shape).ravel()
    B = [coo_matrix((q.ravel(), (ridx, dofs.ravel())), shape=(nb, n3)).tocsr() for q in rows]
    Er = np.einsum("Iab,bn->Ian", UNIT_STRAINS, net.r)          # E_I r, (3 strains, 2, nb)
    n_hat = net.r / d
    t_hat = np.stack([-n_hat[1], n_hat[0]])
    D = np.zeros((3, nb, 3))
    D[0] = np.einsum("an,Ian->nI", n_hat, Er)
    D[1] = np.einsum("an,Ian->nI", t_hat, Er)
    return B, D


def relaxed_fluctuations(net: BondNetwork, held=None, held_v=None):
    """(v, B, D): the relaxed fluctuation field v (3n dofs x, y, w per disk; 3 unit strains)
    and the operators of `bond_operators`.

    Disks in `held` (boolean per disk) keep the affine displacement (v = w = 0), or with held_v
    ((3n, 3), read at the held disks' dofs) the fluctuation given there (a rigid platen: its
    displacement minus the affine one); with no held
    disk (a network periodic in every direction) disk 0's translation is fixed, which only
    removes the rigid translation.  Dofs without stiffness (rattlers) are held; a floppy
    mechanism among the free dofs is regularised by 1e-12 of each dof's own diagonal."""
    B, D = bond_operators(net)
    Kmat = sum(Bk.T @ diags(kk) @ Bk for Bk, kk in zip(B, net.k)).tocsc()
    rhs = -sum(Bk.T @ (kk[:, None] * Dk) for Bk, kk, Dk in zip(B, net.k, D))
    diag = Kmat.diagonal()
    held3 = np.zeros(3 * net.n, bool) if held is None else np.repeat(np.asarray(held, bool), 3)
    if not held3.any():
        held3[:2] = True
    held3 |= diag <= 1e-12 * diag.max()
    free = np.flatnonzero(~held3)
    Kff = Kmat[free][:, free] + diags(1e-12 * diag[free])
    v = np.zeros((3 * net.n, 3))
    if held_v is not None:
        fixed = np.flatnonzero(held3)
        v[fixed] = np.asarray(held_v, dtype=np.float64)[fixed]
        rhs = rhs - Kmat[:, fixed] @ v[fixed]
    v[free] = splu(Kff.tocsc()).solve(np.ascontiguousarray(rhs[free]))
    return v, B, D


def relax(net: BondNetwork, held=None, held_v=None):
    """Relaxed bond deformations (3 kinds, n_bonds, 3 unit strains) and the affine ones
    (`relaxed_fluctuations` for the held disks, their given fluctuations and the gauge)."""
    v, B, D = relaxed_fluctuations(net, held, held_v)
    return np.stack([D[k] + B[k] @ v for k in range(3)]), D


def window_strain(net: BondNetwork, v, window):
    """Mean Voigt strain (e11, e22, 2 e12) in the band y_lo..y_hi under each unit strain: the
    least-squares displacement gradient of the disks in the band (u = E x + v), (3, 3) with
    column J the strain of load J.  It differs from the imposed strain where the layers between
    the band and the held disks are softer or stiffer than the band."""
    y = net.pos[1]
    inb = (y >= window[0]) & (y <= window[1])
    X = np.stack([np.ones(inb.sum()), net.pos[0, inb], y[inb]], axis=1)
    out = np.zeros((3, 3))
    for J in range(3):
        u = UNIT_STRAINS[J] @ net.pos[:, inb] + np.stack([v[0::3, J][inb], v[1::3, J][inb]])
        G = np.linalg.lstsq(X, u.T, rcond=None)[0][1:].T        # G[a, b] = du_a / dx_b
        out[:, J] = G[0, 0], G[1, 1], G[0, 1] + G[1, 0]
    return out


def window_weights(net: BondNetwork, y_lo, y_hi):
    """Share of each bond's segment (from x_i along r) inside y_lo <= y <= y_hi: the bonds'
    weights in a window average, unbiased for a homogeneous packing (a horizontal bond counts
    whole if inside, not at all if outside)."""
    y0 = net.pos[1, net.i]
    y1 = y0 + net.r[1]
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    span = hi - lo
    inside = np.clip(np.minimum(hi, y_hi) - np.maximum(lo, y_lo), 0.0, None)
    flat = span <= 1e-12 * np.abs(net.r).max()
    return np.where(flat, ((lo >= y_lo) & (lo <= y_hi)).astype(float), inside / np.where(flat, 1.0, span))


def energy_tensor(net: BondNetwork, deformations, weights=None, area=None):
    """Voigt moduli from bond energies: C_IJ = (1/A) sum_kinds sum_b w_b k_b u_b^I u_b^J."""
    w = np.ones(net.i.size) if weights is None else weights
    A = net.area if area is None else area
    return np.einsum("kb,kbI,kbJ->IJ", net.k * w, deformations, deformations) / A


def virial_tensor(net: BondNetwork, deformations, weights=None, area=None):
    """Voigt moduli from the bond forces (Love-Weber average stress over the weighted bonds):
    sigma_ab = (1/A) sum_b w_b f_a r_b with f = k_n u_n n + k_s u_s t the force of the bond on
    disk i.  Returns (C, asym): C[I, J] = (s11, s22, sym s12)_I under unit strain J, and the
    largest |s12 - s21| over |C| (zero for the whole of a periodic cell in equilibrium)."""
    w = np.ones(net.i.size) if weights is None else weights
    A = net.area if area is None else area
    d = np.hypot(*net.r)
    n_hat = net.r / d
    t_hat = np.stack([-n_hat[1], n_hat[0]])
    f = (n_hat[:, :, None] * (net.k[0][:, None] * deformations[0])[None]
         + t_hat[:, :, None] * (net.k[1][:, None] * deformations[1])[None])    # (2, nb, 3)
    sig = np.einsum("anJ,bn,n->abJ", f, net.r, w) / A
    C = np.stack([sig[0, 0], sig[1, 1], 0.5 * (sig[0, 1] + sig[1, 0])])
    asym = float(np.abs(sig[0, 1] - sig[1, 0]).max() / np.abs(C).max())
    return C, asym


def relaxed_moduli(net: BondNetwork, held=None, window=None):
    """The relaxed (non-affine) Voigt moduli of a network and their affine counterparts.

    held    disks kept at the affine displacement (boundary layers), or None (periodic cell)
    window  (y_lo, y_hi): also average over the bonds in that band, by their segment share
            (`window_weights`), over the band's area width x (y_hi - y_lo); the band should
            exclude the held layers and the bonds they perturb.
    Returns a dict: 'relaxed', 'affine' (energy forms over every bond and net.area: the
    functional the relaxation minimises), 'virial' and 'virial_asym' (bond-force form, over the
    window if given), and with a window 'window_relaxed', 'window_affine' (energy per imposed
    unit strain), 'window_strain' (`window_strain`) and 'window_secant' (the window's virial
    stress over its own mean strain, virial @ inv(window_strain): the band's moduli whatever
    share of the imposed strain it takes); 'deformations' (3 kinds, n_bonds, 3 strains) of the
    relaxed field."""
    v, B, D = relaxed_fluctuations(net, held)
    dr = np.stack([D[k] + B[k] @ v for k in range(3)])
    out = {"relaxed": energy_tensor(net, dr), "affine": energy_tensor(net, D), "deformations": dr}
    w, A = None, None
    if window is not None:
        w = window_weights(net, *window)
        A = net.width * (window[1] - window[0])
        out["window_relaxed"] = energy_tensor(net, dr, w, A)
        out["window_affine"] = energy_tensor(net, D, w, A)
    out["virial"], out["virial_asym"] = virial_tensor(net, dr, w, A)
    if window is not None:
        out["window_strain"] = window_strain(net, v, window)
        out["window_secant"] = out["virial"] @ np.linalg.inv(out["window_strain"])
    return out
