"""The continuum's crack path (continuum.crack_path): a square bar seeded by a weak disk, pulled
along y with free sides, must crack across the load, not along the mesh lines; the full table:
python -m continuum.crack_path.

Tolerance: the band is one to two elements wide, so the centre line at each of its ends is known
to about h, and its axis over a length L to atan(2 h / L) (8.9-9.3 degrees at h = 0.5 mm,
4.5-4.6 at h = 0.25 mm for the measured L = 6.0-6.4 mm)."""
import functools
import math

import numpy as np
import pytest

from continuum import crack_path as cp
from continuum import mesh as mesh_mod
from continuum import objectivity as obj

BIN_WIDTH = 180.0 / 36     # the law's orientation bins (degrees)


@functools.lru_cache(maxsize=None)
def run(kind, h, load="bar", phi=90.0):
    r = cp.crack_path(kind, h, cp.PATH_BAR, load, phi)
    return {k: v for k, v in r.items() if k not in ("solver", "law")}


def tolerance(r):
    return math.degrees(math.atan(2.0 * r["h"] / r["length"]))


def edge_directions(msh, margin):
    """The directions (degrees, [0, 180)) of the edges of the elements whose centroid lies more
    than margin inside the mesh's bounding box."""
    cen, lo, hi = msh.centroids(), msh.X.min(axis=0), msh.X.max(axis=0)
    tri = msh.tri[np.all((cen > lo + margin) & (cen < hi - margin), axis=1)]
    d = np.concatenate([msh.X[tri[:, b]] - msh.X[tri[:, a]] for a, b in ((0, 1), (1, 2), (2, 0))])
    return np.mod(np.degrees(np.arctan2(d[:, 1], d[:, 0])), 180.0)


def test_band_axis_of_a_known_line():
    """Elements on a line at 120 degrees, 1 mm apart over 6 mm, the band; off-line elements with
    less than half the largest grown damage, not: the axis at 120 -> -60 degrees, length 6 mm."""
    t = np.arange(7) * 1e-3
    on = np.column_stack([np.cos(np.radians(120.0)) * t, np.sin(np.radians(120.0)) * t]) + [5e-3, 1e-3]
    off = np.array([[0.0, 0.0], [9e-3, 9e-3], [1e-3, 8e-3]])
    angle, length, n, thick = cp.band_axis(np.concatenate([on, off]), np.ones(10), np.r_[np.full(7, 0.8), 0.3, 0.39, 0.1])
    assert angle == pytest.approx(-60.0, abs=1e-9) and length == pytest.approx(6e-3, rel=1e-12) and n == 7
    assert thick < 1e-9              # sqrt of a round-off variance (m^2 ~ 1e-21)
    # a 6 mm strip of thickness 0.6 mm, filled by 61 rows at the centres of equal slabs: thickness 0.6 mm
    rows = (np.arange(61) - 30) * 0.6e-3 / 61
    strip = np.array([[x, y] for x in np.linspace(0.0, 6e-3, 41) for y in rows])
    assert cp.band_axis(strip, np.ones(len(strip)), np.ones(len(strip)))[3] == pytest.approx(0.6e-3, rel=1e-3)
    assert math.isnan(cp.band_axis(on, np.ones(7), np.zeros(7))[0])
    assert cp.fold_angle(-90.0) == 90.0 and cp.axis_distance(170.0, -5.0) == pytest.approx(5.0)


@pytest.mark.parametrize("kind", ["diagonal", "crossed", "rotated"])
def test_mesh_lines_are_the_meshes_edges(kind):
    """MESH_LINES, which the table reports the band's distance to, read off the meshes themselves:
    every interior edge runs along one of them (the 30-degree lattice's Delaunay cuts each square
    along one diagonal or the other, 75 or 165 degrees)."""
    h = 0.5e-3
    d = edge_directions(obj.bar_mesh(kind, cp.PATH_BAR, h), 1.5 * h)
    lines = np.array(cp.MESH_LINES[kind])
    assert np.all(np.min(cp.axis_distance(d[:, None], lines[None, :]), axis=1) < 1e-6)
    assert set(np.round(np.mod(d, 180.0)).astype(int) % 180) == set(lines.astype(int))


