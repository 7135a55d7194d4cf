"""Crack path of the continuum's band: does it run across the load, or along the mesh lines?

`continuum.objectivity`'s bar is seeded by a weak ROW, which fixes the band's direction in
advance.  Here the same bar (`objectivity.Bar`, `bar_mesh`, the same fabric and density) is seeded
by a small weak SPOT instead, a disk of radius ~ h at the centre whose elements start with the
larger crack beta_weak, and the band chooses its own path.  Three loadings:

- "bar": the bar pulled along y, its sides free (bottom held in y, one bottom node in x, top
  pulled up at a constant rate after a ramp): uniaxial stress, so the band should run along x.
- "plate": a square of side `Bar.width`, every boundary node driven with the velocity of a
  homogeneous uniaxial stress along phi (strain rate D = e (n n - nu t t), nu the intact law's
  plane-strain ratio C12 / C11): the band should run at phi + 90 degrees, whatever the mesh.
- "traction": the same square loaded instead by the tractions of that uniaxial stress on its
  sides (load control; two corner nodes pinned).
Both squares stop once the band has left the window below (an element outside it has grown a
damage of 0.5): the driven boundary would crack next, and the tractions tear the plate apart.
The law's 36 bins have centres at 2.5 + 5 k degrees, so a pull along y (or x) lies on a bin edge;
the squares' default phi = -27.5 / 27.5 lies on a bin centre.

The band: the elements whose grown damage (mean beta / alpha minus its initial value) exceeds half
the largest; its direction is the principal axis of their centroids (area-weighted PCA), as an
angle to x folded to (-90, 90] degrees, its length the spread of those centroids along that axis.
Only the elements within WINDOW x width of the centre count (the driven boundary of "plate"
cracks too once the band has cut it).  Also reported: the band's bond angle, the mean direction
of the bonds its elements' growth has cut (`law.damage_direction`): 90 degrees for mode-I
cracking under a pull along y, whatever direction the band itself runs.

    python -m continuum.crack_path [--quick]

prints one row per load, mesh kind and h: band angle, the expected one, the nearest mesh-line
direction, length, thickness, bond and strain angles, elements, peak stress.

Measured (tests/test_crack_path.py quotes the figures): pulled along y, the band runs along x
within atan(2 h / L) on the "crossed" mesh (exactly, by symmetry), on the 30-degree lattice and on
jittered meshes (whose scatter falls with h); on the "diagonal" mesh it tilts toward the mesh's
45-degree diagonal by 4-7 degrees.  Under the load turned to -27.5 degrees the lattice's band
turns with it, the "diagonal" mesh's runs along its diagonal (and under +27.5, near its 90-degree
line: mirrored loads crack asymmetrically), the "crossed" mesh's leans toward 45 degrees,
symmetrically.  In every band the bonds cut and the elements' largest strain lie within 7.5
degrees (1.5 bins) of the load's direction while the band runs up to 22 degrees off its expected
direction: the path (which neighbour fails next) leans on the mesh far more than the bins do.
Under "traction" the band fans out (thicker than 4 h at h = 0.25 mm) and a run may stop before
the band has crossed the window (an element near the boundary cracked first).
"""
import argparse
import math
from dataclasses import replace

import numpy as np

from constitutive import damage, law

from . import bcs, materials
from .objectivity import FABRIC, MESH_KINDS, RHO, Bar, bar_mesh
from .solver import Solver

LOADS = ("bar", "plate", "traction")
# the directions (degrees) of each mesh kind's element edges away from the boundary
MESH_LINES = {"diagonal": (0.0, 45.0, 90.0), "crossed": (0.0, 45.0, 90.0, 135.0),
              "rotated": (30.0, 75.0, 120.0, 165.0), "jittered": ()}
