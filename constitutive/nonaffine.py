"""A non-affine moduli law built from a DEM sample's relaxed strain-concentration tensors
(docs/dem.md section 10).

Eq. 8 sums, per orientation bin, the bin's bond stiffness times affine direction tensors:
every bond is assumed to follow the mean strain.  Here the direction tensors are replaced by
ones measured on a relaxed DEM sample.  The relaxed Voigt moduli of a bonded network are

    C_IJ(k) = (1/A) min over the disks' fluctuations of sum_b k_b u_b^I u_b^J,

a minimum of functions linear in the bond stiffnesses k_b (normal, shear, bending), hence
concave in them, and stationary in the internal dofs, so (Hellmann-Feynman)

    dC_IJ / dk_b = (1/A) u_b^I u_b^J           (u_b^I: bond b's relaxed deformation, unit strain I).

Each bond's stiffness is written in a small basis, k_b(beta) ~ sum_c w_bc s_c(beta), with
s_c = k(beta)/k(0) of a few representative bonds (Eq. 1's drop with beta depends on the
half-gap delta and the radii, so one function does not fit all bonds); collecting the
derivatives per orientation bin, basis function and stiffness kind gives Voigt 3x3 tensors
T[bin, c, kind] and the law

    C(beta) = sum_bins sum_c sum_kinds s_kind(beta_bin; delta_c) T[bin, c, kind]

(`nonaffine_moduli`), at Eq. 8's cost per element and basis function.  At the reference damage
the tensors were measured at it equals the relaxed moduli exactly (the weights are scaled to be
exact there); elsewhere it is the tangent of a concave function, so it bounds the relaxed
moduli from above (on the energy, e.C e for every strain e), to the basis' fit, and is tighter
than the affine sum.  Several reference states may be stored;
`NonAffineTensors.moduli` takes, of their tangents, the one of least trace (each is an upper
bound).

The sample file (npz, `save_tensors` / `load_tensors`) is versioned and holds the tensors,
each reference's beta per bin, the basis bonds' half-gaps, alpha and the stiffness model, and
the sample's seed and description.  This module does not depend on the DEM: the DEM side
(dem_validation.longwave) measures the deformations and calls `strain_concentration_tensors`.

The continuum law (constitutive.law, `[material] stiffness_model = "relaxed"`) evaluates the
same `NonAffineTensors.moduli` in compiled code from a flat block (`pack_tensors`, appended to
the law's parameter vector; `packed_moduli` reads it).  The block merges what shares a relative
stiffness: normal and shear of a basis bond drop alike (k_s = k_n G_b / E_b for equal radii),
and under "linear" every kind of every basis bond drops as (alpha - beta) / alpha, so a bin
has 2 n_basis ("exact") or 1 ("linear") groups of a Voigt tensor (6 values) and a relative
stiffness; each reference's per-group traces are stored too, so the least-trace choice costs one
product per group and reference and the full tensor is summed for the chosen reference only.
"""
import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from .bond import (STIFFNESS_LINEAR, STIFFNESS_MODELS, fibre_integrals, fibre_integrals_tabulated, fibre_table,
                   pair_stiffnesses_array, stiffness_code)
from .damage import bin_edges, wrap_angle

KINDS = ("normal", "shear", "bending")
FILE_KIND = "nonaffine-strain-concentration-tensors"
FILE_VERSION = 1


class NonAffineFileError(ValueError):
    """A sample file of non-affine tensors that cannot be used (the message names the file and key)."""


def relative_stiffness(beta, alpha, delta, stiffness="exact"):
    """s_kind(beta) = k_kind(beta) / k_kind(0), shape (3,) + broadcast(beta, delta).shape for
    (normal, shear, bending), of an equal-radius bond with half-gap delta over R under a
    stiffness model of `bond.model_stiffnesses` (R, E_b and nu_b cancel in the ratios)."""
    beta, delta = np.broadcast_arrays(np.asarray(beta, dtype=np.float64), np.asarray(delta, dtype=np.float64))
    d = 2.0 * (1.0 + delta)
    k = np.stack(pair_stiffnesses_array(alpha, beta, 1.0, 1.0, d, 1.0, 0.25, stiffness))
    k0 = np.stack(pair_stiffnesses_array(alpha, np.zeros_like(beta), 1.0, 1.0, d, 1.0, 0.25, stiffness))
    return k / k0


def orientation_bins(theta, n_bins):
    """Bin index (0..n_bins-1) of each bond angle on the n_bins equal bins of (-pi/2, pi/2]."""
    t = wrap_angle(theta)
    return np.clip(np.searchsorted(bin_edges(n_bins), t, side="left") - 1, 0, n_bins - 1)


