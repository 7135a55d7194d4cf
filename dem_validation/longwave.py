"""The DEM's long-wave reference (docs/dem.md section 10): the relaxed (non-affine) moduli
tensor of a sample under a damage pattern, by statics (`statics.relaxed_moduli`), and the
wave speeds of the dynamic DEM as the pulse lengthens and the sample grows, against the static
limit sqrt(C_relaxed / rho).

    net = lattice_network(16, 16, jitter=0.05, seed=3)          # a periodic test network
    ref = sample_reference(smp, material, pattern)               # a DEM sample's relaxed tensor
    python -m dem_validation.longwave [--heights 100,200] [--pulses 5,10,20,40,80] [--out DIR]

A DEM sample is periodic in x and has a bottom wall and a free top: the statics holds its
bottom layer (the wave experiments' driven layer) and a top layer of two mean radii at the
affine displacement, and the long-wave reference is the secant moduli of the band the wave
picking uses (the interior 0.2..0.8 of the height above the driven layer): its stress over its
own mean strain.  Also here: the non-affine law's tensors measured on a sample
(`measure_tensors`, constitutive.nonaffine).  The study that reports all of it is
`longwave_study.py`.
"""
import math
from dataclasses import replace

import numpy as np

from constitutive import damage, theory
from constitutive.bond import pair_stiffnesses_array
from constitutive.nonaffine import (NonAffineTensors, basis_coefficients, orientation_bins, relative_stiffness,
                                    strain_concentration_tensors)
from continuum.picking import measure_wave_speed

from .dem import stiffness_distance
from .materials import Material
from .sample import bond_geometry, sample_statistics, sample_window
from .statics import BondNetwork, bond_operators, relaxed_moduli, window_weights
from .waves import WaveSettings


def lattice_network(nx, ny, R=1.0e-3, delta=0.2, beta=0.0, jitter=0.0, seed=0, material=Material(),
                    periodic_y=True):
    """A triangular lattice of equal disks, periodic in x and y (ny even), spacing
    a = 2R(1 + delta), every nearest-neighbour pair bonded (3 bonds per disk, at 0 and +/-60
    degrees), as a `BondNetwork` over the cell's area.  `jitter` moves every disk by up to
    jitter x a in x and y (seeded) before bonding, stress-free; each bond's stiffness is the
    material's (`pair_stiffnesses_array`) at its own length (floored at delta_min) and crack
    half-width beta (a number or a function of the bond angle).  periodic_y=False drops the
    bonds from the top row to the bottom one (a strip periodic in x only, rows at y = 0..(ny-1) h)."""
    if ny % 2 or nx < 2 or ny < 2:
        raise ValueError(f"lattice_network: need nx >= 2 and an even ny >= 2, got {nx} x {ny}")
    a = 2.0 * R * (1.0 + delta)
    h = a * math.sqrt(3.0) / 2.0
    row, col = np.divmod(np.arange(nx * ny), nx)
    pos = np.stack([(col + 0.5 * (row % 2)) * a, row * h])
    jit = jitter * a * np.random.default_rng(seed).uniform(-1.0, 1.0, pos.shape)
    odd = row % 2
    node = lambda c, r: np.mod(r, ny) * nx + np.mod(c, nx)  # noqa: E731
    # right neighbour, upper right, upper left (the row above is shifted by a/2 on odd rows)
    nbrs = [(node(col + 1, row), (a, 0.0)), (node(col + odd, row + 1), (0.5 * a, h)),
            (node(col + odd - 1, row + 1), (-0.5 * a, h))]
    i = np.tile(np.arange(nx * ny), 3)
    j = np.concatenate([q for q, _ in nbrs])
    off = np.concatenate([np.broadcast_to(np.array(o)[:, None], (2, nx * ny)) for _, o in nbrs], axis=1)
    crosses = np.concatenate([np.zeros(nx * ny, bool), np.tile(row == ny - 1, 2)])   # top row -> row 0
    keep = np.ones(i.size, bool) if periodic_y else ~crosses
    i, j, off = i[keep], j[keep], off[:, keep]
    r = off + jit[:, j] - jit[:, i]
    d = np.hypot(*r)
    theta = np.arctan2(r[1], r[0])
    b = beta(theta) if callable(beta) else np.full(d.size, float(beta))
    d_eff = stiffness_distance(np.full(d.size, R), np.full(d.size, R), d, material.delta_min)
    k = np.stack(pair_stiffnesses_array(material.alpha, b, R, R, d_eff, material.E_b, material.nu_b,
                                        material.stiffness))
    return BondNetwork(pos + jit, i, j, r, k, nx * a * ny * h, nx * a)


