"""The per-element cemented-granular law for the continuum (the paper's constitutive cycle):
    1) the current damage beta_k gives the effective moduli (Eq. 8 on N_theta bins);
    2) the moduli and the strain give the stress;
    3) the bond stresses update the damage by Griffith's law (Eq. 2, subcycled growth).

Kinematic constraint (docs/model.md section 6, like a microplane model): the bonds of bin k,
direction tau_k = (cos, sin), normal n_k, follow the element's Green-Lagrange strain E in the
reference configuration: bond stretch u_n = d tau.E.tau, shear displacement u_s = d n.E.tau.
Bond forces k_n u_n, k_s u_s summed with the Love-Weber average give the second Piola-Kirchhoff
stress  S = n_b d^2 sum_k p_k [k_n,k (tau.E.tau) tau tau + k_s,k (n.E.tau) sym(n tau)],
i.e. S = M(beta) : E with M the Eq. 8 tensor of `theory.moduli_tensor` (tested equal).

One stiffness per option: the stress, the Griffith bound and the crack growth of a bin all take
its (k_n, k_s) from `bond.model_stiffnesses` with the fabric's stiffness model ("linear" or
"exact"), so the force that cracks a bond is the force it carries.

Two moduli models (`MODULI_MODELS`, docs/model.md section 6): "affine" is the Eq. 8 bin sum
above; "relaxed" takes an element's moduli from a DEM sample's relaxed strain-concentration
tensors (constitutive.nonaffine, `NonAffineTensors.moduli` of the element's beta, evaluated in
compiled code from a block packed into params).  Either way the Griffith growth and its bound
keep the bins' affine bond strain and the fabric's bond stiffness (a stated choice: the
driving force is the mean-strain one), and the fast path is the same 3x3 product.

Speed: the law is linear in E at fixed beta, so each element caches its Voigt moduli; and the
Griffith ratio of every bin is bounded by `griffith_bound` (the exact maximum of Eq. 2's ratio
over all bond directions with the largest per-bin coefficients), so an element whose bound is
below 1 costs one 3x3 product.  Only elements that may crack loop over their bins.

State per element (structure of arrays, float64, C-contiguous):
    beta   (n_el, n_theta)      crack half-width over R per bin
    voigt  (n_el, 10)           C11, C22, C33, C12, C13, C23 of S = C [E11, E22, 2 E12], then the
                                Griffith bound's A, B: everything the fast path reads, in one row;
                                then (V_TFAC) the element's crack-band ratio r = max(1, L / h_e), 0
                                without a crack band (`GranularLaw.set_crack_band`), and (V_CONC)
                                its force concentration c (`GriffithParams.concentration` unless
                                `GranularLaw.set_concentration` gave each element its own)
    kbins  (n_el, 2 n_theta)    k_n then k_s per bin (a cache for the bin loops); `GranularLaw.bound`
                                is the same array (the name the continuum's kernels pass it by); with
                                a crack band (n_el, 4 n_theta): then each bin's initial crack beta_c
                                and its normal stiffness there (`griffith.crack_band_factor`); with
                                the contact closure a last block of 2 n_theta + 2 (`contact_tail`):
                                each bin's contact slip gamma_p, whether its cement held at the last
                                update, and the point's friction and switch-on energies so far
                                (`contact_stress`; kept in a restart with the rest of kbins)
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .bond import STIFFNESS_EXACT, fibre_table, model_stiffnesses, stiffness_code
from .damage import DamagePattern, bin_centres
from .griffith import griffith_force_coefficients, grow_crack_from_stiffness
from .nonaffine import NonAffineTensors, nonaffine_moduli, pack_tensors, packed_moduli
from .theory import BondFabric

# layout of the packed parameter vector
# P_STIFFNESS holds the stiffness model's code (bond.STIFFNESS_EXACT / STIFFNESS_LINEAR)
# P_KN0, P_KS0, P_KB0: the intact bond's stiffnesses (a closed crack carries k_n0; the growth starts from them)
# P_MODULI holds the moduli model's code (MODULI_AFFINE / MODULI_RELAXED), P_RELAXED_AT where the
# relaxed tensors' block (nonaffine.pack_tensors) starts in params (0: none)
# P_BAND_TAIL: the crack band's tail start lam (`griffith.crack_band_factor`)
# P_CONC: the force concentration c (`GriffithParams.concentration`): Eq. 2 sees c times the bin's mean bond force
# P_CLOSURE: CLOSURE_OFF, CLOSURE_INTACT or CLOSURE_CONTACT; P_KC, P_KT, P_MU: the contact closure's normal and
# tangential stiffness per bond (each times the touching fraction) and its friction (`ContactParams`)
(P_ALPHA, P_R, P_D, P_EB, P_NUB, P_T, P_VMAX, P_DBETA, P_NB, P_GRIFFITH, P_CLOSURE, P_SHEAR, P_STIFFNESS, P_DELTA,
 P_KN0, P_KS0, P_KB0, P_MODULI, P_RELAXED_AT, P_BAND_TAIL, P_CONC, P_KC, P_KT, P_MU) = range(24)
N_PARAMS = 24
CLOSURE_OFF = 0.0
CLOSURE_INTACT = 1.0      # a compressed bin carries the intact bond's normal stiffness k_n(0)
CLOSURE_CONTACT = 2.0     # a severed compressed bin carries the grains' frictional contact (`ContactParams`)
# params[N_PARAMS:]: with the "exact" stiffness model, the representative bond's `bond.fibre_table`
# (the crack growth reads Eq. 1 from it: one table lookup per sub-step instead of an arcsine and
# an arctangent); empty for "linear".  Then, with "relaxed" moduli, the tensors' block.
MODULI_AFFINE = 0.0
MODULI_RELAXED = 1.0
MODULI_MODELS = {"affine": MODULI_AFFINE, "relaxed": MODULI_RELAXED}
# the voigt row: 6 moduli, the Griffith bound's A and B, then the element's crack-band ratio and
# its force concentration
V_TFAC = 8
V_CONC = 9
N_VOIGT = 10


@dataclass(frozen=True)
class GriffithParams:
    """Crack growth: T surface energy (J/m^2), v_max growth speed (m/s), dbeta_max sub-step size;
    band_length (m, optional) the crack-band regularisation's length L: an element of size h_e
    < L then softens along an R-curve that makes its cracks dissipate L / h_e times the brittle
    drop's work, at the same strength (`griffith.crack_band_factor`; docs/model.md section 6; the
    solver sets h_e, `GranularLaw.set_crack_band`); band_tail (lam) the fraction of the
    threshold force at which the brittle drop arrests and the tail that carries the extra work
    starts (below 3/4: bins in parallel on a tail at lam F_c carry at most 4/3 lam of the
    element's brittle strength, so the strength stays Eq. 2's); concentration (c >= 1) the force
    a bin's most loaded bond carries over the bin's mean-field bond force: Eq. 2 is applied to
    c k u instead of k u (the law's strain is the mean one; a granular network's force chains load
    some bonds more, docs/model.md section 6; measured from a DEM sample's statics by
    `dem_validation.force_concentration`), the stress being still k u; nonlocal_radius (m,
    optional) the other regularisation: Eq. 2 in an element is driven by the weighted average of
    the strain over the elements within that radius (bell weights, continuum.nonlocal_strain;
    docs/model.md section 6) instead of its own strain, so that a band is as wide as the
    average, not as an element (exclusive with band_length)."""
    T: float
    v_max: float
    dbeta_max: float = 0.01
    band_length: float = None
    band_tail: float = 0.25
    concentration: float = 1.0
    nonlocal_radius: float = None

    def __post_init__(self):
        optional = tuple(k for k in ("band_length", "nonlocal_radius") if getattr(self, k) is not None)
        if len(optional) == 2:
            raise ValueError("griffith.band_length and griffith.nonlocal_radius are two regularisations of one "
                             "band: give one of them")
        for k in ("T", "v_max", "dbeta_max") + optional:
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"griffith.{k} must be a positive number, got {v!r}")
        if not (np.isfinite(self.band_tail) and 0.0 < self.band_tail < 0.75):
            raise ValueError(f"griffith.band_tail must lie in (0, 0.75), got {self.band_tail!r}")
        if not (np.isfinite(self.concentration) and 1.0 <= self.concentration <= 100.0):
            raise ValueError(f"griffith.concentration must lie in [1, 100], got {self.concentration!r}")


@dataclass(frozen=True)
class ContactParams:
    """The contact closure (docs/model.md section 6): what a bin's bonds carry once their cement
    is severed, as the DEM's grains do when a severed bonded pair touches.  kn, kt: the contact's
    normal and tangential spring stiffness per bond (N/m per unit thickness, the DEM's
    `Material.contact_kn` and its ratio), friction: its Coulomb coefficient, touching_fraction:
    the fraction of the bonded pairs whose grains touch in the reference state (the others have
    a gap and carry nothing after severance).  A severed bin in compression (eps_n < 0) then
    carries F_n = phi kn d eps_n (phi the touching fraction) and the Coulomb friction of a tangential spring,
    F_s = phi kt d (gamma - gamma_p) capped at mu phi kn d |eps_n|, gamma_p the slip (a state per bin,
    `contact_stress`); a severed bin in tension, nothing; a bin whose cement still holds carries
    its bond whatever the sign, as in the DEM (a compressed crack is not closed).  The tangential
    spring starts when the contact forms (at severance, or when an opened contact closes again),
    as the DEM's does."""
    kn: float
    kt: float
    friction: float
    touching_fraction: float = 1.0

    def __post_init__(self):
        for k in ("kn", "kt", "friction"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"contact.{k} must be a number >= 0, got {v!r}")
        if not (np.isfinite(self.touching_fraction) and 0.0 <= self.touching_fraction <= 1.0):
            raise ValueError(f"contact.touching_fraction must lie in [0, 1], got {self.touching_fraction!r}")