def basis_coefficients(s_bonds, basis):
    """Each bond's relative stiffness s_b(beta) as a combination of the basis bonds' ones:
    coefficients c (3 kinds, n_bonds, n_basis) minimising sum_beta (s_b - sum_c c_bc s_c)^2 over
    a grid of beta; s_bonds (3, n_bonds, n_grid), basis (3, n_basis, n_grid) on the same grid."""
    return np.stack([np.linalg.lstsq(basis[k].T, s_bonds[k].T, rcond=None)[0].T for k in range(3)])


def strain_concentration_tensors(theta, deformations, weights, area, n_bins):
    """T[bin, c, kind] (n_bins, n_basis, 3, 3, 3): the Hellmann-Feynman derivatives of the
    relaxed Voigt moduli in the bonds' stiffnesses, dC_IJ/dk_b = (1/A) u_b^I u_b^J, collected per
    orientation bin, basis function and stiffness kind:

        T[bin, c, kind]_IJ = (1/A) sum_{b in bin} w_b,kind,c u_b,kind^I u_b,kind^J,

    theta (n_bonds,) bond angles; deformations (3 kinds, n_bonds, 3 unit strains) relaxed (or,
    for the affine law, affine) bond deformations; weights (3 kinds, n_bonds, n_basis) each
    bond's stiffness in the law's basis, k_b(beta) ~ sum_c w_bc s_c(beta)."""
    b = orientation_bins(theta, n_bins)
    T = np.zeros((n_bins, weights.shape[2], 3, 3, 3))
    per_bond = np.einsum("knc,knI,knJ->nckIJ", weights / area, deformations, deformations)
    np.add.at(T, b, per_bond)
    return T


def nonaffine_moduli(T, s):
    """The law: C(beta) = sum_bins sum_c sum_kinds s_kind(beta_bin; delta_c) T[bin, c, kind]
    (Voigt 3x3), with s (3, n_basis, n_bins) the basis bonds' relative stiffnesses."""
    return np.einsum("kcb,bckIJ->IJ", s, T)


@dataclass(frozen=True)
class NonAffineTensors:
    """Tensors of one sample: tensors (n_refs, n_bins, n_basis, 3 kinds, 3, 3) in Pa, beta_ref
    (n_refs, n_bins) the reference damage of each, the basis bonds' half-gaps delta (n_basis,),
    alpha and the stiffness model, the sample's seed and a description (a dict, JSON in the
    file)."""
    tensors: np.ndarray
    beta_ref: np.ndarray
    alpha: float
    delta: np.ndarray
    stiffness: str
    seed: int
    info: dict = field(default_factory=dict)

    @property
    def n_bins(self):
        return self.tensors.shape[1]

    def relative_stiffness(self, beta_bins):
        """s (3, n_basis, n_bins) of every basis bond at beta per bin."""
        return relative_stiffness(np.asarray(beta_bins)[None, :], self.alpha, np.asarray(self.delta)[:, None],
                                  self.stiffness)

    def moduli(self, beta_bins):
        """The law's Voigt moduli for beta on the file's bins: each reference's tangent
        C_r(beta) = sum s(beta) T_r, and of these the one of least trace."""
        beta_bins = np.asarray(beta_bins, dtype=np.float64)
        if beta_bins.shape != (self.n_bins,):
            raise ValueError(f"non-affine tensors have {self.n_bins} bins, beta has shape {beta_bins.shape}")
        s = self.relative_stiffness(beta_bins)
        cands = [nonaffine_moduli(T, s) for T in self.tensors]
        return min(cands, key=np.trace)


def save_tensors(path, t: NonAffineTensors):
    """Write the sample file (npz), to a temporary name and renamed: never half-written."""
    path = Path(path)
    part = path.with_name(path.name + ".part")
    with open(part, "wb") as fh:
        np.savez(fh, kind=FILE_KIND, version=FILE_VERSION, tensors=t.tensors, beta_ref=t.beta_ref,
                 alpha=t.alpha, delta=t.delta, stiffness=t.stiffness, seed=t.seed, kinds=json.dumps(KINDS),
                 info=json.dumps(t.info))
    part.replace(path)
    return path


def _scalar(path, z, key, kind):
    try:
        v = z[key]
        if v.shape != ():
            raise ValueError
        return kind(v.item() if kind is not str else str(v))
    except (KeyError, ValueError, TypeError):
        raise NonAffineFileError(f"{path}: key {key!r}: expected a {kind.__name__} scalar") from None


