"""Kernels of 6-node (quadratic, T6) triangles for the explicit solver: total Lagrangian, a
3-point Gauss rule, the granular law at every integration point, HRZ lumped mass.

Node order per element (VTK / gmsh): corners c0, c1, c2 counter-clockwise, then mid(c0, c1),
mid(c1, c2), mid(c2, c0).  With the area coordinates L0 = 1 - xi - eta, L1 = xi, L2 = eta

    N_a = L_a (2 L_a - 1)  (corners),   N_3 = 4 L0 L1,  N_4 = 4 L1 L2,  N_5 = 4 L2 L0

(Zienkiewicz & Taylor, "The Finite Element Method", vol. 1, section 8.8).  The integration
points are at L = (2/3, 1/6, 1/6) and its permutations, weight A/3 each (Strang & Fix): point q
lies next to corner q.  The rule is of degree 2, exact for the stiffness B^T C B of a
straight-sided T6 (B linear).  The reference gradients grad_X N_a at each point and the weight
w_q = det(J) / 6 are computed once (isoparametric, so a curved element read from a file is
integrated by the same rule): one row of 40 numbers per element,

    G6[e, 13 q + a] = dN_a/dX,  G6[e, 13 q + 6 + a] = dN_a/dY,  G6[e, 13 q + 12] = w_q  (q = 0, 1, 2),
    G6[e, 39] = 1 / h^2, h the smallest height of the corner triangle (the critical-step length).

The law's state arrays hold 3 n_el points; integration point q of element e is law point
3 e + q (its moduli, bins, damage and time-step factor stab[3 e + q]).  The element stage adds
the forces into one nodal array per thread like the P1 stage (kernels.element_stage_scatter);
the node stage and every boundary kernel are kernels.py's, called by kernels.run_steps, which
takes this module's stage when tri has 6 columns.
"""
import math

import numpy as np
from numba import njit, prange

from . import kernels

N_POINTS = 3                      # integration points per element
ROW = 13 * N_POINTS + 1           # numbers per element in G6
GAUSS_POINTS = ((1.0 / 6.0, 1.0 / 6.0), (2.0 / 3.0, 1.0 / 6.0), (1.0 / 6.0, 2.0 / 3.0))   # (xi, eta), near c0, c1, c2
# the degree-4 rule of Dunavant (1985), 6 points, for the consistent mass N_a N_b (degree 4)
_D4A, _D4B = 0.445948490915965, 0.091576213509771
MASS_POINTS = ((_D4A, _D4A), (1 - 2 * _D4A, _D4A), (_D4A, 1 - 2 * _D4A),
               (_D4B, _D4B), (1 - 2 * _D4B, _D4B), (_D4B, 1 - 2 * _D4B))
MASS_WEIGHTS = (0.223381589678011,) * 3 + (0.109951743655322,) * 3     # sum 1 (times the area)


# --- shape functions and set-up (NumPy, vectorised over elements) ----------------------------

def shape_functions(xi, eta):
    """N_a (6,) of the T6 at (xi, eta) of the reference triangle."""
    L = (1.0 - xi - eta, xi, eta)
    return np.array([L[0] * (2 * L[0] - 1), L[1] * (2 * L[1] - 1), L[2] * (2 * L[2] - 1),
                     4 * L[0] * L[1], 4 * L[1] * L[2], 4 * L[2] * L[0]])


def shape_derivatives(xi, eta):
    """dN_a / d(xi, eta), (6, 2), of the T6 at (xi, eta)."""
    L = (1.0 - xi - eta, xi, eta)
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    d = np.empty((6, 2))
    for a in range(3):
        d[a] = (4 * L[a] - 1) * dL[a]
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        d[3 + k] = 4 * (dL[a] * L[b] + L[a] * dL[b])
    return d


def _jacobians(X, tri, xi, eta):
    """(dN/d(xi, eta) (6, 2), J (n_el, 2, 2) = dX/d(xi, eta), det J (n_el,)) at one point."""
    d = shape_derivatives(xi, eta)
    J = np.einsum("eai,aj->eij", X[tri], d)
    return d, J, J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]


