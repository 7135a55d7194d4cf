"""Fibre model of one cement bond between two disks (paper Fig. 1, Eq. 1).

Geometry (docs/model.md section 2), per unit out-of-plane thickness, SI units:
    alpha  half-width of the cement, over the (smaller) radius
    beta   half-width of the crack in the cement's mid-plane, over the (smaller) radius
    delta  half the surface-to-surface gap, over the (smaller) radius; a = 1 + delta
A cement fibre at transverse offset y has length h(y); the intact fibres are
beta*R <= |y| <= alpha*R.  Each fibre is a linear spring E dy / h (normal), G dy / h
(shear) and carries y * (relative rotation) of stretch in bending.

Two evaluations of the same integrals:
  * equal radii: the closed forms (Eq. 1 for the normal stiffness, and its analogues);
  * unequal radii R_i != R_j: Gauss-Legendre quadrature of h(y) = d - sqrt(R_i^2 - y^2)
    - sqrt(R_j^2 - y^2), with alpha, beta relative to the smaller radius (parallel-bond
    convention).  `pair_stiffnesses` picks the right one; both are tested against each other.

Two stiffness models (`model_stiffnesses`, the one function the DEM, the continuum law, the
theory and the Griffith growth all take their stiffnesses from):
  * "exact" (STIFFNESS_EXACT): the fibre integrals above at the current crack, Eq. 1 family;
  * "linear" (STIFFNESS_LINEAR): Eq. 8's linearisation, every stiffness of the intact bond scaled
    by the intact ligament fraction, k(beta) = k(0) (alpha - beta) / alpha.
A model travels into compiled code as a float code (a slot of a solver's parameter array).

Every function here is a numba njit function over float64 scalars, callable from numba
kernels (DEM, continuum law) and from Python; `*_array` wrappers take numpy arrays.
"""
import math

import numpy as np
from numba import njit

# Gauss-Legendre rule on [-1, 1] for the unequal-radius fibre integrals.  The integrand
# 1/h(y) is analytic with its nearest singularity at distance ~sqrt(gap * R) from the
# interval, so 32 points reach round-off for delta >= 0.02 (tested).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)
# A crack's growth in one sub-step spans a short piece of the fibre interval (beta grows by at
# most the growth's dbeta_max, 0.01 by default), over which 1/h(y) is a smooth, slowly varying
# function: 4 points integrate that piece to ~1e-13 of its value (tested), so a growing bond
# updates its stiffness from the old one (`stiffnesses_after_growth`) at a fraction of the cost
# of the full integral (unequal radii) or of two closed-form evaluations (equal radii).
_GL4_X, _GL4_W = np.polynomial.legendre.leggauss(4)
GL4_SPAN = 0.02                 # the longest piece (in beta) integrated with the 4-point rule

# stiffness models: float codes (solvers carry them in their float parameter arrays)
STIFFNESS_EXACT = 0.0
STIFFNESS_LINEAR = 1.0
STIFFNESS_MODELS = {"exact": STIFFNESS_EXACT, "linear": STIFFNESS_LINEAR}


def stiffness_code(name):
    """The float code of a stiffness model name ("exact" or "linear"); ValueError otherwise."""
    if not isinstance(name, str) or name not in STIFFNESS_MODELS:
        raise ValueError(f"stiffness must be one of {sorted(STIFFNESS_MODELS)}, got {name!r}")
    return STIFFNESS_MODELS[name]


@njit(cache=True, error_model="numpy")
def fibre_integrals(x, a):
    """(S(w), S_b(w)) at w = asin x (0 <= x < 1, x = alpha or beta), a = 1 + delta:
        S(w)   = int_0^w cos p / (a - cos p) dp            Eq. 1's antiderivative (normal, shear)
        S_b(w) = int_0^w sin^2 p cos p / (a - cos p) dp    its bending analogue.

    The paper prints S(w) = -w + a/sqrt(a^2-1) * arccos((a cos w - 1)/(a - cos w)).  The arccos
    loses digits near w = 0 (its argument is close to 1), so we evaluate the identical
    a/sqrt(a^2-1) * 2 atan(sqrt((a+1)/(a-1)) tan(w/2)), with tan(w/2) = x / (1 + sqrt(1 - x^2)).
    For S_b, with c = cos p: c (1 - c^2) = (a - c)(c^2 + a c + a^2 - 1) - a (a^2 - 1), so the
    integrand is c^2 + a c + (a^2 - 1) - a (a^2 - 1) / (a - c) and S_b shares S's arctangent.
    (The test suite checks both against the arccos form and against quadrature.)
    """
    c = math.sqrt(1.0 - x * x)
    w = math.asin(x)
    a2 = a * a - 1.0
    inv = (2.0 / math.sqrt(a2)) * math.atan(math.sqrt((a + 1.0) / (a - 1.0)) * x / (1.0 + c))
    return -w + a * inv, 0.5 * w + 0.5 * x * c + a * x + a2 * w - a * a2 * inv


