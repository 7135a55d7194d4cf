"""6-node (quadratic) triangles in the explicit solver: mesh, patch tests, HRZ mass, energy,
critical step, dispersion, convergence, boundary conditions and output (elastic; small meshes)."""
import numpy as np
import pytest

from continuum import kernels_t6, materials, mesh, solver

E, NU, RHO = 20e9, 0.25, 2300.0


@pytest.fixture(scope="module")
def mat():
    return materials.Elastic(E, NU, RHO)


def distorted_t6(n=4, amp=0.08, seed=1):
    """A unit square of 2 n^2 T6 elements with its interior corner nodes moved at random (the
    midside nodes stay at the middle of the straight edges)."""
    m = mesh.rectangle(0, 1, 0, 1, n, n)
    rng = np.random.default_rng(seed)
    X = m.X.copy()
    inner = (X[:, 0] > 0) & (X[:, 0] < 1) & (X[:, 1] > 0) & (X[:, 1] < 1)
    X[inner] += amp / n * 4 * rng.uniform(-1, 1, (inner.sum(), 2))
    return mesh.to_quadratic(mesh.Mesh(X, m.tri))


def interior_nodes(m):
    return np.setdiff1d(np.arange(m.n_nodes), np.unique(m.boundary_edges().ravel()))


def point_positions(m):
    """Reference positions of the integration points, (3 n_el, 2) in the order 3 e + q."""
    N = np.array([kernels_t6.shape_functions(*p) for p in kernels_t6.GAUSS_POINTS])     # (3, 6)
    return np.einsum("qa,eai->eqi", N, m.X[m.tri]).reshape(-1, 2)


# --- mesh -------------------------------------------------------------------------------------

def test_to_quadratic_adds_one_midside_node_per_edge():
    m = mesh.rectangle(0, 2, 0, 1, 5, 3)
    mesh.add_set(m, "bottom", {"y_max": 0.0}, "test")
    q = mesh.to_quadratic(m)
    n_edges = 5 * 4 + 3 * 6 + 5 * 3      # horizontal, vertical and diagonal edges of the 5 x 3 squares
    assert q.order == 2 and q.tri.shape == (m.n_elements, 6)
    assert q.n_nodes == m.n_nodes + n_edges
    X = q.X
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        assert np.allclose(X[q.tri[:, 3 + k]], 0.5 * (X[q.tri[:, a]] + X[q.tri[:, b]]), atol=0)
    # neighbours share their midside node: every new node is in one or two elements
    counts = np.bincount(q.tri[:, 3:].ravel())[m.n_nodes:]
    assert set(counts) <= {1, 2} and counts.sum() == 3 * m.n_elements
    # the bottom edge set: (a, b, mid) rows, the node set gains the 5 midside nodes
    ed = q.edge_sets["bottom"]
    assert ed.shape == (5, 3)
    assert np.allclose(X[ed[:, 2]], 0.5 * (X[ed[:, 0]] + X[ed[:, 1]]))
    assert q.node_sets["bottom"].size == 6 + 5 and np.all(X[q.node_sets["bottom"], 1] == 0)
    # boundary edges of the T6 mesh: 2 (5 + 3) of them, (a, b, mid), outward (ccw) oriented
    bnd = q.boundary_edges()
    assert bnd.shape == (16, 3)
    d = X[bnd[:, 1]] - X[bnd[:, 0]]
    out = np.column_stack([d[:, 1], -d[:, 0]])
    centre = np.array([1.0, 0.5])
    assert np.all(np.sum(out * (X[bnd[:, 2]] - centre), axis=1) > 0)


def test_orient_ccw_swaps_the_midside_nodes_with_the_corners():
    X = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [0.5, 0.5], [0, 0.5]], float)
    cw = np.array([[0, 2, 1, 5, 4, 3]])           # clockwise, midside nodes consistent with it
    m = mesh.Mesh(X, cw)
    t = m.tri[0]
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        assert np.allclose(X[t[3 + k]], 0.5 * (X[t[a]] + X[t[b]]))