def reference_geometry(X, tri):
    """G6 (n_el, ROW): the reference gradients and weights of the three integration points and
    1/h^2 of each element (layout in the module docstring).  Raises ValueError for an element
    whose Jacobian is not positive at a point (an inverted or badly curved element)."""
    tri = np.asarray(tri, dtype=np.int64)
    n = tri.shape[0]
    G6 = np.empty((n, ROW))
    for q, (xi, eta) in enumerate(GAUSS_POINTS):
        d, J, det = _jacobians(X, tri, xi, eta)
        if not np.all(det > 0):
            e = int(np.flatnonzero(~(det > 0))[0])
            raise ValueError(f"6-node element {e} has a non-positive Jacobian at integration point {q}")
        # grad_X N_a = J^-T dN_a/dxi
        inv11, inv12 = J[:, 1, 1] / det, -J[:, 0, 1] / det
        inv21, inv22 = -J[:, 1, 0] / det, J[:, 0, 0] / det
        G6[:, 13 * q:13 * q + 6] = np.outer(inv11, d[:, 0]) + np.outer(inv21, d[:, 1])
        G6[:, 13 * q + 6:13 * q + 12] = np.outer(inv12, d[:, 0]) + np.outer(inv22, d[:, 1])
        G6[:, 13 * q + 12] = det / 6.0
    G6[:, ROW - 1] = 1.0 / corner_heights(X, tri) ** 2
    return G6


# where a curved (isoparametric) element must keep a positive Jacobian: the corners, the
# midside nodes and the integration points
CHECK_POINTS = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.5, 0.0), (0.5, 0.5), (0.0, 0.5)) + GAUSS_POINTS


def inverted_elements(X, tri):
    """The elements whose isoparametric map has det J <= 0 at a corner, a midside node or an
    integration point (a midside node placed outside its edge's reach folds the element)."""
    bad = np.zeros(np.shape(tri)[0], dtype=bool)
    for xi, eta in CHECK_POINTS:
        bad |= ~(_jacobians(X, np.asarray(tri, dtype=np.int64), xi, eta)[2] > 0)
    return np.flatnonzero(bad)


def corner_heights(X, tri):
    """The smallest height 2 A / (longest edge) of each element's corner triangle."""
    p = X[np.asarray(tri)[:, :3]]
    e = p[:, [1, 2, 0]] - p
    a2 = e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0]
    return a2 / np.sqrt((e ** 2).sum(axis=2).max(axis=1))


def point_weights(G6):
    """(n_el, 3) the integration points' weights w_q (their reference areas)."""
    return G6[:, 12:ROW - 1:13]


def element_areas(G6):
    """Reference areas: the sum of the integration weights."""
    return point_weights(G6).sum(axis=1)


def hrz_mass(X, tri, rho, n_nodes, nodes=None):
    """HRZ lumped mass (Hinton, Rock & Zienkiewicz 1976) of T6 elements: the diagonal of the
    consistent mass, rho int N_a^2 dA (the degree-4 rule, isoparametric), scaled per element so
    that it sums to the element mass rho int dA.  A straight-sided element gets 3/57 of rho A at
    each corner and 16/57 at each midside node; the row-sum lumping would give the corners 0
    (int N_a dA = 0 for a corner function), which has no explicit dynamics.  rho: (n_el,); nodes
    (default tri): the nodes the element masses go to (a periodic mesh's merged nodes; the
    geometry is always that of tri's own nodes)."""
    tri = np.asarray(tri, dtype=np.int64)
    diag = np.zeros((tri.shape[0], 6))
    area = np.zeros(tri.shape[0])
    for (xi, eta), wq in zip(MASS_POINTS, MASS_WEIGHTS):
        det = _jacobians(X, tri, xi, eta)[2]
        w = 0.5 * wq * det
        diag += w[:, None] * shape_functions(xi, eta)[None, :] ** 2
        area += w
    m_el = diag * (np.asarray(rho) * area / diag.sum(axis=1))[:, None]
    m = np.zeros(n_nodes)
    np.add.at(m, (tri if nodes is None else np.asarray(nodes)).ravel(), m_el.ravel())
    return m


def point_positions(X, tri):
    """Reference positions of the integration points, (3 n_el, 2), point q of element e at row
    3 e + q (e.g. for an initial stress that varies with depth)."""
    N = np.array([shape_functions(*p) for p in GAUSS_POINTS])
    return np.einsum("qa,eai->eqi", N, X[np.asarray(tri)]).reshape(-1, 2)


def consistent_nodal_weights(X, tri, nodes=None):
    """int N_a dA per node (the consistent load of a unit body force): 0 at the corners and A/3 at
    the midside nodes of a straight element (the 3-point rule is exact for N_a); nodes as in
    hrz_mass."""
    tri = np.asarray(tri, dtype=np.int64)
    w = np.zeros((tri.shape[0], 6))
    for xi, eta in GAUSS_POINTS:
        w += (_jacobians(X, tri, xi, eta)[2] / 6.0)[:, None] * shape_functions(xi, eta)[None, :]
    out = np.zeros(X.shape[0])
    np.add.at(out, (tri if nodes is None else np.asarray(nodes)).ravel(), w.ravel())
    return out


