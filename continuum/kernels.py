"""numba kernels of the explicit cycle (total Lagrangian constant-strain triangles, lumped mass,
central difference).  Plain functions over structure-of-arrays state; no Python objects inside.

One time step is the paper's cycle (Trent & Margolin 1994, "Constitutive Theory and Anisotropic
Damage": stress divergence -> velocity -> strain rate -> constitutive update), here

    node_stage      stress divergence: gather the element force contributions of each node
                    (CSR node -> element incidences: race-free under prange), then
                    v^{n+1/2} = v^{n-1/2} + dt M^-1 f^n,   u^{n+1} = u^n + dt v^{n+1/2}
    fixups          the few boundary nodes: tractions, Lysmer-Kuhlemeyer dashpots, contact,
                    prescribed velocities (serial, small lists)
    element_stage   strain: F = I + grad_X u, Green-Lagrange E = (F^T F - I)/2;
                    constitutive update S(E) (elastic or the granular law), bulk viscosity,
                    first Piola-Kirchhoff P = F S, element nodal forces -A P grad_X N_a

On one thread element_stage_scatter / node_stage_scatter replace the gather: the element
forces go straight into the nodal array (less memory traffic).  Both share element_update.

Belytschko, Liu & Moran (2000), "Nonlinear Finite Elements for Continua and Structures",
Box 6.1 (explicit central difference) and section 4.9 (total Lagrangian); Abaqus/Explicit
bulk viscosity (linear b1, quadratic b2) for the shock terms.
"""
import math

import numpy as np
from numba import njit, prange

from constitutive import law

ELASTIC = 0
GRANULAR = 1

# status codes returned by run_steps
OK = 0
NOT_FINITE = 1       # NaN / inf strain or an inverted element (J <= 0)
DT_UNSTABLE = 2      # the time step exceeds the current critical step of some element


# --- set-up kernels ---------------------------------------------------------------------------

@njit(cache=True)
def reference_gradients(X, tri):
    """Reference shape-function gradients of P1 triangles: gx, gy (n_el, 3) and area (n_el,).

    grad N_a = (y_b - y_c, x_c - x_b) / (2 A) for the cyclic (a, b, c); A > 0 for
    counter-clockwise triangles (the caller orients them)."""
    n = tri.shape[0]
    gx = np.empty((n, 3))
    gy = np.empty((n, 3))
    area = np.empty(n)
    for e in range(n):
        x0, y0 = X[tri[e, 0], 0], X[tri[e, 0], 1]
        x1, y1 = X[tri[e, 1], 0], X[tri[e, 1], 1]
        x2, y2 = X[tri[e, 2], 0], X[tri[e, 2], 1]
        a2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        area[e] = 0.5 * a2
        gx[e, 0], gy[e, 0] = (y1 - y2) / a2, (x2 - x1) / a2
        gx[e, 1], gy[e, 1] = (y2 - y0) / a2, (x0 - x2) / a2
        gx[e, 2], gy[e, 2] = (y0 - y1) / a2, (x1 - x0) / a2
    return gx, gy, area


@njit(cache=True)
def smallest_heights(X, tri, area):
    """Each triangle's smallest height 2A / (longest edge): the CFL length of a P1 element."""
    n = tri.shape[0]
    h = np.empty(n)
    for e in range(n):
        lmax = 0.0
        for a in range(3):
            i, j = tri[e, a], tri[e, (a + 1) % 3]
            dx, dy = X[j, 0] - X[i, 0], X[j, 1] - X[i, 1]
            lmax = max(lmax, dx * dx + dy * dy)
        h[e] = 2.0 * area[e] / math.sqrt(lmax)
    return h