@njit(cache=True)
def fibre_integral_normal(w, a):
    """S(w) of `fibre_integrals` at an angle 0 <= w <= pi/2."""
    return fibre_integrals(math.sin(w), a)[0]


@njit(cache=True)
def fibre_integral_bending(w, a):
    """S_b(w) of `fibre_integrals` at an angle 0 <= w <= pi/2."""
    return fibre_integrals(math.sin(w), a)[1]


# Eq. 1's fibre integrals of ONE bond geometry, tabulated for a solver that evaluates them at
# many cracks of that geometry (the continuum law's representative bond): cubic Hermite on
# FIBRE_TABLE_INTERVALS intervals of x in [0, alpha] with the exact derivatives.  Measured
# largest error of k_n, k_b relative to the intact bond's: 1.3e-12 (alpha 0.5, delta 0.01) to
# 1.2e-10 (alpha 0.99); tests/test_bond.py bounds it at 2e-10 and checks the fourth order.
FIBRE_TABLE_INTERVALS = 1024
NO_TABLE = np.zeros(0)          # "no table": the closed forms


def fibre_table(alpha, a, n=FIBRE_TABLE_INTERVALS):
    """Flat table [n, n / alpha, then (S, h S', S_b, h S_b') at x_i = i alpha / n, i = 0..n] of
    `fibre_integrals` for `fibre_integrals_tabulated` (h = alpha / n), with the derivatives
        dS/dx = 1 / (a - sqrt(1 - x^2)),   dS_b/dx = x^2 / (a - sqrt(1 - x^2))
    (the integrands of Eq. 1 and of its bending analogue after the substitution x = sin p)."""
    n = int(n)
    x = np.linspace(0.0, float(alpha), n + 1)
    h = float(alpha) / n
    vals = np.array([fibre_integrals(v, float(a)) for v in x])
    dS = 1.0 / (a - np.sqrt(1.0 - x * x))
    rows = np.column_stack([vals[:, 0], h * dS, vals[:, 1], h * x * x * dS])
    return np.concatenate([[float(n), n / float(alpha)], rows.ravel()])


@njit(cache=True, error_model="numpy", inline="always")
def fibre_integrals_tabulated(x, table):
    """(S, S_b) of `fibre_integrals` at 0 <= x <= alpha from `fibre_table` (cubic Hermite)."""
    n = int(table[0])
    u = x * table[1]
    i = min(int(u), n - 1)
    t = u - i
    t1 = 1.0 - t
    h00 = (1.0 + 2.0 * t) * t1 * t1
    h10 = t * t1 * t1
    h01 = t * t * (3.0 - 2.0 * t)
    h11 = -t * t * t1
    b = 2 + 4 * i
    S = h00 * table[b] + h10 * table[b + 1] + h01 * table[b + 4] + h11 * table[b + 5]
    Sb = h00 * table[b + 2] + h10 * table[b + 3] + h01 * table[b + 6] + h11 * table[b + 7]
    return S, Sb


@njit(cache=True)
def bond_normal_stiffness(alpha, beta, delta, E_b):
    """Paper Eq. 1: k_n = E_b [S(asin alpha) - S(asin beta)], force per stretch per unit thickness."""
    if beta >= alpha:
        return 0.0
    a = 1.0 + delta
    return E_b * (fibre_integrals(alpha, a)[0] - fibre_integrals(beta, a)[0])


@njit(cache=True)
def bond_shear_stiffness(alpha, beta, delta, E_b, nu_b):
    """Shear analogue of Eq. 1 (docs/model.md section 2): k_s = G_b [S(asin alpha) - S(asin beta)]."""
    G_b = E_b / (2.0 * (1.0 + nu_b))
    return bond_normal_stiffness(alpha, beta, delta, G_b)


@njit(cache=True)
def bond_bending_stiffness(alpha, beta, delta, R, E_b):
    """Bending ("rolling torsion") analogue of Eq. 1: moment per relative rotation per thickness,
    k_b = E_b R^2 int_{asin beta}^{asin alpha} sin^2 p cos p / (a - cos p) dp."""
    if beta >= alpha:
        return 0.0
    a = 1.0 + delta
    return E_b * R * R * (fibre_integrals(alpha, a)[1] - fibre_integrals(beta, a)[1])


