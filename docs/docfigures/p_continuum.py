"""Producers for continuum/: every shipped case run by `python -m continuum run`, figures read
from its summary.json (and, for the damage figures, from its last .vtu)."""
import re
import shutil

import numpy as np

from .registry import producer

FIG = "docs/figures"
PVD_RE = re.compile(r'timestep="([^"]+)"[^>]*file="([^"]+)"')


def run_case(ctx, case, overrides=(), threads=1, tag=None):
    """`python -m continuum run cases/CASE --out W --quiet [--set ...]`; (summary, out folder)."""
    out = ctx.out(f"case_{tag or case}")
    args = ["-m", "continuum", "run", f"cases/{case}", "--out", out, "--quiet"]
    for o in overrides:
        args += ["--set", o]
    ctx.run(args, threads=threads)
    s = ctx.read_json(out / "summary.json")
    if s["status"] != "ok":
        raise ValueError(f"cases/{case}: status {s['status']}: {s['message']}")
    return s, out


def basics(s):
    """What every case reports, and its timing apart (timing is not reproducible)."""
    return {"n_elements": s["n_elements"], "steps": s["steps"], "t_final_s": s["t_final_s"],
            "energy_balance_error": s["energy_balance_error"], "max_damage": s["max_damage"],
            "damaged_elements": s["damaged_elements"],
            "timing": {"threads": s["threads"], "wall_s": s["wall_s"], "loop_s": s["loop_s"],
                       "ns_per_element_cycle": s["ns_per_element_cycle"]}}


def wave(s):
    return {"measured_speed_m_s": s["measured_speed_m_s"], "theory_speed_m_s": s["theory_speed_m_s"],
            "measured_over_theory": s["measured_over_theory"]}


def series(out, name):
    """[(time, path)] of a run's .vtu files, from its .pvd."""
    return [(float(t), out / f) for t, f in PVD_RE.findall((out / f"{name}.pvd").read_text())]


def cell_damage(path):
    """(centroids (n, 2), damage (n,)) of one .vtu."""
    import meshio
    m = meshio.read(path)
    xy = m.points[m.cells[0].data].mean(axis=1)[:, :2]
    return xy, np.asarray(m.cell_data["damage"][0])


def copy_png(s, dest):
    """Copy the run's last PNG snapshot to docs/figures/dest (if the run rendered any)."""
    if s.get("png"):
        shutil.copyfile(s["png"][-1], f"{FIG}/{dest}")
        return f"{FIG}/{dest}"
    return None


def wave_case(case, retest=False):
    @producer(f"case_{case}", f"python -m continuum run cases/{case}", retest=retest)
    def produce(ctx):
        """The measured wave speed beside the theory's (summary.json), steps, energy balance."""
        s, _ = run_case(ctx, case)
        v = {**basics(s), **wave(s)}
        print(f"  measured {v['measured_speed_m_s']:.2f} m/s, theory {v['theory_speed_m_s']:.2f} m/s")
        return v
    return produce


case_plane_wave_p = wave_case("plane_wave_p", retest=True)     # a few seconds: the one case the tests rerun
case_plane_wave_s = wave_case("plane_wave_s")

DENSITIES = (1038.5, 4154.0, 8308.0)


@producer("density_sweep", "python -m continuum run cases/plane_wave_p --set material.density=RHO "
                           f"(RHO = {', '.join(f'{d:g}' for d in DENSITIES)})")
def density_sweep(ctx):
    """The measured speed follows the theory's when only the density changes."""
    rows = []
    for rho in DENSITIES:
        s, _ = run_case(ctx, "plane_wave_p", [f"material.density={rho}"], tag=f"plane_wave_p_rho{rho:g}")
        rows.append({"density": rho, **wave(s)})
        print(f"  rho {rho:g}: measured {rows[-1]['measured_speed_m_s']:.2f}, theory {rows[-1]['theory_speed_m_s']:.2f}")
    return {"rows": rows}


@producer("case_plate_impact", "python -m continuum run cases/plate_impact")
def case_plate_impact(ctx):
    """Contact stress against rho c v / 2; where the spall band lies (cells whose damage rose
    by more than 0.05 in the last .vtu) against where the release waves meet."""
    s, out = run_case(ctx, "plate_impact")
    xy, d = cell_damage(series(out, "plate_impact")[-1][1])
    y = xy[:, 1]
    cracked = d > d.min() + 0.05
    rc = s["resolved_case"]
    flyer = rc["mesh"]["y_max"] - rc["sets"]["flyer"]["y_min"]          # the release waves meet one
    back = rc["mesh"].get("y_min", 0.0)                                 # flyer thickness from the back
    v = {**basics(s), "contact_stress_median_Pa": s["contact_stress_median_Pa"],
         "contact_stress_theory_Pa": s["contact_stress_theory_Pa"],
         "contact_over_theory": s["contact_stress_median_Pa"] / s["contact_stress_theory_Pa"],
         "spall_from_back_m": [float(y[cracked].min() - back), float(y[cracked].max() - back)],
         "spall_predicted_m": flyer, "cracked_cells": int(cracked.sum())}
    print(f"  contact {v['contact_over_theory']:.4f} of theory; spall {v['spall_from_back_m']} m, predicted {flyer} m")
    return v