def elastic_voigt(E, nu):
    """Plane-strain isotropic Voigt matrix: [S11, S22, S12] = C [E11, E22, 2 E12]."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


@njit(cache=True)
def bin_stiffness(beta, params):
    """(k_n, k_s) of a bin's representative bond (equal radii R, centre distance d) under the
    law's stiffness model (`bond.model_stiffnesses`); k_s = 0 without bond shear."""
    R, d = params[P_R], params[P_D]
    kn, ks, _ = model_stiffnesses(params[P_STIFFNESS], params[P_ALPHA], beta, R, R, d, params[P_EB], params[P_NUB])
    return kn, (ks if params[P_SHEAR] > 0.5 else 0.0)


@njit(cache=True)
def refresh_element(e, beta, voigt, kbins, params, cs, sn, w):
    """Recompute element e's bin stiffnesses from its beta, then its moduli and Griffith bound."""
    n = cs.shape[0]
    for k in range(n):
        kbins[e, k], kbins[e, n + k] = bin_stiffness(beta[e, k], params)
    refresh_moduli(e, beta, voigt, kbins, params, cs, sn, w)


@njit(cache=True, error_model="numpy", fastmath=True)
def refresh_moduli(e, beta, voigt, kbins, params, cs, sn, w):
    """Element e's cached moduli and Griffith bound: the moduli by the Eq. 8 bin sum of its
    cached bin stiffnesses kbins (k_n, k_s per bin at the current beta), or with "relaxed"
    moduli (P_MODULI) `nonaffine.packed_moduli` of its beta; the bound from kbins either way.

    Two loops over the bins: the moduli sum, branch-free so that it vectorises (fastmath lets
    the sums reassociate; error_model="numpy" drops the zero-divisor branch), and the bound's
    maxima, which do not (a max reduction kept in the first loop made it 5x slower, measured)."""
    n = cs.shape[0]
    scale = params[P_NB] * params[P_D] * params[P_D]
    alpha, R, d = params[P_ALPHA], params[P_R], params[P_D]
    E_b, nu_b, T = params[P_EB], params[P_NUB], params[P_T]      # a crack band only raises T: the bound holds
    c11 = c22 = c33 = c12 = c13 = c23 = 0.0
    for k in range(n):
        kn, ks = kbins[e, k], kbins[e, n + k]
        c, s = cs[k], sn[k]
        a1, a2, a3 = c * c, s * s, c * s                  # tau tau in Voigt
        b1, b2, b3 = -c * s, c * s, 0.5 * (c * c - s * s)  # sym(n tau)
        gn = scale * w[k] * kn
        gs = scale * w[k] * ks
        c11 += gn * a1 * a1 + gs * b1 * b1
        c22 += gn * a2 * a2 + gs * b2 * b2
        c33 += gn * a3 * a3 + gs * b3 * b3
        c12 += gn * a1 * a2 + gs * b1 * b2
        c13 += gn * a1 * a3 + gs * b1 * b3
        c23 += gn * a2 * a3 + gs * b2 * b3
    voigt[e, 0], voigt[e, 1], voigt[e, 2] = c11, c22, c33
    voigt[e, 3], voigt[e, 4], voigt[e, 5] = c12, c13, c23
    if params[P_MODULI] > 0.5:
        # relaxed: the tensors' moduli replace the bin sum (kept unconditional above: a branch
        # around it changed its vectorisation and the affine moduli in the last bit, measured)
        packed_moduli(e, beta, voigt, params, int(params[P_RELAXED_AT]))
    amax = 0.0
    bmax = 0.0
    if params[P_GRIFFITH] > 0.5:
        cd = voigt[e, V_CONC] * d
        for k in range(n):
            # f_k = A_k max(eps_n, 0)^2 + B_k gamma_k^2: Eq. 2 for the bin's forces c k u with
            # u = d eps, the very (k_n, k_s) of the affine stress above, which the crack growth also uses
            cn, cs_ = griffith_force_coefficients(alpha, beta[e, k], R, E_b, nu_b, T)
            amax = max(amax, cn * (kbins[e, k] * cd) ** 2)
            bmax = max(bmax, cs_ * (kbins[e, n + k] * cd) ** 2)
    voigt[e, 6] = max(amax, bmax)   # griffith_bound needs A >= B
    voigt[e, 7] = bmax


