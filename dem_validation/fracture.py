"""DEM fracture tests with Griffith crack growth (docs/fracture.md): uniaxial tension and
compression, the Brazilian disk, plate-impact spall, on a settled, bonded, seeded sample.

    python -m dem_validation.fracture --test tension|compression|brazilian|spall [--rate R]
        [--seed N] [--preset 1042|270] [--beta0 B] [--out DIR]

Every bond starts with the crack beta0 (a crack needs a seed, docs/model.md section 3); growth by
Eq. 2 at speed <= v_max is on; no gravity, damping or wall.  Loads come through platens of disks
(`fracture_run`): for tension/compression the bottom layer is held and the top layer moves at
v = rate x height, ramped over `ramp_transits` p-wave transits of the height; for the Brazilian
disk two caps of disks at the poles close at rate x D; for spall the bottom layer gives a
trapezoidal velocity pulse v0 = rate x height and is then released.

Writes DIR/dem_fracture.json, DIR/dem_fracture.csv (the curve) and DIR/dem_fracture.png.
Exit status: 0 done; 2 a bad option; 3 the run went unstable.
"""
from dataclasses import dataclass, field

import numpy as np

from .dem import DEM
from .errors import DEMInputError
from .fracture_analysis import band_width, cap_bond_readings, damage_profile, section_load
from .fracture_run import LoadedRun, Platen, smooth_ramp
from .materials import Material
from .sample import Sample, sample_window
from .waves import affine_speeds

TESTS = ("tension", "compression", "brazilian", "spall")
MAX_STEPS = 10_000_000       # a run longer than this (about 20 minutes a 1e6 steps) is refused
DEFAULT_RATE = {"tension": 1.0, "compression": 1.0, "brazilian": 1.0, "spall": 200.0}