@producer("case_brazilian_disk", "python -m continuum run cases/brazilian_disk")
def case_brazilian_disk(ctx):
    """When the damage appears (first output with a cell whose damage rose by more than 0.1),
    and the band's extent across and along the loaded (vertical) diameter."""
    s, out = run_case(ctx, "brazilian_disk")
    R = s["resolved_case"]["mesh"]["radius"]
    first = None
    for t, path in series(out, "brazilian_disk"):
        xy, d = cell_damage(path)
        cracked = d > d.min() + 0.1
        if first is None and cracked.any():
            first = t
    v = {**basics(s), "radius_m": R, "first_damage_output_s": first,
         "band_half_width_over_R": float(np.abs(xy[cracked, 0]).max() / R),
         "band_length_over_R": float(np.ptp(xy[cracked, 1]) / R), "cracked_cells": int(cracked.sum()),
         "output_every_s": s["resolved_case"]["output"]["every"], "png": copy_png(s, "brazilian_disk_damage.png")}
    print(f"  damage from t = {first} s; band |x| < {v['band_half_width_over_R']:.3f} R, "
          f"length {v['band_length_over_R']:.2f} R")
    return v


# the buried source at 8 mm elements, local and with the nonlocal driving strain over 2.5 elements
SOURCE_SETS = ("mesh.nx=500", "mesh.ny=250")
SOURCE_RADIUS = 0.02


@producer("buried_source_nonlocal", "python -m continuum run cases/buried_source --set mesh.nx=500 --set mesh.ny=250 "
          f"[--set material.griffith.nonlocal_radius={SOURCE_RADIUS:g}]; continuum.crack_path.local_band_axes",
          expensive=True)
def buried_source_nonlocal(ctx):
    """The buried source's radial cracks with and without the nonlocal driving strain: the final
    damage pictures and, below the hole, how far the local band directions stray from the radial
    one and how close they lie to the mesh's lines (0, 45, 90, 135 degrees)."""
    import meshio

    from continuum import crack_path as cp
    out = {}
    for key, extra in (("local", ()), ("nonlocal", (f"material.griffith.nonlocal_radius={SOURCE_RADIUS:g}",))):
        s, d = run_case(ctx, "buried_source", SOURCE_SETS + extra, threads=ctx.threads,
                        tag=f"buried_source_{key}")
        m = meshio.read(sorted((d / "vtu").glob("*.vtu"))[-1])
        tri = m.cells_dict["triangle"]
        cen = m.points[tri, :2].mean(axis=1)
        band, radial = cp.local_band_axes(cen, np.asarray(m.cell_data["damage"][0]).ravel(), (0.0, -0.5), 0.12, 0.3,
                                          0.04)
        to_mesh = np.array([cp.nearest_mesh_line("diagonal", b)[1] for b in band])
        v = {"elements": s["n_elements"], "damaged_elements": s["damaged_elements"], "points": int(len(band)),
             "off_radial_deg_median": float(np.median(cp.axis_distance(band, radial))),
             "to_mesh_line_deg_mean": float(to_mesh.mean()), "within_3_deg_of_a_mesh_line": float((to_mesh < 3.0).mean()),
             "ns_per_element_cycle": s["ns_per_element_cycle"], "png": copy_png(s, f"buried_source_{key}.png")}
        print(f"  {key}: {v['points']} band points, median {v['off_radial_deg_median']:.1f} deg off radial, "
              f"{v['to_mesh_line_deg_mean']:.1f} deg from a mesh line on average, "
              f"{100 * v['within_3_deg_of_a_mesh_line']:.0f} % within 3 deg")
        out[key] = v
    even = np.array([cp.nearest_mesh_line("diagonal", a)[1] for a in np.linspace(-90.0, 90.0, 3600, endpoint=False)])
    out["evenly_spread"] = {"to_mesh_line_deg_mean": float(even.mean()), "within_3_deg_of_a_mesh_line": float((even < 3.0).mean())}
    return out


@producer("case_buried_source", "python -m continuum run cases/buried_source", expensive=True)
def case_buried_source(ctx):
    """The 1e6-element case: size, steps, wall time on ctx.threads threads, cracked share."""
    s, _ = run_case(ctx, "buried_source", threads=ctx.threads)
    v = {**basics(s), "damaged_fraction": s["damaged_elements"] / s["n_elements"],
         "png": copy_png(s, "buried_source_damage.png")}
    t = v["timing"]
    print(f"  {v['n_elements']} elements, {v['steps']} steps, {t['wall_s']:.1f} s wall on {t['threads']} threads")
    return v


