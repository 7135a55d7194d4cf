"""The continuum's crack path (continuum.crack_path): a square seeded by a weak disk, pulled along
y with free sides or under a uniaxial stress turned to -27.5 / 27.5 degrees, must crack across
the load, not along the mesh lines; the full table: python -m continuum.crack_path.

Tolerance: the band is one to two elements wide, so the centre line at each of its ends is known
to about h, and its axis over a length L to atan(2 h / L) (8.9-9.3 degrees at h = 0.5 mm,
4.5-4.6 at h = 0.25 mm for the measured L = 6.0-6.4 mm)."""
import functools
import math
from dataclasses import replace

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


def check_band(r, h, across):
    """The band crossed the window, is one band (thickness below 4 h: one to three element rows;
    two crossing bands would be thicker) and cut its bonds along the load (within one bin)."""
    assert r["length"] > 0.7 * 2 * cp.WINDOW * cp.PATH_BAR.width
    assert r["thickness"] < 4.0 * h
    assert cp.axis_distance(r["bond_angle"], across + 90.0) < BIN_WIDTH


@pytest.mark.parametrize("h", [0.5e-3, 0.25e-3])
@pytest.mark.parametrize("kind", ["crossed", "rotated"])
def test_band_runs_across_the_pull(kind, h):
    """Pulled along y, the band runs along x within atan(2 h / L) (measured: crossed 0.0 / 0.0,
    rotated -0.1 / 2.3 degrees at h = 0.5 / 0.25 mm), one band, its bonds cut along the load
    (mode I).  On the 30-degree lattice the tolerance (9.5 / 4.5 degrees) is below the 15 degrees
    from x to its nearest mesh direction (the 165-degree diagonal; the lattice lines are at 30 and
    120): a band that followed any of the lattice's lines would fail.  Pulled at 20/s instead of
    5/s, the band fans out into an X of partial damage 7.0-8.7 h thick at h = 0.25 mm, which the
    thickness check fails."""
    r = run(kind, h)
    tol = tolerance(r)
    assert abs(r["angle"]) <= tol
    check_band(r, h, 0.0)
    if kind == "rotated":
        lines = np.array(cp.MESH_LINES["rotated"])
        assert tol < np.min(cp.axis_distance(0.0, lines))
        assert np.all(cp.axis_distance(r["angle"], lines) > tol)


def test_jittered_band_wanders_within_the_resolution():
    """Eight jittered meshes (seeds 1-8) per spacing: the band's angle to x scatters with the mesh
    (measured 8.4, 0.1, 1.1, 1.2, 0.1, -0.3, 0.5, -6.6 degrees at h = 0.5 mm; 2.6, -1.0, 0.3, -0.2,
    -1.1, -0.2, -3.6, -0.4 at 0.25 mm), every one within atan(2 h / L); the rms (3.8, 1.7) below
    atan(h / L) (4.6, 2.3) and falling with h about as h (a resolution limit, not a bias)."""
    rms = []
    for h in (0.5e-3, 0.25e-3):
        rs = [cp.crack_path("jittered", h, replace(cp.PATH_BAR, seed=seed)) for seed in range(1, 9)]
        for r in rs:
            assert abs(r["angle"]) <= tolerance(r)
            check_band(r, h, 0.0)
        rms.append(math.sqrt(np.mean([r["angle"] ** 2 for r in rs])))
        assert rms[-1] < np.mean([math.degrees(math.atan(h / r["length"])) for r in rs])
    assert rms[1] < 0.75 * rms[0]


@pytest.mark.parametrize("h", [0.5e-3, 0.25e-3])
def test_turned_load_turns_the_band_on_the_lattice(h):
    """The square under a uniaxial stress along -27.5 degrees (a bin centre; driven boundary
    velocities): on the 30-degree lattice the band runs at 62.5 degrees within atan(2 h / L)
    (measured 66.3 / 64.1 at h = 0.5 / 0.25 mm), a tolerance below the 12.5 degrees to the
    lattice's nearest direction (75), one band, its bonds cut along the load."""
    r = run("rotated", h, "plate", -27.5)
    tol = tolerance(r)
    assert cp.axis_distance(r["angle"], 62.5) <= tol < np.min(cp.axis_distance(62.5, np.array(cp.MESH_LINES["rotated"])))
    check_band(r, h, -27.5 + 90.0)


