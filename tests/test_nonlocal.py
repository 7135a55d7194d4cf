"""The nonlocal driving strain of the Griffith growth (continuum.nonlocal_strain, [material.griffith]
nonlocal_radius): the bell weights against a brute-force evaluation of their formula, across the
periodic sides too; the screen that skips the average never skips an element the average would
crack; a radius below the element spacing reproduces the local law bit for bit; and on the
periodic tension bar (continuum.objectivity) the band's released energy stops depending on h."""
import numpy as np
import pytest

from continuum import mesh as mesh_mod
from continuum import nonlocal_strain as nls
from continuum import objectivity as obj


def areas(m):
    a = m.X[m.tri]
    return 0.5 * ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1]) - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1]))


def brute_weights(P, A, R, period=None):
    """The module docstring's w_ej by the definition: every pair, minimum-image distance in x."""
    d = P[:, None, :] - P[None, :, :]
    if period is not None:
        d[..., 0] -= period * np.round(d[..., 0] / period)
    r = np.hypot(d[..., 0], d[..., 1])
    w = np.where(r < R, A[None, :] * (1.0 - (r / R) ** 2) ** 2, 0.0)
    return w / w.sum(axis=1, keepdims=True)


def dense(ptr, idx, wts, n):
    W = np.zeros((n, n))
    for e in range(n):
        W[e, idx[ptr[e]:ptr[e + 1]]] += wts[ptr[e]:ptr[e + 1]]
    return W


@pytest.mark.parametrize("period", [None, 4e-3])
def test_bell_weights_are_the_formula_and_sum_to_one(period):
    m = mesh_mod.rectangle(0.0, 4e-3, 0.0, 3e-3, 8, 6, "crossed")
    P, A = m.centroids(), areas(m)
    ptr, idx, wts = nls.bell_weights(P, A, 1.1e-3, period)
    W = dense(ptr, idx, wts, m.n_elements)
    assert np.allclose(W, brute_weights(P, A, 1.1e-3, period), rtol=1e-12, atol=1e-15)
    assert np.allclose(W.sum(axis=1), 1.0, rtol=1e-14)
    # a uniform strain is its own average (the boundary's elements too)
    E = np.tile([1e-4, -3e-5, 2e-5], (m.n_elements, 1))
    assert np.allclose(W @ E, E, rtol=1e-13)


def test_periodic_average_sees_across_the_sides():
    """An element at x = 0 averages over the elements at x = W: the left column's and the right
    column's weights are mirror images, which the open mesh's are not."""
    m = mesh_mod.rectangle(0.0, 4e-3, 0.0, 4e-3, 8, 8, "diagonal")
    P, A = m.centroids(), areas(m)
    left = np.argmin(P[:, 0] + 1e-3 * np.abs(P[:, 1] - 2e-3))
    for period, across in ((4e-3, True), (None, False)):
        ptr, idx, wts = nls.bell_weights(P, A, 1.2e-3, period)
        far = P[idx[ptr[left]:ptr[left + 1]], 0] > 3e-3
        assert far.any() == across


def test_screen_never_skips_an_element_the_average_would_crack():
    """driving_strains keeps an element's own strain only where the average's Griffith bound
    (law.griffith_bound with that element's A, B) is below 1; everywhere else it is the average."""
    from constitutive import law
    m = mesh_mod.rectangle(0.0, 6e-3, 0.0, 6e-3, 24, 24, "crossed")
    P, A, n = m.centroids(), areas(m), m.n_elements
    rng = np.random.default_rng(7)
    own = rng.normal(0.0, 1e-5, (n, 3))
    hot = rng.choice(n, 2, replace=False)
    own[hot] += rng.normal(0.0, 2e-2, (2, 3))            # two loaded spots
    gv = np.zeros((n, 10))
    gv[:, 6] = 1.0 / (2e-4) ** 2 * rng.uniform(0.5, 1.5, n)     # threshold strains around 2e-4
    gv[:, 7] = 0.3 * gv[:, 6]
    for period in (None, 6e-3):
        nl = nls.build(P, A, 0.9e-3, period)
        Ed = np.zeros((n, 3))
        nls.driving_strains(own, nl, gv, Ed)
        avg = dense(*nl[:3], n) @ own
        kept = np.abs(Ed - avg).max(axis=1) > 1e-12 * np.abs(own).max()     # beyond the sums' round-off
        assert np.array_equal(Ed[kept], own[kept])
        bound = np.array([law.griffith_bound(gv, e, *avg[e]) for e in range(n)])
        assert np.all(bound[kept] < 1.0)
        assert (bound > 1.0).sum() > 10 and kept.sum() > 100 and (~kept).sum() > 100     # both branches taken