@njit(cache=True)
def node_incidence_csr(tri, n_nodes):
    """CSR of node -> (3 e + a) incidences, so each node gathers its element forces."""
    n = tri.shape[0]
    count = np.zeros(n_nodes + 1, dtype=np.int64)
    for e in range(n):
        for a in range(3):
            count[tri[e, a] + 1] += 1
    ptr = np.cumsum(count)
    fill = ptr[:-1].copy()
    idx = np.empty(3 * n, dtype=np.int32)
    for e in range(n):
        for a in range(3):
            i = tri[e, a]
            idx[fill[i]] = 3 * e + a
            fill[i] += 1
    return ptr, idx


@njit(cache=True)
def lumped_mass(tri, area, rho, n_nodes):
    """Row-sum lumped mass of P1 triangles: rho A / 3 to each vertex."""
    m = np.zeros(n_nodes)
    for e in range(tri.shape[0]):
        for a in range(3):
            m[tri[e, a]] += rho[e] * area[e] / 3.0
    return m


# --- the three stages ---------------------------------------------------------------------------

@njit(cache=True)
def nodal_gradient(e, tri, gx, gy, w):
    """sum_a w_a (x) grad_X N_a of a nodal field w (displacement: F - I; velocity: F')."""
    G11 = 0.0
    G12 = 0.0
    G21 = 0.0
    G22 = 0.0
    for a in range(3):
        i = tri[e, a]
        G11 += w[i, 0] * gx[e, a]
        G12 += w[i, 0] * gy[e, a]
        G21 += w[i, 1] * gx[e, a]
        G22 += w[i, 1] * gy[e, a]
    return G11, G12, G21, G22


@njit(cache=True)
def deformation_gradient(e, tri, gx, gy, u):
    """F = I + sum_a u_a (x) grad_X N_a (total Lagrangian, BLM section 4.9)."""
    G11, G12, G21, G22 = nodal_gradient(e, tri, gx, gy, u)
    return 1.0 + G11, G12, G21, 1.0 + G22


@njit(cache=True)
def previous_strain(e, tri, gx, gy, u, v, dt):
    """Green-Lagrange strain of the previous step: F^n = F^{n+1} - dt F'(v^{n+1/2})."""
    F11, F12, F21, F22 = deformation_gradient(e, tri, gx, gy, u)
    D11, D12, D21, D22 = nodal_gradient(e, tri, gx, gy, v)
    return green_lagrange(F11 - dt * D11, F12 - dt * D12, F21 - dt * D21, F22 - dt * D22)


@njit(cache=True)
def fracture_work(e, tri, gx, gy, u, v, dt, E11, E22, G12, Sb11, Sb22, Sb12, S11, S22, S12):
    """Energy released by this step's crack growth, consistent with the central-difference
    work: the forces do (S^n + S^{n+1})/2 : (E^{n+1} - E^n) over the step, the secant energy
    changes by (C^{n+1} E^{n+1} E^{n+1} - C^n E^n E^n)/2, the difference is
    E^n (C^n - C^{n+1}) E^{n+1} / 2 = E^n . (S_before - S_after) / 2 (C symmetric; with crack
    closure the same per bin while no bin changes sign within the step).  The law's own w_frac,
    E^{n+1} (C^n - C^{n+1}) E^{n+1} / 2, differs from it by O(dt)."""
    P11, P22, P12 = previous_strain(e, tri, gx, gy, u, v, dt)
    return 0.5 * (P11 * (Sb11 - S11) + P22 * (Sb22 - S22) + P12 * (Sb12 - S12))


@njit(cache=True)
def green_lagrange(F11, F12, F21, F22):
    """E = (F^T F - I) / 2, returned as (E11, E22, G12 = 2 E12)."""
    E11 = 0.5 * (F11 * F11 + F21 * F21 - 1.0)
    E22 = 0.5 * (F12 * F12 + F22 * F22 - 1.0)
    G12 = F11 * F12 + F21 * F22
    return E11, E22, G12


