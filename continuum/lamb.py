"""The exact 2D Lamb problem: a vertical line load on the free surface of an elastic half-space
(plane strain), the surface displacement and velocity at distance x (docs/verification.md).

    python -m continuum.lamb RESULTS_DIR      # L2 error of a run's probe velocities against it

Conventions.  The half-space is y <= 0 (the project's case: surface y = 0, body below); in the
derivation z = -y is the depth.  The load is F(t) = F0 s(t) newtons per metre, pushing DOWN (into
the body, the case's point_force vector [0, -F0]) at x = 0.  Results are in the project's frame:
u_x along +x, u_y along +y (up), so the surface under a downward load moves down (u_y < 0).

Route (Lamb 1904; Cagniard 1939; de Hoop 1960; Miklowitz, "The Theory of Elastic Waves and
Waveguides", 1978, ch. 7): Laplace transform in t (s), plane waves exp(s(p x - eta z)) in x of
slowness p; the free-surface conditions give the transformed surface displacements
(`surface_kernels`); on the surface the Cagniard path is the real p axis, p = -t/x, so the
impulse response is algebraic, g(t) = -Im K(-t/x + i0) / (pi x) (`impulse_response`), zero
before t = |x|/c_p.  The Rayleigh pole lies on the cut: it gives u_z a principal-value term
c / (t - t_R) and u_x a delta d delta(t - t_R) (`rayleigh_pole`).  A response to F(t) is the
convolution of g with F (displacement) or F' (velocity), evaluated by `convolve`: the regular
part of g by Gauss-Legendre on the pieces between the arrivals with a cosine substitution that
absorbs the square-root branch points, the principal value by singularity subtraction (its
logarithm integrated exactly), the delta exactly.  The source is `sin4_pulse`.
"""
import json
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq


# --- wave speeds and the Rayleigh root ---------------------------------------------------------

def wave_speeds(E, nu, rho):
    """Plane-strain body-wave speeds (c_p, c_s) in m/s: c_p^2 = (lambda + 2 mu) / rho,
    c_s^2 = mu / rho, mu = E / (2 (1 + nu)), lambda = E nu / ((1 + nu)(1 - 2 nu))."""
    mu = E / (2.0 * (1.0 + nu))
    lam = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    return float(np.sqrt((lam + 2.0 * mu) / rho)), float(np.sqrt(mu / rho))


def rayleigh_equation(xi, k):
    """Rayleigh's equation (Rayleigh 1885; Graff, "Wave Motion in Elastic Solids", 1975,
    eq. 6.3.9) in its irrational form, xi = c / c_s, k = c_s / c_p:

        (2 - xi^2)^2 - 4 sqrt(1 - k^2 xi^2) sqrt(1 - xi^2) = 0,   0 < xi < 1."""
    return (2.0 - xi ** 2) ** 2 - 4.0 * np.sqrt(1.0 - k ** 2 * xi ** 2) * np.sqrt(1.0 - xi ** 2)


def rayleigh_speed(c_p, c_s):
    """The Rayleigh speed c_R (m/s): the root of `rayleigh_equation` in (0, c_s) (it has exactly
    one there for 0 < c_s / c_p < 1 / sqrt(2))."""
    k = c_s / c_p
    return c_s * brentq(rayleigh_equation, 1e-3, 1.0 - 1e-15, args=(k,), xtol=1e-15, rtol=1e-15)


# --- the transform-domain solution on the surface ----------------------------------------------

def vertical_slowness(p, c):
    """eta(p + i0) = sqrt(1/c^2 - p^2) on the upper side of the real p axis, the branch with
    Re eta >= 0 (waves decaying with depth): beyond the branch point |p| > 1/c it is
    -i sign(p) sqrt(p^2 - 1/c^2) (de Hoop 1960)."""
    p = np.asarray(p, dtype=np.float64)
    arg = 1.0 / c ** 2 - p ** 2
    root = np.sqrt(np.abs(arg))
    return np.where(arg >= 0, root + 0j, -1j * np.sign(p) * root)