@producer("case_lamb_line_load", "python -m continuum run cases/lamb_line_load [--set mesh.order=2] && "
          "python -m continuum.lamb RESULTS")
def case_lamb_line_load(ctx):
    """Lamb's problem at the shipped mesh, P1 and T6: the relative L2 error of the surface
    velocities against the exact solution (continuum.lamb.compare), all receivers and each."""
    from continuum import lamb
    v = {}
    for order in (1, 2):
        s, out = run_case(ctx, "lamb_line_load", [f"mesh.order={order}", "output.vtu=false"],
                          tag=f"lamb_line_load_p{order}")
        setup, t, v_run, v_ex, e = lamb.compare(out)
        each = [100 * lamb.l2_error(t, v_run[k:k + 1], v_ex[k:k + 1]) for k in range(len(setup["x"]))]
        v[f"p{order}"] = {"n_elements": s["n_elements"], "n_nodes": s["n_nodes"], "steps": s["steps"],
                          "error_pct": 100 * e, "receivers_mm": [1e3 * x for x in setup["x"]],
                          "receiver_error_pct": each, "window_end_us": 1e6 * float(t[-1])}
        print(f"  P{order}: {s['n_elements']} elements, L2 error {100 * e:.3f} %")
    return v


@producer("t6_dispersion", "python tests/test_continuum_t6.py")
def t6_dispersion(ctx):
    """Bloch phase speeds of the lumped P1 and T6 unit cells per elements per wavelength, and the
    standing wave's L2 errors and orders (what the dispersion and convergence tests check)."""
    import re
    out = ctx.run(["tests/test_continuum_t6.py"], threads=1)
    speeds, l2 = {}, {}
    for m in re.finditer(r"^(P1|T6) ([ps])\s+([\d. ]+)$", out, re.M):
        speeds[f"{m[1]}_{m[2]}"] = [float(x) for x in m[3].split()]
    for m in re.finditer(r"^(P1|T6) ([\de.\- ]+) orders ([\d. ]+)$", out, re.M):
        l2[m[1]] = {"errors": [float(x) for x in m[2].split()], "orders": [float(x) for x in m[3].split()]}
    if len(speeds) != 4 or len(l2) != 2:
        raise ValueError(f"python tests/test_continuum_t6.py: unexpected output:\n{out}")
    return {"per_wavelength": [2, 4, 8, 16], "phase_speed": speeds, "standing_wave_ny": [5, 10, 20, 40],
            "standing_wave": l2}


@producer("crack_path", "python -m continuum.crack_path", expensive=True)
def crack_path(ctx):
    """The crack-path study (continuum.crack_path.study, what the command prints): a band seeded
    by a weak spot on four mesh kinds and two spacings, under a pull and turned loads."""
    import time

    from continuum import crack_path as cp
    t = time.perf_counter()
    keep = ("load", "phi_deg", "kind", "h", "angle", "expected", "mesh_line", "line_distance", "length",
            "thickness", "bond_angle", "strain_angle", "band", "elements", "peak_pa")
    rows = [{k: (float(r[k]) if isinstance(r[k], (float, np.floating)) else r[k]) for k in keep}
            for r in cp.study((0.5e-3, 0.25e-3))]
    for r in rows:
        print(f"  {r['load']} {r['phi_deg']:g} {r['kind']} h {r['h'] * 1e3:g} mm: band {r['angle']:.1f} deg "
              f"(expected {r['expected']:.1f}), bonds cut at {r['bond_angle']:.1f}")
    return {"rows": rows, "timing": {"wall_s": time.perf_counter() - t}}


@producer("objectivity", "python -m continuum.objectivity", expensive=True)
def objectivity(ctx):
    """The softening's refinement study (continuum.objectivity.study, the function the command
    prints): a periodic tension bar on four mesh kinds and four spacings, unregularised, with
    band_length and with nonlocal_radius; per run the peak stress and the released and surface
    energies."""
    import time

    from continuum import objectivity as obj
    t = time.perf_counter()
    rows = obj.study(obj.SPACINGS, obj.MESH_KINDS, obj.Bar())
    keep = ("regularisation", "kind", "h", "elements", "peak_pa", "released", "surface", "damaged_rows")
    return {"bar": {k: v for k, v in obj.Bar().__dict__.items() if isinstance(v, (int, float))},
            "end_strain": obj.END_STRAIN,
            "rows": [{k: (float(r[k]) if isinstance(r[k], (float, np.floating)) else r[k]) for k in keep}
                     for r in rows], "timing": {"wall_s": time.perf_counter() - t}}