def lattice_sample(jitter, nx=12, ny=80, seed=2, R=1.0e-3, delta=0.2):
    """A triangular-lattice strip (`lattice_network` periodic in x only, ny rows, spacing
    2R(1 + delta)) as a DEM `Sample`, bottom row one radius above y = 0 (inside the driven
    layer): a column for the wave experiment whose static limit is known (relaxed = affine =
    `lattice_moduli` without jitter)."""
    from .sample import Sample
    net = lattice_network(nx, ny, R=R, delta=delta, jitter=jitter, seed=seed, periodic_y=False)
    pos = net.pos.copy()
    pos[0] = np.mod(pos[0], net.width)
    pos[1] += R
    bonds = np.stack([np.minimum(net.i, net.j), np.maximum(net.i, net.j)])
    smp = Sample(pos, np.full(net.n, R), net.width, bonds, {"lattice": {"nx": nx, "ny": ny, "jitter": jitter}}, {})
    smp.info.update(sample_statistics(smp))
    return smp


def lattice_moduli(kn, ks):
    """Analytic Voigt moduli of the perfect triangular lattice (3 bonds per disk of area
    sqrt(3)/2 a^2, affine = relaxed): C11 = C22 = sqrt3/4 (3 kn + ks), C12 = sqrt3/4 (kn - ks),
    C33 = sqrt3/4 (kn + ks), independent of the spacing."""
    q = math.sqrt(3.0) / 4.0
    return q * np.array([[3 * kn + ks, kn - ks, 0.0], [kn - ks, 3 * kn + ks, 0.0], [0.0, 0.0, kn + ks]])


# --- a DEM sample's relaxed tensor --------------------------------------------------------------

def sample_area(smp):
    """The area the sample's moduli are averaged over (its bulk area, sample_statistics)."""
    return float(smp.info.get("area") or sample_statistics(smp)["area"])


def bulk_density(smp, material):
    """Mass per area of the sample's bulk: grain density x solid fraction (as waves.wave_run)."""
    return material.rho_grain * float(np.sum(np.pi * smp.rad ** 2)) / sample_area(smp)


def damaged_network(smp, material, beta_bonds):
    """The sample's bonds with crack half-widths beta_bonds (one per bond) as a BondNetwork
    of its intact bonds, their angles, and the intact mask over the sample's bonds."""
    dem = smp.to_dem(material)
    dem.set_beta(beta_bonds)
    return BondNetwork.from_dem(dem, sample_area(smp)), dem.bond_angles()[dem.intact], dem.intact


def held_layers(smp, ws: WaveSettings = WaveSettings()):
    """(held, window) of a DEM sample: the wave runs' driven bottom layer and a top layer of two
    mean radii, held at the affine displacement; the window (y_lo, y_hi) is the picking's
    interior band (ws.interior of the height between the driven layer and the surface)."""
    r0 = float(np.mean(smp.rad))
    _, _, surface = sample_window(smp)
    lo = ws.drive_layer * r0
    y = smp.pos[1]
    held = (y < lo) | (y > surface - 2.0 * r0)
    return held, (lo + ws.interior[0] * (surface - lo), lo + ws.interior[1] * (surface - lo))


def sample_reference(smp, material, pattern, ws: WaveSettings = WaveSettings()):
    """The relaxed moduli of the sample with beta_b = pattern(theta_b): `statics.relaxed_moduli`
    with `held_layers` (dict: 'relaxed'/'affine' over the whole sample, 'window_relaxed'/
    'window_affine' and 'virial' over the window), plus 'network', 'theta' and 'intact'."""
    net, theta, intact = damaged_network(smp, material, pattern(bond_geometry(smp)[0]))
    held, window = held_layers(smp, ws)
    out = relaxed_moduli(net, held=held, window=window)
    out.update(network=net, theta=theta, intact=intact)
    return out