def rayleigh_function(p, c_p, c_s):
    """The Rayleigh function of slowness p on the upper side of the cut (Miklowitz 1978, ch. 7;
    de Hoop 1960):  R(p) = (1/c_s^2 - 2 p^2)^2 + 4 p^2 eta_p eta_s,  eta = `vertical_slowness`.
    Its zeros p = +-1/c_R are `rayleigh_speed`'s root."""
    p = np.asarray(p, dtype=np.float64)
    return (1.0 / c_s ** 2 - 2.0 * p ** 2) ** 2 + 4.0 * p ** 2 * vertical_slowness(p, c_p) * vertical_slowness(p, c_s)


def surface_kernels(p, c_p, c_s, mu):
    """Transformed surface displacements per unit line force, from the potentials
    phi = A exp(s(p x - eta_p z)), psi = B exp(s(p x - eta_s z)) and the free-surface conditions
    sigma_zz = -F delta(x) f(t), sigma_xz = 0 at z = 0 (derivation: docs/verification.md):

        u_z(x, s) = F f(s) (1 / 2 pi i) int K_z(p) exp(s p x) dp,  K_z = eta_p / (mu c_s^2 R(p))
        u_x(x, s) = F f(s) (1 / 2 pi i) int K_x(p) exp(s p x) dp,  K_x = -p (1/c_s^2 - 2 p^2 - 2 eta_p eta_s) / (mu R(p))

    z is the depth (down), the force pushes down.  Returns (K_x, K_z), complex."""
    p = np.asarray(p, dtype=np.float64)
    ep, es = vertical_slowness(p, c_p), vertical_slowness(p, c_s)
    R = rayleigh_function(p, c_p, c_s)
    return -p * (1.0 / c_s ** 2 - 2.0 * p ** 2 - 2.0 * ep * es) / (mu * R), ep / (mu * c_s ** 2 * R)


def impulse_response(x, t, c_p, c_s, mu):
    """The Cagniard-de Hoop surface Green's function of the line load (de Hoop 1960; Miklowitz
    1978, ch. 7): on the surface the Cagniard path is p = -t/x, and

        g(x, t) = -Im K(-t/x + i0) / (pi x)   for t > |x| / c_p,   0 before,

    K = `surface_kernels` (for either sign of x: no symmetry is assumed).  The Rayleigh pole's
    principal value (in g_z) is part of these values; its delta (in g_x) is not
    (`rayleigh_pole`).  Returns (g_x, g_z) in m/s per (N/m), z down."""
    t = np.asarray(t, dtype=np.float64)
    Kx, Kz = surface_kernels(-t / x, c_p, c_s, mu)
    live = t > abs(x) / c_p
    return np.where(live, -Kx.imag / (np.pi * x), 0.0), np.where(live, -Kz.imag / (np.pi * x), 0.0)


def rayleigh_function_slope(p, c_p, c_s):
    """dR/dp for |p| > 1/c_s, where both radicals are imaginary and R is real:
    R = (1/c_s^2 - 2 p^2)^2 - 4 p^2 a b, a = sqrt(p^2 - 1/c_p^2), b = sqrt(p^2 - 1/c_s^2),

        dR/dp = -8 p (1/c_s^2 - 2 p^2) - 8 p a b - 4 p^3 (b / a + a / b)."""
    a, b = np.sqrt(p ** 2 - 1.0 / c_p ** 2), np.sqrt(p ** 2 - 1.0 / c_s ** 2)
    return -8.0 * p * (1.0 / c_s ** 2 - 2.0 * p ** 2) - 8.0 * p * a * b - 4.0 * p ** 3 * (b / a + a / b)


