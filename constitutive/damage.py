"""Damage patterns beta(theta): the crack half-width (over R) of a bond as a function of its
orientation theta, measured from the horizontal x axis (docs/model.md section 1).

theta and theta + pi are the same bond, so every pattern is pi-periodic; angles are wrapped
into (-pi/2, pi/2].  A pattern is a small immutable object that both solvers use:
    pat(theta)                 beta at bond angles (numpy array in, array out)
    pat.bins(n_theta)          (theta_centres, beta_bins): bin averages on n_theta equal bins
                               of (-pi/2, pi/2], exact to round-off (breakpoints respected)
    pat.rotated(psi_deg)       the same pattern turned counter-clockwise by psi
    pat.spec                   a plain dict that recreates the pattern (`from_spec`)

    from constitutive import damage
    pat = damage.case1(beta0=0.05, beta1=0.40, phi_deg=0.0)    # Eq. 9
    pat = damage.case2(beta0=0.05, beta1=0.40, phi_deg=45.0)   # Eq. 10
"""
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)


def wrap_angle(theta):
    """Map bond angles to (-pi/2, pi/2] (a bond and its reverse are the same bond)."""
    t = np.mod(np.asarray(theta, dtype=np.float64) + 0.5 * np.pi, np.pi) - 0.5 * np.pi
    return np.where(t <= -0.5 * np.pi, t + np.pi, t)


def bin_edges(n_theta):
    """Edges of n_theta equal orientation bins covering (-pi/2, pi/2]."""
    return np.linspace(-0.5 * np.pi, 0.5 * np.pi, int(n_theta) + 1)


def bin_centres(n_theta):
    e = bin_edges(n_theta)
    return 0.5 * (e[1:] + e[:-1])


@dataclass(frozen=True)
class DamagePattern:
    """beta(theta) with the breakpoints where it is not smooth (needed for exact bin averages)."""
    func: Callable = field(repr=False)
    name: str
    spec: dict
    breakpoints: tuple = ()

    def __call__(self, theta):
        return np.asarray(self.func(wrap_angle(theta)), dtype=np.float64) + 0.0 * np.asarray(theta, dtype=np.float64)

    def bins(self, n_theta):
        """Bin-averaged beta on n_theta equal bins of (-pi/2, pi/2]; returns (centres, beta_k)."""
        edges = bin_edges(n_theta)
        bps = np.sort(wrap_angle(np.asarray(self.breakpoints, dtype=np.float64))) if self.breakpoints else np.empty(0)
        out = np.empty(int(n_theta))
        for k in range(int(n_theta)):
            lo, hi = edges[k], edges[k + 1]
            cuts = np.concatenate(([lo], bps[(bps > lo) & (bps < hi)], [hi]))
            total = 0.0
            for a, b in zip(cuts[:-1], cuts[1:]):
                x = 0.5 * (a + b) + 0.5 * (b - a) * _GL8_X
                total += 0.5 * (b - a) * np.dot(_GL8_W, self(x))
            out[k] = total / (hi - lo)
        return bin_centres(n_theta), out

    def rotated(self, psi_deg):
        """The pattern turned counter-clockwise by psi: beta'(theta) = beta(theta - psi)."""
        psi = np.deg2rad(float(psi_deg))
        f = self.func
        return DamagePattern(lambda t: f(wrap_angle(t - psi)), f"{self.name} rotated {psi_deg} deg",
                             {"kind": "rotated", "psi_deg": float(psi_deg), "of": self.spec},
                             tuple(float(b) + psi for b in self.breakpoints))

    def is_symmetric(self, n=721):
        """True if beta(theta) = beta(-theta) (then the paper's 0..pi/2 integrals apply)."""
        t = np.linspace(0.0, 0.5 * np.pi, n)
        return bool(np.allclose(self(t), self(-t), atol=1e-13))


def _check_beta(name, value):
    value = float(value)
    if not (value >= 0.0 and np.isfinite(value)):
        raise ValueError(f"damage pattern: {name} must be a finite number >= 0, got {value!r}")
    return value


def isotropic(beta0):
    """Uniform damage beta(theta) = beta0 (the paper's rows with beta1 = 0)."""
    b0 = _check_beta("beta0", beta0)
    return DamagePattern(lambda t: np.full_like(t, b0), f"isotropic beta0={b0}",
                         {"kind": "isotropic", "beta0": b0})


def case1(beta0, beta1, phi_deg=0.0):
    """Paper Eq. 9: beta = beta0 + beta1 cos^2(theta + phi)."""
    b0, b1 = _check_beta("beta0", beta0), _check_beta("beta1", beta1)
    phi = np.deg2rad(float(phi_deg))
    return DamagePattern(lambda t: b0 + b1 * np.cos(t + phi) ** 2,
                         f"case1 beta0={b0} beta1={b1} phi={phi_deg}",
                         {"kind": "case1", "beta0": b0, "beta1": b1, "phi_deg": float(phi_deg)})


def case2(beta0, beta1, phi_deg):
    """Paper Eq. 10: beta = beta1 for -phi < theta < phi, beta0 otherwise (0 <= phi <= 90 deg)."""
    b0, b1 = _check_beta("beta0", beta0), _check_beta("beta1", beta1)
    if not 0.0 <= float(phi_deg) <= 90.0:
        raise ValueError(f"damage pattern case2: phi_deg must be in [0, 90], got {phi_deg!r}")
    phi = np.deg2rad(float(phi_deg))
    return DamagePattern(lambda t: np.where(np.abs(t) < phi, b1, b0),
                         f"case2 beta0={b0} beta1={b1} phi={phi_deg}",
                         {"kind": "case2", "beta0": b0, "beta1": b1, "phi_deg": float(phi_deg)},
                         (-phi, phi))


def tabulated(theta_deg, beta):
    """Piecewise-linear, pi-periodic interpolation of (theta_deg, beta) samples."""
    th = wrap_angle(np.deg2rad(np.asarray(theta_deg, dtype=np.float64)))
    b = np.asarray(beta, dtype=np.float64)
    if th.shape != b.shape or th.size < 1:
        raise ValueError("damage pattern tabulated: theta_deg and beta need the same, non-zero length")
    if np.any(b < 0) or not np.all(np.isfinite(b)):
        raise ValueError("damage pattern tabulated: beta values must be finite and >= 0")
    order = np.argsort(th)
    th, b = th[order], b[order]
    return DamagePattern(lambda t: np.interp(t, th, b, period=np.pi), "tabulated",
                         {"kind": "tabulated", "theta_deg": np.rad2deg(th).tolist(), "beta": b.tolist()},
                         tuple(th))


def from_function(fn, name="user"):
    """Any user function of the bond angle theta (radians, from the horizontal)."""
    return DamagePattern(lambda t: np.asarray(fn(t), dtype=np.float64), name, {"kind": "function", "name": name})


_KINDS = {"isotropic": isotropic, "case1": case1, "case2": case2, "tabulated": tabulated}


def from_spec(spec):
    """Recreate a pattern from its `spec` dict (as written in case files and sample outputs)."""
    spec = dict(spec)
    kind = spec.pop("kind", None)
    if kind == "rotated":
        return from_spec(spec["of"]).rotated(spec["psi_deg"])
    if kind not in _KINDS:
        raise ValueError(f"damage pattern: unknown kind {kind!r}; expected one of {sorted(_KINDS) + ['rotated']}")
    try:
        return _KINDS[kind](**spec)
    except TypeError as exc:
        raise ValueError(f"damage pattern {kind}: {exc}") from None
