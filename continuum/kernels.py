"""numba kernels of the explicit cycle (total Lagrangian constant-strain triangles, lumped mass,
central difference).  Plain functions over structure-of-arrays state; no Python objects inside.

One time step is the paper's cycle (Trent & Margolin 1994, "Constitutive Theory and Anisotropic
Damage": stress divergence -> velocity -> strain rate -> constitutive update), here

    node_stage_scatter   stress divergence: the nodal forces f^n (added up by the element
                    stage of the previous step), then
                    v^{n+1/2} = v^{n-1/2} + dt M^-1 f^n,   u^{n+1} = u^n + dt v^{n+1/2}
    fixups          the few boundary nodes: tractions, Lysmer-Kuhlemeyer dashpots, contact,
                    prescribed velocities (serial, small lists)
    element_stage_scatter   strain: F = I + grad_X u, Green-Lagrange E = (F^T F - I)/2;
                    constitutive update S(E) (elastic or the granular law), bulk viscosity,
                    first Piola-Kirchhoff P = F S, element nodal forces -A P grad_X N_a added
                    into the nodal force array of the element's chunk

Threads: the elements are cut into one contiguous chunk per thread, each chunk adding its
forces into its own nodal array fT[t] (race-free), summed by the node stage.  This replaced a
gather over a node -> element CSR (per-incidence forces fe written and read back: 108 more bytes
per element-cycle, 15.0 vs 12.0 ns at 1e6 elements on 2 threads).  The per-incidence form
(element_stage, nodal_forces) remains for the set-up evaluation and diagnostics.  Both forms
call element_update.

Memory traffic sets the cost at 1e6 elements, so an element's whole reference geometry is one
row of G (n_el, 4) = (dN0/dX, dN1/dX, dN0/dY, dN1/dY): dN2 = -(dN0 + dN1) (the gradients of a
partition of unity sum to zero), the area A = 1 / (2 det[grad N0, grad N1]) and the inverse
squared smallest height 1/h^2 = max_a |grad N_a|^2 follow from it (element_geometry): 44 bytes
per element with the int32 connectivity instead of 76 for tri, gx, gy, area, 1/h^2.  The
element loops carry no fast-math flags: numba passes a caller's flags on to the jitted
functions it calls (the law's), and its cache keeps whichever compilation came first, so a
flagged element loop made the law's arithmetic, and the post-crack fracture runs, depend on the
order in which a machine first ran things (tests/test_compile_flags.py; docs/fracture.md).
Contracting a*b + c into fused multiply-adds had saved 8 % of an elastic element-cycle and about
2 % of a cracking one (bench_fe, 1e4 elements, one thread, measured when it was removed).

Belytschko, Liu & Moran (2000), "Nonlinear Finite Elements for Continua and Structures",
Box 6.1 (explicit central difference) and section 4.9 (total Lagrangian); Abaqus/Explicit
bulk viscosity (linear b1, quadratic b2) for the shock terms.
"""
import math

import numpy as np
from numba import njit, prange

from constitutive import law

from . import nonlocal_strain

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
def packed_gradients(gx, gy):
    """G (n_el, 4) = (gx0, gx1, gy0, gy1), the one geometry array of the element loops."""
    n = gx.shape[0]
    G = np.empty((n, 4))
    for e in range(n):
        G[e, 0], G[e, 1], G[e, 2], G[e, 3] = gx[e, 0], gx[e, 1], gy[e, 0], gy[e, 1]
    return G


@njit(cache=True)
def element_gradients(e, G):
    """grad_X N_a of element e from its row of G: (gx0, gx1, gx2, gy0, gy1, gy2), with
    grad N2 = -(grad N0 + grad N1) (P1 shape functions sum to one)."""
    g0x, g1x, g0y, g1y = G[e, 0], G[e, 1], G[e, 2], G[e, 3]
    return g0x, g1x, -(g0x + g1x), g0y, g1y, -(g0y + g1y)


@njit(cache=True)
def element_geometry(g):
    """Reference area A and 1/h^2 (h the smallest height) of a P1 triangle from its gradients
    g = element_gradients(e, G): det[grad N0, grad N1] = 1 / (2 A) and |grad N_a| = 1 / (the
    height over the edge opposite a)."""
    g0x, g1x, g2x, g0y, g1y, g2y = g
    area = 0.5 / (g0x * g1y - g0y * g1x)
    hinv2 = max(g0x * g0x + g0y * g0y, g1x * g1x + g1y * g1y, g2x * g2x + g2y * g2y)
    return area, hinv2


@njit(cache=True)
def element_areas(G):
    """The reference areas of all elements as the element loops see them (element_geometry)."""
    n = G.shape[0]
    area = np.empty(n)
    for e in range(n):
        area[e] = element_geometry(element_gradients(e, G))[0]
    return area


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
def nodal_gradient(e, tri, g, w):
    """sum_a w_a (x) grad_X N_a of a nodal field w (displacement: F - I; velocity: F'), with
    g = element_gradients(e, G)."""
    g0x, g1x, g2x, g0y, g1y, g2y = g
    i0, i1, i2 = tri[e, 0], tri[e, 1], tri[e, 2]
    G11 = w[i0, 0] * g0x + w[i1, 0] * g1x + w[i2, 0] * g2x
    G12 = w[i0, 0] * g0y + w[i1, 0] * g1y + w[i2, 0] * g2y
    G21 = w[i0, 1] * g0x + w[i1, 1] * g1x + w[i2, 1] * g2x
    G22 = w[i0, 1] * g0y + w[i1, 1] * g1y + w[i2, 1] * g2y
    return G11, G12, G21, G22