def load_tensors(path):
    """Read and validate a sample file; NonAffineFileError naming the file, the key and what
    was expected for anything missing, of the wrong version, shape or value."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            return _read_tensors(path, z)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        if isinstance(exc, NonAffineFileError):
            raise
        raise NonAffineFileError(f"{path}: not a readable npz file ({type(exc).__name__}: {exc})") from None


def _read_tensors(path, z):
    """`load_tensors` on the opened file z."""
    missing = sorted({"kind", "version", "tensors", "beta_ref", "alpha", "delta", "stiffness", "seed",
                      "info"} - set(z.files))
    if missing:
        raise NonAffineFileError(f"{path}: key(s) {missing} missing: expected a non-affine tensor file "
                                 f"(written by save_tensors)")
    if _scalar(path, z, "kind", str) != FILE_KIND:
        raise NonAffineFileError(f"{path}: key 'kind': expected {FILE_KIND!r}, got {str(z['kind'])!r}")
    version = _scalar(path, z, "version", int)
    if version != FILE_VERSION:
        raise NonAffineFileError(f"{path}: key 'version': expected {FILE_VERSION}, got {version}")
    tensors, beta_ref = z["tensors"], z["beta_ref"]
    alpha, delta = _scalar(path, z, "alpha", float), np.asarray(z["delta"], dtype=np.float64)
    stiffness, seed = _scalar(path, z, "stiffness", str), _scalar(path, z, "seed", int)
    try:
        info = json.loads(str(z["info"]))
    except ValueError:
        raise NonAffineFileError(f"{path}: key 'info': expected a JSON object") from None
    if tensors.ndim != 6 or tensors.shape[3:] != (3, 3, 3) or min(tensors.shape[:3]) < 1 or tensors.shape[1] < 4:
        raise NonAffineFileError(f"{path}: key 'tensors': expected shape (n_refs >= 1, n_bins >= 4, n_basis >= 1, "
                                 f"3, 3, 3), got {tensors.shape}")
    if not np.all(np.isfinite(tensors)) or not np.allclose(tensors, np.swapaxes(tensors, -1, -2),
                                                           rtol=0, atol=1e-9 * np.abs(tensors).max()):
        raise NonAffineFileError(f"{path}: key 'tensors': expected finite tensors symmetric in their last two axes")
    if beta_ref.shape != tensors.shape[:2]:
        raise NonAffineFileError(f"{path}: key 'beta_ref': expected shape {tensors.shape[:2]}, got {beta_ref.shape}")
    if not 0.0 < alpha < 1.0:
        raise NonAffineFileError(f"{path}: key 'alpha': expected 0 < alpha < 1, got {alpha}")
    if not (np.all(np.isfinite(beta_ref)) and np.all((beta_ref >= 0) & (beta_ref < alpha))):
        raise NonAffineFileError(f"{path}: key 'beta_ref': expected values in [0, alpha = {alpha})")
    if delta.shape != (tensors.shape[2],) or not np.all(np.isfinite(delta) & (delta > 0.0)):
        raise NonAffineFileError(f"{path}: key 'delta': expected {tensors.shape[2]} half-gaps > 0 (one per basis "
                                 f"bond), got {delta.tolist()}")
    if stiffness not in STIFFNESS_MODELS:
        raise NonAffineFileError(f"{path}: key 'stiffness': expected one of {sorted(STIFFNESS_MODELS)}, "
                                 f"got {stiffness!r}")
    if not isinstance(info, dict):
        raise NonAffineFileError(f"{path}: key 'info': expected a JSON object, got {type(info).__name__}")
    return NonAffineTensors(tensors, beta_ref, alpha, delta, stiffness, seed, info)


# --- the packed block the continuum law evaluates (`pack_tensors`, `packed_moduli`) -------------
# header slots of the block; then per basis bond (exact model) 1/S(alpha), 1/S_b(alpha) at
# H_BASIS + 2c, + 2c + 1; then the traces, the tensors and the basis bonds' fibre tables
(H_NREFS, H_NBINS, H_NGROUPS, H_MODEL, H_ALPHA, H_TRACE_AT, H_TENSOR_AT, H_TABLE_AT, H_TABLE_LEN) = range(9)
H_BASIS = 9
VOIGT6 = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))   # the law's packed order C11 C22 C33 C12 C13 C23


def group_tensors(t: NonAffineTensors):
    """The tensors merged by shared relative stiffness, (n_refs, n_bins, n_groups, 6): "exact":
    groups (2c: normal + shear, 2c + 1: bending) of basis bond c; "linear": one group (all)."""
    T = t.tensors
    if stiffness_code(t.stiffness) == STIFFNESS_LINEAR:
        G = T.sum(axis=(2, 3))[:, :, None]
    else:
        G = np.stack([T[:, :, :, 0] + T[:, :, :, 1], T[:, :, :, 2]], axis=3).reshape(T.shape[:2] + (-1, 3, 3))
    return np.stack([G[..., i, j] for i, j in VOIGT6], axis=-1)


def pack_tensors(t: NonAffineTensors):
    """The flat float64 block of `packed_moduli`: header, per-basis 1/S(alpha) and 1/S_b(alpha)
    (Eq. 1's integrals of the basis bond, a = 1 + delta_c), per reference and group the trace
    C11 + C22 + C33 of its tensor, the tensors (`group_tensors`), and ("exact") each basis bond's
    `bond.fibre_table` for the relative stiffnesses s = 1 - S(beta) / S(alpha)."""
    G = group_tensors(t)
    n_refs, n_bins, n_groups = G.shape[:3]
    linear = stiffness_code(t.stiffness) == STIFFNESS_LINEAR
    n_basis = 0 if linear else len(t.delta)
    inv = np.zeros(2 * n_basis)
    tables = []
    for c in range(n_basis):
        S, Sb = fibre_integrals(t.alpha, 1.0 + float(t.delta[c]))
        inv[2 * c], inv[2 * c + 1] = 1.0 / S, 1.0 / Sb
        tables.append(fibre_table(t.alpha, 1.0 + float(t.delta[c])))
    head = np.zeros(H_BASIS)
    trace_at = H_BASIS + inv.size
    tensor_at = trace_at + G[..., 0].size
    table_at = tensor_at + G.size
    head[:] = (n_refs, n_bins, n_groups, stiffness_code(t.stiffness), t.alpha, trace_at, tensor_at, table_at,
               tables[0].size if tables else 0)
    traces = G[..., 0] + G[..., 1] + G[..., 2]
    return np.concatenate([head, inv, traces.ravel(), G.ravel()] + tables)


@njit(cache=True, error_model="numpy", fastmath=True)
def packed_moduli(e, beta, voigt, params, at):
    """`NonAffineTensors.moduli` of element e (beta[e] on the block's bins) from the block
    `pack_tensors` stored at params[at:]: each reference's tangent C_r = sum s(beta) T_r, and of
    these the one of least trace, written to voigt[e, 0:6] (C11 C22 C33 C12 C13 C23)."""
    b = params[at:]
    n_refs, n_bins, n_groups = int(b[H_NREFS]), int(b[H_NBINS]), int(b[H_NGROUPS])
    alpha = b[H_ALPHA]
    nj = n_bins * n_groups
    s = np.empty(nj)
    if b[H_MODEL] == STIFFNESS_LINEAR:
        for k in range(n_bins):
            s[k] = max(alpha - beta[e, k], 0.0) * (1.0 / alpha)
    else:
        t0, tl = int(b[H_TABLE_AT]), int(b[H_TABLE_LEN])
        for k in range(n_bins):
            x = beta[e, k]
            for c in range(n_groups // 2):
                j = k * n_groups + 2 * c
                if x >= alpha:
                    s[j] = 0.0
                    s[j + 1] = 0.0
                else:
                    S, Sb = fibre_integrals_tabulated(x, b[t0 + c * tl:t0 + (c + 1) * tl])
                    s[j] = 1.0 - S * b[H_BASIS + 2 * c]
                    s[j + 1] = 1.0 - Sb * b[H_BASIS + 2 * c + 1]
    tr_at = int(b[H_TRACE_AT])
    best = 0
    best_tr = np.inf
    for r in range(n_refs):
        tr = 0.0
        row = b[tr_at + r * nj:tr_at + (r + 1) * nj]     # a slice: j >= 0 needs no wrap-around check
        for j in range(nj):
            tr += s[j] * row[j]
        if tr < best_tr:
            best_tr = tr
            best = r
    c11 = c22 = c33 = c12 = c13 = c23 = 0.0
    g = int(b[H_TENSOR_AT]) + best * nj * 6
    G = b[g:g + 6 * nj]
    for j in range(nj):
        sj = s[j]
        c11 += sj * G[6 * j]
        c22 += sj * G[6 * j + 1]
        c33 += sj * G[6 * j + 2]
        c12 += sj * G[6 * j + 3]
        c13 += sj * G[6 * j + 4]
        c23 += sj * G[6 * j + 5]
    voigt[e, 0], voigt[e, 1], voigt[e, 2] = c11, c22, c33
    voigt[e, 3], voigt[e, 4], voigt[e, 5] = c12, c13, c23
