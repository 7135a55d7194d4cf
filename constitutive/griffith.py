"""Generalized Griffith criterion (paper Eq. 2) and finite-rate, subcycled crack growth.

One implementation serves the DEM's bonds and the continuum law's orientation bins, so that
"identical damage" means identical code (docs/model.md section 3).  The stiffness that turns a
displacement into the ligament stress is the bond's stiffness model (`bond.model_stiffnesses`),
the same one the solver's stress uses: the force that cracks a bond is the force it carries.

Conventions: c = beta * R is the current crack length (R the smaller radius of the pair),
sigma_n and sigma_s are the mean normal and shear stress on the intact ligament of width
2 R (alpha - beta) per unit thickness; a compressed crack takes sigma_n = 0 in the criterion.
Eq. 2 is implemented as printed (its right-hand side has the form of Sack's penny-crack
criterion; a plane-strain through crack would give 2 T E / (pi (1 - nu^2) c)).
"""
import math

from numba import njit

from .bond import NO_TABLE, model_stiffnesses, stiffnesses_after_growth


@njit(cache=True)
def ligament_stresses(F_n, F_s, alpha, beta, R):
    """Mean normal (tension only) and shear stress on the intact ligament, F / (2 R (alpha - beta))."""
    width = 2.0 * R * (alpha - beta)
    if width <= 0.0:
        return 0.0, 0.0
    return max(F_n, 0.0) / width, F_s / width


@njit(cache=True)
def griffith_ratio(sigma_n, sigma_s, c, E, nu, T):
    """Paper Eq. 2 as the ratio f = G / G_c; the crack can grow where f >= 1:
        f = (sigma_n^2 + sigma_s^2 / (2 (1 + nu))) * 2 (1 - nu^2) c / (pi T E).
    """
    return (sigma_n * sigma_n + sigma_s * sigma_s / (2.0 * (1.0 + nu))) * 2.0 * (1.0 - nu * nu) * c / (math.pi * T * E)


@njit(cache=True, error_model="numpy", inline="always")
def griffith_constants(R, E, nu, T):
    """The crack-independent factors of Eq. 2 in the ligament's forces (`griffith_force_coefficients`):
    (c0, s) with f = c0 beta / (alpha - beta)^2 (max(F_n, 0)^2 + s F_s^2),
        c0 = (1 - nu^2) / (2 pi T E R),   s = 1 / (2 (1 + nu)).

    Inlined (as `griffith_force_coefficients`): the law's fast-math moduli refresh calls them, and a
    shared compiled callee would take the flags of its first caller (tests/test_compile_flags.py)."""
    return (1.0 - nu * nu) / (2.0 * math.pi * T * E * R), 0.5 / (1.0 + nu)


@njit(cache=True, error_model="numpy", inline="always")
def griffith_force_coefficients(alpha, beta, R, E, nu, T):
    """Eq. 2 in the ligament's forces: (GN, GS) with f = GN max(F_n, 0)^2 + GS F_s^2.

    With sigma = F / (2 R (alpha - beta)) (`ligament_stresses`) and c = beta R, Eq. 2's ratio
    (`griffith_ratio`) is  f = (F_n^2 + F_s^2 / (2 (1 + nu))) (1 - nu^2) beta / (2 pi T E R (alpha - beta)^2),
    so  GN = (1 - nu^2) beta / (2 pi T E R (alpha - beta)^2)  and  GS = GN / (2 (1 + nu));  (0, 0) for a
    severed bond.  The factors that do not depend on the crack are grouped so that a loop over
    bonds or bins of equal R evaluates them once: one division per call."""
    c0, shear = griffith_constants(R, E, nu, T)
    w = alpha - beta
    gn = c0 * beta / (w * w) if w > 0.0 else 0.0
    return gn, gn * shear


@njit(cache=True, error_model="numpy")
def bond_griffith_terms(u_n, u_s, k_n, k_s, alpha, beta, R, E, nu, T):
    """Eq. 2's ratio for a bond under normal stretch u_n and shear displacement u_s (forces
    k_n u_n, tension only, and k_s u_s) as a fraction (p, q), f = p / q with
    q = (alpha - beta)^2 (`griffith_force_coefficients`), so that the threshold test f > 1 is
    p > q, with no division.  A severed bond carries no force (p = 0)."""
    c0, shear = griffith_constants(R, E, nu, T)
    w = alpha - beta
    f_n = max(k_n * u_n, 0.0)
    f_s = k_s * u_s
    return c0 * beta * (f_n * f_n + shear * f_s * f_s), w * w


