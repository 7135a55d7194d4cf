"""Plate-impact spall on a bonded sample (docs/fracture.md): the bottom layer gives a trapezoidal
velocity pulse v0 = rate x height upward (rise and fall ramped over `ramp_transits` grain transits,
plateau `spall_pulse` p-wave transits of the height) and is then released; the compressive pulse
reflects at the free top as tension, which is largest about half a pulse length below the top.

The curve is the bond stress syy (`fracture_run.bond_virial_stress` restricted to the slab's bonds)
of the most damaged slab (one mean diameter thick) against time, its strain from the mean height
of the disks in the slabs either side.
"""
import numpy as np

from .fracture import FractureResult, FractureSettings, layered_setup
from .fracture_analysis import band_width, damage_profile
from .fracture_run import LoadedRun, Platen, smooth_ramp
from .materials import Material
from .sample import Sample


def slab_stress(dem, slab_of_bond, n_slabs, slab_area):
    """syy carried by the bonds of each slab, sum F_y d_y / slab area (tension > 0)."""
    fn, fs, _ = dem.bond_loads()
    dx, dy, d = dem.pair_vectors(dem.bidx[0], dem.bidx[1])
    fy = (fn * dy + fs * dx) / d
    return np.bincount(slab_of_bond, weights=fy * dy, minlength=n_slabs) / slab_area


def slab_curve(S, Hs, k):
    """The spall curve from the slabs' stress S (times, slabs) and mean heights Hs: the slab k
    (None: the slab of the largest stress), its strain from the slabs either side, its stress
    and the index of its peak."""
    k = int(np.argmax(S.max(axis=0))) if k is None else k
    lo, hi = max(k - 1, 0), min(k + 1, S.shape[1] - 1)
    strain = (Hs[:, hi] - Hs[:, lo]) / (Hs[0, hi] - Hs[0, lo]) - 1.0
    curve = S[:, k]
    return k, strain, curve, int(np.argmax(curve))


def end_rose(run, t, strain, curve):
    """The rose entry at the end of a spall run (a LoadedRun or a continuum run)."""
    return {"label": "end", "time": float(t), "strain": float(strain[-1]), "stress": float(curve[-1]),
            "rose": run.rose().tolist(), "grown_fraction": run.grown_fraction_rose().tolist()}


def spall(smp: Sample, material: Material, settings: FractureSettings = FractureSettings()):
    area, dem, r0, surface, y, bottom, c_p = layered_setup(smp, material, settings)
    height = surface - float(y[bottom].mean())
    t_rise = settings.ramp_transits * 2.0 * r0 / c_p
    t_pulse = settings.spall_pulse * height / c_p
    v0 = settings.rate * height

    def pulse(t):
        up = smooth_ramp(t, t_rise)
        down = 1.0 - smooth_ramp(t - t_pulse, t_rise) if t > t_pulse else 1.0
        return (0.0, v0 * up * down)

    plate = Platen(bottom, pulse, "bottom")
    run = LoadedRun(dem, [plate], area)
    dt = dem.set_time_step(safety=settings.safety)
    slab = 2.0 * r0
    n_slabs = max(int(np.floor(surface / slab)), 3)
    i, j = dem.bidx
    mid = 0.5 * (y[i] + y[j])
    bond_slab = np.clip((mid / slab).astype(np.int64), 0, n_slabs - 1)
    disk_slab = np.clip((y / slab).astype(np.int64), 0, n_slabs - 1)
    cnt = np.maximum(np.bincount(disk_slab, minlength=n_slabs), 1)
    every = max(int(round(2.0 * r0 / c_p / dt)), 1)           # a grain transit
    t_end = t_pulse + 2.0 * t_rise + 2.5 * height / c_p
    times, stresses, heights = [], [], []
    released = False
    while dem.time < t_end:
        for _ in range(every):
            run.step()
            if not released and dem.time > t_pulse + t_rise:
                run.release(plate)
                released = True
        times.append(dem.time)
        stresses.append(slab_stress(dem, bond_slab, n_slabs, smp.width * slab))
        heights.append(np.bincount(disk_slab, weights=dem.pos[1], minlength=n_slabs) / cnt)
    S, Hs = np.array(stresses), np.array(heights)
    frac, centres = damage_profile(mid, ~dem.intact, 0.0, n_slabs * slab, slab)
    w, k = band_width(frac, slab)
    k, strain, curve, p = slab_curve(S, Hs, k)
    rose = end_rose(run, dem.time, strain, curve)
    extra = {"height_m": height, "c_p": c_p, "dt": dt, "v0_m_per_s": v0, "pulse_s": t_pulse,
             "expected_depth_m": 0.5 * c_p * t_pulse, "spall_position_m": float(centres[k]),
             "spall_depth_m": float(surface - centres[k]), "spall_severed_fraction": float(frac[k]),
             "damage_profile": frac.tolist(), "profile_centres_m": centres.tolist(),
             "band_width_diameters": w / slab, "severed_bonds": int(np.count_nonzero(~dem.intact)),
             "bonds": int(dem.n_bonds), "area_m2": area,
             "peak_slab_stress_pa": S.max(axis=0).tolist()}
    return FractureResult("spall", settings.rate, np.array(times), strain, curve, float(curve[p]),
                          float(strain[p]), run.energy_books(), [rose], extra)
