"""Mesh objectivity of the continuum's softening: a tension bar on several meshes, without
regularisation, with the crack band ([material.griffith] band_length) and with the nonlocal
driving strain ([material.griffith] nonlocal_radius; docs/model.md section 6).

The bar: width W, height H, periodic sides, bottom held, top pulled up at a constant rate after a
smooth start, the cemented-granular law with Griffith growth in every element, and a weak row
(a larger initial crack) across mid-height to seed the band: one element row thick for the
local law and the crack band (whose band is one element), 1 mm thick (= the nonlocal radius) for
the nonlocal law, whose average would otherwise dilute a seed thinner than R more as h falls.
Reported per run: the peak of the mean axial stress, and the energy released by the law's crack
growth and the surface energy it was charged, both per unit width (J/m^2).  Meshes: "diagonal"
and "crossed" rectangles of spacing h, and "rotated" (a square lattice of spacing h turned 30
degrees, clipped to the bar, with boundary nodes every h, Delaunay) or "jittered" (grid points
moved at random by up to 0.3 h, seeded; Delaunay), the last two written to a gmsh file with
meshio and read back as a [mesh] kind = "file" mesh would be.

    python -m continuum.objectivity [--quick]

prints the refinement study (docs/model.md section 6 quotes it).
"""
import argparse
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from constitutive import damage, law, theory

from . import bcs, materials, mesh as mesh_mod
from .solver import InstabilityError, Solver

FABRIC = theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2,
                           bond_density=5.58 * 0.78 / (2 * np.pi * 0.5e-3 ** 2))
RHO = 2070.0
MESH_KINDS = ("diagonal", "crossed", "rotated", "jittered")
END_STRAIN = 15.0                          # the bar's final strain over the intact threshold strain
SETTLED_STRAIN = 2.0                       # ... or the released energy settled over this much pull
SPACINGS = (1e-3, 0.5e-3, 0.25e-3, 0.125e-3)   # the refinement study's element sizes h
# (label, Bar fields): no regularisation, the crack band over L = 2 mm and the nonlocal average over
# R = L / 2 = 1 mm (the average's support is L wide; docs/model.md section 6), seeded 1 mm thick
REGULARISATIONS = (("none", {}), ("band_length 2 mm", {"band_length": 2e-3}),
                   ("nonlocal_radius 1 mm", {"nonlocal_radius": 1e-3, "weak_width": 1e-3}))


@dataclass(frozen=True)
class Bar:
    """The tension bar's set-up (SI)."""
    width: float = 4e-3
    height: float = 8e-3
    beta0: float = 0.05
    beta_weak: float = 0.07          # initial crack in the weak row
    weak_width: float = None         # the weak row's height (m); None: one element row, h
    T: float = 0.5
    v_max: float = 300.0
    strain_rate: float = 20.0        # 1/s
    band_length: float = None        # None: no crack band
    nonlocal_radius: float = None    # None: a local driving strain (continuum.nonlocal_strain)
    seed: int = 1                    # "jittered" meshes
    safety: float = 0.8              # time step / critical step (the solver's default)


def delaunay_mesh(interior, bar: Bar, h):
    """Delaunay triangulation of the interior points plus boundary nodes every ~h on the four
    sides (the x sides at equal heights, so that they pair up periodically)."""
    import scipy.spatial
    nx, ny = max(1, round(bar.width / h)), max(1, round(bar.height / h))
    xs, ys = np.linspace(0.0, bar.width, nx + 1), np.linspace(0.0, bar.height, ny + 1)
    border = np.concatenate([np.column_stack([xs, np.zeros_like(xs)]), np.column_stack([xs, np.full_like(xs, bar.height)]),
                             np.column_stack([np.zeros(ny - 1), ys[1:-1]]),
                             np.column_stack([np.full(ny - 1, bar.width), ys[1:-1]])])
    X = np.concatenate([border, interior])
    tri = scipy.spatial.Delaunay(X).simplices
    a = X[tri]
    area = 0.5 * np.abs((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
                        - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1]))
    return mesh_mod.Mesh(X, tri[area > 1e-9 * h * h])


def interior_points(kind, bar: Bar, h):
    """The interior nodes of a "rotated" or "jittered" mesh, at least 0.3 h inside the bar."""
    n = int(2 * max(bar.width, bar.height) / h) + 2
    i, j = (g.ravel() for g in np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1)))
    if kind == "rotated":
        c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
        P = np.column_stack([h * (c * i - s * j), h * (s * i + c * j)]) + [0.5 * bar.width, 0.5 * bar.height]
    else:
        P = np.column_stack([h * i, h * j]).astype(float)
        P += np.random.default_rng(bar.seed).uniform(-0.3 * h, 0.3 * h, P.shape)
    m = 0.3 * h
    keep = (P[:, 0] > m) & (P[:, 0] < bar.width - m) & (P[:, 1] > m) & (P[:, 1] < bar.height - m)
    return P[keep]


def bar_mesh(kind, bar: Bar, h, folder=None):
    """The bar's mesh of the given kind and spacing h; "rotated" and "jittered" go through a
    gmsh 2.2 file (meshio) and `mesh.read`, as a [mesh] kind = "file" case does."""
    if kind not in MESH_KINDS:
        raise ValueError(f"mesh kind must be one of {MESH_KINDS}, got {kind!r}")
    if kind in ("diagonal", "crossed"):
        return mesh_mod.rectangle(0.0, bar.width, 0.0, bar.height, round(bar.width / h), round(bar.height / h),
                                  kind)
    import meshio
    m = delaunay_mesh(interior_points(kind, bar, h), bar, h)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        path = Path(tmp) / f"bar_{kind}.msh"
        meshio.write(str(path), meshio.Mesh(np.column_stack([m.X, np.zeros(m.n_nodes)]), [("triangle", m.tri)]),
                     file_format="gmsh22", binary=False)
        return mesh_mod.read(path)