@njit(cache=True, error_model="numpy")
def bond_griffith_ratio(u_n, u_s, k_n, k_s, alpha, beta, R, E, nu, T):
    """Eq. 2's ratio for a bond under normal stretch u_n and shear displacement u_s
    (`bond_griffith_terms`; 0 for a severed bond)."""
    p, q = bond_griffith_terms(u_n, u_s, k_n, k_s, alpha, beta, R, E, nu, T)
    return p / q if q > 0.0 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def crack_growth_rate_inverse(inv_f, v_max):
    """The growth law of `crack_growth_rate` from 1 / f, the form the sub-steps hold (Eq. 2's
    ratio as q / p, one division): v_max (1 - inv_f) for inv_f < 1, else 0."""
    if inv_f >= 1.0:
        return 0.0
    return v_max * (1.0 - inv_f)


@njit(cache=True, error_model="numpy")
def crack_growth_rate(f, v_max):
    """Finite-rate growth law dc/dt = v_max (1 - 1/f) for f > 1, else 0 (docs/model.md section 3)."""
    if f <= 1.0:
        return 0.0
    return crack_growth_rate_inverse(1.0 / f, v_max)


@njit(cache=True)
def grow_crack_subcycled(beta, alpha, u_n, u_s, dt, R_i, R_j, d, E, nu, T, v_max, dbeta_max, stiffness):
    """Grow a bond's crack over one time step dt at imposed bond displacements (u_n, u_s).

    Subcycling (paper, after Eq. 2): within the step the displacement is imposed; the crack
    grows in sub-steps, the stiffness, ligament stress and Griffith ratio being recomputed
    after each, until the step is used up or f <= 1.  A sub-step grows beta by at most
    dbeta_max (forward Euler in the rate law; first order in dbeta_max).  A crack reaching
    alpha severs the bond: the returned beta is then exactly alpha.  `stiffness` is the model
    code (bond.STIFFNESS_EXACT or bond.STIFFNESS_LINEAR) of `bond.model_stiffnesses`.

    Returns (beta_new, n_substeps).
    """
    k_n, k_s, k_b = model_stiffnesses(stiffness, alpha, beta, R_i, R_j, d, E, nu)
    nan = math.nan
    beta, n_sub, k_n, k_s, k_b, _ = grow_crack_from_stiffness(beta, k_n, k_s, k_b, alpha, u_n, u_s, dt, R_i, R_j, d,
                                                              E, nu, T, v_max, dbeta_max, stiffness, nan, nan, nan,
                                                              NO_TABLE, 0.0, 0.0, 0.0, 0.0)
    return beta, n_sub


@njit(cache=True, error_model="numpy", inline="always")
def crack_band_factor(r, lam, beta, beta_c, k_n, k_nc, alpha):
    """The crack band's surface-energy factor T_eff / T of a bin at crack beta (docs/model.md
    section 6): an R-curve that turns Eq. 2's brittle drop into a bilinear softening of the bond
    force F with r times the drop's work, at Eq. 2's own strength.

    From the bin's initial crack beta_c (normal stiffness k_nc, threshold force F_c at stretch
    u_c) the crack grows as Eq. 2 has it (factor 1: unstable at held stretch, the brittle drop)
    until the stiffness ratio s = k_n / k_nc reaches lam; there it arrests at F = lam F_c, and
    beyond it Eq. 2's equilibrium f = 1 traces a tail, linear in the crack opening
    u - F / k_nc, down to F = 0 at an opening omega u_c with lam (omega - lam) = r - 1, so the
    work of the force through failure is r x 1/2 F_c u_c.  On the tail F / F_c = phi = s X,
        X = u / u_c = lam (1 + (1 - lam) / omega) / (s + lam (1 - s) / omega),
    and, Eq. 2's ratio being f ~ beta F^2 / (T (alpha - beta)^2) (`griffith_force_coefficients`),
        T_eff / T = (beta / beta_c) ((alpha - beta_c) / (alpha - beta))^2 phi^2,
    floored at 1 (growth never cheaper than Eq. 2's threshold).  r <= 1: the brittle drop."""
    if r <= 1.0 or beta <= beta_c or beta_c <= 0.0 or k_nc <= 0.0 or beta >= alpha:
        return 1.0
    s = k_n / k_nc
    if s > lam:
        return 1.0
    omega = lam + (r - 1.0) / lam
    phi = s * lam * (1.0 + (1.0 - lam) / omega) / (s + lam * (1.0 - s) / omega)
    q = (alpha - beta_c) / (alpha - beta)
    g = beta / beta_c * q * q * phi * phi
    return g if g > 1.0 else 1.0