@njit(cache=True)
def deformation_gradient(e, tri, g, u):
    """F = I + sum_a u_a (x) grad_X N_a (total Lagrangian, BLM section 4.9).  The one function
    for F: the previous step's F^n = F^{n+1} - dt F'(v^{n+1/2}) reuses it (fracture_work)."""
    G11, G12, G21, G22 = nodal_gradient(e, tri, g, u)
    return 1.0 + G11, G12, G21, 1.0 + G22


@njit(cache=True)
def green_lagrange(F11, F12, F21, F22):
    """E = (F^T F - I) / 2, returned as (E11, E22, G12 = 2 E12)."""
    E11 = 0.5 * (F11 * F11 + F21 * F21 - 1.0)
    E22 = 0.5 * (F12 * F12 + F22 * F22 - 1.0)
    G12 = F11 * F12 + F21 * F22
    return E11, E22, G12


@njit(cache=True)
def fracture_work(F, Fd, dt, Sb11, Sb22, Sb12, S11, S22, S12):
    """Energy (per reference area) released by this step's crack growth, consistent with the
    central-difference work: the forces do (S^n + S^{n+1})/2 : (E^{n+1} - E^n) over the step, the
    secant energy changes by (C^{n+1} E^{n+1} E^{n+1} - C^n E^n E^n)/2, the difference is
    E^n (C^n - C^{n+1}) E^{n+1} / 2 = E^n . (S_before - S_after) / 2 (C symmetric; with crack
    closure the same per bin while no bin changes sign within the step).  E^n is the strain of
    F^n = F^{n+1} - dt F' (F = deformation_gradient, F' its rate from v^{n+1/2}).  The law's own
    w_frac, E^{n+1} (C^n - C^{n+1}) E^{n+1} / 2, differs from it by O(dt)."""
    F11, F12, F21, F22 = F
    D11, D12, D21, D22 = Fd
    P11, P22, P12 = green_lagrange(F11 - dt * D11, F12 - dt * D12, F21 - dt * D21, F22 - dt * D22)
    return 0.5 * (P11 * (Sb11 - S11) + P22 * (Sb22 - S22) + P12 * (Sb12 - S12))


@njit(cache=True)
def bulk_viscosity_pressure(Fd, F11, F12, F21, F22, J, rho, c, L, b1, b2):
    """Artificial bulk-viscosity pressure q and the volumetric strain rate tr(D) = J'/J
    (Abaqus/Explicit: q = b1 rho c L (-tr D) + rho (b2 L tr D)^2 for tr D < 0, the linear
    term for any sign; q > 0 acts as a compressive pressure); Fd = F'."""
    Fd11, Fd12, Fd21, Fd22 = Fd
    # tr(F' F^-1) with F^-1 = adj(F) / J
    trD = (Fd11 * F22 - Fd12 * F21 - Fd21 * F12 + Fd22 * F11) / J
    q = -b1 * rho * c * L * trD
    if trD < 0.0:
        q += rho * (b2 * L * trD) ** 2
    return q, trD


@njit(cache=True, inline="always")
def step_too_long(E11, E22, J, a):
    """The per-step stability check of one strain point: with s = sigma_min(F)^2 the smaller
    root of s^2 - 2 hm s + J^2 = 0 (hm = tr(F^T F)/2 = E11 + E22 + 1), s < a (a = (c dt / h)^2
    scaled by the point's wave-modulus ratio) <=> hm < a or J^2 + a^2 < 2 a hm (no square root)."""
    hm = E11 + E22 + 1.0
    return 1 if hm < a or J * J + a * a < 2.0 * a * hm else 0