SPOT_RADIUS = 1.2      # the weak disk's radius over h: the centre element and its neighbours
STOP_FRACTION = 0.05   # a run stops once the mean stress along the load falls below this x its peak
STRAIN_CAP = 2.5       # ... or once the imposed strain reaches this x the strongest element's threshold
WINDOW = 0.4           # the band is measured on the elements within WINDOW x width of the centre
# the study's bar: a square, so that a band may run in any direction; a weak spot well below the
# intact strength and a slow pull (at 20/s, the objectivity study's rate, the band fans out into
# a wedge of partial damage once it has run about 1 mm)
PATH_BAR = Bar(width=8e-3, height=8e-3, beta_weak=0.2, strain_rate=5.0)


def fold_angle(deg):
    """An axis direction in degrees folded to (-90, 90]."""
    a = np.mod(np.asarray(deg, dtype=float) + 90.0, 180.0) - 90.0
    return np.where(a == -90.0, 90.0, a)


def axis_distance(a, b):
    """The angle (degrees, 0..90) between two undirected axes at a and b degrees."""
    d = np.mod(np.asarray(a, dtype=float) - b, 180.0)
    return np.minimum(d, 180.0 - d)


def nearest_mesh_line(kind, deg):
    """(direction, distance) of the mesh line of `kind` nearest to the axis at deg degrees
    (None, 90.0 for a jittered mesh, which has no lines)."""
    lines = MESH_LINES[kind]
    if not lines:
        return None, 90.0
    d = [float(axis_distance(deg, x)) for x in lines]
    k = int(np.argmin(d))
    return lines[k], d[k]


def band_axis(centroids, area, grown, inside=None):
    """The band of the elements (among `inside`, default all) whose grown damage exceeds half its
    maximum there: (angle, length, count, thickness) with angle the direction of the principal axis
    of their area-weighted centroids (degrees from x, folded to (-90, 90]), length their spread
    along it (m), thickness sqrt(12 x their variance across it) (m: a uniform strip's thickness;
    two crossing bands, an X whose axis PCA would still put between them, give a thick one)."""
    grown = np.where(np.ones(len(area), bool) if inside is None else inside, np.asarray(grown, dtype=float), 0.0)
    if not grown.max() > 0.0:
        return math.nan, 0.0, 0, 0.0
    band = grown > 0.5 * grown.max()
    P, w = centroids[band], area[band]
    mean = w @ P / w.sum()
    d = P - mean
    cov = (w[:, None] * d).T @ d / w.sum()
    vals, vecs = np.linalg.eigh(cov)
    axis = vecs[:, np.argmax(vals)]
    s = d @ axis
    return (float(fold_angle(math.degrees(math.atan2(axis[1], axis[0])))), float(np.ptp(s)), int(band.sum()),
            math.sqrt(12.0 * max(vals.min(), 0.0)))


def local_band_axes(centroids, damage, centre, r_min, r_max, probe, elongation=4.0, lower_only=True):
    """The local direction of the crack bands in an annulus around `centre` (a source's radial
    cracks): at every element with more than half the largest damage whose centroid lies within
    r_min..r_max of the centre (below it if lower_only: a buried source's spall layer above it
    is left out), the principal axis of the damaged centroids within `probe` of it, where they
    are line-like (the axes' variances differ by at least `elongation`).  Returns (band axis,
    radial axis), degrees, one pair per such element: axis_distance(band, radial) is how far a
    band strays from the radial direction, nearest_mesh_line how close it lies to a mesh line."""
    import scipy.spatial
    hot = np.asarray(damage) > 0.5 * np.max(damage)
    P = np.asarray(centroids, dtype=float)[hot]
    d = P - np.asarray(centre, dtype=float)
    r = np.hypot(d[:, 0], d[:, 1])
    keep = (r > r_min) & (r < r_max) & ((d[:, 1] < 0.0) if lower_only else True)
    tree = scipy.spatial.cKDTree(P)
    band, radial = [], []
    for i in np.nonzero(keep)[0]:
        nb = tree.query_ball_point(P[i], probe)
        if len(nb) < 6:
            continue
        Q = P[nb] - P[nb].mean(axis=0)
        vals, vecs = np.linalg.eigh(Q.T @ Q)
        if vals[1] < elongation * vals[0]:
            continue
        band.append(math.degrees(math.atan2(vecs[1, 1], vecs[0, 1])))
        radial.append(math.degrees(math.atan2(d[i, 1], d[i, 0])))
    return fold_angle(band), fold_angle(radial)


