"""Wave experiments on a bonded sample (the paper's p- and s-waves, docs/dem.md section 4).

Protocol: the bottom layer (disks whose centre is within `drive_layer` mean radii of the
bottom wall's plane) moves at v0 (downward for p, sideways for s) for t0 = `pulse_transits`
grain transit times 2 R / c, then is held at rest.  No gravity, no damping, no wall, free top,
periodic sides.  The mean velocity component of the disks in horizontal slabs (one mean
diameter thick) is recorded every step, and continuum.picking.measure_wave_speed (the one
picking function of the project) gives the speed from the interior slabs.  The amplitude is
small: a run in which any bond's crack grew is reported (`beta_changed`).
"""
from dataclasses import asdict, dataclass

import numpy as np

from constitutive import theory
from continuum.picking import measure_wave_speed

from .dem import DEM
from .errors import DEMInputError
from .materials import Material
from .sample import Sample, sample_statistics, sample_window


@dataclass(frozen=True)
class WaveSettings:
    v0: float = 0.01               # m/s, drive velocity (strain ~ v0 / c ~ 1e-5: linear)
    pulse_transits: float = 10.0   # t0 in grain transit times 2 R / c (theory's c)
    drive_layer: float = 1.2       # driven: centre below this many mean radii
    fraction: float = 0.5          # arrival pick: fraction of the first peak (docs/dem.md)
    interior: tuple = (0.2, 0.8)   # slabs used in the fit (fractions of the height range)
    duration_factor: float = 2.0   # run to t0 + factor x height / c_theory
    safety: float = 0.8            # dt = safety x stability bound

    def to_dict(self):
        return asdict(self)


def affine_speeds(dem: DEM, rho_bulk, area):
    """(c_p, c_s) for vertical propagation from the affine (Voigt) moduli of the sample's
    actual bonds, theory.affine_moduli_from_bonds (an upper bound on the stiffness)."""
    theta = dem.bond_angles()
    _, _, d = dem.pair_vectors(dem.bidx[0], dem.bidx[1])
    M = theory.affine_moduli_from_bonds(theta, d, dem.bflt[0] * dem.intact, dem.bflt[1] * dem.intact, area)
    return theory.wave_speeds(M, rho_bulk, 90.0)


def wave_run(smp: Sample, material: Material, pattern, wave, settings: WaveSettings = WaveSettings(),
             state_path=None):
    """One wave experiment: bonds damaged by `pattern` (beta_b = pattern(theta_b)), a p or s
    pulse from the bottom; returns a dict with the speed, picks and diagnostics.  A run that
    goes unstable writes its state to `state_path` (DEM.state_path) and raises UnstableRunError."""
    if wave not in ("p", "s"):
        raise DEMInputError(f"wave_run: wave must be 'p' or 's', got {wave!r}")
    dem = smp.to_dem(material)
    dem.state_path = state_path
    theta = dem.bond_angles()
    dem.set_beta(pattern(theta))
    beta0 = dem.beta.copy()
    dem.set_gravity(0.0)
    dem.set_damping(0.0)
    dem.set_wall(False)
    dem.set_griffith(True)

    r0 = float(np.mean(smp.rad))
    y = smp.pos[1]
    area = smp.info.get("area") or sample_statistics(smp)["area"]
    phi = 1.0 - float(np.sum(np.pi * smp.rad ** 2)) / area
    rho_bulk = material.rho_grain * (1.0 - phi)
    c_p, c_s = affine_speeds(dem, rho_bulk, area)
    c_th = c_p if wave == "p" else c_s

    driven = y < settings.drive_layer * r0
    t0 = settings.pulse_transits * 2.0 * r0 / c_th
    v = (0.0, -settings.v0) if wave == "p" else (settings.v0, 0.0)
    dem.drive(driven, v, t0)

    _, y_hi, surface = sample_window(smp)
    y_start = settings.drive_layer * r0
    n_slabs = max(int((surface - y_start) / (2.0 * r0)), 3)
    edges = np.linspace(y_start, surface, n_slabs + 1)
    slab = np.where(driven, -1, np.clip(np.searchsorted(edges, y, side="right") - 1, -1, n_slabs - 1))
    counts = np.bincount(slab[slab >= 0], minlength=n_slabs)
    keep = counts > 0
    positions = np.array([y[slab == k].mean() if keep[k] else np.nan for k in range(n_slabs)])

    dt = dem.set_time_step(safety=settings.safety)
    t_end = t0 + settings.duration_factor * (surface - y_start) / c_th
    n_steps = int(np.ceil(t_end / dt))
    dem.record(slab, n_slabs, n_steps, every=1, component=1 if wave == "p" else 0)
    dem.run(n_steps)
    t, sig = dem.recorded()
    res = measure_wave_speed(t, sig[:, keep], positions[keep], fraction=settings.fraction,
                             interior=settings.interior)
    changed = int(np.count_nonzero(dem.beta != beta0))
    return {
        "wave": wave, "speed": res["speed"], "residual": res["residual"],
        "arrivals": res["arrivals"], "positions": res["positions"], "used": res["used"],
        "t": t, "signals": sig[:, keep], "dt": dt, "steps": n_steps, "t0": t0,
        "affine_c_p": c_p, "affine_c_s": c_s, "rho_bulk": rho_bulk,
        "beta_changed": changed, "n_driven": int(driven.sum()),
        "theta": theta, "beta": beta0,
    }
