"""Blocks of docs/dem.md section 10 (the long-wave reference and the non-affine law)."""
from .fmt import provenance, table
from .registry import block

LAW_NAMES = {"eq8": "Eq. 8 (exact, shear, fabric)", "affine_bonds": "affine sum of the bonds"}


def _law_name(name):
    if name in LAW_NAMES:
        return LAW_NAMES[name]
    return f"non-affine, {name.split('_')[1]} reference(s)"


@block("dem_longwave_samples", "dem_longwave")
def longwave_samples(e):
    rows = []
    for name, s in e["values"]["samples"].items():
        cost = "" if s["build_wall_s"] is None else f"{s['build_wall_s']:.0f} s ({s['settle_steps']:,} steps)"
        rows.append((name, f"{s['particles']:,}", f"{s['bonds']:,}",
                     f"{s['height_diameters']:.1f} x {s['width_diameters']:.0f}", cost))
    return (table(("sample", "disks", "bonds", "height x width (mean diameters)", "build (settling) wall time"), rows)
            + f"\n\n(seed {e['values']['seed']}; {provenance(e)}; one core, shared machine.)")


@block("dem_longwave_tensors", "dem_longwave")
def longwave_tensors(e):
    rows = []
    for name, s in e["values"]["samples"].items():
        for pat, v in s["patterns"].items():
            C = v["long_wave_GPa"]
            sp = v["static_speeds"]
            rows.append((name, pat, " ".join(f"{x:.3f}" for x in (C[0][0], C[1][1], C[2][2], C[0][1], C[0][2],
                                                                  C[1][2])),
                         f"{v['secant_asymmetry']:.3f}", f"{v['window_strain_e22']:.3f}",
                         " / ".join(f"{sp[k][0]:.0f} ({sp[k][1]:.0f})" for k in ("relaxed", "relaxed_energy",
                                                                               "relaxed_all", "affine"))))
    return (table(("sample", "pattern", "C11 C22 C33 C12 C13 C23 (GPa)", "asym.", "e22 share",
                   "c_p (c_s), m/s: long-wave / window energy / whole sample / affine"), rows)
            + f"\n\n({provenance(e)}.)")


@block("dem_longwave_pulses", "dem_longwave")
def longwave_pulses(e):
    from dem_validation.longwave_study import pulse_rows
    pulses = e["values"]["pulses"]
    rows = [(name, pat, wave, *(f"{x:.3f}" + ("" if ok else "*") for x, ok in ratios), " / ".join(f"{x:.3f}" for x in sub))
            for name, pat, wave, ratios, sub in pulse_rows(e["values"])]
    return (table(("sample", "pattern", "wave", *(f"t0 = {p}" for p in pulses),
                   "fit 0.2-0.5 / 0.5-0.8 (longest clean pulse)"), rows)
            + f"\n\n(measured speed / long-wave static speed; t0 in grain transit times; * the free top's "
              f"reflection reaches the fit window before the pulse's plateau ends; {provenance(e)}.)")


@block("dem_longwave_law", "dem_longwave")
def longwave_law(e):
    out = []
    for sample, law in e["values"]["law"].items():
        rows = []
        for set_name, laws in law["errors"].items():
            for name, st in laws.items():
                lw = st["vs_long_wave"]
                rows.append((set_name.replace("_", " "), _law_name(name), f"{st['mean']:.3f}",
                             f"{st['mae_percent']:.2f} %", f"{st['spread_percent']:.2f} %",
                             f"{st['max_percent']:.1f} %", f"{st['bound_slack']:+.4f}",
                             f"{lw['mae_percent']:.2f} % / {lw['spread_percent']:.2f} %"))
        out.append(f"Sample {sample}: {law['n_refs']} random reference patterns (seed {law['ref_seed']}), "
                   f"{law['n_bins']} bins, stiffness basis at half-gaps "
                   + ", ".join(f"{d:.3f}" for d in law["basis_deltas"]) + ":\n\n"
                   + table(("set", "law", "mean c/c_relaxed", "mean abs err", "spread", "max err",
                            "bound slack", "vs long-wave: err / spread"), rows))
    return "\n\n".join(out) + f"\n\n({provenance(e)}.)"


@block("dem_longwave_findings", "dem_longwave")
def longwave_findings(e):
    """The pulse table read out: ranges at the shortest and the longest clean pulse per sample,
    the sub-windows' trend, and what the energy per imposed strain would have said."""
    from dem_validation.longwave_study import pulse_rows
    v = e["values"]
    rows = pulse_rows(v)
    parts = []
    for name in v["pulses_by_sample"]:
        sel = [r for r in rows if r[0] == name]
        first = [r[3][0][0] for r in sel]
        last = [next(x for x, ok in reversed(r[3]) if ok) if any(ok for _, ok in r[3]) else r[3][0][0] for r in sel]
        farther = sum(1 for r in sel if r[4][1] > r[4][0])
        parts.append(f"sample {name}: {min(first):.3f}-{max(first):.3f} at t0 = {v['pulses'][0]}, "
                     f"{min(last):.3f}-{max(last):.3f} at the longest clean pulse, the upper half of the fit band "
                     f"faster than the lower in {farther} of {len(sel)} rows")
    samples = v["samples"]
    short, tall = next(iter(samples)), list(samples)[-1]

    def energy_over_secant(name):
        sp = [p["static_speeds"] for p in samples[name]["patterns"].values()]
        return [s["relaxed_energy"][0] / s["relaxed"][0] for s in sp]

    share = [p["window_strain_e22"] for p in samples[short]["patterns"].values()]
    t0 = 10 if 10 in v["pulses"] else v["pulses"][0]
    runs = [r for r in v["pulses_by_sample"][short] if r["pulse_transits"] == t0]
    over_energy = [r["speed"] / r["static_relaxed_energy"] for r in runs]
    over_lw = [r["over_static"] for r in runs]
    lat = {j: {r["wave"]: r for r in rows_} for j, rows_ in v["lattice_columns"].items()}
    perfect, jittered = lat["0.0"], lat["0.1"]
    lattice = (f"Lattice columns (80 rows, t0 = 20): the perfect lattice, whose static limit is exact, picks at "
               f"{perfect['p']['over_static']:.3f} (p) / {perfect['s']['over_static']:.3f} (s) of it; with jitter 0.1 "
               f"at {jittered['p']['over_static']:.3f} / {jittered['s']['over_static']:.3f} of its relaxed limit and "
               f"{jittered['p']['over_affine']:.3f} / {jittered['s']['over_affine']:.3f} of its affine one. ")
    return ("Measured over long-wave static speed, all patterns and both waves: " + "; ".join(parts) + ". " + lattice
            + f"On sample {short} the band takes {min(share):.3f}-{max(share):.3f} of the imposed e22, and the "
            f"energy per imposed strain puts the static p speed at "
            f"{min(energy_over_secant(short)):.3f}-{max(energy_over_secant(short)):.3f} of the long-wave one "
            f"({min(energy_over_secant(tall)):.3f}-{max(energy_over_secant(tall)):.3f} on sample {tall}); at the "
            f"default t0 = {t0} the measured speeds are {min(over_energy):.3f}-{max(over_energy):.3f} of that "
            f"reading and {min(over_lw):.3f}-{max(over_lw):.3f} of the long-wave one. The excess over the static "
            f"relaxed value of section 5 (the same energy-per-imposed-strain reading) is that reading's bias on "
            f"a short sample ({provenance(e)}).")