def run_bar(msh, bar: Bar, h):
    """Pull the bar to END_STRAIN times the intact threshold strain eps_c (far enough for a crack
    band's tail, which opens its bins to ~L / band_tail times the threshold stretch, to cut the
    bar), or until the released energy has grown by less than 0.1 % over the last SETTLED_STRAIN
    eps_c of pull (a brittle band has cut the bar: stop before its severed elements fold), or until
    a severed element folds (InstabilityError: the energies of the last check are kept and `stop`
    says so).  Returns dict(peak_pa, released, surface (J/m^2, per unit width), elements, steps,
    damaged_rows (the height of the damaged zone over h), end_strain (over eps_c), stop)."""
    cen = msh.centroids()
    weak = np.abs(cen[:, 1] - 0.5 * bar.height) < 0.5 * (h if bar.weak_width is None else bar.weak_width)
    beta = np.tile(damage.isotropic(bar.beta0).bins(36)[1], (msh.n_elements, 1))
    beta[weak] = damage.isotropic(bar.beta_weak).bins(36)[1]
    g = law.GriffithParams(T=bar.T, v_max=bar.v_max, dbeta_max=0.01, band_length=bar.band_length,
                           nonlocal_radius=bar.nonlocal_radius)
    gl = law.GranularLaw(FABRIC, msh.n_elements, beta, n_theta=36, griffith=g)
    sim = Solver(msh, materials.Granular(gl, RHO), periodic=True, safety=bar.safety)
    # the threshold strain of the intact elements (f = A eps^2 in the vertical bins)
    intact = law.GranularLaw(FABRIC, 1, damage.isotropic(bar.beta0), n_theta=36,
                             griffith=law.GriffithParams(T=bar.T, v_max=bar.v_max))
    eps_c = 1.0 / math.sqrt(intact.voigt[0, 6])
    y = msh.X[:, 1]
    bottom, top = np.nonzero(y < 1e-9 * bar.height)[0], np.nonzero(y > bar.height * (1 - 1e-9))[0]
    for comp in "xy":
        sim.fixed(bottom, comp)
    sim.fixed(top, "x")
    v = bar.strain_rate * bar.height
    t_rise = 2.0 * bar.height / sim.c_max * 4
    sim.velocity_bc(top, "y", bcs.ramp(v, t_rise))
    t_end = END_STRAIN * eps_c / bar.strain_rate + 0.5 * t_rise
    window = SETTLED_STRAIN * eps_c / bar.strain_rate
    area = sim.area
    peak = 0.0
    books = []                      # (t, released, surface) every 10 steps
    stop = "end strain"
    sim.run(0.0)
    try:
        while sim.t < t_end:
            sim.advance(10)
            peak = max(peak, float(np.sum(area * sim.cauchy_stress()[:, 1]) / np.sum(area)))
            e = sim.energies()
            books.append((sim.t, e["released"], e["surface"]))
            past = [b for b in books if b[0] <= sim.t - window]
            if past and books[-1][1] > 0 and books[-1][1] - past[-1][1] < 1e-3 * books[-1][1]:
                stop = "released settled"
                break
    except InstabilityError as exc:   # a severed element folds: the energies of the last good check
        stop = f"stopped: {exc}"
    grown = law.damage_scalar(gl) - law.damage_scalar(gl).min()
    rows = cen[grown > 0.5 * grown.max(), 1] if grown.max() > 0 else np.zeros(1)
    t, released, surface = books[-1]
    return {"peak_pa": peak, "released": released / bar.width, "surface": surface / bar.width,
            "elements": msh.n_elements, "steps": sim.step, "damaged_rows": float(np.ptp(rows) / h + 1),
            "end_strain": (t - 0.5 * t_rise) * bar.strain_rate / eps_c, "stop": stop}


def study(spacings, kinds, bar: Bar, regularisations=REGULARISATIONS):
    """The runs of the refinement study: one row per (regularisation label, mesh kind, h)."""
    rows = []
    for label, fields in regularisations:
        b = Bar(**{**bar.__dict__, **fields})
        for kind in kinds:
            for h in spacings:
                r = run_bar(bar_mesh(kind, b, h), b, h)
                rows.append({"regularisation": label, "kind": kind, "h": h, **r})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m continuum.objectivity", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the two coarsest spacings only")
    a = ap.parse_args(argv)
    spacings = SPACINGS[:2] if a.quick else SPACINGS
    bar = Bar()
    print(f"tension bar {bar.width * 1e3:g} x {bar.height * 1e3:g} mm, periodic sides, rate {bar.strain_rate:g}/s, "
          f"T = {bar.T:g} J/m^2, beta0 = {bar.beta0:g}, weak row beta0 = {bar.beta_weak:g}")
    print("regularisation        mesh      h_mm  elements  peak_MPa  released_J/m2  surface_J/m2  released/surface  "
          "damaged_rows  end_strain  stop")
    for r in study(spacings, MESH_KINDS, bar):
        print(f"{r['regularisation']:20s}  {r['kind']:8s}  {r['h'] * 1e3:4.2f}  {r['elements']:8d}  {r['peak_pa'] / 1e6:8.3f}  "
              f"{r['released']:13.4f}  {r['surface']:12.4f}  {r['released'] / max(r['surface'], 1e-300):16.2f}  "
              f"{r['damaged_rows']:12.1f}  {r['end_strain']:10.1f}  {r['stop']}")


if __name__ == "__main__":
    main()