@njit(cache=True, error_model="numpy", inline="always")
def grow_crack_from_stiffness(beta, k_n, k_s, k_b, alpha, u_n, u_s, dt, R_i, R_j, d, E, nu, T, v_max, dbeta_max,
                              stiffness, k0n, k0s, k0b, table, band_r, band_tail, beta_c, k_nc):
    """`grow_crack_subcycled` for a caller that already holds the bond's stiffnesses (k_n, k_s, k_b)
    at beta (a solver's cache): a bond below the threshold costs one Eq.-2 ratio without division
    and no stiffness evaluation (this function is small, so a caller's loop over bonds or bins inlines it; the
    sub-steps are `subcycled_growth`), and a growing one is evaluated once per sub-step, at the
    sub-step's new crack, by `bond.stiffnesses_after_growth` with the intact stiffnesses
    (k0n, k0s, k0b) when the caller keeps them (NaN otherwise) and the bond's `bond.fibre_table`
    when it holds one (bond.NO_TABLE otherwise).

    band_r > 0 (the continuum's crack band, `crack_band_factor`; the DEM passes 0): the surface
    energy is T x crack_band_factor(band_r, band_tail, beta, beta_c, k_n, k_nc, alpha), re-evaluated every
    sub-step; the threshold test with T comes first (T_eff >= T, so a bin below it is below).

    Returns (beta_new, n_substeps, k_n, k_s, k_b, charged), the stiffnesses at beta_new (zero once
    severed), so the caller's cache needs no second evaluation, and charged = sum over the
    sub-steps of T_eff x their growth (T (beta_new - beta) without a crack band)."""
    R = min(R_i, R_j)
    p, q = bond_griffith_terms(u_n, u_s, k_n, k_s, alpha, beta, R, E, nu, T)
    if not (p > q and q > 0.0):          # f = p / q <= 1, or severed
        return beta, 0, k_n, k_s, k_b, 0.0
    inv_f = q / p
    if band_r > 0.0:
        inv_f *= crack_band_factor(band_r, band_tail, beta, beta_c, k_n, k_nc, alpha)
        if inv_f >= 1.0:
            return beta, 0, k_n, k_s, k_b, 0.0
    return subcycled_growth(inv_f, beta, k_n, k_s, k_b, alpha, u_n, u_s, dt, R_i, R_j, d, E, nu, T, v_max, dbeta_max,
                            stiffness, k0n, k0s, k0b, table, band_r, band_tail, beta_c, k_nc)


@njit(cache=True, error_model="numpy", inline="always")
def subcycled_growth(inv_f, beta, k_n, k_s, k_b, alpha, u_n, u_s, dt, R_i, R_j, d, E, nu, T, v_max, dbeta_max,
                     stiffness, k0n, k0s, k0b, table, band_r, band_tail, beta_c, k_nc):
    """The sub-steps of `grow_crack_from_stiffness` from a bond whose Eq.-2 ratio f > 1 (given as
    inv_f = 1 / f: the rate law needs only it, so the threshold's p / q costs one division): each grows
    beta at the rate law by at most dbeta_max (the rest of the step in one sub-step when that is
    less, the common case, with no division), then re-evaluates the stiffnesses and the ratio
    (with a crack band, at the new T_eff).  Returns (beta, n_sub, k_n, k_s, k_b, charged)."""
    R = min(R_i, R_j)
    inv_R = 1.0 / R
    t = 0.0
    n_sub = 0
    t_eff = T * crack_band_factor(band_r, band_tail, beta, beta_c, k_n, k_nc, alpha) if band_r > 0.0 else T
    charged = 0.0
    while True:
        rate = crack_growth_rate_inverse(inv_f, v_max) * inv_R  # d(beta)/dt
        left = dt - t
        before = beta
        if rate * left <= dbeta_max:
            beta += rate * left
            t = dt
        else:
            beta += dbeta_max
            t += dbeta_max / rate
        n_sub += 1
        if beta >= alpha:
            return alpha, n_sub, 0.0, 0.0, 0.0, charged + t_eff * (alpha - before)
        charged += t_eff * (beta - before)
        k_n, k_s, k_b = stiffnesses_after_growth(stiffness, alpha, before, beta, k_n, k_s, k_b, R_i, R_j, d, E, nu,
                                                 k0n, k0s, k0b, table)
        if t >= dt:
            break
        if band_r > 0.0:
            t_eff = T * crack_band_factor(band_r, band_tail, beta, beta_c, k_n, k_nc, alpha)
        p, q = bond_griffith_terms(u_n, u_s, k_n, k_s, alpha, beta, R, E, nu, t_eff)
        if not (p > q and q > 0.0):
            break
        inv_f = q / p
    return beta, n_sub, k_n, k_s, k_b, charged