def vertical_speeds(C, rho):
    """(c_qp, c_qs) for vertical propagation from Voigt moduli (Christoffel matrix
    [[C33, C23], [C23, C22]] for the direction (0, 1))."""
    lam = np.linalg.eigvalsh(np.array([[C[2, 2], C[1, 2]], [C[1, 2], C[1, 1]]]))
    return float(math.sqrt(lam[1] / rho)), float(math.sqrt(max(lam[0], 0.0) / rho))


def eq8_moduli(smp, material, pattern, n_bins):
    """Affine Eq. 8 for the sample (theory.moduli_tensor: exact Eq.-1 stiffness, bond shear,
    the sample's orientation weights) as Voigt moduli."""
    from .tables import theory_variants
    fab = theory_variants(smp, material, n_bins)["eq8_exact_shear_fabric"]
    return theory.voigt(theory.moduli_tensor(fab, pattern.bins(n_bins)[1]))


# --- the non-affine law's tensors, measured on a sample --------------------------------------------

def bin_pattern(values, name="bins"):
    """A damage pattern constant on each of len(values) equal bins of (-pi/2, pi/2]."""
    v = np.asarray(values, dtype=np.float64)
    n = v.size
    return damage.DamagePattern(lambda t: v[orientation_bins(t, n)], name,
                                {"kind": "bins", "beta": v.tolist()}, tuple(damage.bin_edges(n)[1:-1]))


def random_patterns(seed, count, n_bins, alpha=0.5, c2_max=0.25, c4_max=0.1):
    """`count` seeded random damage patterns, constant per bin: beta = c0 + c2 cos 2(theta - p2)
    + c4 cos 4(theta - p4) at the bin centres, c0 in U(0.05, 0.35), c2 in U(0, c2_max), c4 in
    U(0, c4_max), clipped to [0, 0.9 alpha]: isotropic to strongly anisotropic damage."""
    rng = np.random.default_rng(seed)
    t = damage.bin_centres(n_bins)
    out = []
    for k in range(count):
        c0, c2, c4 = rng.uniform(0.05, 0.35), rng.uniform(0.0, c2_max), rng.uniform(0.0, c4_max)
        p2, p4 = rng.uniform(0.0, np.pi, 2)
        beta = np.clip(c0 + c2 * np.cos(2 * (t - p2)) + c4 * np.cos(4 * (t - p4)), 0.0, 0.9 * alpha)
        out.append(bin_pattern(beta, f"random {seed}/{k}"))
    return out


def stiffness_basis(smp, material, n_basis=3, n_grid=24):
    """The law's stiffness basis for a sample's bonds: (deltas, k0, coef).  Basis bonds: equal
    radii at the stiffness floor delta_min (most bonds of a settled sample) and at the mean
    half-gaps of n_basis - 1 quantile groups of the others; k0 (3, n_bonds) the bonds' intact
    stiffnesses; coef (3, n_bonds, n_basis) their relative stiffness k_b(beta)/k_b(0) fitted on
    the basis' (`nonaffine.basis_coefficients`, beta in 0..0.95 alpha; Eq. 1's drop with beta
    depends on delta and the radii: k(0.4)/k(0) differs by over a third between delta = 0.1 and 0.5)."""
    _, d, delta = bond_geometry(smp)
    de = np.maximum(delta, material.delta_min)
    rest = de[de > material.delta_min * (1.0 + 1e-9)]
    deltas = [material.delta_min]
    if n_basis > 1 and rest.size:
        groups = np.array_split(np.sort(rest), n_basis - 1)
        deltas += [float(g.mean()) for g in groups if g.size]
    deltas = np.array(deltas)
    i, j = smp.bonds
    Ri, Rj = smp.rad[i][:, None], smp.rad[j][:, None]
    d_eff = stiffness_distance(Ri, Rj, d[:, None], material.delta_min)
    grid = np.linspace(0.0, 0.95 * material.alpha, n_grid)[None, :]
    k = np.stack(pair_stiffnesses_array(material.alpha, grid, Ri, Rj, d_eff, material.E_b, material.nu_b,
                                        material.stiffness))
    basis = relative_stiffness(grid, material.alpha, deltas[:, None], material.stiffness)
    return deltas, k[:, :, 0], basis_coefficients(k / k[:, :, :1], basis)


READINGS = ("energy", "secant")