@njit(cache=True, inline="always")
def point_stress(k, E11, E22, G12, D11, D22, DG12, dt, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                 closure, stab, m0inv):
    """The constitutive update at law point k (a P1 element, or an integration point of a T6):
    S(E) elastic or the granular law (law.granular_stress, unrolled: most points take the
    one-product fast path, one Griffith bound evaluation; a point that may crack keeps its
    stress before growth Sb for the released energy and refreshes stab[k]; with the contact
    closure Sb - S is the bond springs' drop alone, law.stored_energy).  Returns
    (S11, S22, S12, released, Sb11, Sb22, Sb12, w_rel, w_surf): released whether its cracks grew,
    w_rel and w_surf the law's released and surface energies per reference area
    (law.grow_element_cracks).  (D11, D22, DG12) drives the growth (law.granular_stress_bins: the
    point's own strain, or the nonlocal one of continuum.nonlocal_strain)."""
    released = False
    Sb11 = Sb22 = Sb12 = 0.0
    wf = ws = 0.0
    if kind == ELASTIC:
        S11, S22, S12 = law.voigt_stress(voigt, 0, E11, E22, G12)
    elif law.needs_bins(k, D11, D22, DG12, gvoigt, params):
        may_grow = params[law.P_GRIFFITH] > 0.5 and law.griffith_bound(gvoigt, k, D11, D22, DG12) > 1.0
        contact = params[law.P_CLOSURE] > 1.5
        if may_grow:
            if closure and not contact:
                Sb11, Sb22, Sb12 = law.closure_stress(k, E11, E22, G12, beta, bound, params, cs, sn, w)
            else:
                Sb11, Sb22, Sb12 = law.voigt_stress(gvoigt, k, E11, E22, G12)
        S11, S22, S12, wf, ws = law.granular_stress_bins(k, E11, E22, G12, D11, D22, DG12, dt, beta, gvoigt, bound,
                                                         params, cs, sn, w)
        released = may_grow and wf != 0.0
        if may_grow:
            stab[k] = wave_modulus_ratio(gvoigt, k, closure, m0inv)
            if contact:
                # the contact closure's release is the bonds' own drop (law.stored_energy): Sb is
                # returned as S plus the bond springs' stress drop, so that Sb - S is that drop
                Sa11, Sa22, Sa12 = law.voigt_stress(gvoigt, k, E11, E22, G12)
                Sb11 += S11 - Sa11
                Sb22 += S22 - Sa22
                Sb12 += S12 - Sa12
    else:
        S11, S22, S12 = law.voigt_stress(gvoigt, k, E11, E22, G12)
    return S11, S22, S12, released, Sb11, Sb22, Sb12, wf, ws


@njit(cache=True, inline="always")
def stored_stress(k, S11, S22, S12, S0, has_s0, S_out, store):
    """S plus the initial stress S0[k] (has_s0), kept in S_out[k] when store: the stress of law
    point k the forces and the output use."""
    if has_s0:
        S11 += S0[k, 0]
        S22 += S0[k, 1]
        S12 += S0[k, 2]
    if store:
        S_out[k, 0] = S11
        S_out[k, 1] = S22
        S_out[k, 2] = S12
    return S11, S22, S12


@njit(cache=True, inline="always")
def piola_stress(F11, F12, F21, F22, S11, S22, S12, J, visc, Fd, rho, c, L, b1, b2):
    """First Piola-Kirchhoff stress P = F S, with the bulk-viscosity pressure q pulled back
    (P_visc = -q J F^-T = -q adj(F)^T) when visc; returns (P11, P12, P21, P22, viscous power per
    reference area -q tr(D) J)."""
    P11 = F11 * S11 + F12 * S12
    P12 = F11 * S12 + F12 * S22
    P21 = F21 * S11 + F22 * S12
    P22 = F21 * S12 + F22 * S22
    pv = 0.0
    if visc:
        q, trD = bulk_viscosity_pressure(Fd, F11, F12, F21, F22, J, rho, c, L, b1, b2)
        P11 -= q * F22
        P12 += q * F21
        P21 += q * F12
        P22 -= q * F11
        pv = -q * trD * J
    return P11, P12, P21, P22, pv


@njit(cache=True, inline="always")
def element_update(e, tri, G, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                   S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv, Ed, S_out, store):
    """One element's strain -> constitutive update -> nodal forces f_a = -A P grad_X N_a (P the
    first Piola-Kirchhoff stress).

    Also checks the element: finite and J > 0, and its current critical step: the smallest
    height shrinks at most by the smallest singular value of F, so dt c / h_ref > sigma_min(F)
    flags an unstable step (c^2 = c2dt2 / dt^2; for the granular law scaled by stab[e], the
    element's wave-modulus ratio, so that a cracked, softened element may distort; see
    `wave_modulus_ratio`; `step_too_long`).  The check reuses F and E (a few multiplies, no
    square root).  An element whose cracks grew refreshes stab[e] (`point_stress`).  The growth
    is driven by Ed[e], the nonlocal driving strain (continuum.nonlocal_strain), when Ed has a row per
    element, else by E.  Returns
    (f0x, f0y, f1x, f1y, f2x, f2y, bad_finite, bad_dt, viscous power, fracture energy released (the
    central-difference form, `fracture_work`), the law's released and surface energies)."""
    g = element_gradients(e, G)
    area, hinv2 = element_geometry(g)
    F11, F12, F21, F22 = deformation_gradient(e, tri, g, u)
    E11, E22, G12 = green_lagrange(F11, F12, F21, F22)
    J = F11 * F22 - F12 * F21
    bad_finite = 0
    if not (J > 0.0):
        bad_finite = 1
        J = 1.0
    a = c2dt2 * hinv2
    if kind == GRANULAR:
        a *= stab[e]
    bad_dt = step_too_long(E11, E22, J, a)
    wfrac = 0.0
    D11, D22, DG12 = E11, E22, G12
    if Ed.shape[0] > 0:
        D11, D22, DG12 = Ed[e, 0], Ed[e, 1], Ed[e, 2]
    S11, S22, S12, released, Sb11, Sb22, Sb12, wrel, wsurf = point_stress(e, E11, E22, G12, D11, D22, DG12, dt, kind,
                                                                          voigt, beta, gvoigt, bound, params, cs, sn,
                                                                          w, closure, stab, m0inv)
    # the velocity gradient only where it is needed (v is not read otherwise)
    Fd = (0.0, 0.0, 0.0, 0.0)
    if visc or released:
        Fd = nodal_gradient(e, tri, g, v)
    if released:
        wfrac = area * fracture_work((F11, F12, F21, F22), Fd, dt, Sb11, Sb22, Sb12, S11, S22, S12)
    S11, S22, S12 = stored_stress(e, S11, S22, S12, S0, has_s0, S_out, store)
    L = 1.0 / math.sqrt(hinv2) if visc else 0.0
    P11, P12, P21, P22, pv = piola_stress(F11, F12, F21, F22, S11, S22, S12, J, visc, Fd, rho, c, L, b1, b2)
    pv *= area
    g0x, g1x, g2x, g0y, g1y, g2y = g
    P11 *= area
    P12 *= area
    P21 *= area
    P22 *= area
    return (-(P11 * g0x + P12 * g0y), -(P21 * g0x + P22 * g0y),
            -(P11 * g1x + P12 * g1y), -(P21 * g1x + P22 * g1y),
            -(P11 * g2x + P12 * g2y), -(P21 * g2x + P22 * g2y),
            bad_finite, bad_dt, pv, wfrac, area * wrel, area * wsurf)