def mean_axis(deg, weights):
    """The weighted mean of undirected axes (degrees), averaged as doubled angles, folded to (-90, 90]."""
    a = np.radians(2.0 * np.asarray(deg, dtype=float))
    return float(fold_angle(0.5 * math.degrees(math.atan2(weights @ np.sin(a), weights @ np.cos(a)))))


def principal_strain_angle(sim):
    """Per element, the direction (degrees, (-90, 90]) of its largest principal small strain,
    sym grad u of the P1 element's displacements (sim.u, sim.gx, sim.gy)."""
    ue = sim.u[sim.tri]
    ux_x, ux_y = np.sum(ue[:, :, 0] * sim.gx, axis=1), np.sum(ue[:, :, 0] * sim.gy, axis=1)
    uy_x, uy_y = np.sum(ue[:, :, 1] * sim.gx, axis=1), np.sum(ue[:, :, 1] * sim.gy, axis=1)
    return fold_angle(0.5 * np.degrees(np.arctan2(ux_y + uy_x, ux_x - uy_y)))


def within(centroids, centre, radius):
    """The elements whose centroid lies within radius of centre."""
    return np.hypot(*(centroids - np.asarray(centre)).T) <= radius


def spot_law(n_elements, weak, bar: Bar):
    """The law of every element: an isotropic initial crack beta0, beta_weak in the weak spot,
    Griffith growth with the bar's T and v_max (and its band_length, if any)."""
    beta = np.where(weak[:, None], damage.isotropic(bar.beta_weak).bins(36)[1],
                    damage.isotropic(bar.beta0).bins(36)[1])
    g = law.GriffithParams(T=bar.T, v_max=bar.v_max, dbeta_max=0.01, band_length=bar.band_length)
    return law.GranularLaw(FABRIC, n_elements, beta, n_theta=36, griffith=g)


def uniaxial_stress_rate(phi_deg, rate, nu):
    """The velocity gradient (2x2, 1/s) of a homogeneous uniaxial stress along phi: D = rate
    (n n - nu t t), t the direction at phi + 90 degrees."""
    p = math.radians(phi_deg)
    n, t = np.array([math.cos(p), math.sin(p)]), np.array([-math.sin(p), math.cos(p)])
    return rate * (np.outer(n, n) - nu * np.outer(t, t))


def drive_bar(sim, X, bar: Bar, t_rise):
    """"bar": bottom held in y (and its node nearest the middle in x), top pulled up at
    strain_rate x height, reached over t_rise; the sides free."""
    y = X[:, 1]
    bottom, top = np.flatnonzero(y < 1e-9 * bar.height), np.flatnonzero(y > bar.height * (1 - 1e-9))
    sim.fixed(bottom, "y")
    sim.fixed(bottom[[np.argmin(np.abs(X[bottom, 0] - 0.5 * bar.width))]], "x")
    sim.velocity_bc(top, "y", bcs.ramp(bar.strain_rate * bar.height, t_rise))


def drive_plate(sim, X, bar: Bar, t_rise, phi_deg):
    """"plate": every boundary node of the square moves with v = D (x - centre), D the uniaxial
    stress rate along phi (`uniaxial_stress_rate`, nu the intact law's C12 / C11), reached over t_rise."""
    C = sim.material.law.voigt_max
    D = uniaxial_stress_rate(phi_deg, bar.strain_rate, C[0, 1] / C[0, 0])
    lo, hi = X.min(axis=0), X.max(axis=0)
    tol = 1e-9 * bar.width
    edge = np.flatnonzero(np.any((X < lo + tol) | (X > hi - tol), axis=1))
    v = (X[edge] - 0.5 * (lo + hi)) @ D.T
    for node, (vx, vy) in zip(edge, v):
        sim.velocity_bc([node], "x", bcs.ramp(vx, t_rise))
        sim.velocity_bc([node], "y", bcs.ramp(vy, t_rise))


