"""The loaded run behind the fracture tests (docs/fracture.md): platens of driven disks, a step
loop that reads their reaction, and the energy books.

A platen is a set of disks given infinite mass (inverse mass and inertia 0: the kernel's update
then leaves their velocity as set) whose velocity is prescribed from Python before every step;
the sample reaches them through their bonds and contacts, and `DEM.frc` after a step holds the
force the sample puts on each (the kernel resets and sums forces each step and keeps them).
No kernel is changed for this.  Two platens may move differently (a Brazilian disk's caps).

Energy, per unit thickness (J/m), all from the step loop:
    work      W = sum_steps sum_platens -F_n . (v_{n-1/2} + v_{n+1/2}) / 2 dt   (the leapfrog's
                  trapezoid: F_n at x_n, the platen's half-step velocities either side)
    stored    E = bond + contact springs (`DEM.potential_energy`),  K = kinetic energy of the free disks
    released  R = sum over the bonds whose crack grew in a step of 1/2 (k_before - k_after) u^2 for the
                  normal, shear and bending springs at the step's displacements (the total-form bond
                  loses that energy when its stiffness drops at held displacement; a severed bond
                  all of it)
    surface   S = sum_bonds 2 T x (crack length grown), the crack length 2 beta R_min (the crack
                  spans -beta R..beta R across the cement, `constitutive.griffith`'s c = beta R
                  being its half-length)
so W - (E + K - E_0 - K_0) = R + (contact friction) + (integration error), and S is what Eq. 2
charges for the same growth: R - S is the energy the finite crack speed lets the crack
overshoot with (f > 1 while growing).
"""
from dataclasses import dataclass, field

import numpy as np

from . import kernels as K
from .dem import DEM
from .errors import DEMInputError

N_BINS = 18


def smooth_ramp(t, t_ramp):
    """0 -> 1 over t_ramp with zero slope at both ends, (1 - cos(pi t / t_ramp)) / 2."""
    if t_ramp <= 0.0 or t >= t_ramp:
        return 1.0
    return 0.5 * (1.0 - np.cos(np.pi * max(t, 0.0) / t_ramp))


def rose_bins(theta):
    """Bin index 0..17 of orientations theta (rad) in the 10-degree bins (-90 + 10 k, -80 + 10 k]."""
    deg = np.rad2deg(theta)
    return np.clip(np.ceil((deg + 90.0) / 10.0).astype(np.int64) - 1, 0, N_BINS - 1)


def bin_centres_deg():
    return -85.0 + 10.0 * np.arange(N_BINS)


def damage_rose(bins, beta):
    """Mean beta of the bonds in each orientation bin (NaN for an empty bin)."""
    cnt = np.bincount(bins, minlength=N_BINS).astype(float)
    tot = np.bincount(bins, weights=beta, minlength=N_BINS)
    return np.where(cnt > 0, tot / np.maximum(cnt, 1.0), np.nan)


def bond_virial_stress(dem: DEM, area):
    """Cauchy stress (sxx, syy, sxy; tension > 0) carried by the intact bonds,
    (1/A) sum_b (F_n n + F_s t) (x) d over the sample area A (contacts are not included)."""
    fn, fs, _ = dem.bond_loads()
    dx, dy, d = dem.pair_vectors(dem.bidx[0], dem.bidx[1])
    nx, ny = dx / d, dy / d
    fx, fy = fn * nx - fs * ny, fn * ny + fs * nx
    return (float(np.sum(fx * dx)) / area, float(np.sum(fy * dy)) / area,
            0.5 * float(np.sum(fx * dy + fy * dx)) / area)


@dataclass
class Platen:
    """Disks driven at velocity(t) -> (vx, vy)."""
    mask: np.ndarray
    velocity: object
    name: str = ""


@dataclass
class Books:
    """The run's energy books (J/m) and counters."""
    work: float = 0.0
    released: float = 0.0
    switch_on: float = 0.0      # the contacts' energy where a compressed bond was cut through (`_account_switch_on`)
    friction0: float = 0.0      # the DEM's friction work at the start (kernels.P_FRICTION)
    e0: float = 0.0
    growth_events: int = 0
    history: list = field(default_factory=list)