@pytest.mark.parametrize("h", [0.5e-3, 0.25e-3])
@pytest.mark.parametrize("kind", ["crossed", "rotated", "jittered"])
def test_band_runs_across_the_pull(kind, h):
    """Pulled along y, the band runs along x within atan(2 h / L) (measured: crossed 0.0 / 0.0,
    rotated -0.1 / 2.3, jittered 8.4 / 2.6 degrees at h = 0.5 / 0.25 mm), and every element of it
    cut its bonds along the load (mode I: the band's bond angle within one bin of 90 degrees).
    On the 30-degree lattice the tolerance is below the 15 degrees from x to its nearest mesh
    direction (the 165-degree diagonal; the lattice lines are at 30 and 120): a band that
    followed any of the lattice's lines would fail.  One band, not two crossing ones (whose PCA
    axis could still be x): its thickness (`band_axis`) below 4 h, a band of one to three element
    rows (measured 0.8-2.9 h; pulled at 20/s instead, the band fans out into an X of partial
    damage 7.0-8.7 h thick at h = 0.25 mm, which this check fails)."""
    r = run(kind, h)
    tol = tolerance(r)
    assert r["length"] > 0.7 * 2 * cp.WINDOW * cp.PATH_BAR.width      # it crossed the window
    assert r["thickness"] < 4.0 * h                                    # one band, not an X
    assert abs(r["angle"]) <= tol
    assert cp.axis_distance(r["bond_angle"], 90.0) < BIN_WIDTH
    if kind == "rotated":
        lines = np.array(cp.MESH_LINES["rotated"])
        assert tol < np.min(cp.axis_distance(0.0, lines))
        assert np.all(cp.axis_distance(r["angle"], lines) > tol)


def test_crossed_band_is_mirror_symmetric():
    """The crossed mesh, the disk and the load are symmetric under x -> -x, and so is the band:
    its axis is x to round-off at both spacings."""
    for h in (0.5e-3, 0.25e-3):
        assert abs(run("crossed", h)["angle"]) < 1e-6


def test_diagonal_mesh_tilts_the_band_toward_its_diagonal():
    """Reported as it is: on the "diagonal" mesh (every square cut along the 45-degree diagonal)
    the band tilts toward that diagonal, 4.1 degrees at h = 0.5 mm and 7.0 at 0.25 mm, so on the
    finer mesh it lies outside atan(2 h / L) = 4.5 degrees and refining does not remove it; it does
    not lock onto 45 degrees, and its elements still cut the bonds along the load (mode I): the
    law's bins open across the load, the path (which neighbour fails next) leans on the mesh."""
    coarse, fine = run("diagonal", 0.5e-3), run("diagonal", 0.25e-3)
    assert 0.0 < coarse["angle"] < fine["angle"]
    assert tolerance(fine) < fine["angle"] < 45.0 - tolerance(fine)
    assert cp.axis_distance(fine["bond_angle"], 90.0) < BIN_WIDTH


@pytest.mark.parametrize("kind", ["crossed", "rotated"])
def test_turned_load_cuts_the_bonds_along_it(kind):
    """A square under the tractions of a uniaxial stress along -30 degrees: the damaged elements
    cut the bonds along the load (bond angle within one bin of -30 degrees; measured -26.5 crossed,
    -27.9 rotated), not along a mesh line.  (The band's own direction is reported, not tested: it
    fans out under load control; the table gives 54-66 degrees against 60 expected.)"""
    r = run(kind, 0.5e-3, "traction", -30.0)
    assert cp.axis_distance(r["bond_angle"], -30.0) < BIN_WIDTH
    assert np.all(cp.axis_distance(r["bond_angle"], np.array(cp.MESH_LINES[kind])) > BIN_WIDTH)


def test_bad_load_is_refused():
    msh = mesh_mod.rectangle(0.0, 8e-3, 0.0, 8e-3, 4, 4, "crossed")
    with pytest.raises(ValueError, match="load must be one of"):
        cp.pull(msh, cp.PATH_BAR, 2e-3, "shear")
    with pytest.raises(ValueError, match="phi_deg must be 90"):
        cp.pull(msh, cp.PATH_BAR, 2e-3, "bar", 30.0)
    with pytest.raises(SystemExit) as e:
        cp.main(["--fine"])
    assert e.value.code == 2
