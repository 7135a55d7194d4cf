"""Numba kernels of the bonded-disk DEM: the time loop and its stages.

Layout (structure of arrays, float64, C-contiguous; 2D per unit thickness, SI units):
    pos, vel, frc   (2, n)   centre position, velocity (half step), force
    rot, omg, trq   (n,)     rotation since bonding, angular velocity (half step), torque
    minv, iinv, rad (n,)     inverse mass, inverse moment of inertia, radius
    fixed           (n,)     int64: 0 free, 1 driven (prescribed velocity, no rotation)
    bidx            (2, nb)  int64 particle indices i < j of each cement bond
    bflt            (NB_ROWS, nb) per-bond floats, rows named B_* below
    nl_ptr, nl_j    CSR neighbour list (pairs i < j within r_i + r_j + skin), nl_b the
                    bond joining the pair or -1, nl_ut the contact's tangential spring
    prm             float parameters, rows named P_* below;  ctr int64 counters C_*

The step (`run_steps`) reads as the cycle of Cundall's TRUBAL / YADE:
    reset forces -> neighbour search (if any particle moved > skin/2) -> contacts ->
    bonds (+ Griffith) -> walls, gravity, damping -> integrate -> record.
Time integration is the explicit central-difference (leapfrog) scheme: velocities live at
half steps, positions at full steps.
"""
import math

import numpy as np
from numba import njit

from constitutive.bond import NO_TABLE
from constitutive.griffith import (bond_griffith_ratio, griffith_constants, griffith_force_coefficients,
                                   grow_crack_from_stiffness)

# --- per-bond rows of bflt ----------------------------------------------------------------
B_KN, B_KS, B_KB = 0, 1, 2          # stiffnesses of the model P_STIFFNESS (recomputed when beta changes)
B_D0 = 3                            # bonded (stress-free) centre distance
B_US = 4                            # accumulated shear displacement at the bond midpoint
B_ROT0 = 5                          # relative rotation rot_j - rot_i at bonding
B_ALPHA, B_BETA = 6, 7              # cement and crack half-widths over the smaller radius
B_GN = 8                            # Griffith coefficient: f = GN (max(Fn,0)^2 + Fs^2 / (2 (1 + nu_b)))
B_RI, B_RJ, B_DEFF = 9, 10, 11      # radii and the (delta_min floored) stiffness distance
NB_ROWS = 12
# (the bond loads are not stored: `bond_loads` computes them from the state for output; at 1e5
# disks the bond loop streams its rows from memory, and three stores a bond a step cost ~15 %)

# --- float parameters ---------------------------------------------------------------------
P_DT, P_TIME, P_GX, P_GY, P_DAMP = 0, 1, 2, 3, 4
P_KCN, P_KCT, P_MU = 5, 6, 7        # contact normal/tangential stiffness, friction
P_WALL, P_WALL_Y = 8, 9             # bottom wall on (> 0) and its height
P_SKIN, P_WIDTH = 10, 11            # Verlet skin; periodic width in x (<= 0: not periodic)
P_EB, P_NUB, P_T, P_VMAX, P_DBMAX = 12, 13, 14, 15, 16   # cement E, nu, surface energy, growth
P_GRIFFITH = 17                     # crack growth on (> 0)
P_T_OFF, P_VDX, P_VDY = 18, 19, 20  # driven particles: velocity (VDX, VDY) until T_OFF, then 0
P_REC_COMP = 21                     # recorded velocity component (0 x, 1 y)
P_STIFFNESS = 22                    # bond stiffness model code (constitutive.bond.STIFFNESS_*)
P_FRICTION = 23                     # not a parameter: the contacts' friction work so far (J/m, `contact_forces`)
NP = 24

# --- int64 counters -------------------------------------------------------------------------
C_STEP, C_REBUILDS, C_GROWTH, C_SEVERED, C_REC_EVERY, C_NREC = 0, 1, 2, 3, 4, 5
NC = 6

# --- status codes ----------------------------------------------------------------------------
OK, NL_OVERFLOW, NOT_FINITE = 0, 1, 2