def test_a_radius_far_below_the_spacing_takes_no_more_cells_than_points():
    m = mesh_mod.rectangle(0.0, 1.0, 0.0, 1.0, 10, 10, "diagonal")
    for period in (None, 1.0):
        cell_of, grid = nls.cells(m.centroids(), 1e-9, period)
        assert 1 <= grid[0] * grid[1] <= m.n_elements and cell_of.max() < grid[0] * grid[1]


def test_too_many_neighbours_are_refused_before_building():
    m = mesh_mod.rectangle(0.0, 1.0, 0.0, 1.0, 100, 100, "diagonal")
    with pytest.raises(nls.NonlocalError, match=r"needs about .* neighbour entries .* more than the 5e\+07"):
        nls.bell_weights(m.centroids(), areas(m), 0.5)


def test_a_radius_below_the_spacing_is_the_local_law_bit_for_bit():
    """R smaller than any two centroids' distance: each element's average is its own strain, so the
    nonlocal path (driving strain computed every step, passed to the growth) must reproduce the
    local run exactly: same peak, same released energy, same steps."""
    h = 1e-3
    local = obj.run_bar(obj.bar_mesh("diagonal", obj.Bar(), h), obj.Bar(), h)
    bar = obj.Bar(nonlocal_radius=1e-6)
    same = obj.run_bar(obj.bar_mesh("diagonal", bar, h), bar, h)
    for k in ("peak_pa", "released", "surface", "steps"):
        assert same[k] == local[k]


@pytest.mark.parametrize("kind", ["diagonal", "rotated"])
def test_nonlocal_band_s_released_energy_converges_over_three_meshes(kind):
    """R = 1 mm, the weak row 1 mm thick, the bar at h = 0.5, 0.25 and 0.125 mm, on right triangles
    and on the lattice turned 30 degrees (where the crack band misses the aim): the released energy
    per unit width converges (the second halving of h changes it less than the first: measured
    8.36 / 7.68 / 7.61 and 8.52 / 7.92 / 7.65 J/m^2) and on the two finest agrees within 5 % (unregularised
    it falls by 21 % and 14 %, docs/model.md section 6), the peak within 1 % (5.66 / 5.67 and
    5.67 / 5.67 MPa), and the damaged zone is as high in mm on both (3.6 / 3.3 and 3.4 / 3.3 mm:
    set by R, about 3.4 R), i.e. twice as many element rows on the finer mesh, where the local
    law's band stays 2.3 rows on the diagonal mesh."""
    bar = obj.Bar(nonlocal_radius=1e-3, weak_width=1e-3)
    coarsest, coarse, fine = (obj.run_bar(obj.bar_mesh(kind, bar, h), bar, h) for h in (0.5e-3, 0.25e-3, 0.125e-3))
    assert abs(fine["released"] - coarse["released"]) < abs(coarse["released"] - coarsest["released"])
    assert fine["released"] == pytest.approx(coarse["released"], rel=0.05)
    assert fine["peak_pa"] == pytest.approx(coarse["peak_pa"], rel=0.01)
    height = [r["damaged_rows"] * h for r, h in ((coarse, 0.25e-3), (fine, 0.125e-3))]
    assert height[1] == pytest.approx(height[0], rel=0.15)
    assert min(height) > 2.0 * bar.nonlocal_radius


def _impact(tmp, name, *sets):
    """The shrunk plate impact (Griffith on, the target spalls) on 6-node triangles: its summary."""
    from pathlib import Path

    from continuum import case, runner
    root = Path(__file__).resolve().parents[1]
    over = ["mesh.nx=2", "mesh.ny=100", "mesh.order=2", "output.vtu=false", *sets]
    return runner.run(case.load(root / "cases" / "plate_impact", over), tmp / name, progress=False)


def test_six_node_points_average_over_their_neighbours(tmp_path):
    """On 6-node triangles the law points are the integration points: a radius below their
    spacing reproduces the local run to round-off (the points' strains are computed again in the
    driving-strain pass, whose compiled arithmetic may differ in the last bits: measured 1e-13
    relative; the 3-node path is bit for bit), a radius of 2 mm (a few element sizes) changes the
    cracking but keeps the energy books closed as tightly as the local run's."""
    local = _impact(tmp_path, "local")
    tiny = _impact(tmp_path, "tiny", "material.griffith.nonlocal_radius=1e-9")
    wide = _impact(tmp_path, "wide", "material.griffith.nonlocal_radius=2e-3")
    assert local["status"] == tiny["status"] == wide["status"] == "ok"
    for k, x in local["energy_J_per_m"].items():
        assert tiny["energy_J_per_m"][k] == pytest.approx(x, rel=1e-9, abs=1e-12), k
    assert tiny["damaged_elements"] == local["damaged_elements"]
    assert local["damaged_elements"] > 0 and wide["damaged_elements"] > 0
    assert wide["energy_J_per_m"]["fracture"] != local["energy_J_per_m"]["fracture"]
    assert abs(wide["energy_balance_error"]) <= max(2.0 * abs(local["energy_balance_error"]), 1e-3)