@njit(cache=True, parallel=True)
def element_stage(tri, G, u, v, fe, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
                  S0, dt, rho, c, b1, b2, c2dt2, stab, m0inv, Ed, S_out, store):
    """Strain -> constitutive update -> per-incidence element forces fe[3e + a] = -A P grad_X N_a,
    over all elements in parallel (nodal_forces gathers them).  The set-up evaluation and the
    diagnostics use this form; the time loop uses element_stage_scatter.
    Returns (status, viscous power, fracture energy released, law's released, surface energy)."""
    n = tri.shape[0]
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    w_rel = 0.0
    w_surf = 0.0
    has_s0, visc, closure = stage_switches(n, S0, b1, b2, kind, params)
    for e in prange(n):
        f0x, f0y, f1x, f1y, f2x, f2y, bf, bd, pv, wf, wr, ws = element_update(
            e, tri, G, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
            S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv, Ed, S_out, store)
        bad_finite += bf
        bad_dt += bd
        p_visc += pv
        w_frac += wf
        w_rel += wr
        w_surf += ws
        fe[3 * e, 0], fe[3 * e, 1] = f0x, f0y
        fe[3 * e + 1, 0], fe[3 * e + 1, 1] = f1x, f1y
        fe[3 * e + 2, 0], fe[3 * e + 2, 1] = f2x, f2y
    return stage_status(bad_finite, bad_dt), p_visc, w_frac, w_rel, w_surf


@njit(cache=True, parallel=True)
def element_stage_scatter(tri, G, u, v, fT, kind, voigt, beta, gvoigt, bound, params, cs, sn,
                          w, S0, dt, rho, c, b1, b2, c2dt2, stab, m0inv, Ed, S_out, store, lo, hi):
    """element_stage of the elements lo:hi (0, n_el: all of them) with the forces added straight
    into nodal arrays: those elements are cut into fT.shape[0] contiguous chunks, one per thread,
    each adding into its own nodal array fT[t] (no write conflicts; node_stage_scatter sums them).
    Against the gather form this saves the per-incidence array fe and the CSR read (48 + 48 + 12
    bytes per element-cycle).  A range lets a distributed run split the stage (the elements
    touching shared nodes first, then the rest while the halo exchange travels).

    With one chunk the loop still sits inside a (one-iteration) prange, so that numba compiles
    it as a parallel-region body: as a plain njit loop the same body (with the granular branch
    inlined) ran 10x slower (205 vs 19.5 ns per element, measured).
    Returns (status, viscous power, fracture energy released, law's released, surface energy)."""
    n = tri.shape[0]
    n_chunks = fT.shape[0]
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    w_rel = 0.0
    w_surf = 0.0
    has_s0, visc, closure = stage_switches(n, S0, b1, b2, kind, params)
    for t in prange(n_chunks):
        first = lo + (t * (hi - lo)) // n_chunks
        last = lo + ((t + 1) * (hi - lo)) // n_chunks
        bf, bd, pv, wf, wr, ws = scatter_loop((first, last), tri, G, u, v, fT[t], kind, voigt, beta, gvoigt,
                                              bound, params, cs, sn, w, S0, has_s0, dt, rho, c, b1, b2, visc,
                                              closure, c2dt2, stab, m0inv, Ed, S_out, store)
        bad_finite += bf
        bad_dt += bd
        p_visc += pv
        w_frac += wf
        w_rel += wr
        w_surf += ws
    return stage_status(bad_finite, bad_dt), p_visc, w_frac, w_rel, w_surf