@njit(cache=True)
def voigt_stress(voigt, e, E11, E22, G12):
    """S = C [E11, E22, 2 E12] with element e's cached Voigt moduli."""
    S11 = voigt[e, 0] * E11 + voigt[e, 3] * E22 + voigt[e, 4] * G12
    S22 = voigt[e, 3] * E11 + voigt[e, 1] * E22 + voigt[e, 5] * G12
    S12 = voigt[e, 4] * E11 + voigt[e, 5] * E22 + voigt[e, 2] * G12
    return S11, S22, S12


@njit(cache=True)
def griffith_bound(voigt, e, E11, E22, G12):
    """Upper bound of the Griffith ratio over all bins of element e, tight for the worst bin.

    Bin k sees f_k = A_k max(eps_n, 0)^2 + B_k gamma^2 (`refresh_element`) with, on Mohr's circle
    (centre m, radius r, principal strains e1 = m + r, e2 = m - r), eps_n = m + r c and
    gamma^2 = r^2 (1 - c^2), c = cos 2(theta - theta_1).  With A, B the largest A_k, B_k and
    B <= A, h(c) = A max(m + r c, 0)^2 + B r^2 (1 - c^2) is convex where m + r c >= 0 and
    concave where it is negative, so its maximum over all directions is
        max(A max(e1, 0)^2, B (r^2 - max(m, 0)^2)),
    reached at the most tensile direction or where the normal strain changes sign.  It equals
    the worst bin's ratio under uniaxial tension along that bin.  B <= A holds for both
    stiffness models when nu_b > -1/2 (B_k / A_k = (2 (1 + nu_b))^-3); otherwise
    `refresh_element` stores A = B, which keeps the bound valid (looser)."""
    m = 0.5 * (E11 + E22)
    r = math.sqrt(0.25 * (E11 - E22) ** 2 + 0.25 * G12 * G12)
    e1 = m + r
    en = e1 if e1 > 0.0 else 0.0
    mp = m if m > 0.0 else 0.0
    t1 = voigt[e, 6] * en * en
    t2 = voigt[e, 7] * (r * r - mp * mp)
    return t1 if t1 > t2 else t2


@njit(cache=True, inline="always")
def bin_strain(c, s, E11, E22, G12):
    """A bin's direction products and strains: (c^2, s^2, c s, (c^2 - s^2) / 2, eps_n = tau.E.tau,
    gamma = n.E.tau), tau = (c, s), for the strain (E11, E22, G12 = 2 E12)."""
    cc = c * c
    ss = s * s
    cs_ = c * s
    h = 0.5 * (cc - ss)
    return cc, ss, cs_, h, cc * E11 + ss * E22 + cs_ * G12, cs_ * (E22 - E11) + h * G12


@njit(cache=True, fastmath=True)  # reassociating the bin sums lets them vectorise
def closure_stress(e, E11, E22, G12, beta, kbins, params, cs, sn, w):
    """Bin-sum stress with the intact crack closure (CLOSURE_INTACT): a compressed bond carries its
    intact (beta = 0) normal stiffness.  (CLOSURE_CONTACT: `contact_stress`; a dispatch here
    cost ~4 % of a closure element's update, measured.)"""
    n = cs.shape[0]
    scale = params[P_NB] * params[P_D] * params[P_D]
    kn0 = params[P_KN0]
    S11 = 0.0
    S22 = 0.0
    S12 = 0.0
    row = kbins[e]
    for k in range(n):
        cc, ss, cs_, h, en, gam = bin_strain(cs[k], sn[k], E11, E22, G12)
        kn = row[k]
        kn = kn if en >= 0.0 else kn0
        fn = w[k] * kn * en
        fs = w[k] * row[n + k] * gam
        S11 += fn * cc - fs * cs_
        S22 += fn * ss + fs * cs_
        S12 += fn * cs_ + fs * h
    return scale * S11, scale * S22, scale * S12


