"""Blocks from the continuum case runs (README, docs/continuum.md)."""
from .fmt import f, provenance, signed_pct, table, thousands
from .registry import block


def _threads(n):
    return f"{n} thread" + ("" if n == 1 else "s")


def speeds(e):
    v = e["values"]
    return (f"{f(v['measured_speed_m_s'])} m/s against the theory's {f(v['theory_speed_m_s'])} m/s "
            f"({signed_pct(v['measured_over_theory'])})")


def density_text(e):
    rows = e["values"]["rows"]
    return (" / ".join(f"{r['density']:g}" for r in rows) + " kg/m^3 give "
            + " / ".join(f(r["measured_speed_m_s"]) for r in rows) + " m/s against "
            + " / ".join(f(r["theory_speed_m_s"]) for r in rows))


def spall_text(e):
    v = e["values"]
    lo, hi = (1e3 * x for x in v["spall_from_back_m"])
    return (f"a contact stress {signed_pct(v['contact_over_theory'])} from rho c v / 2 "
            f"({v['contact_stress_median_Pa'] / 1e6:.2f} against {v['contact_stress_theory_Pa'] / 1e6:.2f} MPa) and a "
            f"spall band {lo:.1f}-{hi:.1f} mm from the target's back where {1e3 * v['spall_predicted_m']:.1f} mm is "
            "predicted")


def brazilian_text(e):
    v = e["values"]
    return (f"damage along the loaded diameter from the output at t = {1e6 * v['first_damage_output_s']:.0f} us "
            f"(outputs every {1e6 * v['output_every_s']:.0f} us); at the end {v['cracked_cells']} cells, all within "
            f"abs(x) < {v['band_half_width_over_R']:.2f} R of the diameter, over {v['band_length_over_R']:.2f} R of it; "
            f"energy balance error {v['energy_balance_error']:.1e}")


def load(e):
    """The load average around a timed run, as figures.json recorded it."""
    la = e["environment"]["load_average"]
    la = la if isinstance(la, list) else [la]
    return "load average " + " -> ".join(f"{x:.1f}" for x in la) + f" on {e['environment']['cpus']} cores"


def buried_text(e):
    v = e["values"]
    t = v["timing"]
    return (f"{v['steps']} steps, {t['wall_s']:.0f} s wall on {_threads(t['threads'])} at {load(e)} "
            f"({t['ns_per_element_cycle']:.0f} ns per element-cycle with output), "
            f"{100 * v['damaged_fraction']:.1f} % of the elements cracked, energy balance error "
            f"{100 * abs(v['energy_balance_error']):.2f} %")


@block("readme_buried_source", "case_buried_source")
def readme_buried_source(e):
    v = e["values"]
    t = v["timing"]
    return (f"{thousands(v['n_elements'])} triangles: a pressurised borehole under a free surface, radial cracking "
            f"and surface spall: {v['steps']} steps in {t['wall_s']:.0f} s wall on {_threads(t['threads'])}, "
            f"{load(e)} ({provenance(e)})")


@block("readme_continuum_cases", "case_plane_wave_p", "case_plane_wave_s", "density_sweep", "case_plate_impact")
def readme_continuum_cases(p, s, d, pi):
    return (f"\n`python -m continuum run cases/plane_wave_p` measures {speeds(p)}; `plane_wave_s` "
            f"{speeds(s)}; `--set material.density=` {density_text(d)} (the speed follows the theory, nothing is "
            f"hard-coded). `plate_impact` gives {spall_text(pi)}. ({provenance(p, s, d, pi)}.)\n")


@block("continuum_cases_table", "case_plane_wave_p", "density_sweep", "case_plane_wave_s", "case_plate_impact",
       "case_brazilian_disk", "case_buried_source")