@njit(cache=True, inline="always")
def scatter_loop(span, tri, G, u, v, f, kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, has_s0, dt,
                 rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv, Ed, S_out, store):
    """Elements span = (lo, hi) of element_stage_scatter, serially: element_update, forces added
    into f.  (One tuple for the range: CPython passes a call of more than 30 arguments as *args,
    which numba cannot inline.)"""
    lo, hi = span
    bad_finite = 0
    bad_dt = 0
    p_visc = 0.0
    w_frac = 0.0
    w_rel = 0.0
    w_surf = 0.0
    for e in range(lo, hi):
        f0x, f0y, f1x, f1y, f2x, f2y, bf, bd, pv, wf, wr, ws = element_update(
            e, tri, G, u, v, kind, voigt, beta, gvoigt, bound, params, cs, sn, w,
            S0, has_s0, dt, rho, c, b1, b2, visc, closure, c2dt2, stab, m0inv, Ed, S_out, store)
        bad_finite += bf
        bad_dt += bd
        p_visc += pv
        w_frac += wf
        w_rel += wr
        w_surf += ws
        i0, i1, i2 = tri[e, 0], tri[e, 1], tri[e, 2]
        f[i0, 0] += f0x
        f[i0, 1] += f0y
        f[i1, 0] += f1x
        f[i1, 1] += f1y
        f[i2, 0] += f2x
        f[i2, 1] += f2y
    return bad_finite, bad_dt, p_visc, w_frac, w_rel, w_surf


@njit(cache=True)
def stage_switches(n, S0, b1, b2, kind, params):
    """What an element stage must do besides the stress: add an initial stress, bulk viscosity,
    crack closure (the granular law's bin sum in every element)."""
    return S0.shape[0] == n, b1 > 0.0 or b2 > 0.0, kind == GRANULAR and params[law.P_CLOSURE] > 0.5


@njit(cache=True)
def stage_status(bad_finite, bad_dt):
    if bad_finite > 0:
        return NOT_FINITE
    if bad_dt > 0:
        return DT_UNSTABLE
    return OK


@njit(cache=True, parallel=True)
def node_stage_scatter(fT, minv, gravity, v, u, dt):
    """The node update from the chunks' nodal forces f = sum_t fT[t] (BLM Box 6.1: v += dt f / m,
    u += dt v), which are zeroed for the next step.  Serial for one chunk (no parallel region to
    start: it costs more than this loop on small meshes)."""
    gx_, gy_ = gravity[0], gravity[1]
    n_chunks = fT.shape[0]
    if n_chunks == 1:
        f = fT[0]
        for i in range(minv.shape[0]):
            node_update(i, f[i, 0], f[i, 1], minv, gx_, gy_, v, u, dt)
            f[i, 0] = 0.0
            f[i, 1] = 0.0
    else:
        for i in prange(minv.shape[0]):
            fx = fT[0, i, 0]
            fy = fT[0, i, 1]
            fT[0, i, 0] = 0.0
            fT[0, i, 1] = 0.0
            for t in range(1, n_chunks):
                fx += fT[t, i, 0]
                fy += fT[t, i, 1]
                fT[t, i, 0] = 0.0
                fT[t, i, 1] = 0.0
            node_update(i, fx, fy, minv, gx_, gy_, v, u, dt)


@njit(cache=True, inline="always")
def node_update(i, fx, fy, minv, gx_, gy_, v, u, dt):
    """Central difference at node i: v^{n+1/2} = v^{n-1/2} + dt (f / m + g), u^{n+1} = u^n + dt v^{n+1/2}."""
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
def acoustic_tensor(C11, C22, C33, C12, C13, C23, n1, n2):
    """Acoustic (Christoffel) tensor A_ik = C_ijkl n_j n_l of 2D Voigt moduli [S11, S22, S12] =
    C [E11, E22, 2 E12] for the unit direction n, as (A11, A22, A12); rho c^2 of the plane waves
    along n are its eigenvalues."""
    return (C11 * n1 * n1 + 2.0 * C13 * n1 * n2 + C33 * n2 * n2,
            C22 * n2 * n2 + 2.0 * C23 * n1 * n2 + C33 * n1 * n1,
            C13 * n1 * n1 + (C12 + C33) * n1 * n2 + C23 * n2 * n2)


@njit(cache=True)
def christoffel_impedance(C11, C22, C33, C12, C13, C23, n1, n2, rho):
    """Plane-wave impedance of an anisotropic medium for waves along the unit normal n: the
    2x2 matrix Z = sqrt(rho A(n)), A_ik = C_ijkl n_j n_l the acoustic (Christoffel) tensor,
    returned as (Z11, Z22, Z12).  A plane wave travelling along n with particle velocity v
    carries the traction -Z v (Z = rho c_qp p p + rho c_qs q q over its polarisations p, q), so a
    boundary dashpot of matrix Z absorbs it exactly at normal incidence (Lysmer-Kuhlemeyer in
    the isotropic case: rho c_p normal, rho c_s tangential).  Closed-form square root of a 2x2
    symmetric positive semi-definite matrix: sqrt(M) = (M + sqrt(det M) I) / sqrt(tr M + 2 sqrt(det M))."""
    A11, A22, A12 = acoustic_tensor(C11, C22, C33, C12, C13, C23, n1, n2)
    M11, M22, M12 = rho * A11, rho * A22, rho * A12
    sd = math.sqrt(max(M11 * M22 - M12 * M12, 0.0))
    t = math.sqrt(max(M11 + M22 + 2.0 * sd, 0.0))
    if t == 0.0:
        return 0.0, 0.0, 0.0
    return (M11 + sd) / t, (M22 + sd) / t, M12 / t