def drive_traction(sim, X, bar: Bar, t_load, phi_deg, s_max):
    """"traction": the square's sides carry the traction sigma N of a uniaxial stress sigma = s n n
    along phi (N each side's outward normal), s rising linearly to s_max over t_load; the corner
    nodes nearest (0, 0) held in x and y and nearest (width, 0) in y (the load is self-equilibrated,
    so these carry no force until the plate cracks)."""
    p = math.radians(phi_deg)
    n = np.array([math.cos(p), math.sin(p)])
    edges = sim.mesh.boundary_edges()
    d = X[edges[:, 1]] - X[edges[:, 0]]
    normal = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    for N in ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)):
        side = edges[normal @ np.array(N) > 1.0 - 1e-9]
        sim.traction(side, (n @ np.array(N)) * n, bcs.ramp(s_max, t_load))
    lo, hi = X.min(axis=0), X.max(axis=0)
    a, b = np.argmin(np.hypot(*(X - lo).T)), np.argmin(np.hypot(*(X - [hi[0], lo[1]]).T))
    sim.fixed([a], "x")
    sim.fixed([a, b], "y")


def drive(sim, X, bar: Bar, load, phi_deg):
    """Apply the load's boundary conditions; returns the time at which the imposed strain reaches
    STRAIN_CAP x the strongest element's threshold (for "traction": the time at which the ramped
    stress reaches that strain's uniaxial stress)."""
    gl = sim.material.law
    t_rise = 8.0 * bar.height / sim.c_max
    # f = A eps^2 along the most tensile bin (law.griffith_bound): the strongest element cracks at 1 / sqrt(A)
    t_cap = STRAIN_CAP / math.sqrt(gl.voigt[:, 6].min()) / bar.strain_rate
    if load == "bar":
        drive_bar(sim, X, bar, t_rise)
    elif load == "plate":
        drive_plate(sim, X, bar, t_rise, phi_deg)
    else:
        C = gl.voigt_max
        E = C[0, 0] - C[0, 1] ** 2 / C[0, 0]         # uniaxial stress, plane strain
        drive_traction(sim, X, bar, t_cap, phi_deg, E * bar.strain_rate * t_cap)
        return t_cap
    return t_cap + 0.5 * t_rise


def pull(msh, bar: Bar, h, load="bar", phi_deg=90.0):
    """Pull the mesh (seeded by a weak disk of radius SPOT_RADIUS h at its centre) until the mean
    stress along the load falls below STOP_FRACTION x its peak or the strain reaches STRAIN_CAP x
    the strongest element's threshold ("plate", "traction": or the band has left the window).  load
    "bar" pulls along y (phi_deg must be 90); "plate" and "traction" along phi_deg.  Returns
    dict(angle (deg), length, thickness (m, `band_axis`), band (element count), bond_angle and
    strain_angle (deg: the mean direction of the bonds cut in the band and of its elements' largest
    principal strain), peak_pa, elements, steps, solver, law)."""
    if load not in LOADS:
        raise ValueError(f"load must be one of {LOADS}, got {load!r}")
    if load == "bar" and phi_deg != 90.0:
        raise ValueError(f"the bar is pulled along y: phi_deg must be 90, got {phi_deg!r}")
    cen = msh.centroids()
    centre = 0.5 * (msh.X.min(axis=0) + msh.X.max(axis=0))
    gl = spot_law(msh.n_elements, within(cen, centre, SPOT_RADIUS * h), bar)
    sim = Solver(msh, materials.Granular(gl, RHO))
    t_end = drive(sim, msh.X, bar, load, phi_deg)
    inside, outside = within(cen, centre, WINDOW * bar.width), lambda g: g[~inside]
    p = math.radians(phi_deg)
    nn = np.array([math.cos(p) ** 2, math.sin(p) ** 2, 2.0 * math.sin(p) * math.cos(p)])
    d0 = law.damage_scalar(gl)
    peak = 0.0
    sim.run(0.0)
    while sim.t < t_end:
        sim.advance(10)
        stress = float(sim.area @ (sim.cauchy_stress() @ nn) / sim.area.sum())
        peak = max(peak, stress)
        if stress < STOP_FRACTION * peak or (load != "bar" and np.any(outside(law.damage_scalar(gl) - d0) > 0.5)):
            break
    grown = law.damage_scalar(gl) - d0
    angle, length, count, thickness = band_axis(cen, sim.area, grown, inside)
    w = np.where(inside & (grown > 0.5 * grown[inside].max()), sim.area * grown, 0.0)
    return {"angle": angle, "length": length, "thickness": thickness, "band": count,
            "bond_angle": mean_axis(np.degrees(law.damage_direction(gl)), w) if count else math.nan,
            "strain_angle": mean_axis(principal_strain_angle(sim), w) if count else math.nan,
            "peak_pa": peak, "elements": msh.n_elements, "steps": sim.step, "solver": sim, "law": gl}