def rayleigh_pole(x, c_p, c_s, mu):
    """The Rayleigh pole's terms of g (per unit line force, z down): near t_R = |x| / c_R,
    with K = N(p) / R(p) and R(p + i0) = R'(p_R)(p - p_R) + i0 R'(p_R), p_R = -t_R / x,

        g(t) ~ c / (t - t_R) + d delta(t - t_R),   c = Im N(p_R) / (pi R'(p_R)),
                                                   d = sign(x) Re N(p_R) / R'(p_R)

    (Im 1/(X + i0) = -pi delta(X)).  N_z = eta_p / (mu c_s^2) is imaginary there, N_x real, so
    u_z gets the principal value only and u_x the delta only.  Returns (t_R, c_x, c_z, d_x, d_z)."""
    c_r = rayleigh_speed(c_p, c_s)
    t_r = abs(x) / c_r
    p_r = -t_r / x
    slope = rayleigh_function_slope(p_r, c_p, c_s)
    ep, es = vertical_slowness(p_r, c_p), vertical_slowness(p_r, c_s)
    Nx = -p_r * (1.0 / c_s ** 2 - 2.0 * p_r ** 2 - 2.0 * ep * es) / mu
    Nz = ep / (mu * c_s ** 2)
    sx = np.sign(x)
    return (t_r, float(Nx.imag / (np.pi * slope)), float(Nz.imag / (np.pi * slope)),
            float(sx * Nx.real / slope), float(sx * Nz.real / slope))


# --- the static limit ---------------------------------------------------------------------------

def flamant_surface(E, nu):
    """Static surface displacements of a line load P (N/m) pressing on a half-space, plane strain
    (Flamant 1892; Johnson, "Contact Mechanics", 1985, eq. 2.19, z into the solid):

        u_x = -(1 - 2 nu)(1 + nu) P sign(x) / (2 E)         (towards the load)
        u_z = -2 (1 - nu^2) P ln|x| / (pi E) + C            (down, the constant undetermined)

    (derived for plane strain in docs/verification.md section 2).  Returns (the u_x magnitude,
    the u_z slope -du_z/d ln|x|), both per unit P (m per N/m)."""
    return (1.0 - 2.0 * nu) * (1.0 + nu) / (2.0 * E), 2.0 * (1.0 - nu ** 2) / (np.pi * E)


# --- the source ---------------------------------------------------------------------------------

def sin4_pulse(t, T, derivative=0):
    """The source time function s(t) = sin^4(pi t / T) for 0 <= t <= T, 0 otherwise (a smooth
    compact pulse: s, s', s'', s''' vanish at both ends; its spectrum falls as f^-5 beyond
    1 / T).  derivative = 1 gives s'(t) = (4 pi / T) sin^3(pi t / T) cos(pi t / T) (1/s)."""
    t = np.asarray(t, dtype=np.float64)
    w = np.pi / T
    s = np.sin(w * np.clip(t, 0.0, T))
    inside = (t > 0) & (t < T)
    if derivative == 0:
        return np.where(inside, s ** 4, 0.0)
    if derivative == 1:
        return np.where(inside, 4.0 * w * s ** 3 * np.cos(w * t), 0.0)
    raise ValueError(f"sin4_pulse: derivative must be 0 or 1, got {derivative!r}")


def step(t):
    """The Heaviside source, H(t) = 1 for t >= 0 (the step response's source)."""
    return (np.asarray(t, dtype=np.float64) >= 0).astype(np.float64)


# --- the convolution ----------------------------------------------------------------------------

def _cosine_gauss(a, b, n):
    """Nodes and weights of int_a^b by n-point Gauss-Legendre after tau = a + (b - a)(1 - cos pi u)/2:
    exact for polynomials in u, and a square-root end point (tau - a)^(1/2) ~ u becomes smooth."""
    u, w = np.polynomial.legendre.leggauss(n)
    u, w = 0.5 * (u + 1.0), 0.5 * w
    tau = a + (b - a) * 0.5 * (1.0 - np.cos(np.pi * u))
    return tau, w * (b - a) * 0.5 * np.pi * np.sin(np.pi * u)


def _pieces(lo, hi, breaks, ratio=1.5):
    """[lo, hi] cut at the breaks inside it, and the last piece (beyond the largest break)
    cut geometrically (edges b * ratio^k) so a long late-time tail keeps its resolution."""
    edges = [lo] + [b for b in breaks if lo < b < hi]
    top = max(edges[-1], breaks[-1])
    while top * ratio < hi:
        top *= ratio
        if top > edges[-1]:
            edges.append(top)
    return list(zip(edges, edges[1:] + [hi]))