@njit(cache=True)
def _min_image(dx, width):
    """The periodic image of dx nearest zero.  Positions are kept in [0, width) (`integrate`),
    so |dx| < width and one comparison replaces dx - width floor(dx / width + 1/2) (a division
    per bond and pair, measured as a tenth of a bond update)."""
    if width > 0.0:
        if dx > 0.5 * width:
            dx -= width
        elif dx < -0.5 * width:
            dx += width
    return dx


@njit(cache=True, inline="always")
def separation(pos, i, j, width):
    """Vector from centre i to centre j (minimum image across the periodic x sides)."""
    return _min_image(pos[0, j] - pos[0, i], width), pos[1, j] - pos[1, i]


@njit(cache=True, inline="always")
def joined_by_intact_bond(bflt, bnd):
    """True if neighbour-list bond index bnd (-1: none) is a bond whose crack has not severed it."""
    return bnd >= 0 and bflt[B_BETA, bnd] < bflt[B_ALPHA, bnd]


@njit(cache=True)
def reset_forces(frc, trq):
    """Stage 1: zero forces and torques."""
    frc[:, :] = 0.0
    trq[:] = 0.0


@njit(cache=True)
def needs_rebuild(pos, pos_ref, half_skin, width):
    """True if any particle moved more than half the skin since the last neighbour build."""
    h2 = half_skin * half_skin
    for i in range(pos.shape[1]):
        dx = _min_image(pos[0, i] - pos_ref[0, i], width)
        dy = pos[1, i] - pos_ref[1, i]
        if dx * dx + dy * dy > h2:
            return True
    return False


@njit(cache=True)
def _bond_of(i, j, lk_ptr, lk_j, lk_id):
    """Index of the bond joining i < j, or -1 (rows of the lookup are short)."""
    for q in range(lk_ptr[i], lk_ptr[i + 1]):
        if lk_j[q] == j:
            return lk_id[q]
    return -1


@njit(cache=True)
def rebuild_neighbours(pos, rad, pos_ref, nl_ptr, nl_j, nl_b, nl_ut, lk_ptr, lk_j, lk_id, skin, width):
    """Stage 2: cell-list neighbour search (cost linear in n), pairs i < j with gap < skin.

    Cells are at least 2 r_max + skin wide; periodic in x when width > 0.  Contact
    tangential springs are carried over from the old list.  Returns NL_OVERFLOW (list
    unchanged) when the capacity nl_j.size is too small.
    """
    n = pos.shape[1]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, rad[i])
    cs = 2.0 * rmax + skin
    ymin, ymax = pos[1].min(), pos[1].max()
    span = max(ymax - ymin, 0.0 if width > 0.0 else pos[0].max() - pos[0].min())
    while (span / cs) ** 2 > 16.0 * n + 64.0:   # sparse or scattered: fewer, larger cells
        cs *= 2.0
    if width > 0.0:
        xmin = 0.0
        ncx = int(width / cs)
        periodic = ncx >= 3
        if not periodic:
            ncx = 1
        csx = width / ncx
    else:
        xmin = pos[0].min()
        ncx = int((pos[0].max() - xmin) / cs) + 1
        periodic = False
        csx = cs
    ncy = int((ymax - ymin) / cs) + 1
    head = np.full(ncx * ncy, -1, np.int64)
    nxt = np.empty(n, np.int64)
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    for i in range(n):
        if width > 0.0:
            xi = pos[0, i] - width * math.floor(pos[0, i] / width)
        else:
            xi = pos[0, i]
        a = min(int((xi - xmin) / csx), ncx - 1)
        b = min(int((pos[1, i] - ymin) / cs), ncy - 1)
        cx[i] = a
        cy[i] = b
        nxt[i] = head[a + ncx * b]
        head[a + ncx * b] = i
    count = np.zeros(n + 1, np.int64)
    old_ptr = nl_ptr.copy()
    old_j = nl_j[:0].copy()
    old_ut = nl_ut[:0].copy()
    fill = count[:n].copy()
    for sweep in range(2):               # sweep 0 counts, sweep 1 fills
        if sweep == 1:
            total = 0
            for i in range(n):
                c = count[i]
                count[i] = total
                total += c
            count[n] = total
            if total > nl_j.shape[0]:
                return NL_OVERFLOW
            old_ptr = nl_ptr.copy()
            old_j = nl_j[:old_ptr[n]].copy()
            old_ut = nl_ut[:old_ptr[n]].copy()
            fill = count[:n].copy()
        for i in range(n):
            for ddy in range(-1, 2):
                b = cy[i] + ddy
                if b < 0 or b >= ncy:
                    continue
                for ddx in range(-1, 2):
                    if ncx == 1 and ddx != 0:
                        continue
                    a = cx[i] + ddx
                    if periodic:
                        a = (a + ncx) % ncx
                    elif a < 0 or a >= ncx:
                        continue
                    j = head[a + ncx * b]
                    while j >= 0:
                        if j > i:
                            dx, dy = separation(pos, i, j, width)
                            rc = rad[i] + rad[j] + skin
                            if dx * dx + dy * dy < rc * rc:
                                if sweep == 0:
                                    count[i] += 1
                                else:
                                    q = fill[i]
                                    fill[i] += 1
                                    nl_j[q] = j
                                    nl_b[q] = _bond_of(i, j, lk_ptr, lk_j, lk_id)
                                    ut = 0.0
                                    for r in range(old_ptr[i], old_ptr[i + 1]):
                                        if old_j[r] == j:
                                            ut = old_ut[r]
                                            break
                                    nl_ut[q] = ut
                        j = nxt[j]
    nl_ptr[:] = count
    pos_ref[:, :] = pos
    return OK


