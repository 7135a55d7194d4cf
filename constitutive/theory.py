"""The theory: Eq. 8 effective moduli of a bonded assembly with a crack-width function
beta(theta), the appendix's angular integrals (a1)-(a9), and predicted wave speeds.

Two levels, both used by the project:
  * the paper's angular integrals (a1)/(a2), evaluated by quadrature, by the appendix's closed
    forms ((a7) corrected), or by the bin sum a discretised law uses;
  * the full 2D moduli tensor M_ijkm (Eq. 8) of a `BondFabric` with beta on N_theta bins,
    with options for the linearised (alpha - beta) of Eq. 8 or the exact Eq.-1 stiffness,
    isotropic or measured orientation weights, and the bonds' shear stiffness (non-central
    terms, which break the Cauchy relation M_1122 = M_1212).

The prefactor is derived in docs/theory.md from the exact average-stress (Love-Weber) form of
Eq. 3 with the average-particle assumption:
    M_ijkm = n_b * sum_k p_k d^2 [k_n(beta_k) t_i t_j t_k t_m + k_s(beta_k) S_ijkm(t)],
n_b = bonds per unit area, p_k the fraction of bonds in bin k, d = 2R(1+delta) the centre
distance.  With the linearised stiffness k_n(beta) = k_n(0)(alpha - beta)/alpha this is Eq. 8
with Lbar = R (1+delta)^2 k_n(0) / (alpha E_b)  (-> R (1+delta)^2/delta for small alpha).
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from .bond import bond_normal_stiffness, pair_stiffnesses_array
from .damage import DamagePattern, bin_centres

WAVES = ("p", "s")


def wave_weight(theta, wave):
    """Angular weight of the appendix: sin^4 (p, Eq. a1: M_2222) or sin^2 cos^2 (s, Eq. a2: M_1212)."""
    s, c = np.sin(theta), np.cos(theta)
    if wave == "p":
        return s ** 4
    if wave == "s":
        return (s * c) ** 2
    raise ValueError(f"wave must be 'p' or 's', got {wave!r}")


def angular_integral(pattern: DamagePattern, wave="p", alpha=0.5):
    """The paper's angular integral (a1) (p) or (a2) (s) by adaptive quadrature.

    Generalised to half the integral over all orientations -pi/2..pi/2, which equals the
    paper's 0..pi/2 integral for patterns symmetric about theta = 0.
    """
    pts = sorted({float(b) for b in np.atleast_1d(pattern.breakpoints)} | {0.0}) if pattern.breakpoints else [0.0]
    pts = [p for p in pts if -0.5 * np.pi < p < 0.5 * np.pi]
    f = lambda t: wave_weight(t, wave) * (alpha - float(pattern(np.array([t]))[0]))
    val, _ = integrate.quad(f, -0.5 * np.pi, 0.5 * np.pi, points=pts, epsabs=1e-13, epsrel=1e-12, limit=200)
    return 0.5 * val


def angular_integral_bins(beta_bins, wave="p", alpha=0.5, weights=None):
    """Bin-sum form of (a1)/(a2) as a discretised law sees it: (1/2) sum_k w(theta_k)(alpha-beta_k) dtheta.

    `weights` (fractions of bonds per bin, summing to 1) replace the isotropic 1/N.
    Converges to `angular_integral` as N^-2 for smooth patterns (midpoint rule).
    """
    beta_bins = np.asarray(beta_bins, dtype=np.float64)
    n = beta_bins.size
    p = np.full(n, 1.0 / n) if weights is None else np.asarray(weights, dtype=np.float64) / np.sum(weights)
    return 0.5 * np.pi * np.sum(p * wave_weight(bin_centres(n), wave) * (alpha - beta_bins))


# --- the appendix's closed forms ------------------------------------------------------------

def angular_integral_a3(alpha, beta0, beta1):
    """(a3): case 1, phi = 0, p-wave: (alpha - beta0) 3pi/16 - beta1 pi/32."""
    return (alpha - beta0) * 3 * np.pi / 16 - beta1 * np.pi / 32


def angular_integral_a4(alpha, beta0, beta1):
    """(a4): case 1, phi = pi/2, p-wave: (alpha - beta0) 3pi/16 - beta1 5pi/32."""
    return (alpha - beta0) * 3 * np.pi / 16 - beta1 * 5 * np.pi / 32


def angular_integral_a5(alpha, beta0, beta1):
    """(a5): case 1, s-wave, phi = 0 or pi/2: (alpha - beta0) pi/16 - beta1 pi/32."""
    return (alpha - beta0) * np.pi / 16 - beta1 * np.pi / 32


def angular_integral_a7(alpha, beta0, beta1, phi):
    """(a7) corrected (the paper's print has two sign errors): case 2, p-wave,
    (alpha - beta0) 3pi/16 - (beta1 - beta0)[3phi/8 - sin(2phi)/4 + sin(4phi)/32]."""
    return (alpha - beta0) * 3 * np.pi / 16 - (beta1 - beta0) * (
        3 * phi / 8 - np.sin(2 * phi) / 4 + np.sin(4 * phi) / 32)


def angular_integral_a9(alpha, beta0, beta1, phi):
    """(a9): case 2, s-wave,
    (alpha - beta0)[pi/16 - phi/8 + sin(4phi)/32] + (alpha - beta1)[phi/8 - sin(4phi)/32]."""
    return ((alpha - beta0) * (np.pi / 16 - phi / 8 + np.sin(4 * phi) / 32)
            + (alpha - beta1) * (phi / 8 - np.sin(4 * phi) / 32))


def angular_integral_closed(pattern: DamagePattern, wave="p", alpha=0.5):
    """The appendix's closed form for an isotropic, case-1 (phi = 0 or 90) or case-2 pattern."""
    s = pattern.spec
    kind = s["kind"]
    if kind == "isotropic":
        return angular_integral_a3(alpha, s["beta0"], 0.0) if wave == "p" else angular_integral_a5(alpha, s["beta0"], 0.0)
    if kind == "case1" and wave == "s" and s["phi_deg"] in (0.0, 90.0):
        return angular_integral_a5(alpha, s["beta0"], s["beta1"])
    if kind == "case1" and s["phi_deg"] == 0.0:
        return angular_integral_a3(alpha, s["beta0"], s["beta1"])
    if kind == "case1" and s["phi_deg"] == 90.0:
        return angular_integral_a4(alpha, s["beta0"], s["beta1"])
    if kind == "case2":
        phi = np.deg2rad(s["phi_deg"])
        f = angular_integral_a7 if wave == "p" else angular_integral_a9
        return f(alpha, s["beta0"], s["beta1"], phi)
    raise ValueError(f"no closed form in the appendix for {pattern.name!r}, wave {wave!r}")


def form_factor(speed, angular_integral_value):
    """The paper's form factor K = measured speed / sqrt(angular integral)."""
    return np.asarray(speed) / np.sqrt(np.asarray(angular_integral_value))


# --- Eq. 8: the moduli tensor ---------------------------------------------------------------

def bond_density(R, coordination=None, solid_fraction=None, given=None):
    """Bonds per unit area n_b of Eq. 8's prefactor: `given` if not None, else

        n_b = coordination * phi / (2 pi R^2).

    Derivation: N disks of radius R in an area A cover phi A = N pi R^2 (phi the solid, i.e.
    area, fraction), so N / A = phi / (pi R^2); each disk has <N_a> = coordination bonds and
    each bond joins two disks, so n_b = N <N_a> / (2 A) = coordination phi / (2 pi R^2).
    (The average-particle assumption of docs/theory.md section 2.)"""
    if given is not None:
        return float(given)
    if coordination is None or solid_fraction is None:
        raise ValueError("bond_density: give the bond density, or coordination and solid_fraction")
    return float(coordination) * float(solid_fraction) / (2.0 * math.pi * float(R) ** 2)


@dataclass(frozen=True)
class BondFabric:
    """What Eq. 8 needs of an assembly, SI units.

    alpha, delta    bond half-width and half-gap over R (representative values)
    R               grain radius in Eq. 8 (the mean radius for a spread of radii)
    E_b, nu_b       Young's modulus and Poisson ratio of the cement
    bond_density    bonds per unit area n_b = N <N_a> / (2 A)
    weights         fraction of bonds per orientation bin (None: isotropic)
    stiffness       "linear": Eq. 8's (alpha - beta); "exact": the Eq.-1 stiffness k_n(beta)
                    (the models of `bond.model_stiffnesses`)
    shear           add the bonds' shear stiffness (non-central terms)
    """
    alpha: float
    delta: float
    R: float
    E_b: float
    nu_b: float
    bond_density: float
    weights: tuple | None = None
    stiffness: str = "linear"
    shear: bool = False

    def bin_weights(self, n_theta):
        if self.weights is None:
            return np.full(n_theta, 1.0 / n_theta)
        w = np.asarray(self.weights, dtype=np.float64)
        if w.size != n_theta:
            raise ValueError(f"fabric has {w.size} orientation weights, beta has {n_theta} bins")
        return w / w.sum()

    @property
    def centre_distance(self):
        return 2.0 * self.R * (1.0 + self.delta)

    def bin_stiffnesses(self, beta_bins):
        """(k_n, k_s) per bin of the fabric's stiffness model (`bond.model_stiffnesses`)."""
        beta_bins = np.asarray(beta_bins, dtype=np.float64)
        kn, ks, _ = pair_stiffnesses_array(self.alpha, beta_bins, self.R, self.R, self.centre_distance,
                                           self.E_b, self.nu_b, self.stiffness)
        return kn, (ks if self.shear else np.zeros_like(ks))


def eq8_prefactor(fabric: BondFabric):
    """The derived prefactor P of M_ijkm = P sum_k p_k t_i t_j t_k t_m (alpha - beta_k)
    (linear, central bonds): P = n_b d^2 k_n(alpha, 0, delta) / alpha (docs/theory.md)."""
    return fabric.bond_density * fabric.centre_distance ** 2 * bond_normal_stiffness(
        fabric.alpha, 0.0, fabric.delta, fabric.E_b) / fabric.alpha


def eq8_effective_length(fabric: BondFabric):
    """Eq. 8's Lbar implied by the derivation: R (1+delta)^2 k_n(0) / (alpha E_b)."""
    return fabric.R * (1 + fabric.delta) ** 2 * bond_normal_stiffness(
        fabric.alpha, 0.0, fabric.delta, fabric.E_b) / (fabric.alpha * fabric.E_b)


def orientation_tensors(theta):
    """tau (n,2), n (n,2) for bond angles theta."""
    t = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    n = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    return t, n


def bond_sum_moduli(theta, kn_d2, ks_d2):
    """sum_b [k_n d^2 t t t t + k_s d^2 sym(n t) sym(n t)] over bonds/bins (weights folded in).

    The building block of Eq. 8 and of the affine (Voigt) moduli of a DEM sample."""
    t, n = orientation_tensors(np.asarray(theta, dtype=np.float64))
    tt = np.einsum("bi,bj->bij", t, t)
    nt = 0.5 * (np.einsum("bi,bj->bij", n, t) + np.einsum("bi,bj->bij", t, n))
    return (np.einsum("b,bij,bkl->ijkl", kn_d2, tt, tt) + np.einsum("b,bij,bkl->ijkl", ks_d2, nt, nt))


def moduli_tensor(fabric: BondFabric, beta_bins):
    """Eq. 8: the 2D moduli M_ijkm (shape (2,2,2,2)) for beta on N_theta equal bins."""
    beta_bins = np.asarray(beta_bins, dtype=np.float64)
    n = beta_bins.size
    p = fabric.bin_weights(n)
    kn, ks = fabric.bin_stiffnesses(beta_bins)
    scale = fabric.bond_density * fabric.centre_distance ** 2 * p
    return bond_sum_moduli(bin_centres(n), scale * kn, scale * ks)


def affine_moduli_from_bonds(theta, d, k_n, k_s, area):
    """Affine (Voigt) moduli of an actual bond set: (1/A) sum_b d_b^2 [k_n tttt + k_s S(t)]."""
    d = np.asarray(d, dtype=np.float64)
    return bond_sum_moduli(theta, d * d * np.asarray(k_n) / area, d * d * np.asarray(k_s) / area)


def voigt(M):
    """3x3 Voigt matrix of M: stress (s11, s22, s12) from strain (e11, e22, 2 e12)."""
    idx = [(0, 0), (1, 1), (0, 1)]
    return np.array([[M[i, j, k, l] for (k, l) in idx] for (i, j) in idx])


def rotate_tensor(M, psi):
    """M rotated counter-clockwise by psi (radians)."""
    c, s = np.cos(psi), np.sin(psi)
    Q = np.array([[c, -s], [s, c]])
    return np.einsum("ia,jb,kc,ld,abcd->ijkl", Q, Q, Q, Q, M)


def wave_speeds(M, rho, direction_deg=90.0):
    """2D Christoffel problem: (c_qp, c_qs) for propagation at direction_deg from the x axis.

    A_ik = M_ijkl n_j n_l, rho c^2 = eigenvalues of A.  direction 90 deg is the paper's
    vertical propagation (p: M_2222, s: M_1212)."""
    a = np.deg2rad(direction_deg)
    nvec = np.array([np.cos(a), np.sin(a)])
    A = np.einsum("ijkl,j,l->ik", M, nvec, nvec)
    lam = np.linalg.eigvalsh(A)
    return float(np.sqrt(lam[1] / rho)), float(np.sqrt(max(lam[0], 0.0) / rho))


def predicted_form_factor(fabric: BondFabric, rho):
    """Theory's form factor K = c / sqrt(angular integral) for the linear, central Eq. 8 with
    isotropic fabric: K = sqrt(2 P / (pi rho)) (the 2/pi turns the half-range integral into
    the orientation average)."""
    return float(np.sqrt(2.0 * eq8_prefactor(fabric) / (np.pi * rho)))


def mean_beta_over_alpha(pattern: DamagePattern, theta_bonds, alpha=0.5):
    """The tables' "Mean beta/alpha": the mean over the sample's own bond angles."""
    return float(np.mean(pattern(np.asarray(theta_bonds))) / alpha)