@njit(cache=True)
def bulk_viscosity_pressure(e, tri, gx, gy, v, F11, F12, F21, F22, J, rho, c, L, b1, b2):
    """Artificial bulk-viscosity pressure q and the volumetric strain rate tr(D) = J'/J
    (Abaqus/Explicit: q = b1 rho c L (-tr D) + rho (b2 L tr D)^2 for tr D < 0, the linear
    term for any sign; q > 0 acts as a compressive pressure)."""
    Fd11, Fd12, Fd21, Fd22 = nodal_gradient(e, tri, gx, gy, v)
    # tr(F' F^-1) with F^-1 = adj(F) / J
    trD = (Fd11 * F22 - Fd12 * F21 - Fd21 * F12 + Fd22 * F11) / J
    q = -b1 * rho * c * L * trD
    if trD < 0.0:
        q += rho * (b2 * L * trD) ** 2
    return q, trD


@njit(cache=True, inline="always")
def element_update(e, tri, gx, gy, area, hinv2, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                   S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, trace0, S_out, store):
    """One element's strain -> constitutive update -> A P (first Piola-Kirchhoff times area).

    Also checks the element: finite and J > 0, and its current critical step: the smallest
    height shrinks at most by the smallest singular value of F, so dt c / h_ref > sigma_min(F)
    flags an unstable step (c^2 = c2dt2 / dt^2; for the granular law scaled by the element's
    stiffness left, trace(C_e) / trace0 in Mandel form, so that a cracked, softened element may
    distort).  Returns (A P11, A P12, A P21, A P22, bad_finite, bad_dt, viscous power, fracture
    energy released)."""
    F11, F12, F21, F22 = deformation_gradient(e, tri, gx, gy, u)
    E11, E22, G12 = green_lagrange(F11, F12, F21, F22)
    J = F11 * F22 - F12 * F21
    bad_finite = 0
    if not (J > 0.0):
        bad_finite = 1
        J = 1.0
    # stability: with s = sigma_min(F)^2 the smaller root of s^2 - 2 hm s + J^2 = 0
    # (hm = tr(F^T F)/2), s >= a  <=>  hm >= a and J^2 + a^2 >= 2 a hm  (no square root)
    hm = E11 + E22 + 1.0
    a = c2dt2 * hinv2[e]
    if kind == GRANULAR:
        a *= (gvoigt[e, 0] + gvoigt[e, 1] + 2.0 * gvoigt[e, 2]) / trace0
    bad_dt = 0
    if hm < a or J * J + a * a < 2.0 * a * hm:
        bad_dt = 1
    wfrac = 0.0
    if kind == ELASTIC:
        S11, S22, S12 = law.voigt_stress(voigt, 0, E11, E22, G12)
    else:
        # an element that may crack keeps its stress before growth, for the released energy
        may_grow = params[law.P_GRIFFITH] > 0.5 and law.griffith_bound(gvoigt, e, E11, E22, G12) > 1.0
        Sb11 = Sb22 = Sb12 = 0.0
        if may_grow:
            if closure:
                Sb11, Sb22, Sb12 = law.closure_stress(e, E11, E22, G12, beta, bound, params, cs, sn, w)
            else:
                Sb11, Sb22, Sb12 = law.voigt_stress(gvoigt, e, E11, E22, G12)
        S11, S22, S12, wf = law.granular_stress(e, E11, E22, G12, dt, beta, gvoigt, bound, params, cs, sn, w)
        if may_grow and wf != 0.0:
            wfrac = area[e] * fracture_work(e, tri, gx, gy, u, v, dt, E11, E22, G12,
                                            Sb11, Sb22, Sb12, S11, S22, S12)
    if has_s0:
        S11 += S0[e, 0]
        S22 += S0[e, 1]
        S12 += S0[e, 2]
    if store:
        S_out[e, 0] = S11
        S_out[e, 1] = S22
        S_out[e, 2] = S12
    P11 = F11 * S11 + F12 * S12
    P12 = F11 * S12 + F12 * S22
    P21 = F21 * S11 + F22 * S12
    P22 = F21 * S12 + F22 * S22
    pv = 0.0
    if visc:
        L = 1.0 / math.sqrt(hinv2[e])
        q, trD = bulk_viscosity_pressure(e, tri, gx, gy, v, F11, F12, F21, F22, J, rho, c, L, b1, b2)
        # Cauchy -q I pulled back: P_visc = -q J F^-T = -q adj(F)^T
        P11 -= q * F22
        P12 += q * F21
        P21 += q * F12
        P22 -= q * F11
        pv = -q * trD * J * area[e]
    A = area[e]
    return A * P11, A * P12, A * P21, A * P22, bad_finite, bad_dt, pv, wfrac