@njit(cache=True)
def _fibre_quadrature_unequal(R_i, R_j, d, y0, y1):
    """int_{y0}^{y1} dy / h and int y^2 dy / h for h = d - sqrt(R_i^2-y^2) - sqrt(R_j^2-y^2)."""
    return _fibre_gauss(R_i, R_j, d, y0, y1, _GL_X, _GL_W)


@njit(cache=True, error_model="numpy")
def _fibre_gauss(R_i, R_j, d, y0, y1, gx, gw):
    """`_fibre_quadrature_unequal` with the Gauss-Legendre rule (gx, gw) on [-1, 1]."""
    half = 0.5 * (y1 - y0)
    mid = 0.5 * (y1 + y0)
    s0 = 0.0
    s2 = 0.0
    for q in range(gx.shape[0]):
        y = mid + half * gx[q]
        wh = gw[q] / (d - math.sqrt(R_i * R_i - y * y) - math.sqrt(R_j * R_j - y * y))
        s0 += wh
        s2 += wh * y * y
    return half * s0, half * s2


@njit(cache=True, error_model="numpy")
def pair_stiffnesses(alpha, beta, R_i, R_j, d, E_b, nu_b):
    """Normal, shear and bending stiffness (k_n, k_s, k_b) of the bond between disks of radii
    R_i, R_j at centre distance d; alpha, beta relative to the smaller radius.

    Equal radii use the closed forms (Eq. 1 and analogues) with delta = d/(2R) - 1; unequal
    radii integrate the exact fibre length by Gauss-Legendre quadrature.
    """
    if beta >= alpha:
        return 0.0, 0.0, 0.0
    R = min(R_i, R_j)
    if abs(R_i - R_j) <= 1e-12 * R:
        # Eq. 1 and its analogues (bond_*_stiffness) from one evaluation of the fibre integrals:
        # the shear stiffness is the normal one's integral times G_b
        a = 0.5 * d / R
        s_a, sb_a = fibre_integrals(alpha, a)
        s_b, sb_b = fibre_integrals(beta, a)
        kn = E_b * (s_a - s_b)
        return kn, kn * (0.5 / (1.0 + nu_b)), E_b * R * R * (sb_a - sb_b)
    i0, i2 = _fibre_quadrature_unequal(R_i, R_j, d, beta * R, alpha * R)
    G_b = E_b / (2.0 * (1.0 + nu_b))
    return 2.0 * E_b * i0, 2.0 * G_b * i0, 2.0 * E_b * i2


@njit(cache=True, error_model="numpy")
def model_stiffnesses(model, alpha, beta, R_i, R_j, d, E_b, nu_b):
    """(k_n, k_s, k_b) of a bond under stiffness model `model` (STIFFNESS_EXACT or
    STIFFNESS_LINEAR, see the module docstring); arguments as `pair_stiffnesses`.

    "exact" is `pair_stiffnesses` at the current crack beta; "linear" is Eq. 8's
    k(beta) = k(0) (alpha - beta) / alpha applied to all three stiffnesses of the intact bond.
    """
    if beta >= alpha:
        return 0.0, 0.0, 0.0
    if model == STIFFNESS_LINEAR:
        kn, ks, kb = pair_stiffnesses(alpha, 0.0, R_i, R_j, d, E_b, nu_b)
        lin = (alpha - beta) * (1.0 / alpha)
        return kn * lin, ks * lin, kb * lin
    return pair_stiffnesses(alpha, beta, R_i, R_j, d, E_b, nu_b)


