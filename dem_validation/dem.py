"""The bonded-disk DEM in Python: state arrays, bond creation, time step control, runs.

The compiled cycle is `kernels.run_steps`; this module owns the arrays (structure of
arrays), validates input, picks the stable time step, and drives the kernel in chunks
(for progress, checks and output).

    dem = DEM(pos, rad, material, width=W)          # disks, periodic in x if W > 0
    dem.add_bonds(i, j, beta)                        # cement bonds, stress-free now
    dem.set_time_step()                              # safety x the stability bound
    dem.run(1000)
"""
import json
import math
import os
import tempfile

import numpy as np

from constitutive.bond import STIFFNESS_MODELS, pair_stiffnesses_array
from constitutive.griffith import griffith_force_coefficients

from . import kernels as K
from .errors import DEMInputError, TimeStepError, UnstableRunError
from .materials import Material


def disk_mass(rad, rho):
    """Mass per unit thickness of a disk, rho pi R^2 (kg/m)."""
    return rho * math.pi * rad * rad


def stiffness_distance(rad_i, rad_j, d, delta_min):
    """Centre distance used in the stiffness integrals: the actual one, or the one giving
    delta = delta_min for touching/near-touching pairs (Eq. 1 diverges at delta = 0)."""
    rmin = np.minimum(rad_i, rad_j)
    return np.maximum(d, rad_i + rad_j + 2.0 * delta_min * rmin)