def edge_weights():
    """int N dl / length of the three nodes (a, b, mid) of a straight T6 edge: 1/6, 1/6, 2/3
    (the consistent nodal load of a uniform traction)."""
    return np.array([1.0, 1.0, 4.0]) / 6.0


# --- compiled kernels ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def point_gradient(e, q, tri, G6, w):
    """sum_a w_a (x) grad_X N_a at integration point q of element e (w = u: F - I; w = v: F')."""
    o = 13 * q
    G11 = G12 = G21 = G22 = 0.0
    for a in range(6):
        i = tri[e, a]
        gx, gy = G6[e, o + a], G6[e, o + 6 + a]
        G11 += w[i, 0] * gx
        G12 += w[i, 0] * gy
        G21 += w[i, 1] * gx
        G22 += w[i, 1] * gy
    return G11, G12, G21, G22


@njit(cache=True, inline="always")
def point_deformation(e, q, tri, G6, u):
    """F = I + sum_a u_a (x) grad_X N_a at integration point q of element e."""
    G11, G12, G21, G22 = point_gradient(e, q, tri, G6, u)
    return 1.0 + G11, G12, G21, 1.0 + G22


@njit(cache=True, inline="always")
def element_update(e, tri, G6, u, v, f, kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, has_s0, dt,
                   rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv, Ed, S_out, store):
    """One T6 element: at each integration point q strain -> the law at point 3 e + q
    (kernels.point_stress) -> P = F S (+ bulk viscosity, kernels.piola_stress), the nodal forces
    -w_q P grad_X N_a added into f.  The checks of the P1 element (kernels.element_update) at
    each point: J > 0 and the critical step (kernels.step_too_long with the corner triangle's
    1/h^2 and the point's stab).  The growth at point k is driven by Ed[k], the nonlocal driving
    strain (continuum.nonlocal_strain over the integration points), when Ed has a row per point,
    else by the point's own strain.  Returns (bad_finite, bad_dt, viscous power, fracture energy,
    the law's released and surface energies)."""
    hinv2 = G6[e, ROW - 1]
    # the bulk viscosity's length: the node spacing, half the corner triangle's height
    L = 0.5 / math.sqrt(hinv2) if visc else 0.0
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    w_rel = 0.0
    w_surf = 0.0
    PA = PB = PC = (0.0, 0.0, 0.0, 0.0)          # w_q P at the three points
    for q in range(N_POINTS):
        k = N_POINTS * e + q
        wq = G6[e, 13 * q + 12]
        F11, F12, F21, F22 = point_deformation(e, q, tri, G6, u)
        E11, E22, G12 = kernels.green_lagrange(F11, F12, F21, F22)
        J = F11 * F22 - F12 * F21
        if not (J > 0.0):
            bad_finite = 1
            J = 1.0
        a = c2dt2 * hinv2
        if kind == kernels.GRANULAR:
            a *= stab[k]
        bad_dt += kernels.step_too_long(E11, E22, J, a)
        D11, D22, DG12 = E11, E22, G12
        if Ed.shape[0] > 0:
            D11, D22, DG12 = Ed[k, 0], Ed[k, 1], Ed[k, 2]
        S11, S22, S12, released, Sb11, Sb22, Sb12, wr, ws = kernels.point_stress(k, E11, E22, G12, D11, D22, DG12,
                                                                                 dt, kind, voigt, beta, gvoigt, bound,
                                                                                 params, cs, sn, w, closure, stab,
                                                                                 m0inv)
        w_rel += wq * wr
        w_surf += wq * ws
        Fd = (0.0, 0.0, 0.0, 0.0)
        if visc or released:
            Fd = point_gradient(e, q, tri, G6, v)
        if released:
            w_frac += wq * kernels.fracture_work((F11, F12, F21, F22), Fd, dt, Sb11, Sb22, Sb12, S11, S22, S12)
        S11, S22, S12 = kernels.stored_stress(k, S11, S22, S12, S0, has_s0, S_out, store)
        P11, P12, P21, P22, pv = kernels.piola_stress(F11, F12, F21, F22, S11, S22, S12, J, visc, Fd, rho, c, L,
                                                      b1, b2)
        p_visc += wq * pv
        Pw = (wq * P11, wq * P12, wq * P21, wq * P22)
        if q == 0:
            PA = Pw
        elif q == 1:
            PB = Pw
        else:
            PC = Pw
    # the nodal forces -sum_q w_q P_q grad N_a(q), added once per node
    for b in range(6):
        i = tri[e, b]
        gax, gay, gbx, gby = G6[e, b], G6[e, 6 + b], G6[e, 13 + b], G6[e, 19 + b]
        gcx, gcy = G6[e, 26 + b], G6[e, 32 + b]
        f[i, 0] -= PA[0] * gax + PA[1] * gay + PB[0] * gbx + PB[1] * gby + PC[0] * gcx + PC[1] * gcy
        f[i, 1] -= PA[2] * gax + PA[3] * gay + PB[2] * gbx + PB[3] * gby + PC[2] * gcx + PC[3] * gcy
    return bad_finite, min(bad_dt, 1), p_visc, w_frac, w_rel, w_surf