@njit(cache=True, error_model="numpy", inline="always")
def model_stiffnesses_from_intact(model, alpha, beta, R_i, R_j, d, E_b, nu_b, k0n, k0s, k0b, table):
    """`model_stiffnesses` for a caller that keeps the intact bond's stiffnesses
    (k0n, k0s, k0b) = model_stiffnesses(model, alpha, 0, ...), as a crack-growth loop does:
    "linear" then needs no fibre integral, and "exact" with equal radii one instead of two, since
    S(0) = 0 makes E_b S(asin alpha) = k0n (Eq. 1 is k_n = E_b [S(asin alpha) - S(asin beta)]),
    read from `table` (`fibre_table` of this bond's alpha and a = d / 2R) when the caller holds
    one (NO_TABLE otherwise).  Unequal radii, or k0n = NaN (the caller keeps no intact
    stiffness), use model_stiffnesses."""
    if beta >= alpha:
        return 0.0, 0.0, 0.0
    if not (k0n == k0n):
        return model_stiffnesses(model, alpha, beta, R_i, R_j, d, E_b, nu_b)
    if model == STIFFNESS_LINEAR:
        lin = (alpha - beta) * (1.0 / alpha)
        return k0n * lin, k0s * lin, k0b * lin
    R = min(R_i, R_j)
    if abs(R_i - R_j) <= 1e-12 * R:
        if table.shape[0] > 0:
            s_b, sb_b = fibre_integrals_tabulated(beta, table)
        else:
            s_b, sb_b = fibre_integrals(beta, 0.5 * d / R)
        kn = k0n - E_b * s_b
        return kn, kn * (0.5 / (1.0 + nu_b)), k0b - E_b * R * R * sb_b
    return pair_stiffnesses(alpha, beta, R_i, R_j, d, E_b, nu_b)


@njit(cache=True, error_model="numpy", inline="always")
def stiffnesses_after_growth(model, alpha, beta_old, beta_new, k_n, k_s, k_b, R_i, R_j, d, E_b, nu_b, k0n, k0s,
                             k0b, table):
    """The stiffnesses at beta_new of a bond whose crack grew from beta_old, where they were
    (k_n, k_s, k_b).  With the bond's `fibre_table` (equal radii) or its intact stiffnesses
    (k0n not NaN): `model_stiffnesses_from_intact` at beta_new.  Otherwise from the old ones:
    "linear" scales them by (alpha - beta_new) / (alpha - beta_old); "exact" subtracts the intact
    fibres lost between beta_old R and beta_new R (Eq. 1 is additive over fibres), integrated
    with 4 Gauss points (the short piece a sub-step cuts, at most GL4_SPAN; see _GL4_X) instead
    of two closed-form evaluations or 32 points over the whole ligament (unequal radii)."""
    if beta_new >= alpha:
        return 0.0, 0.0, 0.0
    if table.shape[0] > 0 or k0n == k0n or beta_new - beta_old > GL4_SPAN:
        return model_stiffnesses_from_intact(model, alpha, beta_new, R_i, R_j, d, E_b, nu_b, k0n, k0s, k0b, table)
    if model == STIFFNESS_LINEAR:
        lin = (alpha - beta_new) / (alpha - beta_old)
        return k_n * lin, k_s * lin, k_b * lin
    R = min(R_i, R_j)
    i0, i2 = _fibre_gauss(R_i, R_j, d, beta_old * R, beta_new * R, _GL4_X, _GL4_W)
    return k_n - 2.0 * E_b * i0, k_s - E_b / (1.0 + nu_b) * i0, k_b - 2.0 * E_b * i2


@njit(cache=True)
def pair_delta(R_i, R_j, d):
    """delta of a pair: half the surface gap over the smaller radius (docs/model.md section 2)."""
    return 0.5 * (d - R_i - R_j) / min(R_i, R_j)


@njit(cache=True)
def _stiffness_arrays(model, alpha, beta, R_i, R_j, d, E_b, nu_b, kn, ks, kb):
    for b in range(beta.shape[0]):
        kn[b], ks[b], kb[b] = model_stiffnesses(model, alpha[b], beta[b], R_i[b], R_j[b], d[b], E_b, nu_b)


def pair_stiffnesses_array(alpha, beta, R_i, R_j, d, E_b, nu_b, stiffness="exact"):
    """Vectorised `model_stiffnesses` over arrays of bonds; returns (k_n, k_s, k_b) arrays."""
    model = stiffness_code(stiffness)
    arrs = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (alpha, beta, R_i, R_j, d)))
    flat = [np.ascontiguousarray(x.ravel()) for x in arrs]
    out = [np.empty_like(flat[0]) for _ in range(3)]
    _stiffness_arrays(model, *flat, float(E_b), float(nu_b), *out)
    return tuple(o.reshape(arrs[0].shape) for o in out)


def bond_stiffnesses_array(alpha, beta, delta, R, E_b, nu_b, stiffness="exact"):
    """(k_n, k_s, k_b) for equal-radius bonds given (alpha, beta, delta, R) arrays."""
    alpha, beta, delta, R = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (alpha, beta, delta, R)))
    d = 2.0 * R * (1.0 + delta)
    return pair_stiffnesses_array(alpha, beta, R, R, d, E_b, nu_b, stiffness)