@dataclass(frozen=True)
class FractureSettings:
    rate: float = 1.0               # 1/s: nominal strain rate (spall: pulse velocity / height)
    beta0: float = 0.05             # initial crack of every bond (over the smaller radius)
    layer: float = 1.2              # platen: disks whose centre is within this many mean radii of the face
    ramp_transits: float = 4.0      # drive ramped over this many p-wave transits of the height
    window_strain: float = 5e-6     # the curve's points: reaction averaged over this much strain
    max_strain: float = 0.01        # stop at this strain at the latest
    stop_fraction: float = 0.2      # ... or when the stress falls below this fraction of the peak
    n_snapshots: int = 8            # damage roses kept at this many strains (plus first growth, peak, end)
    brazilian_diameter: float = 0.9  # disk diameter over the smaller of the sample's width and height
    brazilian_cap: float = 3.0      # Brazilian caps: disks whose centre is within this many mean radii of a pole
    spall_pulse: float = 0.6        # spall pulse length in p-wave transits of the height
    safety: float = 0.8             # dt = safety x the stability bound

    def check(self, alpha):
        for k in ("rate", "beta0", "safety", "layer", "window_strain", "max_strain", "brazilian_diameter",
                  "brazilian_cap", "spall_pulse"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise DEMInputError(f"fracture settings: {k!r} must be a finite number > 0, got {v!r}")
        if not self.beta0 < alpha:
            raise DEMInputError(f"fracture settings: 'beta0' must be below alpha = {alpha:g}, got {self.beta0!r}")


@dataclass
class FractureResult:
    test: str
    rate_per_s: float
    time: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    strength_pa: float
    strain_at_peak: float
    energies: dict
    roses: list
    extra: dict = field(default_factory=dict)
    dissipated_key: str = "dissipated_balance"     # the continuum's: "fracture" (fracture_continuum)

    @property
    def dissipated_j_per_m(self):
        """The DEM's work balance, external work minus (stored elastic + kinetic) energy gained;
        the continuum's accumulated fracture energy (`dissipated_key`)."""
        return self.energies[self.dissipated_key]


def _bulk(smp: Sample):
    area = smp.info.get("area")
    if not area:
        raise DEMInputError("fracture: the sample has no 'area' in its info (build it with build_sample)")
    return float(area)


def _prepare(dem: DEM, settings):
    dem.set_beta(settings.beta0)
    dem.set_gravity(0.0)
    dem.set_damping(0.0)
    dem.set_wall(False)
    dem.set_griffith(True)
    return dem


def _check_duration(settings, dt):
    """Refuse a rate so slow that reaching max_strain would take more than MAX_STEPS steps."""
    steps = settings.max_strain / (settings.rate * dt)
    if steps > MAX_STEPS:
        raise DEMInputError(f"fracture: --rate {settings.rate:g}/s would need {steps:.3g} steps to reach "
                            f"strain {settings.max_strain:g}; expected a rate >= "
                            f"{settings.max_strain / (MAX_STEPS * dt):.3g}/s")


class _Recorder:
    """Window means of the stress, the curve, roses at snapshot strains, first growth and peak."""

    def __init__(self, run: LoadedRun, window_steps, snapshot_strains):
        self.run, self.window = run, max(int(window_steps), 1)
        self.snap_at = list(snapshot_strains)
        self.t, self.e, self.s = [], [], []
        self.roses = []
        self.first_growth = None
        self.peak = (-np.inf, 0.0, None)

    def add(self, t, strain, stress):
        run = self.run
        self.t.append(t), self.e.append(strain), self.s.append(stress)
        if self.first_growth is None and run.has_grown():
            self.first_growth = {"time": t, "strain": strain, "stress": stress,
                                 "bond_stress": run.stress_state(),
                                 "bond_midpoints_m": run.grown_midpoints().tolist()}
            self._snap("first growth", t, strain, stress)
        if stress > self.peak[0]:
            self.peak = (stress, strain, dict(self._rose_entry("peak", t, strain, stress),
                                              bond_stress=run.stress_state()))
        while self.snap_at and abs(strain) >= self.snap_at[0]:
            self.snap_at.pop(0)
            self._snap("strain", t, strain, stress)

    def _rose_entry(self, label, t, strain, stress):
        return {"label": label, "time": t, "strain": strain, "stress": stress,
                "rose": self.run.rose().tolist(), "grown_fraction": self.run.grown_fraction_rose().tolist()}

    def _snap(self, label, t, strain, stress):
        self.roses.append(self._rose_entry(label, t, strain, stress))

    def finish(self, test, rate, extra):
        t, e, s = map(np.asarray, (self.t, self.e, self.s))
        self._snap("end", t[-1], e[-1], s[-1])
        roses = sorted(self.roses + [self.peak[2]], key=lambda r: r["time"])
        extra = dict(extra, first_growth=self.first_growth)
        return FractureResult(test, rate, t, e, s, float(self.peak[0]), float(self.peak[1]),
                              self.run.energy_books(), roses, extra)


def _load(run: LoadedRun, rec: _Recorder, strain_of, stress_of, settings, stop_on_drop=True):
    """Step until the stress has dropped below stop_fraction of the peak after it, or max_strain.
    `run` is a LoadedRun or any object with its step() -> reactions, time and the recorder's
    readings (the continuum's, fracture_continuum.ContinuumRun)."""
    acc, k = 0.0, 0
    while True:
        acc += stress_of(run.step())
        k += 1
        if k == rec.window:
            rec.add(run.time, strain_of(run.time), acc / k)
            acc, k = 0.0, 0
            eps = abs(rec.e[-1])
            peak = rec.peak[0]
            if eps >= settings.max_strain:
                return
            if stop_on_drop and peak > 0 and rec.s[-1] < settings.stop_fraction * peak and eps > 1.2 * abs(rec.peak[1]):
                return


def uniaxial(smp: Sample, material: Material, test="tension", settings: FractureSettings = FractureSettings(),
             run_class=LoadedRun):
    """Uniaxial tension (test='tension') or compression: periodic sides, bottom layer held, top
    layer moved at v = rate x height (ramped); stress = reaction on the top layer / width,
    strain = displacement / height.  run_class(dem, platens, area) builds the LoadedRun (a
    subclass that logs more: fracture_analysis.GrowthLoadsRun)."""
    sign = {"tension": 1.0, "compression": -1.0}[test]
    area, dem, r0, surface, y, bottom, c_p = layered_setup(smp, material, settings)
    top = y > surface - r0 - settings.layer * r0
    height = float(y[top].mean() - y[bottom].mean())
    t_ramp = settings.ramp_transits * height / c_p
    v = settings.rate * height

    def top_velocity(t):
        return (0.0, sign * v * smooth_ramp(t, t_ramp))

    run = run_class(dem, [Platen(bottom, lambda t: (0.0, 0.0), "bottom"), Platen(top, top_velocity, "top")], area)
    y_top0 = float(dem.pos[1, top].mean())
    dt = dem.set_time_step(safety=settings.safety)
    _check_duration(settings, dt)
    rec = _Recorder(run, settings.window_strain / (settings.rate * dt),
                    np.linspace(0, settings.max_strain, settings.n_snapshots + 1)[1:])
    width = smp.width
    _load(run, rec, lambda t: (float(dem.pos[1, top].mean()) - y_top0) / height,
          lambda reactions: -sign * float(reactions[1][1]) / width, settings)
    res = rec.finish(test, settings.rate, {"height_m": height, "width_m": width, "c_p": c_p, "dt": dt,
                                           "n_top": int(top.sum()), "n_bottom": int(bottom.sum()),
                                           "area_m2": area})
    _band(res, dem, run, axis=1, lo=float(y.min()), hi=surface, r0=r0)
    res.extra["band_height_m"] = res.extra["band_position_m"]     # above the lowest disk centre
    return res


def layered_setup(smp: Sample, material: Material, settings: FractureSettings):
    """The periodic sample as a DEM ready to load, and its facts: (area, dem, mean radius, top
    surface, disk heights, bottom-layer mask, affine p speed)."""
    settings.check(material.alpha)
    area = _bulk(smp)
    dem = _prepare(smp.to_dem(material), settings)
    r0 = float(np.mean(smp.rad))
    _, _, surface = sample_window(smp)
    y = smp.pos[1]
    bottom = y < float(y.min()) + settings.layer * r0
    return area, dem, r0, surface, y, bottom, _p_speed(dem, smp, material, area)


def _p_speed(dem, smp, material, area):
    phi = 1.0 - float(np.sum(np.pi * smp.rad ** 2)) / area
    return affine_speeds(dem, material.rho_grain * (1.0 - phi), area)[0]


def _band(res, dem, run, axis, lo, hi, r0):
    """Damage profile along `axis` (slabs one mean diameter thick) and the band width in diameters."""
    p0 = run.pos_ref
    i, j = dem.bidx
    mid = 0.5 * (p0[axis, i] + p0[axis, j])
    if axis == 0 and dem.width > 0:
        mid = np.where(np.abs(p0[0, j] - p0[0, i]) > 0.5 * dem.width, mid + 0.5 * dem.width, mid) % dem.width
    frac, centres = damage_profile(mid, ~dem.intact, lo, hi, 2.0 * r0)
    w, k = band_width(frac, 2.0 * r0)
    res.extra.update(damage_profile=frac.tolist(), profile_centres_m=centres.tolist(),
                     band_width_diameters=w / (2.0 * r0),
                     band_position_m=None if k is None else float(centres[k]),
                     band_severed_fraction=float(frac.max()) if frac.size else 0.0,
                     severed_bonds=int(np.count_nonzero(~dem.intact)), bonds=int(dem.n_bonds))


def brazilian_disk(smp: Sample, material: Material, settings: FractureSettings):
    """The Brazilian disk ready to load: (dem, diameter D, centre (xc, yc), top-cap mask,
    bottom-cap mask): the disks of the sample's middle within D / 2 - a mean radius of its centre,
    the bonds between them (no periodicity), the caps the disks within brazilian_cap mean radii
    of the top and bottom."""
    r0 = float(np.mean(smp.rad))
    _, _, surface = sample_window(smp)
    D = settings.brazilian_diameter * min(smp.width, surface)
    xc, yc = 0.5 * smp.width, 0.5 * surface
    inside = np.hypot(smp.pos[0] - xc, smp.pos[1] - yc) <= 0.5 * D - r0
    idx = np.flatnonzero(inside)
    new = -np.ones(smp.n, np.int64)
    new[idx] = np.arange(idx.size)
    bi, bj = smp.bonds
    keep = inside[bi] & inside[bj] & (np.abs(smp.pos[0, bj] - smp.pos[0, bi]) < 0.5 * smp.width)
    dem = DEM(smp.pos[:, idx], smp.rad[idx], material, width=0.0)
    dem.add_bonds(new[bi[keep]], new[bj[keep]])
    _prepare(dem, settings)
    y = dem.pos[1]
    cap = settings.brazilian_cap * r0
    return dem, D, (xc, yc), y > y.max() - cap, y < y.min() + cap


def brazilian(smp: Sample, material: Material, settings: FractureSettings = FractureSettings()):
    """Brazilian disk: a disk of diameter D cut from the sample's middle (bonds inside kept, no
    periodicity), loaded by two caps of disks at the poles closing at rate x D; P = mean of the caps'
    reactions, stress = 2 P / (pi D) (the disk's centre tension), strain = closure / D."""
    settings.check(material.alpha)
    r0 = float(np.mean(smp.rad))
    dem, D, (xc, yc), top, bottom = brazilian_disk(smp, material, settings)
    area = float(np.pi * D * D / 4.0)
    y = dem.pos[1]
    c_p = _p_speed(dem, Sample(dem.pos, dem.rad, 0.0, dem.bidx), material, area)
    t_ramp = settings.ramp_transits * D / c_p
    v = 0.5 * settings.rate * D

    def cap_velocity(direction):
        return lambda t: (0.0, direction * v * smooth_ramp(t, t_ramp))

    run = LoadedRun(dem, [Platen(top, cap_velocity(-1.0), "top"), Platen(bottom, cap_velocity(1.0), "bottom")], area)
    gap0 = float(y[top].mean() - y[bottom].mean())
    dt = dem.set_time_step(safety=settings.safety)
    _check_duration(settings, dt)
    rec = _Recorder(run, settings.window_strain / (settings.rate * dt),
                    np.linspace(0, settings.max_strain, settings.n_snapshots + 1)[1:])
    _load(run, rec, lambda t: (gap0 - float(dem.pos[1, top].mean() - dem.pos[1, bottom].mean())) / D,
          lambda r: 2.0 * (0.5 * (float(r[0][1]) - float(r[1][1]))) / (np.pi * D), settings)
    res = rec.finish("brazilian", settings.rate, {"diameter_m": D, "centre_y_m": yc, "c_p": c_p, "dt": dt, "n_top": int(top.sum()),
                                                  "n_bottom": int(bottom.sum()), "area_m2": area,
                                                  "particles": int(dem.n), "bonds_kept": int(dem.n_bonds)})
    _band(res, dem, run, axis=0, lo=xc - 0.5 * D, hi=xc + 0.5 * D, r0=r0)
    caps = res.extra["caps_at_end"] = cap_bond_readings(dem, [(top, 1.0), (bottom, -1.0)])
    res.extra["section_at_end"] = dict(section_load(dem, yc), caps_load_n_per_m=caps["caps_load_n_per_m"])
    return res


def run_test(test, smp: Sample, material: Material = Material(), settings: FractureSettings = FractureSettings()):
    if test not in TESTS:
        raise DEMInputError(f"fracture: --test must be one of {'|'.join(TESTS)}, got {test!r}")
    if test in ("tension", "compression"):
        return uniaxial(smp, material, test, settings)
    if test == "brazilian":
        return brazilian(smp, material, settings)
    from .fracture_spall import spall
    return spall(smp, material, settings)


def main(argv=None):
    from .fracture_cli import main as cli_main
    return cli_main(argv)


if __name__ == "__main__":
    import sys
    sys.exit(main())