@njit(cache=True, parallel=True)
def element_stage(tri, gx, gy, area, hinv2, u, v, fe, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                  S0, dt, rho, c, b1, b2, c2dt2, trace0, S_out, store):
    """Strain -> constitutive update -> element nodal forces fe[3e + a] = -A P grad_X N_a, over
    all elements in parallel (the nodes gather them: no write conflicts).
    Returns (status, viscous power, fracture energy released)."""
    n = tri.shape[0]
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    has_s0 = S0.shape[0] == n
    visc = b1 > 0.0 or b2 > 0.0
    closure = kind == GRANULAR and params[law.P_CLOSURE] > 0.5
    for e in prange(n):
        AP11, AP12, AP21, AP22, bf, bd, pv, wf = element_update(
            e, tri, gx, gy, area, hinv2, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
            S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, trace0, S_out, store)
        bad_finite += bf
        bad_dt += bd
        p_visc += pv
        w_frac += wf
        for a in range(3):
            fe[3 * e + a, 0] = -(AP11 * gx[e, a] + AP12 * gy[e, a])
            fe[3 * e + a, 1] = -(AP21 * gx[e, a] + AP22 * gy[e, a])
    return stage_status(bad_finite, bad_dt), p_visc, w_frac


@njit(cache=True, parallel=True)
def element_stage_scatter(tri, gx, gy, area, hinv2, u, v, f, kind, voigt, beta, gvoigt, bound, params, cs, sn,
                          w, S0, dt, rho, c, b1, b2, c2dt2, trace0, S_out, store):
    """The one-thread form of element_stage: the forces go straight into the nodal array f
    (no per-incidence array and no gather: about 20 % less time per element-cycle).

    The element loop is serial; it sits inside a one-iteration prange only so that numba
    compiles it as a parallel-region body: as a plain njit loop the same body (with the
    granular branch inlined) ran 10x slower (205 vs 19.5 ns per element, measured)."""
    n = tri.shape[0]
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    has_s0 = S0.shape[0] == n
    visc = b1 > 0.0 or b2 > 0.0
    closure = kind == GRANULAR and params[law.P_CLOSURE] > 0.5
    for _ in prange(1):
        for e in range(n):
            AP11, AP12, AP21, AP22, bf, bd, pv, wf = element_update(
                e, tri, gx, gy, area, hinv2, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, trace0, S_out, store)
            bad_finite += bf
            bad_dt += bd
            p_visc += pv
            w_frac += wf
            for a in range(3):
                i = tri[e, a]
                f[i, 0] -= AP11 * gx[e, a] + AP12 * gy[e, a]
                f[i, 1] -= AP21 * gx[e, a] + AP22 * gy[e, a]
    return stage_status(bad_finite, bad_dt), p_visc, w_frac


@njit(cache=True)
def stage_status(bad_finite, bad_dt):
    if bad_finite > 0:
        return NOT_FINITE
    if bad_dt > 0:
        return DT_UNSTABLE
    return OK


@njit(cache=True)
def node_stage_scatter(f, minv, gravity, v, u, dt):
    """The serial node update from scattered forces f (zeroed for the next step)."""
    gx_, gy_ = gravity[0], gravity[1]
    for i in range(minv.shape[0]):
        vx = v[i, 0] + dt * (f[i, 0] * minv[i] + gx_)
        vy = v[i, 1] + dt * (f[i, 1] * minv[i] + gy_)
        f[i, 0] = 0.0
        f[i, 1] = 0.0
        v[i, 0] = vx
        v[i, 1] = vy
        u[i, 0] += dt * vx
        u[i, 1] += dt * vy