@njit(cache=True)
def contact_forces(pos, vel, omg, rad, frc, trq, bflt, nl_ptr, nl_j, nl_b, nl_ut, kcn, kct, mu, dt, width):
    """Stage 3: linear normal spring + tangential spring with Coulomb friction (history
    kept in nl_ut), no cohesion.  A pair joined by an intact bond interacts only through it.
    Returns the step's friction work: each sliding contact's Coulomb force times its slip, the
    spring's stretch cut back to the limit (a first-order quadrature, the force after the slip)."""
    n = pos.shape[1]
    friction = 0.0
    for i in range(n):
        for q in range(nl_ptr[i], nl_ptr[i + 1]):
            j = nl_j[q]
            bnd = nl_b[q]
            if joined_by_intact_bond(bflt, bnd):
                continue
            dx, dy = separation(pos, i, j, width)
            rs = rad[i] + rad[j]
            d2 = dx * dx + dy * dy
            if d2 >= rs * rs:
                nl_ut[q] = 0.0
                continue
            d = math.sqrt(d2)
            nx, ny = dx / d, dy / d
            tx, ty = -ny, nx
            fn = kcn * (rs - d)
            vt = ((vel[0, j] - vel[0, i]) * tx + (vel[1, j] - vel[1, i]) * ty
                  - omg[i] * rad[i] - omg[j] * rad[j])
            ut = nl_ut[q] + vt * dt
            ft = kct * ut
            fmax = mu * fn
            if abs(ft) > fmax:           # sliding: the spring is reset to the Coulomb limit
                ft = math.copysign(fmax, ft)
                friction += ft * (ut - ft / kct)
                ut = ft / kct
            nl_ut[q] = ut
            fx = -fn * nx + ft * tx
            fy = -fn * ny + ft * ty
            frc[0, i] += fx
            frc[1, i] += fy
            frc[0, j] -= fx
            frc[1, j] -= fy
            trq[i] += rad[i] * ft
            trq[j] += rad[j] * ft
    return friction


@njit(cache=True)
def store_bond_stiffness(bflt, b, kn, ks, kb, E, nu, T):
    """Keep bond b's stiffnesses at its current beta and its Griffith coefficient GN (the shear
    one is GN / (2 (1 + nu)), constitutive.griffith.griffith_force_coefficients)."""
    bflt[B_KN, b], bflt[B_KS, b], bflt[B_KB, b] = kn, ks, kb
    bflt[B_GN, b] = griffith_force_coefficients(bflt[B_ALPHA, b], bflt[B_BETA, b],
                                                min(bflt[B_RI, b], bflt[B_RJ, b]), E, nu, T)[0]