@njit(cache=True, inline="always")
def contact_tail(n_theta):
    """Columns of kbins' last block under the contact closure: per bin its contact slip
    gamma_p and a flag, 1 while its cement held at the last update (`contact_stress`), then two
    running energies per reference area, the friction work and the switch-on gain."""
    return 2 * n_theta + 2


@njit(cache=True)
def contact_stress(e, E11, E22, G12, beta, voigt, kbins, params, cs, sn, w):
    """The bin sum of CLOSURE_CONTACT (`ContactParams`), and the step's update of each bin's
    contact slip gamma_p (kbins' contact tail, `contact_tail`): a bin whose cement holds (beta < alpha) carries its
    bond, k_n eps_n and k_s gamma per unit d, in tension and compression alike; a severed bin in
    compression the contact, phi k_c eps_n and the Coulomb friction of a tangential spring
    phi k_t (gamma - gamma_p) capped at mu phi k_c |eps_n|, the cap moving gamma_p (a return
    mapping: the slip that keeps the force on the cap); a severed bin in tension nothing.  As
    in the DEM (a pair joined by an intact bond interacts only through it), the contact switches
    on at severance: a bin cut through in compression, its bond by then softer than the
    contact, gains stored energy at held strain (`contact_energy`).
    gamma_p follows gamma while the cement holds or the contact is open, so that a contact that
    forms at severance or on closing starts with no tangential force, as the DEM's does (its
    tangential spring is created with the contact).  P_KC, P_KT hold phi k_c, phi k_t.  The
    update is idempotent at a given strain (a second call at it changes nothing).

    The update also keeps the point's energy account of the contacts (kbins' last two columns,
    per reference area; `contact_books_total`): the friction work, the Coulomb force times each
    slip increment (the force after the step, a first-order quadrature), and the switch-on gain,
    the energy a contact holds on the update its bin is cut through in compression,
    n_b d^2 p_k (phi k_c eps_n^2 + F_t^2 / (phi k_t)) / 2: what the solver's work balance sees
    appear at held strain.  A contact that closes again after opening starts from eps_n = 0 and
    gains nothing but the step's discretisation.

    With relaxed moduli (P_MODULI) the cemented bins' bonds carry the element's cached relaxed
    moduli instead, voigt_stress (a severed bin's bond stiffness is zero in them as in the bin
    sum), and the contacts of the severed bins are added as their affine bin sum: a stated
    choice, the tensors having no contact stiffness (an upper bound, as Eq. 8 is of the bonds)."""
    n = cs.shape[0]
    scale = params[P_NB] * params[P_D] * params[P_D]
    alpha, kc, kt, mu = params[P_ALPHA], params[P_KC], params[P_KT], params[P_MU]
    bonds = 0.0 if params[P_MODULI] > 0.5 else 1.0     # relaxed: the bonds' stress is the moduli's, below
    S11 = 0.0
    S22 = 0.0
    S12 = 0.0
    row = kbins[e]
    at = row.shape[0] - contact_tail(n)     # the slip block, then the cement flags
    friction = gain = 0.0
    for k in range(n):
        cc, ss, cs_, h, en, gam = bin_strain(cs[k], sn[k], E11, E22, G12)
        if beta[e, k] < alpha:
            fn = bonds * w[k] * row[k] * en
            fs = bonds * w[k] * row[n + k] * gam
            row[at + k] = gam         # (its flag stays 1: set so at the start, a crack never heals)
        elif en < 0.0:
            fn = w[k] * kc * en
            cap = -mu * kc * en
            ft = kt * (gam - row[at + k])
            switch_on = row[at + n + k] > 0.5    # cut through on this update: the contact switches on
            if abs(ft) > cap:
                ft = math.copysign(cap, ft)
                slip = gam - ft / kt
                if not switch_on:                # a contact that acted over the step did the friction work
                    friction += w[k] * ft * (slip - row[at + k])
                row[at + k] = slip
            if switch_on:
                gain += w[k] * (kc * en * en + (ft * ft / kt if kt > 0.0 else 0.0))
            row[at + n + k] = 0.0
            fs = w[k] * ft
        else:
            fn = 0.0
            fs = 0.0
            row[at + k] = gam
            row[at + n + k] = 0.0
        S11 += fn * cc - fs * cs_
        S22 += fn * ss + fs * cs_
        S12 += fn * cs_ + fs * h
    row[-2] += scale * friction
    row[-1] += 0.5 * scale * gain
    if bonds > 0.5:
        return scale * S11, scale * S22, scale * S12
    B11, B22, B12 = voigt_stress(voigt, e, E11, E22, G12)
    return B11 + scale * S11, B22 + scale * S22, B12 + scale * S12


@njit(cache=True)
def contact_energy(e, E11, E22, G12, beta, voigt, kbins, params, cs, sn, w):
    """Law point e's stored energy per reference area under CLOSURE_CONTACT at strain E, the
    springs' own: the cemented bins' bonds through the cached moduli (their S:E/2, affine or
    relaxed: linear springs), plus each severed compressed bin's contact, n_b d^2 p_k (k_c eps_n^2
    + k_t (gamma - gamma_p)^2) / 2 at its slip gamma_p (kbins' contact tail, as `contact_stress`
    left it).  The secant S:E/2 of the contact stress is not this once a contact has slipped (its
    tangential term is k_t (gamma - gamma_p) gamma / 2); the difference is the friction work."""
    n = cs.shape[0]
    scale = params[P_NB] * params[P_D] * params[P_D]
    alpha, kc, kt = params[P_ALPHA], params[P_KC], params[P_KT]
    row = kbins[e]
    at = row.shape[0] - contact_tail(n)
    total = 0.0
    for k in range(n):
        _, _, _, _, en, gam = bin_strain(cs[k], sn[k], E11, E22, G12)
        if en >= 0.0:
            continue
        if beta[e, k] >= alpha:
            slip = gam - row[at + k]
            total += w[k] * (kc * en * en + kt * slip * slip)
    return strain_energy(voigt, e, E11, E22, G12) + 0.5 * scale * total