@njit(cache=True, parallel=True)
def node_stage(ptr, idx, fe, minv, gravity, v, u, dt):
    """Stress divergence and the central-difference update of every node (BLM Box 6.1):
    f = sum of element contributions (+ m g), v += dt f / m, u += dt v."""
    n = minv.shape[0]
    gx_, gy_ = gravity[0], gravity[1]
    for i in prange(n):
        fx = 0.0
        fy = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            fx += fe[j, 0]
            fy += fe[j, 1]
        vx = v[i, 0] + dt * (fx * minv[i] + gx_)
        vy = v[i, 1] + dt * (fy * minv[i] + gy_)
        v[i, 0] = vx
        v[i, 1] = vy
        u[i, 0] += dt * vx
        u[i, 1] += dt * vy


# --- boundary fix-ups (small serial loops over boundary nodes) ----------------------------------

@njit(cache=True)
def table_value(tab_t, tab_v, k0, k1, t):
    """Piecewise-linear time function number k (rows k0:k1 of the stacked tables); constant
    beyond its ends; a repeated time is a jump (the later value holds after it)."""
    if t <= tab_t[k0]:
        return tab_v[k0]
    for k in range(k0 + 1, k1):
        if t < tab_t[k]:
            t0, t1 = tab_t[k - 1], tab_t[k]
            if t1 <= t0:
                return tab_v[k]
            return tab_v[k - 1] + (tab_v[k] - tab_v[k - 1]) * (t - t0) / (t1 - t0)
    return tab_v[k1 - 1]


@njit(cache=True)
def eval_tables(tab_ptr, tab_t, tab_v, t, out):
    for k in range(tab_ptr.shape[0] - 1):
        out[k] = table_value(tab_t, tab_v, tab_ptr[k], tab_ptr[k + 1], t)


@njit(cache=True)
def apply_tractions(tr_node, tr_vec, tr_tab, tabval_n, minv, v, u, v_old, dt):
    """Nodal traction loads f = g(t^n) f_ref (dead loads, reference configuration).
    Returns their work over the step, f . (v^{n-1/2} + v^{n+1/2})/2 dt."""
    work = 0.0
    for k in range(tr_node.shape[0]):
        i = tr_node[k]
        s = tabval_n[tr_tab[k]]
        for d in range(2):
            f = s * tr_vec[k, d]
            dv = dt * f * minv[i]
            v[i, d] += dv
            u[i, d] += dt * dv
            work += f * (v_old[i, d] + v[i, d]) * 0.5 * dt
    return work


@njit(cache=True)
def apply_dashpots(dp_node, dp_coef, minv, v, u, v_old, dt):
    """Lysmer-Kuhlemeyer dashpots f = -C v, C = rho c_p l (normal) and rho c_s l (tangential),
    integrated at the half step, v = v_old + dt (f_rest - C (v_old + v)/2) / m, which stays
    stable for any C.  Returns the energy they absorb."""
    absorbed = 0.0
    for k in range(dp_node.shape[0]):
        i = dp_node[k]
        for d in range(2):
            cc = dp_coef[k, d]
            if cc == 0.0:
                continue
            r = 0.5 * dt * cc * minv[i]
            vo = v_old[i, d]
            vp = v[i, d]
            vn = (vp - r * vo) / (1.0 + r)
            u[i, d] += dt * (vn - vp)
            v[i, d] = vn
            absorbed += cc * (0.5 * (vo + vn)) ** 2 * dt
    return absorbed