def basis_weights(ref, beta_bins, material, basis, n_bins):
    """Each intact bond's stiffness in the law's basis, (3 kinds, n_bonds, n_basis): the
    weights of `stiffness_basis` scaled so that each bond's fitted stiffness is exact at the
    reference damage beta_bins (the law then reproduces the reference's moduli there)."""
    deltas, k0, coef = basis
    net, theta, ok = ref["network"], ref["theta"], ref["intact"]
    k0, coef = k0[:, ok], coef[:, ok]
    s_basis = relative_stiffness(np.asarray(beta_bins)[None, :], material.alpha, deltas[:, None], material.stiffness)
    s_fit = np.einsum("knc,kcn->kn", coef, s_basis[:, :, orientation_bins(theta, n_bins)])
    return k0[:, :, None] * coef * (net.k / (k0 * s_fit))[:, :, None]


def band_secant_tensors(ref, weights, window, n_bins):
    """T (n_bins, n_basis, 3, 3, 3) whose law equals the band's secant moduli (the long-wave
    reference, `long_wave_moduli`) at the reference damage: the band's virial stress is linear
    in the bond stiffnesses, C_sec = (1/A_w) sum_b w_b k_b sym(D_b (x) u_b S^-1) (D_b the bond's
    affine deformation, u_b its relaxed one, S the band's mean strain per imposed strain,
    w_b its share inside the band, normal and shear kinds; a bending moment carries no
    symmetric stress), and each bond's term, with u_b and S held at the reference, is its
    tangent.  Unlike the energy reading (`strain_concentration_tensors`) this is not an exact
    derivative, so it bounds nothing: it is a first-order expansion about each reference."""
    net, theta = ref["network"], ref["theta"]
    ww = window_weights(net, *window)
    area = net.width * (window[1] - window[0])
    _, D = bond_operators(net)
    u = np.einsum("knK,KJ->knJ", ref["deformations"], np.linalg.inv(ref["window_strain"]))
    per = np.einsum("knc,n,knI,knJ->nckIJ", weights / area, ww, D, u)
    per[:, :, 2] = 0.0
    per = 0.5 * (per + np.swapaxes(per, -1, -2))
    T = np.zeros((n_bins, weights.shape[2], 3, 3, 3))
    np.add.at(T, orientation_bins(theta, n_bins), per)
    return T


def tensors_at(ref, beta_bins, material, basis, n_bins, reading="energy", ws: WaveSettings = WaveSettings(), smp=None):
    """T (n_bins, n_basis, 3, 3, 3) from a `sample_reference` result whose damage is beta_bins
    per bin.  reading "energy": the Hellmann-Feynman derivatives of the whole sample's relaxed
    energy (the law equals `ref['relaxed']` at the reference and bounds it from above
    elsewhere); "secant": the band's secant moduli (`band_secant_tensors`: the law equals the
    long-wave reference at the reference; needs the sample `smp` for the band)."""
    w = basis_weights(ref, beta_bins, material, basis, n_bins)
    if reading == "secant":
        return band_secant_tensors(ref, w, held_layers(smp, ws)[1], n_bins)
    return strain_concentration_tensors(ref["theta"], ref["deformations"], w, ref["network"].area, n_bins)


def measure_tensors(smp, material, references, n_bins=36, n_basis=3, seed=None, ws: WaveSettings = WaveSettings(),
                    reading="energy"):
    """The non-affine law's tensors of a sample: one tangent per reference pattern (each
    constant per bin, e.g. `random_patterns`), measured by statics (`sample_reference`), in
    the given reading (`tensors_at`)."""
    if reading not in READINGS:
        raise ValueError(f"measure_tensors: reading must be one of {READINGS}, got {reading!r}")
    basis = stiffness_basis(smp, material, n_basis)
    T, B = [], []
    for pat in references:
        beta_bins = pat.bins(n_bins)[1]
        T.append(tensors_at(sample_reference(smp, material, pat, ws), beta_bins, material, basis, n_bins, reading,
                            ws, smp))
        B.append(beta_bins)
    info = {"sample": {k: smp.settings.get(k) for k in ("n", "width_diameters", "delta_max", "seed")},
            "particles": int(smp.n), "bonds": int(smp.n_bonds), "area": sample_area(smp),
            "references": [p.name for p in references], "material": material.to_dict(), "reading": reading}
    return NonAffineTensors(np.array(T), np.array(B), material.alpha, basis[0], material.stiffness,
                            int(smp.settings.get("seed", -1) if seed is None else seed), info)