@njit(cache=True)
def bond_forces(pos, vel, rot, omg, frc, trq, bidx, bflt, prm, ctr):
    """Stage 4: cement bonds in total form (F_n = k_n u_n, F_s = k_s u_s, M = k_b dtheta),
    acting at the bond midpoint (lever arm d/2), with Griffith crack growth (Eq. 2).

    u_s accumulates the relative tangential velocity at the midpoint over the step.  The
    cheap test f > 1 uses precomputed coefficients; only then the shared
    constitutive.griffith code confirms and grows the crack by subcycling, with the same
    stiffness model (prm[P_STIFFNESS]) as the forces.
    """
    dt, width = prm[P_DT], prm[P_WIDTH]
    griffith = prm[P_GRIFFITH] > 0.0
    shear_factor = griffith_constants(1.0, prm[P_EB], prm[P_NUB], prm[P_T])[1]   # GS / GN of the coefficients
    for b in range(bidx.shape[1]):
        alpha, beta = bflt[B_ALPHA, b], bflt[B_BETA, b]
        if beta >= alpha:                # severed: the pair is left to contact
            continue
        i, j = bidx[0, b], bidx[1, b]
        dx, dy = separation(pos, i, j, width)
        d = math.sqrt(dx * dx + dy * dy)
        inv_d = 1.0 / d
        nx, ny = dx * inv_d, dy * inv_d
        tx, ty = -ny, nx
        un = d - bflt[B_D0, b]
        vt = ((vel[0, j] - vel[0, i]) * tx + (vel[1, j] - vel[1, i]) * ty
              - (omg[i] + omg[j]) * 0.5 * d)
        us = bflt[B_US, b] + vt * dt
        bflt[B_US, b] = us
        kn, ks = bflt[B_KN, b], bflt[B_KS, b]
        fn = kn * un
        fs = ks * us
        if griffith:
            fp = max(fn, 0.0)
            if bflt[B_GN, b] * (fp * fp + shear_factor * fs * fs) > 1.0 and \
                    bond_griffith_ratio(un, us, kn, ks, alpha, beta, min(bflt[B_RI, b], bflt[B_RJ, b]), prm[P_EB],
                                        prm[P_NUB], prm[P_T]) > 1.0:
                # from the cached stiffnesses, which come back at the new crack
                beta_new, nsub, kn2, ks2, kb2, _ = grow_crack_from_stiffness(
                    beta, kn, ks, bflt[B_KB, b], alpha, un, us, dt, bflt[B_RI, b], bflt[B_RJ, b], bflt[B_DEFF, b],
                    prm[P_EB], prm[P_NUB], prm[P_T], prm[P_VMAX], prm[P_DBMAX], prm[P_STIFFNESS], math.nan,
                    math.nan, math.nan, NO_TABLE, 0.0, 0.0, 0.0, 0.0)
                if nsub > 0:
                    bflt[B_BETA, b] = beta_new
                    store_bond_stiffness(bflt, b, kn2, ks2, kb2, prm[P_EB], prm[P_NUB], prm[P_T])
                    ctr[C_GROWTH] += 1
                    kn, ks = kn2, ks2
                    fn = kn * un
                    fs = ks * us
                    if beta_new >= alpha:
                        ctr[C_SEVERED] += 1
                        continue
        m = bflt[B_KB, b] * (rot[j] - rot[i] - bflt[B_ROT0, b])
        fx = fn * nx + fs * tx
        fy = fn * ny + fs * ty
        frc[0, i] += fx
        frc[1, i] += fy
        frc[0, j] -= fx
        frc[1, j] -= fy
        ts = 0.5 * d * fs
        trq[i] += ts + m
        trq[j] += ts - m