def convolve(x, t, f, support, c_p, c_s, mu, n=32):
    """(g * f)(t) = int g(tau) f(t - tau) dtau for the surface Green's function g of a unit line
    force at distance x (`impulse_response` plus `rayleigh_pole`'s delta), for a source f that
    vanishes for negative arguments and beyond `support` (np.inf for none).  g's principal value
    c / (tau - t_R) is integrated by subtraction:

        PV int_lo^hi f(t - tau) / (tau - t_R) dtau
            = int_lo^hi (f(t - tau) - C) / (tau - t_R) dtau + C ln|(hi - t_R) / (lo - t_R)|,

    C = f(t - tau*), tau* the point of [lo, hi] nearest t_R (so the integrand stays smooth when
    t is just before t_R, too),

    the regular rest of g by `_cosine_gauss` (n points, n even) on the pieces between the
    arrivals |x|/c_p, |x|/c_s and a piece centred on t_R (no node lands near t_R, where the
    remainder g - c / (tau - t_R) is the difference of two large numbers).  Returns (r_x, r_z)
    at the times t (z down)."""
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    t_p, t_s = abs(x) / c_p, abs(x) / c_s
    t_r, c_x, c_z, d_x, d_z = rayleigh_pole(x, c_p, c_s, mu)
    c_pv = np.array([c_x, c_z])
    half = 0.5 * (t_r - t_s)
    breaks = [t_p, t_s, t_r - half, t_r + half]
    out = np.zeros((2, t.size))
    for i, ti in enumerate(t):
        lo, hi = max(t_p, ti - support), ti
        if hi <= lo:
            continue
        taus, ws = zip(*(_cosine_gauss(a, b, n) for a, b in _pieces(lo, hi, breaks)))
        tau, w = np.concatenate(taus), np.concatenate(ws)
        gx, gz = impulse_response(x, tau, c_p, c_s, mu)
        g = np.array([gx, gz])
        # the constant subtracted: f at the point of [lo, hi] nearest t_R (the identity holds for
        # any constant; this one keeps the integrand smooth also when t_R lies just outside)
        ft, fr = f(ti - tau), float(f(ti - min(max(t_r, lo), hi)))
        regular = g - c_pv[:, None] / (tau - t_r)
        pv = np.sum(w * (ft - fr) / (tau - t_r)) + (fr * np.log(abs((hi - t_r) / (lo - t_r))) if fr else 0.0)
        out[:, i] = regular @ (w * ft) + c_pv * pv
    out += np.array([d_x, d_z])[:, None] * f(t - t_r)
    return out[0], out[1]


def _material(E, nu, rho):
    c_p, c_s = wave_speeds(E, nu, rho)
    return c_p, c_s, E / (2.0 * (1.0 + nu))


def step_response(x, t, E, nu, rho, n=32):
    """Surface displacement (u_x, u_y) in m per (N/m) at distance x for a downward line force
    F(t) = H(t) (the Heaviside response), project frame (y up)."""
    ux, uz = convolve(x, t, step, np.inf, *_material(E, nu, rho), n=n)
    return ux, -uz


def surface_velocity(x, t, F0, T, E, nu, rho, n=32):
    """Surface velocity (v_x, v_y) in m/s at distance x (m) and times t (s) for the downward line
    force F0 sin4_pulse(t, T) (F0 in N/m, T in s), project frame (y up): g * F'."""
    vx, vz = convolve(x, t, lambda s: F0 * sin4_pulse(s, T, 1), T, *_material(E, nu, rho), n=n)
    return vx, -vz


def surface_displacement(x, t, F0, T, E, nu, rho, n=32):
    """Surface displacement (u_x, u_y) in m, as `surface_velocity` (g * F)."""
    ux, uz = convolve(x, t, lambda s: F0 * sin4_pulse(s, T), T, *_material(E, nu, rho), n=n)
    return ux, -uz


# --- a run against the exact solution -----------------------------------------------------------

class LambError(ValueError):
    """A run that is not the Lamb problem this module solves (the message says what and where)."""


