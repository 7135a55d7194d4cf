"""The DEM's long-wave reference (docs/dem.md section 10): the relaxed (non-affine) moduli
tensor of a sample under a damage pattern, by statics (`statics.relaxed_moduli`), and the
wave speeds of the dynamic DEM as the pulse lengthens and the sample grows, against the static
limit sqrt(C_relaxed / rho).

    net = lattice_network(16, 16, jitter=0.05, seed=3)          # a periodic test network
    ref = sample_reference(smp, material, pattern)               # a DEM sample's relaxed tensor
    python -m dem_validation longwave [--heights 100,200] [--pulses 5,10,20,40,80] [--out DIR]

A DEM sample is periodic in x and has a bottom wall and a free top: the statics holds its
bottom layer (the wave experiments' driven layer) and a top layer of two mean radii at the
affine displacement, and the long-wave reference is averaged over the band the wave picking
uses (the interior 0.2..0.8 of the height above the driven layer), away from both.
"""
import math
from dataclasses import replace

import numpy as np

from constitutive import damage, theory
from constitutive.bond import pair_stiffnesses_array
from constitutive.nonaffine import (NonAffineTensors, orientation_bins, relative_stiffness,
                                    strain_concentration_tensors)
from continuum.picking import measure_wave_speed

from .dem import stiffness_distance
from .materials import Material
from .sample import bond_geometry, sample_statistics, sample_window
from .statics import BondNetwork, bond_operators, relaxed_moduli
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


def delta_classes(smp, material, n_classes=3):
    """(class of each bond, the classes' half-gaps): Eq. 1's stiffness falls with beta at a rate
    set by the half-gap (s(0.4) is 0.13 at delta = 0.1 and 0.18 at 0.5), so the law groups the
    bonds by it.  Class 0 holds the bonds at the stiffness floor (delta <= delta_min, stiffness
    at delta_min: most bonds of a settled sample); the others are split at quantiles of delta
    into n_classes - 1 classes, each represented by its mean half-gap."""
    de = np.maximum(bond_geometry(smp)[2], material.delta_min)
    floor = de <= material.delta_min * (1.0 + 1e-9)
    cls = np.zeros(de.size, np.int64)
    reps = [material.delta_min]
    rest = de[~floor]
    if n_classes > 1 and rest.size:
        edges = np.quantile(rest, np.linspace(0.0, 1.0, n_classes)[1:-1])
        cls[~floor] = 1 + np.searchsorted(edges, rest, side="right")
        reps += [float(rest[cls[~floor] == c].mean()) if np.any(cls[~floor] == c) else float(rest.mean())
                 for c in range(1, n_classes)]
    return cls, np.array(reps)


def tensors_at(ref, beta_bins, material, classes, deltas, n_bins):
    """T (n_bins, n_classes, 3, 3, 3) from a `sample_reference` result whose damage is
    beta_bins per bin; classes, deltas from `delta_classes`."""
    net, theta = ref["network"], ref["theta"]
    cls = classes[ref["intact"]]
    s_all = relative_stiffness(np.asarray(beta_bins)[None, :], material.alpha, deltas[:, None], material.stiffness)
    s = s_all[:, cls, orientation_bins(theta, n_bins)]
    return strain_concentration_tensors(theta, cls, ref["deformations"], net.k, s, net.area, n_bins, deltas.size)


def measure_tensors(smp, material, references, n_bins=36, n_classes=3, seed=None, ws: WaveSettings = WaveSettings()):
    """The non-affine law's tensors of a sample: one tangent per reference pattern (each
    constant per bin, e.g. `random_patterns`), measured by statics (`sample_reference`)."""
    classes, deltas = delta_classes(smp, material, n_classes)
    T, B = [], []
    for pat in references:
        beta_bins = pat.bins(n_bins)[1]
        T.append(tensors_at(sample_reference(smp, material, pat, ws), beta_bins, material, classes, deltas, n_bins))
        B.append(beta_bins)
    info = {"sample": {k: smp.settings.get(k) for k in ("n", "width_diameters", "delta_max", "seed")},
            "particles": int(smp.n), "bonds": int(smp.n_bonds), "area": sample_area(smp),
            "references": [p.name for p in references], "material": material.to_dict()}
    return NonAffineTensors(np.array(T), np.array(B), material.alpha, deltas, material.stiffness,
                            int(smp.settings.get("seed", -1) if seed is None else seed), info)