@njit(cache=True)
def wall_and_body_forces(pos, vel, omg, rad, minv, frc, trq, wall_ut, prm):
    """Stage 5: bottom wall contact (same linear spring-friction law), gravity."""
    gx, gy = prm[P_GX], prm[P_GY]
    wall = prm[P_WALL] > 0.0
    if not wall and gx == 0.0 and gy == 0.0:
        return
    yw, kcn, kct, mu, dt = prm[P_WALL_Y], prm[P_KCN], prm[P_KCT], prm[P_MU], prm[P_DT]
    for i in range(pos.shape[1]):
        m = 1.0 / minv[i]
        frc[0, i] += m * gx
        frc[1, i] += m * gy
        if wall:
            ov = yw - (pos[1, i] - rad[i])
            if ov > 0.0:
                fn = kcn * ov
                ut = wall_ut[i] + (vel[0, i] + omg[i] * rad[i]) * dt   # contact point slip
                ft = -kct * ut
                if abs(ft) > mu * fn:
                    ft = math.copysign(mu * fn, ft)
                    ut = -ft / kct
                wall_ut[i] = ut
                frc[1, i] += fn
                frc[0, i] += ft
                trq[i] += rad[i] * ft
            else:
                wall_ut[i] = 0.0


@njit(cache=True)
def integrate(pos, vel, rot, omg, frc, trq, minv, iinv, fixed, prm):
    """Stage 6: central-difference update with Cundall's local damping
    (F_i - damp |F_i| sign(v_i), per component, Cundall 1987), periodic wrap in x.
    Driven particles move at the prescribed velocity until T_OFF, then are held at rest.
    Returns False if a non-finite value appeared."""
    dt, damp, width, t = prm[P_DT], prm[P_DAMP], prm[P_WIDTH], prm[P_TIME]
    vdx, vdy = (prm[P_VDX], prm[P_VDY]) if t < prm[P_T_OFF] else (0.0, 0.0)
    check = 0.0
    for i in range(pos.shape[1]):
        if fixed[i] == 1:
            vel[0, i], vel[1, i], omg[i] = vdx, vdy, 0.0
        else:
            fx, fy, tq = frc[0, i], frc[1, i], trq[i]
            if damp > 0.0:
                fx -= damp * abs(fx) * math.copysign(1.0, vel[0, i]) if vel[0, i] != 0.0 else 0.0
                fy -= damp * abs(fy) * math.copysign(1.0, vel[1, i]) if vel[1, i] != 0.0 else 0.0
                tq -= damp * abs(tq) * math.copysign(1.0, omg[i]) if omg[i] != 0.0 else 0.0
            vel[0, i] += fx * minv[i] * dt
            vel[1, i] += fy * minv[i] * dt
            omg[i] += tq * iinv[i] * dt
        pos[0, i] += vel[0, i] * dt
        pos[1, i] += vel[1, i] * dt
        rot[i] += omg[i] * dt
        if width > 0.0:                # back into [0, width): a particle moves far less than a width a step
            if pos[0, i] >= width:
                pos[0, i] -= width
            elif pos[0, i] < 0.0:
                pos[0, i] += width
        check += vel[0, i] + vel[1, i] + omg[i]
    prm[P_TIME] = t + dt
    return math.isfinite(check)


@njit(cache=True)
def record_slabs(vel, slab, slab_w, rec, comp, k):
    """Stage 7: slab-mean velocity component (vertical for p, horizontal for s) into rec[k]."""
    for i in range(vel.shape[1]):
        s = slab[i]
        if s >= 0:
            rec[k, s] += vel[comp, i] * slab_w[s]