@njit(cache=True)
def contact_energy_total(strains, weights, beta, voigt, kbins, params, cs, sn, w):
    """sum_p weights[p] contact_energy(p, strains[p]) over the law points (J/m for weights the
    points' reference areas)."""
    total = 0.0
    for p in range(strains.shape[0]):
        total += weights[p] * contact_energy(p, strains[p, 0], strains[p, 1], strains[p, 2], beta, voigt, kbins,
                                             params, cs, sn, w)
    return total


def contact_books_total(weights, kbins):
    """The contact closure's energy account over the law points (J/m for weights the points'
    reference areas, `contact_stress`): (friction work, switch-on gain) so far.  A solver's work
    balance W - (K + U - K_0 - U_0) then equals the fracture release + friction - switch-on gain
    to the time step's order."""
    return float(weights @ kbins[:, -2]), float(weights @ kbins[:, -1])


@njit(cache=True, error_model="numpy")
def grow_element_cracks(e, E11, E22, G12, dt, beta, kbins, params, cs, sn, w, r, conc):
    """Step 3 of the constitutive cycle: Griffith growth (Eq. 2, subcycled, surface energy T; with
    the element's crack-band ratio r > 0 the R-curve `griffith.crack_band_factor` from each bin's
    initial crack, kbins' last two blocks; conc the element's force concentration c, Eq. 2 seeing
    c times each bin's mean bond force) in every bin of e, from the cached bin stiffnesses; a
    bin that grows gets its new stiffnesses in kbins (so only the moduli sum is left to refresh:
    `refresh_moduli`).  Returns (changed, surface): whether any beta changed, and per unit
    reference area the surface energy the growth was charged (`bin_surface_charge` of the
    sub-steps' T_eff x growth, summed over the bins); the energy it released is the drop of the
    stored energy at the step's strain (`granular_stress_bins`).

    A bin below the threshold costs one Eq.-2 ratio (`grow_crack_from_stiffness` is inlined
    here); a severed bin has a zero ratio."""
    n = cs.shape[0]
    alpha, R, d = params[P_ALPHA], params[P_R], params[P_D]
    E_b, nu_b, T, v_max, dbeta_max = params[P_EB], params[P_NUB], params[P_T], params[P_VMAX], params[P_DBETA]
    model, k0n, k0s, k0b = params[P_STIFFNESS], params[P_KN0], params[P_KS0], params[P_KB0]
    table = params[N_PARAMS:int(params[P_RELAXED_AT])] if params[P_MODULI] > 0.5 else params[N_PARAMS:]
    shear = 1.0 if params[P_SHEAR] > 0.5 else 0.0
    cd = conc * d                         # Eq. 2 sees the most loaded bond's stretch c d eps
    changed = False
    grown = 0.0
    for k in range(n):
        c, s = cs[k], sn[k]
        en = c * c * E11 + s * s * E22 + c * s * G12
        gam = shear * (-c * s * E11 + c * s * E22 + 0.5 * (c * c - s * s) * G12)
        beta_c = kbins[e, 2 * n + k] if r > 0.0 else 0.0
        k_nc = kbins[e, 3 * n + k] if r > 0.0 else 0.0
        nb, nsub, kn, ks, _, charged = grow_crack_from_stiffness(beta[e, k], kbins[e, k], kbins[e, n + k], 0.0, alpha,
                                                                 cd * en, cd * gam, dt, R, R, d, E_b, nu_b, T, v_max,
                                                                 dbeta_max, model, k0n, k0s, k0b, table, r,
                                                                 params[P_BAND_TAIL], beta_c, k_nc)
        if nsub > 0:
            ks *= shear
            grown += w[k] * charged
            beta[e, k] = nb
            kbins[e, k] = kn
            kbins[e, n + k] = ks
            changed = True
    return changed, bin_surface_charge(grown, 1.0, R, params[P_NB])


@njit(cache=True, inline="always")
def bin_surface_charge(dbeta, T, R, n_b):
    """The surface energy charged per unit area for a crack growth dbeta (fabric-weighted over the
    bins) in n_b bonds per unit area of radius R: 2 T x the crack length grown, the crack spanning
    -beta R .. beta R (length 2 beta R; Eq. 2's c = beta R is its half-length), so 4 T R dbeta a
    bond, the convention of the DEM's energy books (dem_validation.fracture_run)."""
    return 4.0 * T * R * n_b * dbeta


@njit(cache=True)
def strain_energy(voigt, e, E11, E22, G12):
    S11, S22, S12 = voigt_stress(voigt, e, E11, E22, G12)
    return 0.5 * (S11 * E11 + S22 * E22 + S12 * G12)


@njit(cache=True, inline="always")
def stored_energy(e, E11, E22, G12, beta, voigt, kbins, params, cs, sn, w):
    """Element e's stored energy per reference area S:E/2 at strain E: its cached moduli, or with
    crack closure the bin sum in which a compressed bin carries the intact k_n (`closure_stress`;
    the bins' springs are linear, so S:E/2 is their energy).

    The energy a step's growth releases is its drop at the step's strain (held within the step,
    as Eq. 2's growth holds it): the work of the Griffith driving force G = -dW/dbeta on the
    growth, per bin n_b d^2 p_k (dk_n eps_n^2 + dk_s gamma^2) / 2 for the bin's stiffness drop,
    summed here through the moduli (two 3x3 products: a sum in the growth loop was measured to
    cost 115 ns of a ~900 ns growing update).  With relaxed moduli it is the drop of the relaxed
    energy, the one the stress stores.  With CLOSURE_CONTACT the released energy is the bonds'
    energy alone, the cached moduli's (`contact_stress_bins`: a severed bin's contact is not the
    bond's, and the DEM's books also take a severed bond's release as its own springs' drop)."""
    if params[P_CLOSURE] > 0.5:
        return closure_energy(e, E11, E22, G12, beta, kbins, params, cs, sn, w)
    return strain_energy(voigt, e, E11, E22, G12)