@njit(cache=True)
def apply_contact(ct_a, ct_b, ct_n, ct_open, mass, X, v, u, v_old, dt, ct_force):
    """Node-to-node, frictionless, unilateral contact of paired interface nodes (a on one body,
    b on the other, n from a to b): while closed (gap <= 0) and the bodies approach, both get
    the common normal velocity (momentum conserving, a kinematic constraint: BLM section 10.4);
    a pair whose normal impulse would pull (tension) is left free, so the bodies separate.
    ct_force[k] is the compressive normal force transmitted this step (>= 0).  Returns the
    energy the contact dissipates, minus the work of the contact forces on both nodes with the
    same mean-velocity rule as the other boundary terms: zero while a pair stays tied, the
    inelastic loss of the nodal collision at first touch."""
    lost = 0.0
    for k in range(ct_a.shape[0]):
        a, b = ct_a[k], ct_b[k]
        nx, ny = ct_n[k, 0], ct_n[k, 1]
        gap = ((X[b, 0] + u[b, 0]) - (X[a, 0] + u[a, 0])) * nx + ((X[b, 1] + u[b, 1]) - (X[a, 1] + u[a, 1])) * ny
        va = v[a, 0] * nx + v[a, 1] * ny
        vb = v[b, 0] * nx + v[b, 1] * ny
        ct_force[k] = 0.0
        if gap > 0.0 or vb >= va:
            ct_open[k] = 1 if gap > 0.0 else ct_open[k]
            continue
        ma, mb = mass[a], mass[b]
        vc = (ma * va + mb * vb) / (ma + mb)
        ct_open[k] = 0
        dva, dvb = vc - va, vc - vb
        v[a, 0] += dva * nx
        v[a, 1] += dva * ny
        v[b, 0] += dvb * nx
        v[b, 1] += dvb * ny
        u[a, 0] += dt * dva * nx
        u[a, 1] += dt * dva * ny
        u[b, 0] += dt * dvb * nx
        u[b, 1] += dt * dvb * ny
        ct_force[k] = mb * dvb / dt
        va_old = v_old[a, 0] * nx + v_old[a, 1] * ny
        vb_old = v_old[b, 0] * nx + v_old[b, 1] * ny
        lost -= 0.5 * (ma * dva * (va_old + vc) + mb * dvb * (vb_old + vc))
    return lost


@njit(cache=True)
def apply_velocity_bcs(vb_node, vb_dir, vb_tab, tabval_h, mass, v, u, v_old, dt):
    """Prescribed velocity components (fixed = 0): v^{n+1/2} set, u corrected; the reaction
    r = m (v_set - v_free) / dt does work r . (v^{n-1/2} + v^{n+1/2})/2 dt."""
    work = 0.0
    for k in range(vb_node.shape[0]):
        i = vb_node[k]
        d = vb_dir[k]
        vs = tabval_h[vb_tab[k]]
        vp = v[i, d]
        r = mass[i] * (vs - vp) / dt
        u[i, d] += dt * (vs - vp)
        v[i, d] = vs
        work += r * 0.5 * (v_old[k] + vs) * dt
    return work


@njit(cache=True)
def save_old_dir(nodes, dirs, v, out):
    for k in range(nodes.shape[0]):
        out[k] = v[nodes[k], dirs[k]]


# --- the time loop ----------------------------------------------------------------------------