@njit(cache=True, parallel=True)
def element_stage_scatter(tri, G6, u, v, fT, kind, voigt, beta, gvoigt, bound, params, cs, sn,
                          w, S0, dt, rho, c, b1, b2, c2dt2, stab, m0inv, Ed, S_out, store, lo, hi):
    """The T6 element stage of the elements lo:hi with the P1 stage's arguments
    (kernels.element_stage_scatter; Ed the nonlocal driving strain per integration point, or
    empty): one contiguous chunk of them per thread, each adding into its own nodal array fT[t].
    Returns (status, viscous power, fracture energy released, law's released, surface energy)."""
    n = tri.shape[0]
    has_s0, visc, closure = kernels.stage_switches(N_POINTS * n, S0, b1, b2, kind, params)   # S0 per point
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    w_rel = 0.0
    w_surf = 0.0
    for t in prange(fT.shape[0]):
        f = fT[t]
        for e in range(lo + (t * (hi - lo)) // fT.shape[0], lo + ((t + 1) * (hi - lo)) // fT.shape[0]):
            bf, bd, pv, wf, wr, ws = element_update(e, tri, G6, u, v, f, kind, voigt, beta, gvoigt, bound, params, cs, sn,
                                            w, S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv,
                                            Ed, S_out, store)
            bad_finite += bf
            bad_dt += bd
            p_visc += pv
            w_frac += wf
            w_rel += wr
            w_surf += ws
    return kernels.stage_status(bad_finite, bad_dt), p_visc, w_frac, w_rel, w_surf


@njit(cache=True, parallel=True)
def point_strains(tri, G6, u, out):
    """The Green-Lagrange strain (E11, E22, 2 E12) of every integration point into out
    (3 n_el, 3), point q of element e at row 3 e + q (computed as in element_update, so that a
    point's own strain here is the one its update computes)."""
    for e in prange(tri.shape[0]):
        for q in range(N_POINTS):
            F11, F12, F21, F22 = point_deformation(e, q, tri, G6, u)
            out[N_POINTS * e + q, 0], out[N_POINTS * e + q, 1], out[N_POINTS * e + q, 2] = \
                kernels.green_lagrange(F11, F12, F21, F22)


@njit(cache=True, parallel=True)
def critical_length(tri, G6, u, kind, stab):
    """min over elements and points of h_e sigma_min(F_q) / sqrt(s_q): the T6 form of
    kernels.critical_length (h_e the corner triangle's smallest reference height, s_q = stab of
    the point for the granular law).  The current critical step is this times T6_FACTOR / c_max."""
    crit = np.inf
    for e in prange(tri.shape[0]):
        h = 1.0 / math.sqrt(G6[e, ROW - 1])
        for q in range(N_POINTS):
            F11, F12, F21, F22 = point_deformation(e, q, tri, G6, u)
            hm = 0.5 * (F11 * F11 + F21 * F21 + F12 * F12 + F22 * F22)
            J = F11 * F22 - F12 * F21
            sig = math.sqrt(max(hm - math.sqrt(max(hm * hm - J * J, 0.0)), 0.0))
            soft = 1.0
            if kind == kernels.GRANULAR:
                soft = stab[N_POINTS * e + q]
            crit = min(crit, h * sig / math.sqrt(soft))
    return crit


@njit(cache=True, parallel=True)
def strain_energy_total(tri, G6, u, S):
    """Stored energy sum_e sum_q w_q (S_q : E_q) / 2 (S per integration point, 3 n_el rows)."""
    total = 0.0
    for e in prange(tri.shape[0]):
        for q in range(N_POINTS):
            F11, F12, F21, F22 = point_deformation(e, q, tri, G6, u)
            E11, E22, G12 = kernels.green_lagrange(F11, F12, F21, F22)
            k = N_POINTS * e + q
            total += 0.5 * G6[e, 13 * q + 12] * (S[k, 0] * E11 + S[k, 1] * E22 + S[k, 2] * G12)
    return total
