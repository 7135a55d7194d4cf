"""How a tensile band opens in each solver (docs/fracture.md section 6, the 1000/s tension row):
when each bond (DEM) or element (continuum) of the band is cut.

A member is cut when its crack has grown through CUT_LEVEL of the ligament it started with,
(beta - beta0) / (alpha - beta0) >= CUT_LEVEL: a DEM bond's own crack, a continuum element's most
grown bin.  Both runs note the first step at which each member is cut (`CutClock`); the band is
the members within BAND_WINDOW mean grain diameters of the run's own band centre (its damage
profile's peak slab, `fracture._band`, `fracture_continuum._element_damage_profile`), and
`band_cut_times` reads, among its cut members, how long after the first cut the others follow.

The yardstick is one crack's own cut time, CUT_LEVEL (alpha - beta0) R / v_max, the shortest time
in which a bond of the mean radius R is cut at the crack speed limit v_max: a band whose members
all cut within about that time opened at once; one whose cuts spread over many such times opened
one member after another.
"""
import numpy as np

from .fracture import FractureSettings, uniaxial as dem_uniaxial
from .fracture_run import LoadedRun
from .materials import Material
from .sample import Sample

CUT_LEVEL = 0.5          # a member is cut when its crack has grown through this fraction of its ligament
BAND_WINDOW = 1.0        # the band: members within this many mean diameters of the band centre
QUANTILES = (0.1, 0.5, 0.9)


class CutClock:
    """The time (s) at which each of n members was first cut (NaN: not yet)."""

    def __init__(self, n):
        self.cut_time = np.full(int(n), np.nan)

    def tick(self, t, progress):
        """After a step ending at time t: progress = (beta - beta0) / (alpha - beta0) per member."""
        new = np.isnan(self.cut_time) & (progress >= CUT_LEVEL)
        self.cut_time[new] = t


class DEMCutRun(LoadedRun):
    """A LoadedRun that notes when each bond is cut, and where its reference midpoint lies."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.clock = CutClock(self.dem.n_bonds)

    def step(self):
        reactions = super().step()
        grown = self.dem.beta > self.beta0
        if grown.any():
            span = np.maximum(self.alpha - self.beta0, 1e-300)
            self.clock.tick(self.dem.time, np.where(grown, (self.dem.beta - self.beta0) / span, 0.0))
        return reactions

    def member_coordinates(self, axis):
        i, j = self.dem.bidx
        return 0.5 * (self.pos_ref[axis, i] + self.pos_ref[axis, j])


def continuum_cut_run_class():
    """The continuum's counterpart of DEMCutRun (a ContinuumRun subclass; built on demand, as the
    continuum package is imported only when a continuum run is made)."""
    from .fracture_continuum import ContinuumRun

    class ContinuumCutRun(ContinuumRun):
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            self.clock = CutClock(self.law.beta.shape[0])          # one member per law point
            self.alpha = float(self.law.fabric.alpha)

        def step(self):
            reactions = super().step()
            span = np.maximum(self.alpha - self.beta0, 1e-300)
            self.clock.tick(self.sim.t, ((self.law.beta - self.beta0) / span).max(axis=1))
            return reactions

        def member_coordinates(self, axis):
            return np.repeat(self.centroids[:, axis], self.sim.n_points)

    return ContinuumCutRun


def single_crack_cut_time(material: Material, beta0, R):
    """CUT_LEVEL (alpha - beta0) R / v_max (s): a bond of radius R cut at the crack speed limit."""
    return CUT_LEVEL * (material.alpha - beta0) * R / material.v_max


def band_cut_times(cut_time, coord, band_centre, r0, t_first_growth):
    """Among the members within BAND_WINDOW mean diameters (2 r0) of band_centre: how many there
    are and are cut, the first cut's time after the run's first growth, and the QUANTILES of the
    cut members' times after the band's first cut (s)."""
    near = np.abs(np.asarray(coord) - band_centre) <= BAND_WINDOW * 2.0 * r0
    t = np.sort(np.asarray(cut_time)[near & np.isfinite(cut_time)])
    out = {"members": int(near.sum()), "cut": int(t.size)}
    if t.size == 0:
        return dict(out, first_cut_after_growth_s=None, after_first_cut_s=None)
    return dict(out, first_cut_after_growth_s=float(t[0] - t_first_growth),
                after_first_cut_s={f"{q:g}": float(np.quantile(t - t[0], q)) for q in QUANTILES})


def _reading(res, run, centre, r0):
    fg = res.extra["first_growth"]
    t0 = fg["time"] if fg is not None else float("nan")
    return dict(band_cut_times(run.clock.cut_time, run.member_coordinates(1), centre, r0, t0),
                band_centre_m=centre, first_growth_time_s=t0, peak_pa=res.strength_pa,
                peak_time_s=float(res.time[int(np.argmax(res.stress))]))


def tension_cascade(smp: Sample, material: Material = Material(), settings: FractureSettings = FractureSettings(),
                    cs=None):
    """Uniaxial tension in both solvers with their cut clocks: {dem, continuum: `band_cut_times`
    of the run's own band, its first growth and peak times, the band centre}, and the yardstick
    `single_crack_cut_time` of the mean radius (s).  cs: the continuum's ContinuumSettings."""
    from .fracture_continuum import ContinuumSettings, uniaxial as continuum_uniaxial
    cs = ContinuumSettings() if cs is None else cs
    r0 = float(np.mean(smp.rad))
    runs = {}
    res = dem_uniaxial(smp, material, "tension", settings, run_class=lambda *a: runs.setdefault("dem", DEMCutRun(*a)))
    out = {"dem": _reading(res, runs["dem"], res.extra["band_position_m"], r0)}
    cls = continuum_cut_run_class()
    res = continuum_uniaxial(smp, material, "tension", settings, cs,
                             run_class=lambda *a: runs.setdefault("continuum", cls(*a)))
    out["continuum"] = _reading(res, runs["continuum"], res.extra["band_position_m"], r0)
    out["single_crack_cut_time_s"] = single_crack_cut_time(material, settings.beta0, r0)
    return out