@njit(cache=True)
def dashpot_matrices(dp_loc, dp_n, dp_l, dp_row, moduli, rho, dp_mat):
    """Each dashpot node's 2x2 damping matrix (C11, C22, C12) from its edges: half of l Z per end
    node, Z = christoffel_impedance of the moduli row dp_row[k] of edge k (the current moduli of
    the element on the edge, so the impedance follows the damage)."""
    dp_mat[:] = 0.0
    for k in range(dp_loc.shape[0]):
        r = dp_row[k]
        z11, z22, z12 = christoffel_impedance(moduli[r, 0], moduli[r, 1], moduli[r, 2], moduli[r, 3],
                                              moduli[r, 4], moduli[r, 5], dp_n[k, 0], dp_n[k, 1], rho)
        h = 0.5 * dp_l[k]
        for j in range(2):
            a = dp_loc[k, j]
            dp_mat[a, 0] += h * z11
            dp_mat[a, 1] += h * z22
            dp_mat[a, 2] += h * z12


@njit(cache=True)
def apply_dashpots(dp_node, dp_mat, minv, v, u, v_old, dt):
    """Non-reflecting dashpots f = -C v (C the node's 2x2 matrix from dashpot_matrices), integrated
    at the half step, m (v - v_old)/dt = f_rest - C (v_old + v)/2, i.e. with R = dt C / (2 m)
    (I + R) v = v_pred - R v_old, which stays stable for any C >= 0.  Returns the energy they
    absorb, dt (v_mid . C v_mid)."""
    absorbed = 0.0
    for k in range(dp_node.shape[0]):
        i = dp_node[k]
        h = 0.5 * dt * minv[i]
        r11, r22, r12 = h * dp_mat[k, 0], h * dp_mat[k, 1], h * dp_mat[k, 2]
        ox, oy = v_old[i, 0], v_old[i, 1]
        bx = v[i, 0] - (r11 * ox + r12 * oy)
        by = v[i, 1] - (r12 * ox + r22 * oy)
        a11, a22 = 1.0 + r11, 1.0 + r22
        det = a11 * a22 - r12 * r12
        nx = (a22 * bx - r12 * by) / det
        ny = (a11 * by - r12 * bx) / det
        u[i, 0] += dt * (nx - v[i, 0])
        u[i, 1] += dt * (ny - v[i, 1])
        v[i, 0], v[i, 1] = nx, ny
        mx, my = 0.5 * (ox + nx), 0.5 * (oy + ny)
        absorbed += (dp_mat[k, 0] * mx * mx + 2.0 * dp_mat[k, 2] * mx * my + dp_mat[k, 1] * my * my) * dt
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
def save_boundary_velocities(v, vold, bc):
    """Keep v^{n-1/2} of the boundary nodes for the fix-ups' work and dashpot terms."""
    fix_nodes, vb_node, vb_dir, vb_old = bc[4], bc[16], bc[17], bc[19]
    for k in range(fix_nodes.shape[0]):
        i = fix_nodes[k]
        vold[i, 0] = v[i, 0]
        vold[i, 1] = v[i, 1]
    save_old_dir(vb_node, vb_dir, v, vb_old)


@njit(cache=True)
def boundary_fixups(t, dt, kind, voigt, gvoigt, rho, minv, mass, X, u, v, vold, bc, out):
    """The boundary fix-ups of one step after the node update (tractions, dashpots, contact,
    prescribed velocities, in this order), their energies added into out; shared by the element
    orders (the nodes and edge weights they act on were set up for the mesh's order)."""
    (tab_ptr, tab_t, tab_v, tabval, fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_edges, dp_mat,
     ct_a, ct_b, ct_n, ct_open, ct_force, vb_node, vb_dir, vb_tab, vb_old) = bc
    if tr_node.shape[0] > 0:
        eval_tables(tab_ptr, tab_t, tab_v, t, tabval)
        out[0] += apply_tractions(tr_node, tr_vec, tr_tab, tabval, minv, v, u, vold, dt)
    if dp_node.shape[0] > 0:
        # the impedance of the current moduli of each edge's element (damage grows in the loop)
        dp_loc, dp_n, dp_l, dp_row = dp_edges
        dashpot_matrices(dp_loc, dp_n, dp_l, dp_row, voigt if kind == ELASTIC else gvoigt, rho, dp_mat)
        out[3] += apply_dashpots(dp_node, dp_mat, minv, v, u, vold, dt)
    if ct_a.shape[0] > 0:
        out[4] += apply_contact(ct_a, ct_b, ct_n, ct_open, mass, X, v, u, vold, dt, ct_force)
    if vb_node.shape[0] > 0:
        eval_tables(tab_ptr, tab_t, tab_v, t + 0.5 * dt, tabval)
        out[0] += apply_velocity_bcs(vb_node, vb_dir, vb_tab, tabval, mass, v, u, vb_old, dt)


@njit(cache=True, parallel=True)
def element_strains(tri, G, u, out):
    """Every element's Green-Lagrange strain (E11, E22, 2 E12) into out (n_el, 3)."""
    for e in prange(tri.shape[0]):
        g = element_gradients(e, G)
        F11, F12, F21, F22 = deformation_gradient(e, tri, g, u)
        out[e, 0], out[e, 1], out[e, 2] = green_lagrange(F11, F12, F21, F22)