def pulse_duration(table_t, table_v, where):
    """T of a load table that samples sin4_pulse(t, T) (the case's point_force function, a
    factor of the vector): its points on the pulse to 1e-9, and dense enough that the
    piecewise-linear load the solver applies stays within 1e-3 of the pulse (at the midpoints).
    LambError otherwise."""
    t, v = np.asarray(table_t, dtype=np.float64), np.asarray(table_v, dtype=np.float64)
    T = float(t[-1]) if t.size > 1 else 0.0
    if not (T > 0 and t[0] == 0 and np.all(np.diff(t) > 0) and np.all(np.abs(v - sin4_pulse(t, T)) <= 1e-9)):
        raise LambError(f"{where}: expected a table of sin^4(pi t / T) from t = 0 to T (peak 1), got another function")
    mid = 0.5 * (t[1:] + t[:-1])
    gap = float(np.max(np.abs(0.5 * (v[1:] + v[:-1]) - sin4_pulse(mid, T))))
    if gap > 1e-3:
        raise LambError(f"{where}: the table samples sin^4(pi t / T) too coarsely (the linear load is {gap:.2g} "
                        f"off the pulse between its points; expected <= 1e-3: more points)")
    return T


def run_setup(results_dir):
    """From a run's summary.json (its resolved case): the material (E, nu, rho), the load
    (F0 N/m pushing down at the node nearest `at`, pulse T), and the receivers' distances
    x_k = x(probe node) - x(load node); every probe node and the load node on the top surface.
    LambError (naming the file and key) for anything else."""
    from . import probes, runner
    path = Path(results_dir) / "summary.json"
    try:
        summary = json.loads(path.read_text())
        c = summary["resolved_case"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise LambError(f"{path}: cannot read a run's resolved case ({exc})") from None
    if summary.get("status") != "ok":
        raise LambError(f"{path}: the run did not finish (status {summary.get('status')!r}); expected 'ok'")
    mat = c["material"]
    if mat["model"] != "elastic":
        raise LambError(f"{path}: [material] model: expected 'elastic', got {mat['model']!r}")
    loads = [b for b in c["bc"] if b["type"] == "point_force"]
    if len(loads) != 1 or "at" not in loads[0] or loads[0]["vector"][0] != 0 or not loads[0]["vector"][1] < 0:
        raise LambError(f"{path}: [[bc]]: expected one point_force with 'at' and a vector [0, -F0], F0 > 0")
    b = loads[0]
    f = b.get("function") or {}
    if f.get("kind") != "table":
        raise LambError(f"{path}: [[bc]] point_force function: expected kind = 'table' (the sin^4 pulse)")
    T = pulse_duration(f["t"], f["values"], f"{path}: [[bc]] point_force function")
    pts = c["output"].get("probes") or []
    if not pts:
        raise LambError(f"{path}: [output] probes: expected receivers on the surface, got none")
    msh = runner.build_mesh(dict(c, _file=str(path), _dir=str(Path(results_dir))))
    nodes = probes.nearest_nodes(msh.X, [b["at"]] + pts)
    X = msh.X[nodes]
    top = float(msh.X[:, 1].max())
    if np.any(np.abs(X[:, 1] - top) > 1e-9 * max(1.0, abs(top))):
        raise LambError(f"{path}: [output] probes / point_force 'at': expected nodes on the top surface y = {top:g}, "
                        f"got y = {X[:, 1].tolist()}")
    lo, hi = msh.X.min(axis=0), msh.X.max(axis=0)
    return {"E": mat["E"], "nu": mat["nu"], "rho": mat["density"], "F0": -float(b["vector"][1]), "T": T,
            "x": (X[1:, 0] - X[0, 0]).tolist(), "t_end": c["solver"]["t_end"],
            "box": [float(lo[0] - X[0, 0]), float(hi[0] - X[0, 0]), float(top - lo[1])]}


def window(s):
    """(t_passed, t_reflected) of a run setup (`run_setup`): when the Rayleigh pulse has passed
    the farthest receiver, max |x_k| / c_R + T, and the earliest arrival of a wave reflected by
    a side or the bottom of the box (the P wave, the fastest: source -> side x = a -> receiver,
    |a| + |a - x_k|, or source -> bottom at depth D -> receiver, sqrt(x_k^2 + 4 D^2), over c_p).
    A window t_end between the two sees the whole pulse and no reflection."""
    c_p, c_s = wave_speeds(s["E"], s["nu"], s["rho"])
    x = np.abs(np.asarray(s["x"]))
    left, right, depth = s["box"]
    xs = np.asarray(s["x"])
    paths = np.concatenate([abs(left) + np.abs(left - xs), right + np.abs(right - xs), np.hypot(x, 2 * depth)])
    return float(x.max() / rayleigh_speed(c_p, c_s) + s["T"]), float(paths.min() / c_p)


def l2_error(t, v_run, v_exact):
    """Relative L2 error over the window, all receivers and both components together:

        e = sqrt( sum_k int |v_run,k - v_exact,k|^2 dt / sum_k int |v_exact,k|^2 dt )

    (trapezoidal rule on the run's history times; v arrays shaped (receivers, 2, times))."""
    t = np.asarray(t, dtype=np.float64)
    d2 = np.sum((np.asarray(v_run) - np.asarray(v_exact)) ** 2, axis=(0, 1))
    e2 = np.sum(np.asarray(v_exact) ** 2, axis=(0, 1))
    return float(np.sqrt(np.trapezoid(d2, t) / np.trapezoid(e2, t)))


def compare(results_dir):
    """A run of the Lamb case against the exact solution: (setup, t, v_run, v_exact, e) with
    e = `l2_error`; the run's probe velocities are history.csv's p<k>_vx, p<k>_vy."""
    s = run_setup(results_dir)
    path = Path(results_dir) / "history.csv"
    try:
        h = np.genfromtxt(path, delimiter=",", names=True)
    except (OSError, ValueError) as exc:
        raise LambError(f"{path}: cannot read the history ({exc})") from None
    cols = ["time"] + [f"p{k}_v{a}" for k in range(len(s["x"])) for a in "xy"]
    missing = [n for n in cols if n not in (h.dtype.names or ())]
    if missing:
        raise LambError(f"{path}: expected the columns {cols}, missing {missing}")
    t = np.atleast_1d(h["time"])
    v_run = np.array([[h[f"p{k}_vx"], h[f"p{k}_vy"]] for k in range(len(s["x"]))])
    v_ex = np.array([surface_velocity(x, t, s["F0"], s["T"], s["E"], s["nu"], s["rho"]) for x in s["x"]])
    return s, t, v_run, v_ex, l2_error(t, v_run, v_ex)


def main(argv=None):
    """python -m continuum.lamb RESULTS_DIR: prints the run's relative L2 error (`l2_error`)
    against the exact solution, all receivers together and each one.  Exit 2 on a run that is
    not this problem (the message says why)."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m continuum.lamb RESULTS_DIR", file=sys.stderr)
        return 2
    try:
        s, t, v_run, v_ex, e = compare(argv[0])
    except LambError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyError, TypeError, IndexError, AttributeError) as exc:      # a summary.json of another shape
        print(f"error: {Path(argv[0]) / 'summary.json'}: expected the resolved case of a run of the case format "
              f"(material, bc, output, solver, mesh), got another layout ({exc!r})", file=sys.stderr)
        return 2
    c_p, c_s = wave_speeds(s["E"], s["nu"], s["rho"])
    passed, reflected = window(s)
    print(f"lamb: c_p = {c_p:.1f}, c_s = {c_s:.1f}, c_R = {rayleigh_speed(c_p, c_s):.1f} m/s; the Rayleigh pulse "
          f"has passed every receiver at {passed * 1e6:.2f} us, the first reflection arrives at {reflected * 1e6:.2f} us")
    if t[-1] > reflected:
        print(f"warning: the run's window (to {t[-1] * 1e6:.2f} us) includes reflections from the box's sides",
              file=sys.stderr)
    print(f"lamb: {len(s['x'])} receivers, {t.size} times to {t[-1] * 1e6:.2f} us, F0 = {s['F0']:g} N/m down, "
          f"T = {s['T'] * 1e6:g} us: relative L2 error of the surface velocities {100 * e:.3f} %")
    for k, x in enumerate(s["x"]):
        print(f"  x = {x * 1e3:+.2f} mm: {100 * l2_error(t, v_run[k:k + 1], v_ex[k:k + 1]):.3f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