def continuum_cases_table(p, d, s, pi, bd, bs):
    rows = [
        ("`plane_wave_p`", "p-pulse up a periodic column of damaged granular rock (case 1 damage), absorbing top",
         f"{speeds(p)}; with `--set material.density=` {density_text(d)} m/s"),
        ("`plane_wave_s`", "the same, s-pulse", speeds(s)),
        ("`plate_impact`", "flyer on a target of the same granular rock, Griffith on, periodic sides",
         spall_text(pi) + "; the flyer separates when its release wave returns"),
        ("`brazilian_disk`", "disk squeezed by pressure on two arcs, Griffith and crack closure on",
         brazilian_text(bd)),
        ("`buried_source`", f"{thousands(bs['values']['n_elements'])} triangles: a borehole under a free surface, "
                            "pressure pulse, dashpots on sides and bottom",
         "radial cracks around the hole and a spall layer under the surface; " + buried_text(bs)),
    ]
    return ("\n" + table(("case", "what", "measured"), rows) + "\n\nMeasured by "
            + provenance(p, d, s, pi, bd, bs) + " (`--quiet`, `NUMBA_NUM_THREADS=1` except where stated).\n")


@block("lamb_case", "case_lamb_line_load")
def lamb_case(e):
    v = e["values"]
    lines = []
    for order, name in (("p1", "3-node (P1)"), ("p2", "6-node (T6, `--set mesh.order=2`)")):
        r = v[order]
        each = ", ".join(f"{x:+.0f} mm {err:.2f} %" for x, err in zip(r["receivers_mm"], r["receiver_error_pct"]))
        lines.append(f"- {name}: {thousands(r['n_elements'])} elements, {thousands(r['n_nodes'])} nodes, "
                     f"{r['steps']} steps: relative L2 error **{r['error_pct']:.3f} %** over the window to "
                     f"{r['window_end_us']:.2f} us (receivers: {each})")
    return f"\nThe shipped mesh ({provenance(e)}):\n\n" + "\n".join(lines) + "\n"


@block("t6_dispersion_table", "t6_dispersion")
def t6_dispersion_table(e):
    v = e["values"]
    names = {"P1_p": "P1, p", "P1_s": "P1, s", "T6_p": "T6, p", "T6_s": "T6, s"}
    rows = [(names[k],) + tuple(f"{x:.4f}" for x in v["phase_speed"][k]) for k in names]
    sw = v["standing_wave"]
    conv = "; ".join(f"{k} " + ", ".join(f"{x:.2g}" for x in sw[k]["errors"]) + " (orders "
                     + ", ".join(f"{x:.2f}" for x in sw[k]["orders"]) + ")" for k in ("P1", "T6"))
    return ("\nPhase speed over c of plane waves along x on the right-triangle mesh (the lumped-mass unit "
            f"cell's Bloch eigenvalue; {provenance(e)}):\n\n"
            + table(("elements per wavelength",) + tuple(str(n) for n in v["per_wavelength"]), rows)
            + "\n\n**Convergence**: relative L2 error of a standing p-wave after a quarter period, ny = "
            + ", ".join(str(n) for n in v["standing_wave_ny"]) + f": {conv}.\n")


@block("objectivity_table", "objectivity")
def objectivity_table(e):
    """The refinement study: per regularisation and mesh kind, the spacings side by side, the
    damaged zone's height in elements and in mm."""
    rows = e["values"]["rows"]
    groups = {}
    for r in rows:
        groups.setdefault((r["regularisation"], r["kind"]), []).append(r)
    out = []
    for (L, kind), rs in groups.items():
        rs = sorted(rs, key=lambda r: -r["h"])
        fine = [100 * (rs[-1][k] / rs[-2][k] - 1) for k in ("peak_pa", "released")]
        out.append((L, kind, " / ".join(f"{r['h'] * 1e3:g}" for r in rs),
                    " / ".join(f"{r['peak_pa'] / 1e6:.2f}" for r in rs),
                    " / ".join(f"{r['released']:.2f}" for r in rs), f"{fine[0]:+.1f} % / {fine[1]:+.1f} %",
                    " / ".join(f"{r['surface']:.2f}" for r in rs),
                    " / ".join(f"{r['damaged_rows']:.1f}" for r in rs),
                    " / ".join(f"{r['damaged_rows'] * r['h'] * 1e3:.1f}" for r in rs)))
    b = e["values"]["bar"]
    return (table(("regularisation", "mesh", "h (mm)", "peak (MPa)", "released (J/m^2)",
                   "two finest: peak / released", "surface (J/m^2)", "damaged element rows", "damaged height (mm)"),
                  out)
            + f"\n\n(tension bar {b['width'] * 1e3:g} x {b['height'] * 1e3:g} mm, periodic sides, pulled at "
              f"{b['strain_rate']:g}/s to {e['values']['end_strain']:g} times the threshold strain, T = {b['T']:g} J/m^2, "
              f"beta0 = {b['beta0']:g} with a weak row at {b['beta_weak']:g} (one element thick, 1 mm with the nonlocal "
              f"law); energies per unit width; "
              f"{provenance(e)}.)")