@njit(cache=True)
def closure_energy(e, E11, E22, G12, beta, kbins, params, cs, sn, w):
    """S:E/2 with the crack-closure stress (`closure_stress`); a call, not inlined: kept out of the
    growth path's code when closure is off (inlined twice it cost ~40 ns a growing update)."""
    S11, S22, S12 = closure_stress(e, E11, E22, G12, beta, kbins, params, cs, sn, w)
    return 0.5 * (S11 * E11 + S22 * E22 + S12 * G12)


@njit(cache=True)
def needs_bins(e, E11, E22, G12, voigt, params):
    """True if element e must loop over its bins: crack closure on, or its Griffith bound above 1."""
    return params[P_CLOSURE] > 0.5 or (params[P_GRIFFITH] > 0.5 and griffith_bound(voigt, e, E11, E22, G12) > 1.0)


@njit(cache=True)
def granular_stress_bins(e, E11, E22, G12, D11, D22, DG12, dt, beta, voigt, kbins, params, cs, sn, w):
    """The slow path of `granular_stress`: Griffith growth in the bins, then the stress; returns
    (S11, S22, S12, released, surface), the energies per reference area of `grow_element_cracks`.

    (D11, D22, DG12) is the strain that drives the growth: the element's own strain E (a local
    law), or with a nonlocal driving strain its weighted average over a neighbourhood
    (`GriffithParams.nonlocal_radius`, continuum.nonlocal_strain).  The stress and the stored energy
    whose drop is the released energy are always those of the element's own strain."""
    if params[P_CLOSURE] > 1.5:
        return contact_stress_bins(e, E11, E22, G12, D11, D22, DG12, dt, beta, voigt, kbins, params, cs, sn, w)
    released = surface = before = 0.0
    changed = False
    if params[P_GRIFFITH] > 0.5 and griffith_bound(voigt, e, D11, D22, DG12) > 1.0:
        before = stored_energy(e, E11, E22, G12, beta, voigt, kbins, params, cs, sn, w)
        changed, surface = grow_element_cracks(e, D11, D22, DG12, dt, beta, kbins, params, cs, sn, w,
                                               voigt[e, V_TFAC], voigt[e, V_CONC])
        if changed:
            refresh_moduli(e, beta, voigt, kbins, params, cs, sn, w)
    if params[P_CLOSURE] > 0.5:
        S11, S22, S12 = closure_stress(e, E11, E22, G12, beta, kbins, params, cs, sn, w)
    else:
        S11, S22, S12 = voigt_stress(voigt, e, E11, E22, G12)
    if changed:     # the stored energy after the growth is the returned stress's S:E/2 (`stored_energy`)
        released = before - 0.5 * (S11 * E11 + S22 * E22 + S12 * G12)
    return S11, S22, S12, released, surface


@njit(cache=True)
def contact_stress_bins(e, E11, E22, G12, D11, D22, DG12, dt, beta, voigt, kbins, params, cs, sn, w):
    """`granular_stress_bins` with the contact closure (CLOSURE_CONTACT): the stress is
    `contact_stress`, and the released energy the drop of the bonds' own energy (the cached
    moduli, `stored_energy`), the contacts that form on severed bins being apart.  A function of
    its own, dispatched at the top of `granular_stress_bins`: branches inside that function's
    body, or its growth block moved into a shared inlined helper, cost the growing update ~4 %
    (measured, bench_fe granular-growing)."""
    released = surface = 0.0
    if params[P_GRIFFITH] > 0.5 and griffith_bound(voigt, e, D11, D22, DG12) > 1.0:
        before = strain_energy(voigt, e, E11, E22, G12)
        changed, surface = grow_element_cracks(e, D11, D22, DG12, dt, beta, kbins, params, cs, sn, w,
                                               voigt[e, V_TFAC], voigt[e, V_CONC])
        if changed:
            refresh_moduli(e, beta, voigt, kbins, params, cs, sn, w)
            released = before - strain_energy(voigt, e, E11, E22, G12)
    S11, S22, S12 = contact_stress(e, E11, E22, G12, beta, voigt, kbins, params, cs, sn, w)
    return S11, S22, S12, released, surface


@njit(cache=True, inline="always")
def granular_stress(e, E11, E22, G12, dt, beta, voigt, kbins, params, cs, sn, w):
    """The constitutive update of element e for Green-Lagrange strain (E11, E22, G12 = 2 E12):
    returns (S11, S22, S12, w_frac), the 2nd Piola-Kirchhoff stress after this step's crack
    growth and the energy per reference area released by it, from the bins' own stiffness drops
    at the step's strain (`grow_element_cracks`; `granular_stress_bins` also gives the surface
    energy charged).

    Only an element whose Griffith bound exceeds 1 (or with crack closure on) takes the bin loop.
    A solver's hot loop should branch itself, as continuum.kernels.element_update does:
    `needs_bins` -> `granular_stress_bins`, else `voigt_stress` (a call to this function from a
    serial numba loop was measured 10-20x slower than the unrolled branch)."""
    if needs_bins(e, E11, E22, G12, voigt, params):
        S11, S22, S12, w_frac, _ = granular_stress_bins(e, E11, E22, G12, E11, E22, G12, dt, beta, voigt, kbins,
                                                        params, cs, sn, w)
    else:
        S11, S22, S12 = voigt_stress(voigt, e, E11, E22, G12)
        w_frac = 0.0
    return S11, S22, S12, w_frac


@njit(cache=True, parallel=True)
def granular_stress_many(E, dt, beta, voigt, kbins, params, cs, sn, w, S):
    """granular_stress over all elements (E and S of shape (n_el, 3)); returns fracture energy per area summed."""
    n_el = E.shape[0]
    wf = np.zeros(n_el)
    for e in prange(n_el):
        s11, s22, s12, wfe = granular_stress(e, E[e, 0], E[e, 1], E[e, 2], dt, beta, voigt, kbins, params, cs, sn, w)
        S[e, 0], S[e, 1], S[e, 2] = s11, s22, s12
        wf[e] = wfe
    return wf.sum()


@njit(cache=True, parallel=True)
def _refresh_all(beta, voigt, kbins, params, cs, sn, w):
    for e in prange(beta.shape[0]):
        refresh_element(e, beta, voigt, kbins, params, cs, sn, w)