@njit(cache=True)
def run_steps(n_steps, pos, vel, rot, omg, frc, trq, minv, iinv, rad, fixed, wall_ut,
              bidx, bflt, nl_ptr, nl_j, nl_b, nl_ut, pos_ref, lk_ptr, lk_j, lk_id,
              prm, ctr, slab, slab_w, rec):
    """Run n_steps of the DEM cycle compiled; returns (status, steps_done)."""
    half_skin = 0.5 * prm[P_SKIN]
    comp = int(prm[P_REC_COMP])
    for s in range(n_steps):
        reset_forces(frc, trq)
        if needs_rebuild(pos, pos_ref, half_skin, prm[P_WIDTH]):
            if rebuild_neighbours(pos, rad, pos_ref, nl_ptr, nl_j, nl_b, nl_ut, lk_ptr, lk_j, lk_id,
                                  prm[P_SKIN], prm[P_WIDTH]) != OK:
                return NL_OVERFLOW, s
            ctr[C_REBUILDS] += 1
        prm[P_FRICTION] += contact_forces(pos, vel, omg, rad, frc, trq, bflt, nl_ptr, nl_j, nl_b, nl_ut,
                                          prm[P_KCN], prm[P_KCT], prm[P_MU], prm[P_DT], prm[P_WIDTH])
        bond_forces(pos, vel, rot, omg, frc, trq, bidx, bflt, prm, ctr)
        wall_and_body_forces(pos, vel, omg, rad, minv, frc, trq, wall_ut, prm)
        if not integrate(pos, vel, rot, omg, frc, trq, minv, iinv, fixed, prm):
            return NOT_FINITE, s
        ctr[C_STEP] += 1
        ev = ctr[C_REC_EVERY]
        if ev > 0 and ctr[C_STEP] % ev == 0 and ctr[C_NREC] < rec.shape[0]:
            record_slabs(vel, slab, slab_w, rec, comp, ctr[C_NREC])
            ctr[C_NREC] += 1
    return OK, n_steps


# --- diagnostics (called from Python between runs) --------------------------------------------

@njit(cache=True)
def _gershgorin_add(row, dofs, g, sinv, k):
    """Add k g g^T (mass-scaled) to the Gershgorin row sums of the dofs it touches."""
    tot = 0.0
    for a in range(dofs.shape[0]):
        tot += abs(g[a]) * sinv[a]
    for a in range(dofs.shape[0]):
        row[dofs[a]] += k * abs(g[a]) * sinv[a] * tot


@njit(cache=True)
def max_eigenvalue_bound(pos, rad, minv, iinv, fixed, bidx, bflt, nl_ptr, nl_j, nl_b, kcn, kct, width):
    """Gershgorin bound on the largest eigenvalue of M^-1/2 K M^-1/2 over the dofs
    (x, y, rot) of every particle, K the stiffness of intact bonds (normal, shear at the
    midpoint, bending) and of touching unbonded pairs (normal, tangential at the radii).
    Central differences are stable for dt < 2 / sqrt(lambda_max) >= 2 / sqrt(bound)."""
    n = pos.shape[1]
    row = np.zeros(3 * n)
    dofs = np.empty(6, np.int64)
    g = np.empty(6)
    sinv = np.empty(6)
    for b in range(bidx.shape[1]):
        if bflt[B_BETA, b] >= bflt[B_ALPHA, b]:
            continue
        i, j = bidx[0, b], bidx[1, b]
        dx, dy = separation(pos, i, j, width)
        d = math.sqrt(dx * dx + dy * dy)
        nx, ny = dx / d, dy / d
        _pair_rows(row, dofs, g, sinv, i, j, nx, ny, 0.5 * d, 0.5 * d, minv, iinv, fixed,
                   bflt[B_KN, b], bflt[B_KS, b], bflt[B_KB, b])
    for i in range(n):
        for q in range(nl_ptr[i], nl_ptr[i + 1]):
            j = nl_j[q]
            bnd = nl_b[q]
            if joined_by_intact_bond(bflt, bnd):
                continue
            dx, dy = separation(pos, i, j, width)
            d = math.sqrt(dx * dx + dy * dy)
            if d >= rad[i] + rad[j]:
                continue
            _pair_rows(row, dofs, g, sinv, i, j, dx / d, dy / d, rad[i], rad[j], minv, iinv, fixed,
                       kcn, kct, 0.0)
    return row.max()