@block("crack_path_table", "crack_path")
def crack_path_table(e):
    """The crack-path study: per load and mesh kind, the band's angle at the two spacings beside the
    expected one, the nearest mesh line and the angle of the bonds cut."""
    groups = {}
    for r in e["values"]["rows"]:
        groups.setdefault((r["load"], r["phi_deg"], r["kind"]), []).append(r)
    out = []
    for (load, phi, kind), rs in groups.items():
        rs = sorted(rs, key=lambda r: -r["h"])
        line = rs[-1]["mesh_line"]
        out.append((load, f"{phi:g}", kind, f"{rs[0]['expected']:.1f}",
                    " / ".join(f"{r['angle']:.1f}" for r in rs), "-" if line is None else f"{line:g}",
                    " / ".join(f"{r['bond_angle']:.1f}" for r in rs),
                    " / ".join(f"{r['thickness'] / r['h']:.1f}" for r in rs)))
    hs = sorted({r["h"] for r in e["values"]["rows"]}, reverse=True)
    return ("\n" + table(("load", "load angle (deg)", "mesh", "band expected (deg)",
                          "band angle, h = " + " / ".join(f"{h * 1e3:g}" for h in hs) + " mm",
                          "nearest mesh line (finest)", "bonds cut (deg)", "band thickness / h"), out)
            + f"\n\n(band: the elements with more than half the largest grown damage near the centre, its "
              f"angle the principal axis of their centroids; `bar`: pulled along y, sides free; `plate`: "
              f"boundary driven with a uniaxial stress's velocity; `traction`: its tractions; "
              f"{provenance(e)}.)\n")


@block("buried_source_nonlocal", "buried_source_nonlocal")
def buried_source_nonlocal(e):
    """The two damage pictures and the band-direction figures, local beside nonlocal."""
    v = e["values"]
    lo, nl = v["local"], v["nonlocal"]
    line = lambda x: (f"{x['points']} band points, median {x['off_radial_deg_median']:.1f} degrees off the radial "  # noqa: E731
                      f"direction, on average {x['to_mesh_line_deg_mean']:.1f} degrees from the nearest mesh line, "
                      f"{100 * x['within_3_deg_of_a_mesh_line']:.0f} % within 3 degrees of one; "
                      f"{x['ns_per_element_cycle']:.1f} ns per element-cycle")
    return (f"\n![buried source, local law]({lo['png']})\n![buried source, nonlocal_radius]({nl['png']})\n\n"
            f"(`cases/buried_source` at 8 mm elements, {lo['elements']:,} triangles, the end of the run; above: the "
            f"local law, below: nonlocal_radius = 20 mm, 2.5 elements.  Below the hole, 0.12 to 0.3 m from its centre, "
            f"the local direction of the damaged bands (`crack_path.local_band_axes`): local {line(lo)}; nonlocal "
            f"{line(nl)}; directions spread evenly would lie {v['evenly_spread']['to_mesh_line_deg_mean']:.1f} degrees "
            f"from the nearest line on average, {100 * v['evenly_spread']['within_3_deg_of_a_mesh_line']:.0f} % within "
            f"3 degrees; {provenance(e)}.)\n")