@njit(cache=True)
def own_strains(tri, G, u, out):
    """The law points' own strains at displacement u into out's first rows: `element_strains` for
    3-node triangles, kernels_t6.point_strains for 6-node ones."""
    if tri.shape[1] == 6:
        kernels_t6.point_strains(tri, G, u, out)
    else:
        element_strains(tri, G, u, out)


@njit(cache=True)
def driving_strains(tri, G, u, nl, gvoigt, Ed):
    """The nonlocal driving strain Ed of the law points at displacement u
    (continuum.nonlocal_strain.driving_strains of the points' `own_strains`)."""
    own_strains(tri, G, u, nl[6])
    nonlocal_strain.driving_strains(nl[6], nl, gvoigt, Ed)


@njit(cache=True)
def run_steps(n_steps, t0, dt, geo, state, mat, bc, out, lo, hi):
    """Run up to n_steps explicit cycles from time t0 in one compiled call; the element stage of
    each step runs on the elements lo:hi (0, n_el: the whole cycle; a distributed run's split
    step takes 0, n_boundary here and the other elements in a second call, Solver.advance_split).

    geo   = (tri, G, minv, mass, X, gravity, nl), nl the nonlocal driving strain's tuple (continuum.nonlocal_strain.build;
            nonlocal_strain.off() for a local law), G = packed_gradients(gx, gy) for 3-node triangles,
            kernels_t6.reference_geometry for 6-node ones (tri.shape[1] decides the element stage;
            the same types, so one compiled signature serves both orders)
    state = (u, v, fT, S_out, vold_nodes): fT (n_chunks, n_nodes, 2) the element chunks' nodal forces
    mat   = (kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, rho, c, b1, b2, c2dt2, stab, m0inv, Ed), Ed
            the nonlocal driving strain per element (empty: each element's own strain drives its growth)
    bc    = (tab_ptr, tab_t, tab_v, tabval, fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_edges, dp_mat,
             ct_a, ct_b, ct_n, ct_open, ct_force, vb_node, vb_dir, vb_tab, vb_old)
    out   = energies (7,): external work, viscous, fracture, boundary-absorbed, contact, the law's released
            and surface energy (accumulated; solver.ENERGY_KEYS)
    Returns (steps done, status of the last step)."""
    tri, G, minv, mass, X, gravity, nl = geo
    u, v, fT, S_out, vold = state
    kind, voigt, beta, gvoigt, bound, params, cs, sn, w, S0, rho, c, b1, b2, c2dt2, stab, m0inv, Ed = mat
    quadratic = tri.shape[1] == 6
    status = OK
    done = 0
    for s in range(n_steps):
        t = t0 + s * dt
        save_boundary_velocities(v, vold, bc)
        # 1) stress divergence -> 2) velocity (and displacement)
        node_stage_scatter(fT, minv, gravity, v, u, dt)
        boundary_fixups(t, dt, kind, voigt, gvoigt, rho, minv, mass, X, u, v, vold, bc, out)
        # 3) strain -> constitutive update (stress, damage) -> element forces for the next step
        if Ed.shape[0] > 0:
            driving_strains(tri, G, u, nl, gvoigt, Ed)
        if quadratic:
            status, pv, wf, wr, ws = kernels_t6.element_stage_scatter(tri, G, u, v, fT, kind, voigt, beta, gvoigt, bound,
                                                              params, cs, sn, w, S0, dt, rho, c, b1, b2, c2dt2,
                                                              stab, m0inv, Ed, S_out, s == n_steps - 1, lo, hi)
        else:
            status, pv, wf, wr, ws = element_stage_scatter(tri, G, u, v, fT, kind, voigt, beta, gvoigt, bound, params,
                                                   cs, sn, w, S0, dt, rho, c, b1, b2, c2dt2, stab, m0inv,
                                                   Ed, S_out, s == n_steps - 1, lo, hi)
        out[1] += pv * dt
        out[2] += wf
        out[5] += wr
        out[6] += ws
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
def critical_length(tri, G, u, h, kind, stab):
    """min_e h_e sigma_min(F_e) / sqrt(s_e): the current critical step times c_max / CST_FACTOR
    (h_e the reference smallest height, sigma_min(F) the most it can have shrunk, s_e = stab[e]
    the element's wave-modulus ratio for the granular law (`wave_modulus_ratio`), 1 for elastic).
    One parallel pass, for the solver's dt update at each callback (a NumPy form of the same
    cost 110 ms at 1e6 elements, a third of a 10-step call)."""
    crit = np.inf
    for e in prange(tri.shape[0]):
        F11, F12, F21, F22 = deformation_gradient(e, tri, element_gradients(e, G), u)
        hm = 0.5 * (F11 * F11 + F21 * F21 + F12 * F12 + F22 * F22)
        J = F11 * F22 - F12 * F21
        sig = math.sqrt(max(hm - math.sqrt(max(hm * hm - J * J, 0.0)), 0.0))
        soft = 1.0
        if kind == GRANULAR:
            soft = stab[e]
        crit = min(crit, h[e] * sig / math.sqrt(soft))
    return crit