@njit(cache=True)
def _pair_rows(row, dofs, g, sinv, i, j, nx, ny, li, lj, minv, iinv, fixed, kn, ks, kb):
    tx, ty = -ny, nx
    for a in range(2):
        p = i if a == 0 else j
        dofs[3 * a], dofs[3 * a + 1], dofs[3 * a + 2] = 3 * p, 3 * p + 1, 3 * p + 2
        free = 0.0 if fixed[p] == 1 else 1.0      # driven particles are not dofs
        sinv[3 * a] = math.sqrt(minv[p]) * free
        sinv[3 * a + 1] = sinv[3 * a]
        sinv[3 * a + 2] = math.sqrt(iinv[p]) * free
    # normal: u_n = (x_j - x_i) . n
    g[0], g[1], g[2], g[3], g[4], g[5] = -nx, -ny, 0.0, nx, ny, 0.0
    _gershgorin_add(row, dofs, g, sinv, kn)
    # shear at the lever arms: u_s = (x_j - x_i) . t - li rot_i - lj rot_j
    g[0], g[1], g[2], g[3], g[4], g[5] = -tx, -ty, -li, tx, ty, -lj
    _gershgorin_add(row, dofs, g, sinv, ks)
    # bending: rot_j - rot_i
    g[0], g[1], g[2], g[3], g[4], g[5] = 0.0, 0.0, -1.0, 0.0, 0.0, 1.0
    _gershgorin_add(row, dofs, g, sinv, kb)


@njit(cache=True)
def bond_loads(pos, rot, bidx, bflt, width, fn, fs, m):
    """Each bond's normal force k_n u_n, shear force k_s u_s and moment k_b dtheta at the current
    state (zero for a severed bond), into fn, fs, m (for output)."""
    for b in range(bidx.shape[1]):
        if bflt[B_BETA, b] >= bflt[B_ALPHA, b]:
            fn[b] = fs[b] = m[b] = 0.0
            continue
        i, j = bidx[0, b], bidx[1, b]
        dx, dy = separation(pos, i, j, width)
        fn[b] = bflt[B_KN, b] * (math.sqrt(dx * dx + dy * dy) - bflt[B_D0, b])
        fs[b] = bflt[B_KS, b] * bflt[B_US, b]
        m[b] = bflt[B_KB, b] * (rot[j] - rot[i] - bflt[B_ROT0, b])


@njit(cache=True)
def bond_energy(pos, vel, rot, omg, bidx, bflt, dt, width):
    """Elastic energy of the intact bonds at the current positions:
    1/2 (k_n u_n^2 + k_s u_s^2 + k_b dtheta^2), u_s including the increment of the last
    position update (the stored u_s is that of the last force evaluation)."""
    e = 0.0
    for b in range(bidx.shape[1]):
        if bflt[B_BETA, b] >= bflt[B_ALPHA, b]:
            continue
        i, j = bidx[0, b], bidx[1, b]
        dx, dy = separation(pos, i, j, width)
        d = math.sqrt(dx * dx + dy * dy)
        un = d - bflt[B_D0, b]
        vt = ((vel[0, j] - vel[0, i]) * (-dy / d) + (vel[1, j] - vel[1, i]) * (dx / d)
              - (omg[i] + omg[j]) * 0.5 * d)
        us = bflt[B_US, b] + vt * dt
        th = rot[j] - rot[i] - bflt[B_ROT0, b]
        e += 0.5 * (bflt[B_KN, b] * un * un + bflt[B_KS, b] * us * us + bflt[B_KB, b] * th * th)
    return e


@njit(cache=True)
def contact_energy(pos, rad, bflt, nl_ptr, nl_j, nl_b, nl_ut, kcn, kct, width):
    """Elastic energy stored in the contacts' normal and tangential springs."""
    e = 0.0
    for i in range(pos.shape[1]):
        for q in range(nl_ptr[i], nl_ptr[i + 1]):
            j = nl_j[q]
            bnd = nl_b[q]
            if joined_by_intact_bond(bflt, bnd):
                continue
            dx, dy = separation(pos, i, j, width)
            ov = rad[i] + rad[j] - math.sqrt(dx * dx + dy * dy)
            if ov > 0.0:
                e += 0.5 * kcn * ov * ov + 0.5 * kct * nl_ut[q] ** 2
    return e