def affine_tensors(smp, material, n_bins=36, n_basis=3):
    """The affine counterpart of `measure_tensors` (every bond follows the mean strain): the
    sample's own bonds in the law's bin form, for comparison on the same footing."""
    net, theta, intact = damaged_network(smp, material, 0.0)
    _, D = bond_operators(net)
    ref = {"network": net, "theta": theta, "intact": intact, "deformations": D}
    basis = stiffness_basis(smp, material, n_basis)
    T = tensors_at(ref, np.zeros(n_bins), material, basis, n_bins)
    return NonAffineTensors(T[None], np.zeros((1, n_bins)), material.alpha, basis[0], material.stiffness,
                            int(smp.settings.get("seed", -1)), {"affine": True})


# --- wave speeds against the static limit ---------------------------------------------------------

def long_wave_moduli(ref):
    """The long-wave reference of a `sample_reference` result: the window's secant moduli
    (its virial stress over its own mean strain), symmetrised, and their asymmetry
    |C - C^T| / |C| (a measure of the band's inhomogeneity)."""
    C = ref["window_secant"]
    return 0.5 * (C + C.T), float(np.abs(C - C.T).max() / np.abs(C).max())


def static_speeds(ref, rho):
    """Static-limit speeds sqrt(C / rho) (vertical qP, qS) of a `sample_reference` result: the
    long-wave reference (`long_wave_moduli`) and, for comparison, the window's energy per
    imposed strain (relaxed and affine) and the whole sample's relaxed moduli (held layers
    included)."""
    out = {"relaxed": vertical_speeds(long_wave_moduli(ref)[0], rho)}
    out.update({name: vertical_speeds(ref[key], rho) for name, key in (
        ("relaxed_energy", "window_relaxed"), ("affine", "window_affine"), ("relaxed_all", "relaxed"))})
    return out


def pulse_study(smp, material, pattern, pulses, waves=("p", "s"), ws: WaveSettings = WaveSettings(),
                windows=((0.2, 0.5), (0.5, 0.8))):
    """Measured speed over the static limit for pulses of t0 grain transit times (waves.wave_run
    with pulse_transits = t0), and the same signals picked over sub-windows of the height (the
    fit window's share).  Returns a list of dicts, one per wave and pulse; 'clean' is False when
    the pulse is longer than twice the distance from the top slab of the fit to the free top,
    so the reflection reaches that slab before the pulse's plateau ends and lifts its peak."""
    from .waves import wave_run
    ref = sample_reference(smp, material, pattern, ws)
    rho = bulk_density(smp, material)
    c = static_speeds(ref, rho)
    _, _, surface = sample_window(smp)
    travel = (surface - ws.drive_layer * float(np.mean(smp.rad))) / (2.0 * material.r_mean)
    rows = []
    for wave in waves:
        w = 0 if wave == "p" else 1
        for t0 in pulses:
            r = wave_run(smp, material, pattern, wave, replace(ws, pulse_transits=float(t0)))
            sub = {}
            for lo, hi in windows:
                try:
                    sub[f"{lo}-{hi}"] = measure_wave_speed(r["t"], r["signals"], r["positions"], ws.fraction,
                                                           (lo, hi))["speed"] / c["relaxed"][w]
                except ValueError:
                    sub[f"{lo}-{hi}"] = float("nan")
            # the pulse's length: t0 transits of the affine speed (the drive's clock) at the static speed
            length = float(t0) * c["relaxed"][w] / (r["affine_c_p"] if wave == "p" else r["affine_c_s"])
            rows.append({"pattern": pattern.name, "wave": wave, "pulse_transits": float(t0),
                         "pulse_diameters": length, "speed": r["speed"], **{f"static_{k}": v[w] for k, v in c.items()},
                         "over_static": r["speed"] / c["relaxed"][w],
                         "over_affine": r["speed"] / c["affine"][w], "over_static_windows": sub,
                         "beta_changed": r["beta_changed"], "steps": r["steps"],
                         "clean": bool(length < 2.0 * (1.0 - ws.interior[1]) * travel)})
    return rows


if __name__ == "__main__":      # python -m dem_validation.longwave: the study (longwave_study.main)
    from dem_validation.longwave_study import main
    raise SystemExit(main())