@njit(cache=True)
def run_steps(n_steps, t0, dt, geo, state, mat, bc, out, scatter):
    """Run up to n_steps explicit cycles from time t0 in one compiled call.

    geo   = (tri, gx, gy, area, hinv2, ptr, idx, minv, mass, X, gravity)
    state = (u, v, fe, f, S_out, vold_nodes): fe the per-incidence forces (parallel, gather),
            f the nodal forces (scatter = True: the serial path on one thread)
    mat   = (kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, rho, c, b1, b2, c2dt2, trace0)
    bc    = (tab_ptr, tab_t, tab_v, tabval, fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_coef,
             ct_a, ct_b, ct_n, ct_open, ct_force, vb_node, vb_dir, vb_tab, vb_old)
    out   = energies (5,): external work, viscous, fracture, boundary-absorbed, contact (accumulated)
    Returns (steps done, status of the last step)."""
    tri, gx, gy, area, hinv2, ptr, idx, minv, mass, X, gravity = geo
    u, v, fe, f, S_out, vold = state
    kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, rho, c, b1, b2, c2dt2, trace0 = mat
    (tab_ptr, tab_t, tab_v, tabval, fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_coef,
     ct_a, ct_b, ct_n, ct_open, ct_force, vb_node, vb_dir, vb_tab, vb_old) = bc
    status = OK
    done = 0
    for s in range(n_steps):
        t = t0 + s * dt
        # keep v^{n-1/2} of the boundary nodes for the fix-ups' work and dashpot terms
        for k in range(fix_nodes.shape[0]):
            i = fix_nodes[k]
            vold[i, 0] = v[i, 0]
            vold[i, 1] = v[i, 1]
        save_old_dir(vb_node, vb_dir, v, vb_old)
        # 1) stress divergence -> 2) velocity (and displacement)
        if scatter:
            node_stage_scatter(f, minv, gravity, v, u, dt)
        else:
            node_stage(ptr, idx, fe, minv, gravity, v, u, dt)
        if tr_node.shape[0] > 0:
            eval_tables(tab_ptr, tab_t, tab_v, t, tabval)
            out[0] += apply_tractions(tr_node, tr_vec, tr_tab, tabval, minv, v, u, vold, dt)
        if dp_node.shape[0] > 0:
            out[3] += apply_dashpots(dp_node, dp_coef, minv, v, u, vold, dt)
        if ct_a.shape[0] > 0:
            out[4] += apply_contact(ct_a, ct_b, ct_n, ct_open, mass, X, v, u, vold, dt, ct_force)
        if vb_node.shape[0] > 0:
            eval_tables(tab_ptr, tab_t, tab_v, t + 0.5 * dt, tabval)
            out[0] += apply_velocity_bcs(vb_node, vb_dir, vb_tab, tabval, mass, v, u, vb_old, dt)
        # 3) strain -> constitutive update (stress, damage) -> element forces for the next step
        if scatter:
            status, pv, wf = element_stage_scatter(tri, gx, gy, area, hinv2, u, v, f, kind, voigt, beta, gvoigt,
                                                   bound, params, cs, sn, w, S0, dt, rho, c, b1, b2, c2dt2,
                                                   trace0, S_out, s == n_steps - 1)
        else:
            status, pv, wf = element_stage(tri, gx, gy, area, hinv2, u, v, fe, kind, voigt, beta, gvoigt, bound,
                                           params, cs, sn, w, S0, dt, rho, c, b1, b2, c2dt2, trace0, S_out,
                                           s == n_steps - 1)
        out[1] += pv * dt
        out[2] += wf
        done = s + 1
        if status != OK:
            break
    return done, status


@njit(cache=True, parallel=True)
def nodal_forces(ptr, idx, fe, f):
    """f_i = sum of element contributions (the stress divergence alone, for output/energy)."""
    for i in prange(ptr.shape[0] - 1):
        fx = 0.0
        fy = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            fx += fe[idx[k], 0]
            fy += fe[idx[k], 1]
        f[i, 0] = fx
        f[i, 1] = fy


@njit(cache=True, parallel=True)
def strain_energy_total(tri, gx, gy, area, u, S):
    """Stored energy sum_e A (S : E)/2 for a law linear in E at fixed damage (secant form; with an
    initial stress S0 this is the energy measured from the pre-stressed state, to first order)."""
    total = 0.0
    for e in prange(tri.shape[0]):
        F11, F12, F21, F22 = deformation_gradient(e, tri, gx, gy, u)
        E11, E22, G12 = green_lagrange(F11, F12, F21, F22)
        total += 0.5 * area[e] * (S[e, 0] * E11 + S[e, 1] * E22 + S[e, 2] * G12)
    return total