class GranularLaw:
    """State and parameters of the cemented-granular law for n_elements elements.

        mat = GranularLaw(fabric, n_elements, damage.case1(0.05, 0.4, 0.0), n_theta=36,
                          griffith=GriffithParams(T=1.0, v_max=500.0))
        law.granular_stress(e, E11, E22, G12, dt, mat.beta, mat.voigt, mat.bound,
                            mat.params, mat.cos, mat.sin, mat.weights)
    """

    def __init__(self, fabric: BondFabric, n_elements, beta_init, n_theta=36, griffith=None, crack_closure=False,
                 relaxed: NonAffineTensors = None, contact: ContactParams = None):
        n_theta = int(n_theta)
        if n_theta < 4:
            raise ValueError(f"n_theta must be >= 4, got {n_theta}")
        if relaxed is not None:
            check_relaxed(relaxed, fabric, n_theta, crack_closure and contact is None)
        self.relaxed = relaxed
        self.fabric, self.n_theta, self.griffith = fabric, n_theta, griffith
        centres = bin_centres(n_theta)
        self.theta = centres
        self.cos = np.ascontiguousarray(np.cos(centres))
        self.sin = np.ascontiguousarray(np.sin(centres))
        self.weights = np.ascontiguousarray(fabric.bin_weights(n_theta))
        if isinstance(beta_init, DamagePattern):
            _, bb = beta_init.bins(n_theta)
            beta = np.tile(bb, (int(n_elements), 1))
        else:
            beta = np.array(beta_init, dtype=np.float64)
            if beta.shape != (int(n_elements), n_theta):
                raise ValueError(f"beta_init must have shape ({n_elements}, {n_theta}), got {beta.shape}")
        self.beta = np.ascontiguousarray(np.clip(beta, 0.0, fabric.alpha))
        p = np.zeros(N_PARAMS)
        p[P_ALPHA], p[P_R], p[P_D] = fabric.alpha, fabric.R, fabric.centre_distance
        p[P_EB], p[P_NUB], p[P_NB], p[P_DELTA] = fabric.E_b, fabric.nu_b, fabric.bond_density, fabric.delta
        p[P_SHEAR] = 1.0 if fabric.shear else 0.0
        p[P_STIFFNESS] = stiffness_code(fabric.stiffness)
        p[P_CLOSURE] = CLOSURE_OFF if not crack_closure else CLOSURE_INTACT if contact is None else CLOSURE_CONTACT
        p[P_KN0], p[P_KS0], p[P_KB0] = model_stiffnesses(p[P_STIFFNESS], fabric.alpha, 0.0, fabric.R, fabric.R,
                                                         fabric.centre_distance, fabric.E_b, fabric.nu_b)
        if contact is not None:
            check_contact(contact, crack_closure, p[P_KN0], p[P_KS0] * p[P_SHEAR])
            phi = contact.touching_fraction
            p[P_KC], p[P_KT], p[P_MU] = phi * contact.kn, phi * contact.kt, contact.friction
        if griffith is not None:
            p[P_GRIFFITH], p[P_T], p[P_VMAX], p[P_DBETA] = 1.0, griffith.T, griffith.v_max, griffith.dbeta_max
            p[P_BAND_TAIL], p[P_CONC] = griffith.band_tail, griffith.concentration
        else:
            p[P_T] = p[P_VMAX] = p[P_DBETA] = p[P_CONC] = 1.0
        if p[P_STIFFNESS] == STIFFNESS_EXACT:
            p = np.concatenate([p, fibre_table(fabric.alpha, 0.5 * fabric.centre_distance / fabric.R)])
        if relaxed is not None:
            p[P_MODULI], p[P_RELAXED_AT] = MODULI_RELAXED, p.size
            p = np.concatenate([p, pack_tensors(relaxed)])
        self.params = p
        self.voigt = np.zeros((beta.shape[0], N_VOIGT))
        self.voigt[:, V_CONC] = p[P_CONC]
        # with the contact closure a last block (`contact_tail`): each bin's contact slip and cement
        # flag, the point's friction and switch-on energies (`contact_stress`)
        self.contact = contact
        self.kbins = np.zeros((beta.shape[0], 2 * n_theta + (0 if contact is None else contact_tail(n_theta))))
        self.bound = self.kbins
        _refresh_all(self.beta, self.voigt, self.kbins, self.params, self.cos, self.sin, self.weights)
        if contact is not None:                  # the cement flags, after the slip block
            at = self.kbins.shape[1] - contact_tail(n_theta) + n_theta
            self.kbins[:, at:at + n_theta] = self.beta < fabric.alpha
        intact = np.zeros((1, n_theta))
        v1, b1 = np.zeros((1, N_VOIGT)), np.zeros((1, 2 * n_theta))
        v1[0, V_CONC] = p[P_CONC]
        refresh_element(0, intact, v1, b1, self.params, self.cos, self.sin, self.weights)
        self.voigt_max = _voigt_matrix(v1[0])
        # every moduli the law can reach lie below one of these (damage only softens each tangent);
        # with relaxed moduli and the contact closure the affine intact moduli too, which bound
        # the relaxed bonds of cemented bins plus the affine contacts of severed ones
        # (`contact_stress`: a contact is no stiffer than its bin's intact bond, `check_contact`)
        tangents = [self.voigt_max] if relaxed is None else [nonaffine_moduli(T, relaxed.relative_stiffness(intact[0]))
                                                             for T in relaxed.tensors]
        if relaxed is not None and contact is not None:
            affine = self.params.copy()
            affine[P_MODULI] = MODULI_AFFINE
            refresh_element(0, intact, v1, b1, affine, self.cos, self.sin, self.weights)
            tangents.append(_voigt_matrix(v1[0]))
        self.intact_tangents = np.array(tangents)

    @property
    def n_elements(self):
        return self.beta.shape[0]

    def set_concentration(self, c):
        """Each law point's own force concentration c (n_elements values in [1, 100], the range of
        `GriffithParams.concentration` in a case): Eq. 2
        sees c times each bin's mean bond force, as `GriffithParams.concentration` does for all
        points (a heterogeneous material: the spread of the DEM network's most loaded bonds, slab
        by slab, `dem_validation.force_concentration.concentration_profile`).  Refreshes the
        Griffith bounds; the moduli do not depend on c."""
        c = np.asarray(c, dtype=np.float64)
        if c.shape != (self.n_elements,) or not np.all(np.isfinite(c) & (c >= 1.0) & (c <= 100.0)):
            raise ValueError(f"the force concentrations must be {self.n_elements} numbers in [1, 100]")
        self.voigt[:, V_CONC] = c
        _refresh_all(self.beta, self.voigt, self.kbins, self.params, self.cos, self.sin, self.weights)

    def set_crack_band(self, ratio):
        """The crack band (`griffith.crack_band_factor`): every law point's ratio L / h_e
        (n_elements values > 0), stored as r = max(1, L / h_e) (an element larger than L keeps the
        brittle drop: it dissipates more than L's band would, docs/model.md section 6), and each
        bin's current crack and normal stiffness as the R-curve's start (kbins grows by 2 n_theta
        columns, before the contact closure's tail if any).  Returns the number of law points with L / h_e < 1."""
        ratio = np.asarray(ratio, dtype=np.float64)
        if ratio.shape != (self.n_elements,) or not np.all(np.isfinite(ratio) & (ratio > 0)):
            raise ValueError(f"the crack-band ratios L / h_e must be {self.n_elements} positive numbers")
        n = self.n_theta
        self.voigt[:, V_TFAC] = np.maximum(ratio, 1.0)
        tail = self.kbins[:, -contact_tail(n):] if self.contact is not None else self.kbins[:, :0]
        self.kbins = np.ascontiguousarray(np.concatenate([self.kbins[:, :2 * n], self.beta, self.kbins[:, :n], tail],
                                                         axis=1))
        self.bound = self.kbins
        return int(np.count_nonzero(ratio < 1.0))