class LoadedRun:
    """A DEM with platens, stepped one step at a time (so the reaction and the work of every
    step are read), recording window means of the platens' reactions."""

    def __init__(self, dem: DEM, platens, area):
        self.dem, self.platens, self.area = dem, list(platens), float(area)
        self.free = np.ones(dem.n, bool)
        for p in self.platens:
            p.mask = np.asarray(p.mask, bool)
            if not p.mask.any():
                raise DEMInputError(f"fracture: the {p.name or 'platen'} layer holds no disk (sample too small "
                                    f"for the set-up)")
            self.free &= ~p.mask
            dem.minv[p.mask] = 0.0
            dem.iinv[p.mask] = 0.0
        self.alpha = dem.bflt[K.B_ALPHA].copy()
        self.beta0 = dem.beta.copy()
        self.k_prev = dem.bflt[[K.B_KN, K.B_KS, K.B_KB]].copy()
        self.bins = rose_bins(dem.bond_angles())
        self.pos_ref = dem.pos.copy()
        self.books = Books()
        self.v_prev = [np.asarray(p.velocity(0.0), float) for p in self.platens]
        self._set_velocities(self.v_prev)
        self.books.e0 = self.stored_energy() + self.kinetic_energy()
        self.books.friction0 = float(dem.prm[K.P_FRICTION])
        self._before = (dem.pos.copy(), dem.rot.copy(), dem.bflt[K.B_US].copy())

    @property
    def time(self):
        return self.dem.time

    def has_grown(self):
        """True once any bond's crack has grown."""
        return self.books.growth_events > 0

    def stress_state(self):
        """(sxx, syy, sxy) carried by the bonds now (`bond_virial_stress`)."""
        return bond_virial_stress(self.dem, self.area)

    def release(self, platen):
        """Give a platen's disks back their mass: they move freely from now on (their kinetic
        energy at the release joins the books' initial energy, their work so far stays in W)."""
        dem = self.dem
        m = platen.mask
        k = self.platens.index(platen)
        v = self.v_prev[k]
        self.books.e0 += 0.5 * float(np.sum(dem.mass[m])) * float(v @ v)
        dem.minv[m] = 1.0 / dem.mass[m]
        dem.iinv[m] = 1.0 / (0.5 * dem.mass[m] * dem.rad[m] ** 2)
        self.free |= m
        del self.platens[k], self.v_prev[k]

    def _set_velocities(self, vs):
        dem = self.dem
        for p, v in zip(self.platens, vs):
            dem.vel[0, p.mask], dem.vel[1, p.mask] = v[0], v[1]
            dem.omg[p.mask] = 0.0

    def kinetic_energy(self):
        d, f = self.dem, self.free
        return 0.5 * float(np.sum(d.mass[f] * (d.vel[:, f] ** 2).sum(axis=0)) + np.sum(d.omg[f] ** 2 / d.iinv[f]))

    def stored_energy(self):
        return self.dem.potential_energy()

    def step(self):
        """One DEM step; returns the reaction (fx, fy) on each platen (the force the sample puts on it)."""
        dem = self.dem
        t = dem.time
        v_now = [np.asarray(p.velocity(t), float) for p in self.platens]
        self._set_velocities(v_now)
        before = (dem.pos.copy(), dem.rot.copy(), dem.bflt[K.B_US].copy())
        beta_before = dem.beta.copy()
        dem.run(1)
        reactions = [dem.frc[:, p.mask].sum(axis=1) for p in self.platens]
        for r, a, b in zip(reactions, self.v_prev, v_now):
            self.books.work -= float(r @ (0.5 * (a + b))) * dem.dt
        self.v_prev = v_now
        grown = np.flatnonzero(dem.beta != beta_before)
        if grown.size:
            self._account_growth(grown, before, self._before)
            cut = grown[(beta_before[grown] < self.alpha[grown]) & (dem.beta[grown] >= self.alpha[grown])]
            if cut.size:
                self._account_switch_on(cut, before[0])
        self._before = before
        return reactions

    def _account_growth(self, b, now, last):
        """Energy of the springs lost by the bonds b whose stiffness dropped this step.  The step's
        force (new stiffness) acts from the half step before the force evaluation on (the leapfrog
        velocity update spans x_{n-1/2}..x_{n+1/2}), so the springs are taken at the displacement of
        that half step, the mean of the configurations before this step and before the last one:
        with the displacement of the force evaluation itself the books miss u' dt / u of the release
        (first order in dt; docs/fracture.md)."""
        dem, f = self.dem, self.dem.bflt
        i, j = dem.bidx[0, b], dem.bidx[1, b]
        (pos1, rot1, us1), (pos0, rot0, _) = now, last
        un = 0.5 * (self._stretch(pos1, i, j, b) + self._stretch(pos0, i, j, b))
        us = 0.5 * (us1[b] + f[K.B_US, b])
        th = 0.5 * (rot1[j] - rot1[i] + rot0[j] - rot0[i]) - f[K.B_ROT0, b]
        k_new = f[[K.B_KN, K.B_KS, K.B_KB]][:, b]
        dk = self.k_prev[:, b] - k_new
        self.books.released += 0.5 * float(np.sum(dk[0] * un ** 2 + dk[1] * us ** 2 + dk[2] * th ** 2))
        self.k_prev[:, b] = k_new
        self.books.growth_events += b.size

    def _account_switch_on(self, b, pos0):
        """Energy of the contacts that switch on where the bonds b were cut through this step
        (kernels.contact_forces: a pair joined by an intact bond interacts only through it): the
        normal spring k_n overlap^2 / 2 of each pair whose disks overlap, taken where the
        contact's first force acts from: its first force is the next step's, at the configuration
        now, and acts from the half step between the configuration before this step and now (the
        leapfrog's, as in `_account_growth` for a stiffness drop one step earlier).  Its tangential spring starts from its stored
        stretch, which a bonded pair never loads (not counted)."""
        dem = self.dem
        i, j = dem.bidx[0, b], dem.bidx[1, b]
        d = 0.5 * (self._distance(pos0, i, j) + self._distance(dem.pos, i, j))
        overlap = np.maximum(dem.rad[i] + dem.rad[j] - d, 0.0)
        self.books.switch_on += 0.5 * float(dem.prm[K.P_KCN]) * float(np.sum(overlap ** 2))

    def _distance(self, pos, i, j):
        return self.dem.pair_vectors(i, j, pos)[2]

    def _stretch(self, pos, i, j, b):
        return self._distance(pos, i, j) - self.dem.bflt[K.B_D0, b]

    def surface_energy(self):
        """2 T x the crack length grown, 2 (beta - beta0) R_min per bond (J/m)."""
        f = self.dem.bflt
        rmin = np.minimum(f[K.B_RI], f[K.B_RJ])
        return float(2.0 * self.dem.material.T * np.sum(2.0 * (self.dem.beta - self.beta0) * rmin))

    def energy_books(self):
        """dict of the two dissipation routes and what is between them (J/m): the work balance, and
        the bonds' release with the contacts' friction and switch-on gain, whose sum less the
        balance is "balance_error" (the continuum's books, fracture_continuum, in the same sign)."""
        stored, kin = self.stored_energy(), self.kinetic_energy()
        work = self.books.work
        balance = work - (stored + kin - self.books.e0)
        friction, switch_on = float(self.dem.prm[K.P_FRICTION]) - self.books.friction0, self.books.switch_on
        return {"work": work, "stored": stored, "kinetic": kin, "initial": self.books.e0,
                "dissipated_balance": balance, "released": self.books.released,
                "surface": self.surface_energy(),
                "balance_minus_released": balance - self.books.released,
                "friction": friction, "switch_on": switch_on,
                "balance_error": self.books.released + friction - switch_on - balance,   # the continuum's sign
                "growth_events": self.books.growth_events}

    def rose(self):
        return damage_rose(self.bins, self.dem.beta)

    def grown_midpoints(self):
        """(2, k) reference midpoints of the bonds whose crack has grown (periodic image nearest i)."""
        g = np.flatnonzero(self.dem.beta > self.beta0)
        i, j = self.dem.bidx[:, g]
        p = self.pos_ref
        dx = p[0, j] - p[0, i]
        if self.dem.width > 0:
            dx -= self.dem.width * np.floor(dx / self.dem.width + 0.5)
        return np.stack([p[0, i] + 0.5 * dx, 0.5 * (p[1, i] + p[1, j])])

    def grown_fraction_rose(self):
        """Fraction of each bin's bonds whose crack has grown."""
        g = (self.dem.beta > self.beta0).astype(float)
        cnt = np.bincount(self.bins, minlength=N_BINS).astype(float)
        return np.where(cnt > 0, np.bincount(self.bins, weights=g, minlength=N_BINS) / np.maximum(cnt, 1), np.nan)