@njit(cache=True)
def mandel_max_eigenvalue(C11, C22, C33, C12, C13, C23):
    """Largest eigenvalue of the Voigt moduli [S11, S22, S12] = C [E11, E22, 2 E12] in Mandel form
    (shear rows and columns scaled by sqrt 2), by the closed form of a symmetric 3x3 matrix
    (Smith 1961).  It bounds every plane-wave modulus: rho c^2 = v.A(n).v = sym(v n) : C : sym(v n)
    <= lambda_max |sym(v n)|^2 <= lambda_max for unit v, n."""
    r2 = math.sqrt(2.0)
    a11, a22, a33 = C11, C22, 2.0 * C33
    a12, a13, a23 = C12, r2 * C13, r2 * C23
    p1 = a12 * a12 + a13 * a13 + a23 * a23
    q = (a11 + a22 + a33) / 3.0
    d11, d22, d33 = a11 - q, a22 - q, a33 - q
    p2 = d11 * d11 + d22 * d22 + d33 * d33 + 2.0 * p1
    if p2 <= 1e-300 * (q * q + 1e-300):
        return q
    p = math.sqrt(p2 / 6.0)
    det = (d11 * (d22 * d33 - a23 * a23) - a12 * (a12 * d33 - a23 * a13) + a13 * (a12 * a23 - d22 * a13))
    r = 0.5 * det / (p * p * p)
    r = min(1.0, max(-1.0, r))
    return q + 2.0 * p * math.cos(math.acos(r) / 3.0)


@njit(cache=True)
def wave_modulus_ratio(gvoigt, e, closure, m0inv):
    """The time step's stiffness factor of a granular element, s_e = min(1, lambda_max(C_e) / M_0):
    an upper bound of M_e / M_0, with M_e the element's largest plane-wave modulus over all
    directions (`mandel_max_eigenvalue` bounds it) and M_0 the intact material's (damage only
    softens: C_e <= C_0, so M_e <= M_0).  The element's critical step is its intact one divided by
    sqrt(s_e).  With crack closure a closed crack carries its intact stiffness: s_e = 1."""
    if closure:
        return 1.0
    lam = mandel_max_eigenvalue(gvoigt[e, 0], gvoigt[e, 1], gvoigt[e, 2], gvoigt[e, 3], gvoigt[e, 4],
                                gvoigt[e, 5])
    return min(1.0, max(lam * m0inv, 1e-12))


@njit(cache=True, parallel=True)
def wave_modulus_ratios(gvoigt, closure, m0inv, stab):
    """wave_modulus_ratio of every element into stab (set-up, and after damage is set by hand)."""
    for e in prange(stab.shape[0]):
        stab[e] = wave_modulus_ratio(gvoigt, e, closure, m0inv)


@njit(cache=True, inline="always")
def interior_velocity(i, fT, minv, mass, v, gravity, dt):
    """v^n = v^{n-1/2} + dt/2 (f^n / m + g) of node i, f^n the element chunks' forces fT summed."""
    fx = 0.0
    fy = 0.0
    for t in range(fT.shape[0]):
        fx += fT[t, i, 0]
        fy += fT[t, i, 1]
    g = 1.0 if mass[i] > 0.0 else 0.0
    return (v[i, 0] + 0.5 * dt * (fx * minv[i] + g * gravity[0]),
            v[i, 1] + 0.5 * dt * (fy * minv[i] + g * gravity[1]))


@njit(cache=True, parallel=True)
def kinetic_energy_interior(fT, minv, mass, v, u, gravity, dt, fix_nodes):
    """Kinetic energy at the integer step with interior_velocity at every node, that part of it
    on fix_nodes alone (whose v^n the boundary fix-ups change: the caller replaces it), and the
    work of gravity sum m g.u; one pass."""
    ke = 0.0
    wg = 0.0
    for i in prange(v.shape[0]):
        vx, vy = interior_velocity(i, fT, minv, mass, v, gravity, dt)
        ke += 0.5 * mass[i] * (vx * vx + vy * vy)
        wg += mass[i] * (gravity[0] * u[i, 0] + gravity[1] * u[i, 1])
    ke_fix = 0.0
    for k in range(fix_nodes.shape[0]):
        i = fix_nodes[k]
        vx, vy = interior_velocity(i, fT, minv, mass, v, gravity, dt)
        ke_fix += 0.5 * mass[i] * (vx * vx + vy * vy)
    return ke, ke_fix, wg


@njit(cache=True, parallel=True)
def strain_energy_total(tri, G, u, S):
    """Stored energy sum_e A (S : E)/2 for a law linear in E at fixed damage (secant form; with an
    initial stress S0 this is the energy measured from the pre-stressed state, to first order)."""
    total = 0.0
    for e in prange(tri.shape[0]):
        g = element_gradients(e, G)
        area = element_geometry(g)[0]
        F11, F12, F21, F22 = deformation_gradient(e, tri, g, u)
        E11, E22, G12 = green_lagrange(F11, F12, F21, F22)
        total += 0.5 * area * (S[e, 0] * E11 + S[e, 1] * E22 + S[e, 2] * G12)
    return total


# the 6-node element stage that run_steps takes for tri with 6 columns (imported last: it uses this module)
from . import kernels_t6  # noqa: E402