def check_contact(contact: ContactParams, crack_closure, kn0, ks0):
    """The contact closure needs crack closure on, and a contact no stiffer than the intact bond
    (phi k_c <= k_n(0), phi k_t <= k_s(0), 0 without bond shear): the critical time step takes a
    closed bin at the intact stiffness (continuum.kernels.wave_modulus_ratio)."""
    if not crack_closure:
        raise ValueError("a contact closure needs crack_closure on")
    phi = contact.touching_fraction
    if phi * contact.kn > kn0 or phi * contact.kt > ks0:
        raise ValueError(f"contact: touching_fraction x (kn, kt) = ({phi * contact.kn:.4g}, {phi * contact.kt:.4g}) "
                         f"N/m must not exceed the intact bond's (k_n, k_s) = ({kn0:.4g}, {ks0:.4g}) N/m (the "
                         "time step assumes it; k_s is 0 without bond shear)")


def check_relaxed(relaxed: NonAffineTensors, fabric: BondFabric, n_theta, intact_closure):
    """ValueError unless the relaxed tensors fit the law: the law's bins, alpha and stiffness
    model, and not the intact closure (a compressed bin at k_n(0) is a bin-by-bin stiffness, which
    the tensors do not split into; the contact closure leaves the bonds' moduli alone and adds
    the contacts of severed bins, `contact_stress`)."""
    if relaxed.n_bins != n_theta:
        raise ValueError(f"the relaxed tensors have {relaxed.n_bins} bins, n_theta is {n_theta}")
    if not math.isclose(relaxed.alpha, fabric.alpha, rel_tol=1e-12):
        raise ValueError(f"the relaxed tensors have alpha = {relaxed.alpha!r}, the material alpha = {fabric.alpha!r}")
    if relaxed.stiffness != fabric.stiffness:
        raise ValueError(f"the relaxed tensors have stiffness = {relaxed.stiffness!r}, the material "
                         f"stiffness = {fabric.stiffness!r}")
    if intact_closure:
        raise ValueError("the intact crack closure cannot be combined with relaxed moduli: its stress is the affine "
                         "bin sum (Eq. 8 per bin), which relaxed tensors do not split into bins; the contact "
                         "closure (a ContactParams) can")


def _voigt_matrix(v):
    return np.array([[v[0], v[3], v[4]], [v[3], v[1], v[5]], [v[4], v[5], v[2]]])


def voigt_array(mat: GranularLaw):
    """(n_el, 3, 3) current Voigt moduli of every element."""
    v = mat.voigt
    return np.stack([np.stack([v[:, 0], v[:, 3], v[:, 4]], -1), np.stack([v[:, 3], v[:, 1], v[:, 5]], -1),
                     np.stack([v[:, 4], v[:, 5], v[:, 2]], -1)], axis=1)


def damage_scalar(mat: GranularLaw, elements=None):
    """Mean beta/alpha per element (fabric-weighted): 0 intact, 1 all bonds severed; for all
    elements or only the given ones."""
    beta = mat.beta if elements is None else mat.beta[np.asarray(elements, dtype=np.int64)]
    return beta @ mat.weights / mat.fabric.alpha


def damage_tensor(mat: GranularLaw):
    """Second-order damage tensor per element, D = sum_k p_k (beta_k / alpha) tau_k (x) tau_k,
    as (D11, D22, D12) arrays; trace D = `damage_scalar`."""
    b = mat.beta * mat.weights / mat.fabric.alpha
    return b @ (mat.cos ** 2), b @ (mat.sin ** 2), b @ (mat.cos * mat.sin)


def damage_direction(mat: GranularLaw):
    """Bond angle (rad, from x, in (-pi/2, pi/2]) along which each element is most damaged: the
    principal direction of `damage_tensor` (well defined when several bins are severed; 0 for
    isotropic damage)."""
    D11, D22, D12 = damage_tensor(mat)
    ang = 0.5 * np.arctan2(2.0 * D12, D11 - D22)
    return np.where(ang <= -0.5 * np.pi, ang + np.pi, ang)