def case_mesh(kind, bar: Bar, h, load):
    """The mesh of a run: the bar, or for "plate" and "traction" the square of side bar.width."""
    shape = bar if load == "bar" else replace(bar, height=bar.width)
    return bar_mesh(kind, shape, h), shape


def crack_path(kind, h, bar: Bar = PATH_BAR, load="bar", phi_deg=90.0):
    """One run on a mesh of `kind` and spacing h; `pull`'s dict plus kind, h, phi_deg and the
    nearest mesh line (direction, distance in degrees) to the band."""
    msh, shape = case_mesh(kind, bar, h, load)
    r = pull(msh, shape, h, load, phi_deg)
    line, dist = nearest_mesh_line(kind, r["angle"])
    return {**r, "kind": kind, "h": h, "load": load, "phi_deg": phi_deg, "mesh_line": line, "line_distance": dist}


RUNS = (("bar", 90.0), ("plate", -27.5), ("plate", 27.5), ("traction", -27.5), ("traction", 27.5))


def study(spacings, bar: Bar = PATH_BAR):
    """The runs `main` prints: every (load, phi) of RUNS on every mesh kind and spacing; one
    `crack_path` dict per run (without the solver and law) plus the expected band angle."""
    for load, phi in RUNS:
        for kind in MESH_KINDS:
            for h in spacings:
                r = crack_path(kind, h, bar, load, phi)
                yield {**{k: v for k, v in r.items() if k not in ("solver", "law")},
                       "expected": float(fold_angle(phi + 90.0))}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m continuum.crack_path", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one spacing only")
    a = ap.parse_args(argv)
    spacings = (0.5e-3,) if a.quick else (0.5e-3, 0.25e-3)
    bar = PATH_BAR
    print(f"{bar.width * 1e3:g} mm wide, T = {bar.T:g} J/m^2, beta0 = {bar.beta0:g}, weak disk "
          f"(radius {SPOT_RADIUS:g} h) beta0 = {bar.beta_weak:g}, rate {bar.strain_rate:g}/s")
    print("load       phi  mesh      h_mm  angle_deg  expected  nearest_line  length_mm  thickness/h  bond_angle  "
          "strain_angle  band_el  elements  peak_MPa")
    for r in study(spacings, bar):
        line = "-" if r["mesh_line"] is None else f"{r['mesh_line']:g}"
        print(f"{r['load']:8s}  {r['phi_deg']:5g}  {r['kind']:8s}  {r['h'] * 1e3:4.2f}  {r['angle']:9.1f}  "
              f"{r['expected']:8.1f}  {line:>12s}  {r['length'] * 1e3:9.2f}  "
              f"{r['thickness'] / r['h']:11.2f}  {r['bond_angle']:10.1f}  {r['strain_angle']:12.1f}  "
              f"{r['band']:7d}  {r['elements']:8d}  {r['peak_pa'] / 1e6:8.3f}")


if __name__ == "__main__":
    main()