def test_read_triangle6_mesh_with_line3_groups(tmp_path):
    import meshio
    m = mesh.to_quadratic(mesh.rectangle(0, 1, 0, 1, 2, 2))
    bottom = m.boundary_edges()
    bottom = bottom[np.all(m.X[bottom][:, :, 1] == 0, axis=1)]
    f = tmp_path / "q.msh"
    meshio.write(f, meshio.Mesh(np.column_stack([m.X, np.zeros(m.n_nodes)]),
                                [("triangle6", m.tri), ("line3", bottom[:, [1, 0, 2]])],
                                cell_data={"gmsh:physical": [np.full(m.n_elements, 1), np.full(len(bottom), 2)],
                                           "gmsh:geometrical": [np.full(m.n_elements, 1), np.full(len(bottom), 2)]},
                                field_data={"body": np.array([1, 2]), "bottom": np.array([2, 1])}),
                 file_format="gmsh22")
    r = mesh.read(f)
    assert r.order == 2 and r.n_elements == m.n_elements
    assert r.edge_sets["bottom"].shape == (2, 3)
    # oriented like the mesh's boundary (the file had them reversed), midside node last
    assert {tuple(e) for e in r.edge_sets["bottom"]} == {tuple(e) for e in bottom}
    assert r.node_sets["bottom"].size == 5 and r.elem_sets["body"].size == m.n_elements


# --- patch tests ---------------------------------------------------------------------------------

def test_patch_test_linear_field_on_distorted_t6(mat):
    """u = A X + b on a distorted T6 mesh: the exact S = C E(F) at every integration point and
    zero internal force at every interior node (corner and midside)."""
    m = distorted_t6()
    sim = solver.Solver(m, mat)
    A = np.array([[0.04, 0.07], [-0.02, 0.03]])
    sim.u[:] = m.X @ A.T + np.array([1e-3, -2e-3])
    sim._prepare()
    F = np.eye(2) + A
    Eg = 0.5 * (F.T @ F - np.eye(2))
    S = mat.C @ np.array([Eg[0, 0], Eg[1, 1], 2 * Eg[0, 1]])
    assert sim.S.shape == (3 * m.n_elements, 3)
    assert np.abs(sim.S - S).max() < 1e-12 * np.abs(S).max()
    f = sim.fT.sum(axis=0)
    inner = interior_nodes(m)
    assert inner.size > 9 and np.abs(f[inner]).max() < 1e-10 * np.abs(f).max()
    # the top side's forces add up to the traction P N times its length 1
    P = F @ np.array([[S[0], S[2]], [S[2], S[1]]])
    top = np.abs(m.X[:, 1] - 1) < 1e-12
    assert np.isclose(-f[top, 1].sum(), P[1, 1], rtol=1e-10)
    # the Cauchy stress of every element is F S F^T / J
    sig = F @ np.array([[S[0], S[2]], [S[2], S[1]]]) @ F.T / np.linalg.det(F)
    assert np.allclose(sim.cauchy_stress(), [sig[0, 0], sig[1, 1], sig[0, 1]], rtol=1e-12)


def test_patch_test_quadratic_field_reproduced(mat):
    """A quadratic displacement field is in the T6 space: F at every integration point is the
    field's exact gradient there (a P1 mesh cannot do this)."""
    m = distorted_t6(seed=2)
    sim = solver.Solver(m, mat)
    x, y = m.X[:, 0], m.X[:, 1]
    sim.u[:, 0] = 0.01 * (x * x - 2 * x * y + 0.5 * y)
    sim.u[:, 1] = 0.02 * (y * y + x * y - x)
    p = point_positions(m)
    px, py = p[:, 0], p[:, 1]
    F11, F12, F21, F22 = sim._F()
    assert np.allclose(F11, 1 + 0.01 * (2 * px - 2 * py), rtol=0, atol=1e-14)
    assert np.allclose(F12, 0.01 * (-2 * px + 0.5), rtol=0, atol=1e-14)
    assert np.allclose(F21, 0.02 * (py - 1), rtol=0, atol=1e-14)
    assert np.allclose(F22, 1 + 0.02 * (2 * py + px), rtol=0, atol=1e-14)


# --- mass -------------------------------------------------------------------------------------------

def test_hrz_masses_positive_and_sum_to_rho_a(mat):
    """HRZ lumped mass: all positive, total rho A; a straight-sided element gives 3/57 of its
    mass to each corner and 16/57 to each midside node (the consistent mass's diagonal
    rho A/30, 8 rho A/45, scaled to rho A)."""
    X = np.array([[0, 0], [2, 0], [0.5, 1.5]], float)
    one = mesh.to_quadratic(mesh.Mesh(X, np.array([[0, 1, 2]])))
    area = 0.5 * 2 * 1.5
    m1 = kernels_t6.hrz_mass(one.X, one.tri, np.array([RHO]), one.n_nodes)
    assert np.allclose(m1[one.tri[0, :3]], 3 / 57 * RHO * area, rtol=1e-12)
    assert np.allclose(m1[one.tri[0, 3:]], 16 / 57 * RHO * area, rtol=1e-12)
    m = distorted_t6(n=6)
    sim = solver.Solver(m, mat)
    assert sim.mass.min() > 0
    assert np.isclose(sim.mass.sum(), RHO * 1.0, rtol=1e-12)