def test_crossed_band_is_mirror_symmetric():
    """The crossed mesh maps onto itself under x -> -x and y -> -y, so the band of a mirrored load is
    the mirrored band: along x for the pull along y, and -a for the load at +27.5 degrees when it is
    a at -27.5 (a = 53.7 / 55.9 degrees at h = 0.5 / 0.25 mm).  Reported as it is: that band leans
    from the expected 62.5 toward the mesh's 45-degree line, by more than atan(2 h / L) at 0.25 mm."""
    for h in (0.5e-3, 0.25e-3):
        assert abs(run("crossed", h)["angle"]) < 1e-6
        minus, plus = run("crossed", h, "plate", -27.5), run("crossed", h, "plate", 27.5)
        assert plus["angle"] == pytest.approx(-minus["angle"], abs=1e-6)
    assert 45.0 < minus["angle"] < 62.5 - tolerance(minus)


def test_diagonal_mesh_tilts_the_band_toward_its_diagonal():
    """Reported as it is: on the "diagonal" mesh (every square cut along the 45-degree diagonal)
    the band pulled along y tilts toward that diagonal, 4.1 degrees at h = 0.5 mm and 7.0 at 0.25
    mm: on the finer mesh outside atan(2 h / L) = 4.5 degrees, and refining does not remove it.  It
    does not lock onto 45 degrees, and its elements still cut the bonds along the load: the bins
    open across the load, the path (which neighbour fails next) leans on the mesh."""
    coarse, fine = run("diagonal", 0.5e-3), run("diagonal", 0.25e-3)
    assert 0.0 < coarse["angle"] < fine["angle"]
    assert tolerance(fine) < fine["angle"] < 45.0 - tolerance(fine)
    check_band(fine, 0.25e-3, 0.0)


@pytest.mark.parametrize("h", [0.5e-3, 0.25e-3])
def test_diagonal_mesh_locks_a_turned_band_onto_its_lines(h):
    """The user's complaint, reproduced: under the load at -27.5 degrees the "diagonal" mesh's band
    runs along its 45-degree diagonal (measured 49.3 / 48.0 degrees at h = 0.5 / 0.25 mm against
    62.5), within atan(2 h / L) of 45 and outside it of 62.5; under the mirrored load (+27.5) it
    has no diagonal to follow and runs near its 90-degree line (-83.7 / -84.2 against -62.5), so
    the mirrored problems crack asymmetrically, by 34-36 degrees."""
    minus, plus = run("diagonal", h, "plate", -27.5), run("diagonal", h, "plate", 27.5)
    tol = tolerance(minus)
    assert cp.axis_distance(minus["angle"], 45.0) <= tol < cp.axis_distance(minus["angle"], 62.5)
    assert cp.axis_distance(plus["angle"], -62.5) > tol
    assert abs(plus["angle"] + minus["angle"]) > 2 * tol


def test_bad_load_is_refused():
    msh = mesh_mod.rectangle(0.0, 8e-3, 0.0, 8e-3, 4, 4, "crossed")
    with pytest.raises(ValueError, match="load must be one of"):
        cp.pull(msh, cp.PATH_BAR, 2e-3, "shear")
    with pytest.raises(ValueError, match="phi_deg must be 90"):
        cp.pull(msh, cp.PATH_BAR, 2e-3, "bar", 30.0)
    with pytest.raises(SystemExit) as e:
        cp.main(["--fine"])
    assert e.value.code == 2


def test_local_band_axes_find_radial_rays_and_their_mesh_lines():
    """Damaged points along 11 rays below a centre (every 15 degrees): each point's band axis is
    its ray's, within a degree; the rays along 90 and 45 degrees (pointing at -90 and -135) lie on
    lines of the right-triangle mesh, the one along 30 degrees (at -150) 15 degrees from one."""
    from continuum import crack_path as cp
    phis = np.arange(-165.0, 0.0, 15.0)
    s = np.arange(0.1, 0.32, 0.004)
    P = np.concatenate([np.column_stack([s * np.cos(np.radians(p)), s * np.sin(np.radians(p))]) for p in phis])
    band, radial = cp.local_band_axes(P + [0.0, -0.5], np.ones(len(P)), (0.0, -0.5), 0.12, 0.3, 0.02)
    assert len(band) > 0.8 * len(phis) * np.count_nonzero((s > 0.12) & (s < 0.3))
    assert np.max(cp.axis_distance(band, radial)) < 1.0
    for ray, to_line in ((-90.0, 0.0), (-135.0, 0.0), (-150.0, 15.0)):
        on_ray = np.abs(cp.axis_distance(radial, ray)) < 1e-6
        assert on_ray.any()
        assert all(abs(cp.nearest_mesh_line("diagonal", b)[1] - to_line) < 1.0 for b in band[on_ray])