def affine_tensors(smp, material, n_bins=36, n_classes=3):
    """The affine counterpart of `measure_tensors` (every bond follows the mean strain): the
    sample's own bonds in the law's bin form, for comparison on the same footing."""
    net, theta, intact = damaged_network(smp, material, 0.0)
    _, D = bond_operators(net)
    ref = {"network": net, "theta": theta, "intact": intact, "deformations": D}
    classes, deltas = delta_classes(smp, material, n_classes)
    T = tensors_at(ref, np.zeros(n_bins), material, classes, deltas, n_bins)
    return NonAffineTensors(T[None], np.zeros((1, n_bins)), material.alpha, deltas, material.stiffness,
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
            rows.append({"pattern": pattern.name, "wave": wave, "pulse_transits": float(t0),
                         "pulse_diameters": float(t0) * r["speed"] / (r["affine_c_p"] if wave == "p" else r["affine_c_s"]),
                         "speed": r["speed"], **{f"static_{k}": v[w] for k, v in c.items()},
                         "over_static": r["speed"] / c["relaxed"][w],
                         "over_affine": r["speed"] / c["affine"][w], "over_static_windows": sub,
                         "beta_changed": r["beta_changed"], "steps": r["steps"],
                         "clean": bool(float(t0) * r["speed"] / (r["affine_c_p"] if wave == "p" else r["affine_c_s"])
                                       < 2.0 * (1.0 - ws.interior[1]) * travel)})
    return rows


# --- the non-affine law against the relaxed moduli on held-out patterns -----------------------------

def held_out_patterns():
    """The validation set: the 21 damage patterns of the paper's 42 rows (p and s each) and
    named patterns none of the calibration draws is: case 1 and case 2 turned by 30 and 45
    degrees, and isotropic beta0 = 0.4."""
    from .tables import paper_rows, row_pattern
    rows = [(row_pattern(r), r["wave"]) for r in paper_rows()]
    named = [damage.case1(0.05, 0.4, 0.0).rotated(30.0), damage.case1(0.05, 0.4, 0.0).rotated(45.0),
             damage.case2(0.05, 0.4, 45.0).rotated(30.0), damage.isotropic(0.4)]
    return rows, [(p, w) for p in named for w in ("p", "s")]


def law_errors(smp, material, laws, sets, n_bins=36, ws: WaveSettings = WaveSettings()):
    """For each named law (dict name -> function beta_bins -> Voigt C, or the string "eq8"),
    c_law / c_relaxed (vertical p or s, relaxed = `sample_reference`'s whole-sample relaxed
    moduli, the functional the tangents approximate) over each named set of (pattern, wave)
    pairs, also against the long-wave reference, and the bound's slack: the least eigenvalue of
    C_law - C_relaxed over C22 over the set's patterns (>= 0 for an upper bound).
    Returns {set: {law: stats}}."""
    rho = bulk_density(smp, material)
    cache = {}
    out = {}
    for set_name, pairs in sets.items():
        ratios = {name: [] for name in laws}
        lw_ratios = {name: [] for name in laws}
        slack = {name: np.inf for name in laws}
        for pat, wave in pairs:
            if pat.name not in cache:
                ref = sample_reference(smp, material, pat, ws)
                b = pat.bins(n_bins)[1]
                cache[pat.name] = (ref["relaxed"], long_wave_moduli(ref)[0],
                                   {n: (eq8_moduli(smp, material, pat, n_bins) if f == "eq8" else f(b))
                                    for n, f in laws.items()})
            C, Clw, Cl = cache[pat.name]
            w = 0 if wave == "p" else 1
            for name in laws:
                c = vertical_speeds(Cl[name], rho)[w]
                ratios[name].append(c / vertical_speeds(C, rho)[w])
                lw_ratios[name].append(c / vertical_speeds(Clw, rho)[w])
                slack[name] = min(slack[name], float(np.linalg.eigvalsh(Cl[name] - C).min() / C[1, 1]))
        out[set_name] = {name: {**ratio_stats(ratios[name]), "bound_slack": slack[name],
                                "vs_long_wave": ratio_stats(lw_ratios[name])} for name in laws}
    return out


def ratio_stats(v):
    """mean, mean |v - 1| (%), spread std/mean (%), largest |v - 1| (%) of speed ratios."""
    v = np.asarray(v, dtype=np.float64)
    return {"mean": float(v.mean()), "mae_percent": float(100 * np.mean(np.abs(v - 1))),
            "spread_percent": float(100 * v.std() / v.mean()), "max_percent": float(100 * np.max(np.abs(v - 1))),
            "n": int(v.size)}


# --- the study: python -m dem_validation.longwave ---------------------------------------------------

# disks per mean diameter squared of a settled sample: seed-1 builds 32 mean diameters wide of
# 3200 and 6400 disks stand 100.4 and 200.3 diameters tall; sets n for a requested height
DISKS_PER_D2 = 1.0
STUDY_PATTERNS = (damage.isotropic(0.05), damage.case1(0.05, 0.4, 0.0), damage.case2(0.05, 0.4, 60.0))


def tall_sample(out, height, width, seed):
    """Load out/sample_h{H}_w{W}_seed{S}.npz or build it (the sample tools, SampleSettings with
    n for `height` mean diameters, the 1042 preset's delta_max) and save it; build time in
    info['build_wall_s']."""
    import time

    from .errors import DEMInputError
    from .sample import Sample, SampleSettings, build_sample
    n = int(math.ceil(DISKS_PER_D2 * width * height))
    path = out / f"sample_h{height}_w{width}_seed{seed}.npz"
    want = {"n": n, "width_diameters": float(width), "seed": seed}
    if path.exists():
        smp = Sample.load(path)
        bad = {k: smp.settings.get(k) for k, v in want.items() if smp.settings.get(k) != v}
        if bad:
            raise DEMInputError(f"{path}: sample settings {bad} differ from {want}; use another --out or remove it")
        return smp
    t = time.perf_counter()
    smp = build_sample(SampleSettings(n=n, width_diameters=float(width), delta_max=0.5, seed=seed))
    smp.info["build_wall_s"] = time.perf_counter() - t
    smp.save(path)
    return smp


def sample_summary(smp, material, ws):
    """Size, build cost and the study patterns' tensors (GPa) and static speeds of a sample."""
    rho = bulk_density(smp, material)
    out = {"particles": int(smp.n), "bonds": int(smp.n_bonds),
           "height_diameters": float(sample_window(smp)[2] / (2 * material.r_mean)),
           "width_diameters": float(smp.width / (2 * material.r_mean)),
           "build_wall_s": smp.info.get("build_wall_s"), "settle_steps": smp.info.get("settle_steps"),
           "patterns": {}}
    for pat in STUDY_PATTERNS:
        ref = sample_reference(smp, material, pat, ws)
        C, asym = long_wave_moduli(ref)
        out["patterns"][pat.name] = {
            "long_wave_GPa": (C / 1e9).tolist(), "secant_asymmetry": asym,
            "relaxed_GPa": (ref["relaxed"] / 1e9).tolist(), "affine_GPa": (ref["affine"] / 1e9).tolist(),
            "virial_asymmetry": ref["virial_asym"], "window_strain_e22": float(ref["window_strain"][1, 1]),
            "static_speeds": static_speeds(ref, rho)}
    return out


def run_study(out, seed, heights, width, pulses, n_refs, ref_seed, material=Material(), ws=WaveSettings()):
    """Everything `python -m dem_validation.longwave` reports (a dict, also written to
    out/longwave.json; the law's tensors to out/nonaffine_tensors_SAMPLE.npz)."""
    from .__main__ import get_sample
    report = {"seed": seed, "pulses": list(pulses), "material": material.to_dict(), "wave_settings": ws.to_dict()}
    smp = get_sample(out / "sample_1042.npz", 1042, seed, {"preset": True, "seed": True})
    samples = [("1042", smp)] + [(f"h{h}", tall_sample(out, h, width, seed)) for h in heights]
    report["samples"] = {name: sample_summary(s, material, ws) for name, s in samples}
    report["pulses_by_sample"] = {name: [row for pat in STUDY_PATTERNS
                                         for row in pulse_study(s, material, pat, pulses, ws=ws)]
                                  for name, s in samples}
    report["law"] = {name: law_study(s, material, n_refs, ref_seed, seed, ws,
                                     out / f"nonaffine_tensors_{name}.npz")
                     for name, s in (samples[0], samples[-1])}
    return report


def law_study(smp, material, n_refs, ref_seed, seed, ws, path, n_bins=36):
    """Measure the law's tensors on `smp` (n_refs random references), save them to `path`, and
    the errors of Eq. 8, the affine bond sum and the law with the first 1, 4, 16, n_refs
    references on the held-out sets and on unseen random patterns."""
    from constitutive.nonaffine import save_tensors
    tensors = measure_tensors(smp, material, random_patterns(ref_seed, n_refs, n_bins, material.alpha), n_bins,
                              seed=seed, ws=ws)
    save_tensors(path, tensors)
    laws = {"eq8": "eq8", "affine_bonds": affine_tensors(smp, material, n_bins).moduli}
    for r in sorted({1, 4, 16, n_refs}):
        if r <= n_refs:
            laws[f"nonaffine_{r}"] = replace(tensors, tensors=tensors.tensors[:r], beta_ref=tensors.beta_ref[:r]).moduli
    rows, named = held_out_patterns()
    unseen = [(p, w) for p in random_patterns(ref_seed + 1000, 8, n_bins, material.alpha) for w in ("p", "s")]
    return {"n_refs": n_refs, "ref_seed": ref_seed, "n_bins": n_bins, "delta_classes": tensors.delta.tolist(),
            "file": str(path), "errors": law_errors(smp, material, laws, {"paper_rows": rows, "named": named,
                                                                          "random_unseen": unseen}, n_bins, ws)}


def pulse_rows(rep):
    """The pulse study by sample, pattern and wave: (sample, pattern, wave, [(measured / static,
    clean) per pulse], the sub-window ratios of the longest clean pulse)."""
    out = []
    for name, rows in rep["pulses_by_sample"].items():
        for pat in dict.fromkeys(r["pattern"] for r in rows):
            for wave in ("p", "s"):
                sel = [r for r in rows if r["pattern"] == pat and r["wave"] == wave]
                clean = [r for r in sel if r["clean"]] or sel[:1]
                out.append((name, pat, wave, [(r["over_static"], r["clean"]) for r in sel],
                            list(clean[-1]["over_static_windows"].values())))
    return out


def print_report(rep):
    """The study's figures as the tables of docs/dem.md section 10."""
    print("samples (seed %d): particles, bonds, height / width in mean diameters, build wall time" % rep["seed"])
    for name, s in rep["samples"].items():
        cost = "loaded" if s["build_wall_s"] is None else f"{s['build_wall_s']:.0f} s, {s['settle_steps']} settle steps"
        print(f"  {name:6s} {s['particles']:6d} {s['bonds']:6d}  {s['height_diameters']:6.1f} x "
              f"{s['width_diameters']:.0f}  ({cost})")
    print("long-wave reference (window secant, GPa: C11 C22 C33 C12 C13 C23), static speeds p / s (m/s): "
          "long-wave, window energy, whole-sample relaxed, affine")
    for name, s in rep["samples"].items():
        for pat, v in s["patterns"].items():
            C = np.array(v["long_wave_GPa"])
            sp = v["static_speeds"]
            print(f"  {name:6s} {pat:38s} " + " ".join(f"{x:6.3f}" for x in (C[0, 0], C[1, 1], C[2, 2], C[0, 1],
                                                                             C[0, 2], C[1, 2]))
                  + f"  asym {v['secant_asymmetry']:.3f}  e22 share {v['window_strain_e22']:.3f}  "
                  + "  ".join(f"{sp[k][0]:.0f}/{sp[k][1]:.0f}" for k in ("relaxed", "relaxed_energy", "relaxed_all",
                                                                        "affine")))
    pulses = rep["pulses"]
    print("measured speed / long-wave static speed, pulse t0 (grain transit times) = "
          + ", ".join(f"{p:g}" for p in pulses) + "   [sub-windows 0.2-0.5 | 0.5-0.8 at the longest clean pulse]")
    for name, pat, wave, ratios, sub in pulse_rows(rep):
        print(f"  {name:6s} {pat:38s} {wave}  " + " ".join(f"{x:.3f}" + (" " if ok else "*") for x, ok in ratios)
              + "   [" + " | ".join(f"{x:.3f}" for x in sub) + "]")
    print("  (* the free top's reflection reaches the fit window before the pulse's plateau ends)")
    for sample, law in rep["law"].items():
        print(f"non-affine law on sample {sample}: {law['n_refs']} random reference patterns (seed {law['ref_seed']}), "
              f"{law['n_bins']} bins, half-gap classes {', '.join(f'{d:.3f}' for d in law['delta_classes'])}; "
              f"c_law / c_relaxed: mean, mean |err| %, spread %, max |err| %  (mean |err| %, spread % against the "
              f"long-wave reference)")
        for set_name, laws in law["errors"].items():
            for name, st in laws.items():
                lwr = st["vs_long_wave"]
                print(f"  {set_name:14s} {name:14s} {st['mean']:.4f} {st['mae_percent']:6.2f} "
                      f"{st['spread_percent']:6.2f} {st['max_percent']:6.2f}  slack {st['bound_slack']:+.4f}  "
                      f"({lwr['mae_percent']:.2f}, {lwr['spread_percent']:.2f})")


def _int_list(lo, hi):
    import argparse

    def parse(text):
        try:
            vals = [int(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected comma-separated integers from {lo} to {hi}, got {text!r}") from None
        if not vals or min(vals) < lo or max(vals) > hi or len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"expected distinct integers from {lo} to {hi}, got {text!r}")
        return vals
    return parse


def main(argv=None):
    """python -m dem_validation.longwave [--out DIR] [--seed N] [--heights 100,200] [--width W]
    [--pulses 5,10,20,40] [--refs N] [--ref-seed N]; exit 0 done, 2 bad option or file, 3 a run
    went unstable."""
    import json
    import sys

    from constitutive.cli import OneLineParser, bounded_int

    from .__main__ import MAX_SEED, _jsonable, prepare_out
    from .errors import DEMInputError, UnstableRunError
    ap = OneLineParser(prog="python -m dem_validation.longwave",
                       description="relaxed long-wave moduli, wave speeds against them, the non-affine law")
    ap.add_argument("--out", default="out/dem_longwave", metavar="DIR")
    ap.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1, metavar="N")
    ap.add_argument("--heights", type=_int_list(40, 400), default=[100, 200], metavar="LIST",
                    help="tall samples, in mean diameters (default 100,200)")
    ap.add_argument("--width", type=bounded_int(8, 64), default=32, metavar="W", help="in mean diameters (32)")
    ap.add_argument("--pulses", type=_int_list(1, 200), default=[5, 10, 20, 40, 80], metavar="LIST",
                    help="pulse lengths t0 in grain transit times (default 5,10,20,40,80)")
    ap.add_argument("--refs", type=bounded_int(1, 256), default=64, metavar="N", help="reference patterns (64)")
    ap.add_argument("--ref-seed", type=bounded_int(0, MAX_SEED), default=11, metavar="N")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        out = prepare_out(args.out)
        rep = run_study(out, args.seed, args.heights, args.width, args.pulses, args.refs, args.ref_seed)
        (out / "longwave.json").write_text(json.dumps(rep, indent=1, default=_jsonable))
    except (DEMInputError, UnstableRunError) as exc:      # a bad option or file: 2; a run went unstable: 3
        print(f"error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, DEMInputError) else 3
    print_report(rep)
    print(f"wrote {out}/longwave.json, nonaffine_tensors_*.npz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