class DEM:
    """State and driver of one DEM assembly (2D disks per unit thickness, SI units)."""

    def __init__(self, pos, rad, material: Material = Material(), width=0.0, rho=None):
        pos = np.ascontiguousarray(np.asarray(pos, dtype=np.float64))
        rad = np.ascontiguousarray(np.asarray(rad, dtype=np.float64))
        if pos.ndim != 2 or pos.shape[0] != 2 or rad.shape != (pos.shape[1],):
            raise DEMInputError(f"DEM: pos must have shape (2, n) and rad (n,), got {pos.shape} and {rad.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(rad > 0)):
            raise DEMInputError("DEM: positions must be finite and radii > 0")
        if material.stiffness not in STIFFNESS_MODELS:
            raise DEMInputError(f"DEM: material stiffness must be one of {sorted(STIFFNESS_MODELS)}, "
                                f"got {material.stiffness!r}")
        n = rad.size
        self.material = material
        self.width = float(width)
        self.pos = pos.copy()
        self.rad = rad
        self.vel = np.zeros((2, n))
        self.rot = np.zeros(n)
        self.omg = np.zeros(n)
        self.frc = np.zeros((2, n))
        self.trq = np.zeros(n)
        m = disk_mass(rad, material.rho_grain if rho is None else rho)
        self.mass = m
        self.minv = 1.0 / m
        self.iinv = 1.0 / (0.5 * m * rad * rad)
        self.fixed = np.zeros(n, np.int64)
        self.wall_ut = np.zeros(n)
        self.prm = np.zeros(K.NP)
        self.ctr = np.zeros(K.NC, np.int64)
        p = self.prm
        p[K.P_KCN] = material.contact_kn
        p[K.P_KCT] = material.contact_kn * material.contact_kt_ratio
        p[K.P_MU] = material.friction
        p[K.P_SKIN] = 0.3 * float(np.mean(rad))
        p[K.P_WIDTH] = self.width
        p[K.P_EB], p[K.P_NUB], p[K.P_T] = material.E_b, material.nu_b, material.T
        p[K.P_VMAX], p[K.P_DBMAX] = material.v_max, material.dbeta_max
        p[K.P_GRIFFITH] = 1.0
        p[K.P_STIFFNESS] = STIFFNESS_MODELS[material.stiffness]
        p[K.P_T_OFF] = -1.0
        self.set_bonds(np.zeros((2, 0), np.int64), np.zeros((K.NB_ROWS, 0)))
        self.nl_ptr = np.zeros(n + 1, np.int64)
        cap = 8 * n + 16
        self.nl_j = np.zeros(cap, np.int64)
        self.nl_b = np.zeros(cap, np.int64)
        self.nl_ut = np.zeros(cap)
        self.invalidate_neighbours()
        self.stop_recording()
        # where run() writes the state if it goes unstable (None: a new file in the temp directory)
        self.state_path = None

    # --- bonds --------------------------------------------------------------------------
    @property
    def n(self):
        return self.rad.size

    @property
    def n_bonds(self):
        return self.bidx.shape[1]

    def set_bonds(self, bidx, bflt):
        self.bidx = np.ascontiguousarray(bidx, dtype=np.int64)
        self.bflt = np.ascontiguousarray(bflt, dtype=np.float64)
        order = np.lexsort((self.bidx[1], self.bidx[0]))
        ii, jj = self.bidx[0][order], self.bidx[1][order]
        self.lk_ptr = np.ascontiguousarray(np.searchsorted(ii, np.arange(self.n + 1)), dtype=np.int64)
        self.lk_j = np.ascontiguousarray(jj)
        self.lk_id = np.ascontiguousarray(order, dtype=np.int64)
        if hasattr(self, "pos_ref"):
            self.invalidate_neighbours()

    def pair_vectors(self, i, j, pos=None):
        """Branch vectors x_j - x_i (minimum image in x) and their lengths, at the current
        positions or at the given ones pos (2, n)."""
        pos = self.pos if pos is None else pos
        dx = pos[0, j] - pos[0, i]
        if self.width > 0:
            dx -= self.width * np.floor(dx / self.width + 0.5)
        dy = pos[1, j] - pos[1, i]
        return dx, dy, np.hypot(dx, dy)

    def add_bonds(self, i, j, beta=0.0, alpha=None):
        """Cement the pairs (i, j), stress-free in the current configuration.

        Stiffnesses from constitutive.bond.model_stiffnesses with the material's stiffness model
        (alpha, beta relative to the smaller radius; the stiffness distance floored at delta_min,
        `stiffness_distance`)."""
        i, j = np.asarray(i, np.int64), np.asarray(j, np.int64)
        if i.shape != j.shape or np.any(i == j) or np.any((i < 0) | (j < 0) | (i >= self.n) | (j >= self.n)):
            raise DEMInputError("DEM.add_bonds: i, j must be equal-length arrays of distinct particle indices")
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        alpha = self.material.alpha if alpha is None else alpha
        nb = lo.size
        bflt = np.zeros((K.NB_ROWS, nb))
        _, _, d = self.pair_vectors(lo, hi)
        bflt[K.B_D0] = d
        bflt[K.B_ROT0] = self.rot[hi] - self.rot[lo]
        bflt[K.B_ALPHA] = alpha
        bflt[K.B_BETA] = beta
        bflt[K.B_RI], bflt[K.B_RJ] = self.rad[lo], self.rad[hi]
        bflt[K.B_DEFF] = stiffness_distance(self.rad[lo], self.rad[hi], d, self.material.delta_min)
        self.set_bonds(np.concatenate([self.bidx, np.stack([lo, hi])], axis=1),
                       np.concatenate([self.bflt, bflt], axis=1))
        self.set_beta(self.bflt[K.B_BETA])

    def set_beta(self, beta):
        """Prescribe the crack half-width of every bond (and recompute its stiffnesses)."""
        f = self.bflt
        f[K.B_BETA] = np.clip(np.broadcast_to(np.asarray(beta, dtype=np.float64), (self.n_bonds,)), 0.0, f[K.B_ALPHA])
        kn, ks, kb = pair_stiffnesses_array(f[K.B_ALPHA], f[K.B_BETA], f[K.B_RI], f[K.B_RJ], f[K.B_DEFF],
                                            self.material.E_b, self.material.nu_b, self.material.stiffness)
        f[K.B_KN], f[K.B_KS], f[K.B_KB] = kn, ks, kb
        m = self.material
        for b in range(self.n_bonds):
            f[K.B_GN, b] = griffith_force_coefficients(
                f[K.B_ALPHA, b], f[K.B_BETA, b], min(f[K.B_RI, b], f[K.B_RJ, b]), m.E_b, m.nu_b, m.T)[0]

    def bond_loads(self):
        """(normal force, shear force, moment) arrays of the bonds at the current state (N, N, N m
        per m of thickness; zero for severed bonds)."""
        out = [np.zeros(self.n_bonds) for _ in range(3)]
        K.bond_loads(self.pos, self.rot, self.bidx, self.bflt, self.width, *out)
        return tuple(out)

    def contact_loads(self):
        """The grain contacts acting now, as the last force evaluation left their tangential
        springs: (i, j, fx, fy), the pairs (i < j) whose disks overlap and are not joined by an
        intact bond, and the force each contact puts on disk i (N per m of thickness;
        kernels.contact_forces' normal spring k_n overlap and tangential k_t u_t, capped at the
        Coulomb limit of the current overlap)."""
        self.refresh_neighbours()
        nq = int(self.nl_ptr[-1])
        i = np.repeat(np.arange(self.n), np.diff(self.nl_ptr[:self.n + 1]))
        j, b = self.nl_j[:nq], self.nl_b[:nq]
        bonded = np.zeros(nq, bool)
        bonded[b >= 0] = self.intact[b[b >= 0]]
        dx, dy, d = self.pair_vectors(i, j)
        overlap = self.rad[i] + self.rad[j] - d
        on = (overlap > 0.0) & ~bonded
        nx, ny = dx[on] / d[on], dy[on] / d[on]
        fn = self.prm[K.P_KCN] * overlap[on]
        cap = self.prm[K.P_MU] * fn
        ft = np.clip(self.prm[K.P_KCT] * self.nl_ut[:nq][on], -cap, cap)
        return i[on], j[on], -fn * nx - ft * ny, -fn * ny + ft * nx

    def bond_angles(self):
        """Bond orientations theta in (-pi/2, pi/2], from the horizontal."""
        dx, dy, _ = self.pair_vectors(self.bidx[0], self.bidx[1])
        t = np.arctan2(dy, dx)
        t = np.where(t > 0.5 * np.pi, t - np.pi, t)
        return np.where(t <= -0.5 * np.pi, t + np.pi, t)

    # --- time step ----------------------------------------------------------------------
    def invalidate_neighbours(self):
        self.pos_ref = np.full((2, self.n), 1e300)

    def refresh_neighbours(self):
        while True:
            st = K.rebuild_neighbours(self.pos, self.rad, self.pos_ref, self.nl_ptr, self.nl_j, self.nl_b,
                                      self.nl_ut, self.lk_ptr, self.lk_j, self.lk_id, self.prm[K.P_SKIN],
                                      self.width)
            if st == K.OK:
                return
            self._grow_neighbour_list()

    def _grow_neighbour_list(self):
        cap = 2 * self.nl_j.size
        for name in ("nl_j", "nl_b", "nl_ut"):
            old = getattr(self, name)
            new = np.zeros(cap, old.dtype)
            new[:old.size] = old
            setattr(self, name, new)

    def critical_time_step(self):
        """Stability bound of central differences, 2 / sqrt(lambda_max), lambda_max bounded
        by Gershgorin over the current bonds and contacts (kernels.max_eigenvalue_bound)."""
        self.refresh_neighbours()
        lam = K.max_eigenvalue_bound(self.pos, self.rad, self.minv, self.iinv, self.fixed, self.bidx,
                                     self.bflt, self.nl_ptr, self.nl_j, self.nl_b, self.prm[K.P_KCN],
                                     self.prm[K.P_KCT], self.width)
        return math.inf if lam <= 0 else 2.0 / math.sqrt(lam)

    def set_time_step(self, dt=None, safety=0.8):
        """Set dt (default safety x the bound); a dt above the bound is refused."""
        crit = self.critical_time_step()
        if dt is None:
            if not math.isfinite(crit):
                raise TimeStepError("DEM.set_time_step: no stiffness to bound the time step; give dt")
            dt = safety * crit
        dt = float(dt)
        if not dt > 0.0:
            raise TimeStepError(f"DEM.set_time_step: dt must be > 0, got {dt!r}")
        if dt > crit:
            raise TimeStepError(f"DEM.set_time_step: dt = {dt:.4g} s exceeds the stability bound "
                                f"{crit:.4g} s (2/sqrt(lambda_max), Gershgorin over bonds and contacts)")
        self.prm[K.P_DT] = dt
        return dt

    @property
    def dt(self):
        return self.prm[K.P_DT]

    @property
    def time(self):
        return self.prm[K.P_TIME]

    # --- boundary conditions --------------------------------------------------------------
    def set_gravity(self, gy=-9.81, gx=0.0):
        self.prm[K.P_GX], self.prm[K.P_GY] = gx, gy

    def set_damping(self, local_damping):
        self.prm[K.P_DAMP] = local_damping

    def set_wall(self, on, y=0.0):
        self.prm[K.P_WALL], self.prm[K.P_WALL_Y] = (1.0 if on else 0.0), y

    def set_griffith(self, on):
        self.prm[K.P_GRIFFITH] = 1.0 if on else 0.0

    def drive(self, mask, velocity, t_off):
        """Particles in mask move at `velocity` (vx, vy) until time t_off, then rest."""
        self.fixed[:] = 0
        self.fixed[np.asarray(mask, bool)] = 1
        self.prm[K.P_VDX], self.prm[K.P_VDY] = velocity
        self.prm[K.P_T_OFF] = t_off

    def record(self, slab, n_slabs, n_samples, every=1, component=1):
        """Record the mean velocity component per slab (slab[i] = -1: not recorded)."""
        self.slab = np.ascontiguousarray(slab, dtype=np.int64)
        cnt = np.bincount(self.slab[self.slab >= 0], minlength=n_slabs).astype(np.float64)
        self.slab_w = np.where(cnt > 0, 1.0 / np.maximum(cnt, 1), 0.0)
        self.rec = np.zeros((n_samples, n_slabs))
        self.ctr[K.C_REC_EVERY], self.ctr[K.C_NREC] = every, 0
        self.prm[K.P_REC_COMP] = component
        self._rec_t0 = (self.ctr[K.C_STEP], self.time)

    def stop_recording(self):
        self.slab = np.full(self.n, -1, np.int64)
        self.slab_w = np.zeros(1)
        self.rec = np.zeros((0, 1))
        self.ctr[K.C_REC_EVERY] = 0

    def recorded(self):
        """(t, signals): sample times and the recorded slab signals so far."""
        k = int(self.ctr[K.C_NREC])
        every = int(self.ctr[K.C_REC_EVERY])
        step0, t0 = self._rec_t0
        first = (step0 // every + 1) * every - step0         # steps until the first sample
        t = t0 + self.dt * (first + every * np.arange(k))
        return t, self.rec[:k]

    # --- running --------------------------------------------------------------------------
    def run(self, n_steps):
        """Run n_steps compiled; grows the neighbour list if needed; stops cleanly on NaN."""
        if not self.dt > 0:
            raise TimeStepError("DEM.run: no time step set (call set_time_step)")
        left = int(n_steps)
        while left > 0:
            st, done = K.run_steps(left, self.pos, self.vel, self.rot, self.omg, self.frc, self.trq, self.minv,
                                   self.iinv, self.rad, self.fixed, self.wall_ut, self.bidx, self.bflt,
                                   self.nl_ptr, self.nl_j, self.nl_b, self.nl_ut, self.pos_ref, self.lk_ptr,
                                   self.lk_j, self.lk_id, self.prm, self.ctr, self.slab, self.slab_w, self.rec)
            left -= done
            if st == K.NL_OVERFLOW:
                self._grow_neighbour_list()
            elif st == K.NOT_FINITE:
                where = self._keep_unstable_state()
                raise UnstableRunError(f"DEM.run: non-finite velocity at step {int(self.ctr[K.C_STEP])} "
                                       f"(t = {self.time:.4g} s, dt = {self.dt:.4g} s); {where}")

    def save_state(self, path, info=None):
        """Write the particle and bond state as npz in the sample format (pos, rad, width, bonds,
        settings, info: `Sample.load` reads it) plus vel, rot, omg, beta, intact and the bond
        table bflt.  Written to a temporary name and renamed: never half-written."""
        info = {"step": int(self.ctr[K.C_STEP]), "time": float(self.time), "dt": float(self.dt),
                **(info or {})}
        part = f"{path}.part"
        with open(part, "wb") as fh:
            np.savez(fh, pos=self.pos, rad=self.rad, width=self.width, bonds=self.bidx,
                     settings=json.dumps({"n": self.n, "source": "DEM.save_state"}), info=json.dumps(info),
                     vel=self.vel, rot=self.rot, omg=self.omg, beta=self.beta, intact=self.intact,
                     bflt=self.bflt)
        os.replace(part, path)
        return path

    def _keep_unstable_state(self):
        """Save the state at the stop (to state_path, or a new temp file); the message part."""
        bad = ~(np.isfinite(self.vel).all(axis=0) & np.isfinite(self.omg) & np.isfinite(self.pos).all(axis=0))
        path = self.state_path
        try:
            if path is None:
                fd, path = tempfile.mkstemp(prefix="dem_unstable_", suffix=".npz")
                os.close(fd)
            self.save_state(path, {"reason": "non-finite velocity", "nonfinite_particles": int(bad.sum()),
                                   "first_nonfinite": [int(k) for k in np.flatnonzero(bad)[:20]]})
        except OSError as exc:
            return f"the state could not be written to {path}: {exc.strerror or exc}"
        return f"state at the stop written to {path}"

    # --- diagnostics ----------------------------------------------------------------------
    def kinetic_energy(self):
        """Translational + rotational kinetic energy (half-step velocities)."""
        return 0.5 * float(np.sum(self.mass * (self.vel ** 2).sum(axis=0))
                           + np.sum(self.omg ** 2 / self.iinv))

    def potential_energy(self):
        """Elastic energy of bonds and contacts at the current positions (contact springs
        as of the last force evaluation)."""
        self.refresh_neighbours()
        return (K.bond_energy(self.pos, self.vel, self.rot, self.omg, self.bidx, self.bflt, self.dt, self.width)
                + K.contact_energy(self.pos, self.rad, self.bflt, self.nl_ptr, self.nl_j, self.nl_b,
                                   self.nl_ut, self.prm[K.P_KCN], self.prm[K.P_KCT], self.width))

    @property
    def beta(self):
        return self.bflt[K.B_BETA]

    @property
    def intact(self):
        return self.bflt[K.B_BETA] < self.bflt[K.B_ALPHA]
