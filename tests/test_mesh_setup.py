"""The mesh set-up helpers that every large case runs once (boundary edges, centroids, probe
look-up), against plain definitions."""
import numpy as np
import scipy.spatial

from continuum import mesh, probes


def _random_mesh(seed, n=400):
    rng = np.random.default_rng(seed)
    X = rng.random((n, 2))
    return mesh.Mesh(X, scipy.spatial.Delaunay(X).simplices)


def test_boundary_edges_are_the_edges_of_one_triangle_in_its_orientation():
    for m in (_random_mesh(3), mesh.to_quadratic(_random_mesh(4, 60)), mesh.disk(1.0, 6)):
        count = {}
        for t in m.tri[:, :3]:
            for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
                count.setdefault(frozenset((a, b)), []).append((a, b))
        once = {v[0] for v in count.values() if len(v) == 1}
        got = m.boundary_edges()
        assert {(int(a), int(b)) for a, b in got[:, :2]} == {(int(a), int(b)) for a, b in once}
        assert len(got) == len(once)
        if m.order == 2:                      # the midside node of each (a, b, mid) row lies between a and b
            assert np.allclose(m.X[got[:, 2]], 0.5 * (m.X[got[:, 0]] + m.X[got[:, 1]]))


def test_centroids_and_nearest_rows_match_their_definitions():
    m = _random_mesh(5)
    c = m.centroids()
    assert np.array_equal(c, m.X[m.tri].mean(axis=1))
    pts = np.array([[0.1, 0.2], [0.5, 0.5], [0.93, 0.07], [2.0, -1.0]])
    want = [int(np.argmin(np.hypot(*(c - p).T))) for p in pts]
    assert probes.nearest_elements(c, pts).tolist() == want
