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


# --- energy -----------------------------------------------------------------------------------------

def test_energy_conserved_free_body(mat):
    """Free elastic T6 body, smooth initial velocity, no viscosity: the central difference
    conserves exactly (for a linear system) I_n = sum m v^{n-1/2} . v^{n+1/2} / 2 + U(u^n), with
    U the strain energy over the integration points; its relative drift over 3000 steps stays
    below 1e-6 (the amplitude keeps the strain near 1e-7, so St Venant-Kirchhoff's geometric
    terms change I by less than that), while the energy moves between kinetic and strain."""
    m = distorted_t6(n=5, amp=0.05, seed=4)
    sim = solver.Solver(m, mat)
    x, y = m.X[:, 0], m.X[:, 1]
    sim.v[:, 0] = 1e-3 * np.sin(np.pi * x) * np.cos(np.pi * y)
    sim.v[:, 1] = -5e-4 * np.cos(np.pi * x) * np.sin(2 * np.pi * y)
    sim._prepare()

    def invariant():
        v_next = sim.v + sim.dt * sim.minv[:, None] * sim.fT.sum(axis=0)
        return 0.5 * np.sum(sim.mass[:, None] * sim.v * v_next) + sim.energies()["internal"]

    i0 = invariant()
    drift, share = [], []
    for _ in range(30):
        sim.advance(100)
        drift.append(invariant() / i0 - 1)
        share.append(sim.energies()["internal"] / i0)
    assert max(share) > 0.3
    assert np.abs(drift).max() < 1e-6


# --- critical step --------------------------------------------------------------------------------

def critical_step_of_operator(sim):
    """2 / sqrt(lambda_max(M^-1 K)) of the assembled lumped system, lambda_max by Lanczos
    iteration (scipy eigsh) on M^-1/2 K M^-1/2 with K u from the solver's internal forces at a
    small displacement (linear regime)."""
    import scipy.sparse.linalg as sla
    sim._prepare()
    live = sim.mass > 0
    s = 1.0 / np.sqrt(sim.mass[live])
    amp = 1e-9

    def matvec(x):
        sim.u[:] = 0.0
        sim.u[live] = amp * x.reshape(-1, 2) * s[:, None]
        sim._run(0)
        return (-sim.fT.sum(axis=0)[live] * s[:, None] / amp).ravel()

    n = 2 * int(live.sum())
    lam = sla.eigsh(sla.LinearOperator((n, n), matvec=matvec, dtype=float), k=1, which="LA", tol=1e-8,
                    return_eigenvectors=False)[0]
    sim.u[:] = 0.0
    return 2.0 / np.sqrt(lam)


@pytest.mark.parametrize("shape, low", [("structured", 0.78), ("disk", 0.70), ("perturbed", 0.50),
                                        ("distorted", 0.35)])
def test_time_step_below_the_true_critical_step(shape, low):
    """dt at safety 1 (T6_FACTOR h / c) is at most the assembled system's critical step, and not
    far below it: >= 78 % of it on the structured mesh, 70 % on the near-equilateral disk, 50 % and
    35 % on meshes whose corners were moved by up to 16 % and 40 % of the element size (the
    smallest corner height of a skewed element falls faster than its eigenvalue rises)."""
    m = {"structured": lambda: mesh.to_quadratic(mesh.rectangle(0, 1, 0, 1, 6, 6)),
         "disk": lambda: mesh.to_quadratic(mesh.disk(1.0, 5)),
         "perturbed": lambda: distorted_t6(n=6, amp=0.04, seed=5),
         "distorted": lambda: distorted_t6(n=6, amp=0.1, seed=6)}[shape]()
    for nu in (0.25, 0.45):
        sim = solver.Solver(m, materials.Elastic(E, nu, RHO), safety=1.0)
        ratio = sim.dt / critical_step_of_operator(sim)
        assert low <= ratio <= 1.0, (nu, ratio)


# --- dispersion -------------------------------------------------------------------------------------

def lagrange_element(Xe, C):
    """Stiffness (2 n x 2 n, dofs (u0x, u0y, u1x, ...)) of a straight triangle with n = 3 or 6
    nodes, from the monomial basis (1, x, y[, x^2, xy, y^2]) fitted to its nodes and integrated
    by the edge-midpoint rule (exact to degree 2): an element written apart from kernels_t6."""
    n = len(Xe)

    def mono(p):
        return np.array([1, p[0], p[1], p[0] ** 2, p[0] * p[1], p[1] ** 2][:n])

    coef = np.linalg.inv(np.array([mono(p) for p in Xe]))

    def grad(p):
        return np.array([[0, 1, 0, 2 * p[0], p[1], 0][:n], [0, 0, 1, 0, p[0], 2 * p[1]][:n]]) @ coef

    e1, e2 = Xe[1] - Xe[0], Xe[2] - Xe[0]
    area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
    K = np.zeros((2 * n, 2 * n))
    for a, b in ((0, 1), (1, 2), (2, 0)):
        g = grad(0.5 * (Xe[a] + Xe[b]))
        B = np.zeros((3, 2 * n))
        B[0, 0::2], B[1, 1::2], B[2, 0::2], B[2, 1::2] = g[0], g[1], g[1], g[0]
        K += area / 3 * B.T @ C @ B
    return K, area


def node_class(X, h):
    """Nodes of the square lattice of spacing h: corner 0, bottom-edge mid 1, left-edge mid 2,
    square-centre mid 3 (positions mod h)."""
    fx, fy = np.round(2 * X[:, 0] / h).astype(int) % 2, np.round(2 * X[:, 1] / h).astype(int) % 2
    return fx + 2 * fy


def bloch_modes(order, h, C, k):
    """Eigen-pairs of the lumped-mass unit cell (one square of two triangles, periodic in x with
    the Bloch phase exp(i k h) and in y with phase 1): the dense 8 x 8 (T6) or 2 x 2 (P1)
    problem K(k) phi = omega^2 M phi; lumped masses rho A / 3 (P1), 3/57 and 16/57 rho A (T6).
    Returns omega^2 (ascending), the modes (classes, 2) and their x-polarisation."""
    cell = mesh.rectangle(0, h, 0, h, 1, 1)
    if order == 2:
        cell = mesh.to_quadratic(cell)
    n_cls = 4 if order == 2 else 1
    K = np.zeros((2 * n_cls, 2 * n_cls), complex)
    M = np.zeros(2 * n_cls)
    w = np.array([3, 3, 3, 16, 16, 16]) / 57 if order == 2 else np.full(3, 1 / 3)
    for t in cell.tri:
        Xe = cell.X[t]
        Ke, area = lagrange_element(Xe, C)
        cls = node_class(Xe, h)
        P = np.zeros((2 * len(t), 2 * n_cls), complex)
        for a in range(len(t)):
            for d in range(2):
                P[2 * a + d, 2 * cls[a] + d] = np.exp(1j * k * h * np.floor(Xe[a, 0] / h + 1e-9))
            M[2 * cls[a]:2 * cls[a] + 2] += w[a] * RHO * area
        K += P.conj().T @ Ke @ P
    s = 1 / np.sqrt(M)
    lam, vec = np.linalg.eigh(s[:, None] * K * s[None, :])
    vec = s[:, None] * vec
    px = np.sum(np.abs(vec[0::2]) ** 2, axis=0) / np.sum(np.abs(vec) ** 2, axis=0)
    return lam, vec.T.reshape(-1, n_cls, 2), px


@pytest.mark.parametrize("wave", ["p", "s"])
@pytest.mark.parametrize("order", [1, 2])
def test_dispersion_against_the_bloch_unit_cell(mat, order, wave):
    """A plane wave along x on a periodic strip: the acoustic Bloch mode of the unit cell (built
    here from an independent element) laid on the strip's nodes is an eigenvector of the
    solver's M^-1 K in the interior, and the solver's Rayleigh quotient u.Ku / u.Mu equals the
    cell's omega^2 (to 1e-7): the phase speed omega / k per elements per wavelength.  Measured:
    T6 p 0.9899 / 0.9970 / 0.9992 c at 4 / 8 / 16 elements per wavelength, s 0.9952 / 0.9989 /
    0.9997 c_s; P1 the known c sin(kh/2)/(kh/2): 0.9003 / 0.9745 / 0.9936 (p and s alike)."""
    h = 1e-3
    n = 16
    m = mesh.rectangle(0, n * h, 0, 4 * h, n, 4)
    if order == 2:
        m = mesh.to_quadratic(m)
    sim = solver.Solver(m, mat, periodic=True)
    sim._prepare()
    live = sim.mass > 0
    inner = live & (m.X[:, 1] > 0.6 * h) & (m.X[:, 1] < 3.4 * h)
    cls = node_class(m.X, h)
    c = np.sqrt((mat.C[0, 0] if wave == "p" else mat.C[2, 2]) / RHO)
    # strains of 6e-6 (p) and 6e-8 (s): the geometric terms (relative ~ strain^2 for p in the
    # quotient, ~ strain for s) and the round-off of E = (F^T F - I)/2 (1e-16 / strain) stay below 1e-7
    amp = 1e-9 if wave == "p" else 1e-11
    speeds = {}
    for per_wavelength in (4, 8, 16):
        k = 2 * np.pi / (per_wavelength * h)
        lam, modes, px = bloch_modes(order, h, mat.C, k)
        j = [i for i in np.argsort(lam) if (px[i] > 0.5) == (wave == "p")][0]    # the acoustic branch
        phi = modes[j] / modes[j][0, 0 if wave == "p" else 1]
        u = amp * np.real(phi[cls] * np.exp(1j * k * h * np.floor(m.X[:, 0] / h + 1e-9))[:, None])
        sim.u[:] = u
        sim._run(0)
        Ku = -sim.fT.sum(axis=0)
        rq = np.sum(Ku[live] * u[live]) / np.sum(sim.mass[live, None] * u[live] ** 2)
        assert rq / lam[j] - 1 == pytest.approx(0.0, abs=1e-7)
        res = Ku - lam[j] * sim.mass[:, None] * u
        assert np.abs(res[inner]).max() < 1e-5 * np.abs(Ku[live]).max()
        speeds[per_wavelength] = np.sqrt(rq) / k / c
    sim.u[:] = 0.0
    if order == 1:
        for p, s in speeds.items():
            x = np.pi / p
            assert s == pytest.approx(np.sin(x) / x, rel=1e-6)
    else:
        assert speeds[4] > 0.985 and speeds[16] > 0.999
        # second order in h (the HRZ lumping): the error falls ~ 4x per halving
        assert 3.0 < (1 - speeds[8]) / (1 - speeds[16]) < 4.5


# --- convergence ------------------------------------------------------------------------------------

def standing_wave_l2_error(mat, order, ny):
    """u_y = A sin(pi y / L) sin(w t) in a column (fixed ends, x fixed): the relative L2 error of
    the displacement over the domain (6-point rule) after a quarter period."""
    L = 0.1
    h = L / ny
    m = mesh.rectangle(0, 2 * h, 0, L, 2, ny)
    if order == 2:
        m = mesh.to_quadratic(m)
    sim = solver.Solver(m, mat, periodic=True, safety=0.5)
    ends = np.nonzero((m.X[:, 1] < 1e-9) | (m.X[:, 1] > L * (1 - 1e-9)))[0]
    sim.fixed(ends, "y")
    sim.fixed(np.arange(m.n_nodes), "x")
    w = np.pi * np.sqrt(mat.C[1, 1] / RHO) / L
    V = 1e-3
    sim.v[:, 1] = V * np.sin(np.pi * m.X[:, 1] / L) * np.cos(-0.5 * sim.dt * w)
    sim.run(0.25 * 2 * np.pi / w, every=50)
    err = ref = 0.0
    Xe = m.X[m.tri]
    p = Xe[:, :3]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    for (xi, eta), wq in zip(kernels_t6.MASS_POINTS, kernels_t6.MASS_WEIGHTS):
        N = kernels_t6.shape_functions(xi, eta) if order == 2 else np.array([1 - xi - eta, xi, eta])
        y = np.einsum("a,ea->e", N, Xe[:, :, 1])
        uh = np.einsum("a,ea->e", N, sim.u[sim.tri, 1])
        ue = V / w * np.sin(np.pi * y / L) * np.sin(w * sim.t)
        err += np.sum(wq * area * (uh - ue) ** 2)
        ref += np.sum(wq * area * ue ** 2)
    return np.sqrt(err / ref)


def test_convergence_order_of_a_standing_wave(mat):
    """L2 error of a smooth transient against the exact solution, ny = 5, 10, 20: P1 converges
    at order 1.9-2.0 and T6 at order 1.8-2.0 (the HRZ mass's O(h^2) dispersion), 3.0-3.2x smaller
    than P1 on the same elements: 6.5e-3, 1.8e-3, 4.6e-4 against 2.1e-2, 5.5e-3, 1.4e-3."""
    p1 = np.array([standing_wave_l2_error(mat, 1, n) for n in (5, 10, 20)])
    t6 = np.array([standing_wave_l2_error(mat, 2, n) for n in (5, 10, 20)])
    r1, r2 = np.log2(p1[:-1] / p1[1:]), np.log2(t6[:-1] / t6[1:])
    assert np.all((r1 > 1.8) & (r1 < 2.2)), r1
    assert np.all((r2 > 1.75) & (r2 < 2.3)), r2
    assert np.all(t6 < p1 / 2.5), (t6, p1)


# --- boundary conditions -----------------------------------------------------------------------------

def test_traction_consistent_edge_loads_and_impulse(mat):
    """A uniform traction on a T6 edge set: each edge gives 1/6, 1/6, 2/3 of t l to (a, b, mid)
    (so a corner between two edges gets 1/3); on a free body the momentum grows by t L per
    second (the total force, Newton; the loads sum to it)."""
    m = mesh.to_quadratic(mesh.rectangle(0, 0.04, 0, 0.01, 4, 1))
    sim = solver.Solver(m, mat)
    bnd = m.boundary_edges()
    top = bnd[np.all(m.X[bnd][:, :, 1] > 0.01 - 1e-9, axis=1)]
    t = np.array([1e5, -2e5])
    sim.traction(top, t, ([0.0], [1.0]))
    node, fx, fy = (np.array([r[i] for r in sim._tr]) for i in range(3))
    per_node = {}
    for i, f in zip(node, np.column_stack([fx, fy])):
        per_node[int(i)] = per_node.get(int(i), 0) + f
    l = 0.01
    x = {i: m.X[i, 0] for i in per_node}
    for i, f in per_node.items():
        on_grid = abs(x[i] / l - round(x[i] / l)) < 1e-9
        ends = abs(x[i]) < 1e-9 or abs(x[i] - 0.04) < 1e-9
        share = (1 / 6 if ends else 1 / 3) if on_grid else 2 / 3
        assert np.allclose(f, share * t * l, rtol=1e-12)
    sim.run(2e-5, every=50)
    # the half-step velocities after n steps carry n impulses dt F of the constant load
    p = np.sum(sim.mass[:, None] * sim.v, axis=0)
    assert sim.step > 10 and np.allclose(p, t * 0.04 * sim.t, rtol=1e-10)


def test_dashpots_absorb_a_p_pulse(mat):
    """A p-pulse in a periodic T6 column meets the consistent dashpots (1/6, 2/3, 1/6 of l Z) at
    the top: less than 2 % comes back (a free top returns it whole)."""
    from continuum import bcs

    def reflected(dashpots):
        h, ny = 1e-3, 60
        m = mesh.to_quadratic(mesh.rectangle(0, 2 * h, 0, ny * h, 2, ny))
        sim = solver.Solver(m, mat, periodic=True)
        c = np.sqrt(mat.C[1, 1] / RHO)
        rise = 8 * h / c
        base = np.flatnonzero(m.X[:, 1] < 1e-9)
        sim.velocity_bc(base, "y", bcs.pulse(0.01, 4 * rise, rise))
        sim.fixed(base, "x")
        if dashpots:
            bnd = m.boundary_edges()
            sim.dashpots(bnd[np.all(m.X[bnd][:, :, 1] > (ny - 1e-6) * h, axis=1)])
        probe = np.flatnonzero(np.abs(m.X[:, 1] - 0.4 * ny * h) < 1e-6 * h)
        ts, vs = [], []

        def rec(s):
            ts.append(s.t)
            vs.append(s.velocity_now(probe)[:, 1].mean())

        sim.run(2.0 * ny * h / c, every=4, callback=rec)
        ts, vs = np.array(ts), np.array(vs)
        t_back = 1.6 * ny * h / c
        return np.abs(vs[ts > t_back - 4 * rise]).max() / np.abs(vs[ts < 0.9 * t_back]).max()

    assert reflected(False) > 0.9
    assert reflected(True) < 0.02


def test_geostatic_t6_column_stays_at_rest():
    """Gravity with the geostatic stress at the integration points on a T6 column (fixed base,
    roller sides): at rest, with the exact s_yy = -rho g depth (the stress is linear in depth,
    in the T6 space; the weight enters as the consistent body force)."""
    from continuum import case as case_mod, runner
    raw = {"mesh": {"kind": "rectangle", "x_max": 0.2, "y_max": 1.0, "nx": 2, "ny": 10, "order": 2},
           "sets": {"base": {"y_max": 0.0}, "sides": {"expr": "(x < 1e-9) or (x > 0.2 - 1e-9)"}},
           "material": {"model": "elastic", "density": 2000.0, "E": 1e9, "nu": 0.25},
           "solver": {"t_end": 2e-3, "b1": 0.0, "b2": 0.0, "gravity": [0.0, -9.81]},
           "initial_stress": {"kind": "geostatic", "surface_y": 1.0, "k0": 1 / 3},
           "bc": [{"set": "base", "type": "fixed"}, {"set": "sides", "type": "fixed", "component": "x"}]}
    sim, _ = runner.build(case_mod.from_dict(raw, name="geostatic.toml"))
    sim.run(2e-3, every=200)
    assert np.abs(sim.v).max() < 1e-9 * 9.81 * 2e-3
    y = kernels_t6.point_positions(sim.mesh.X, sim.mesh.tri)[:, 1]
    assert np.allclose(sim.S[:, 1], -2000 * 9.81 * (1.0 - y), rtol=1e-9, atol=1e-6)


# --- the shipped cases at order 2, output, case keys ------------------------------------------------

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def run_case(name, tmp_path, *overrides):
    from continuum import case, runner
    c = case.load(ROOT / "cases" / name, ["mesh.order=2", "output.png=false", *overrides])
    return runner.run(c, tmp_path / name, progress=False)


@pytest.mark.parametrize("name", ["plane_wave_p", "plane_wave_s"])
def test_plane_wave_cases_at_order_2(tmp_path, name):
    """The shipped wave cases on T6: the picked speed within 1 % of the Eq. 8 theory (measured
    0.9996 p and 0.9998 s at the shipped size), and the VTU has quadratic cells that pyvista and
    meshio read back (triangle6), with the element fields."""
    import meshio
    import pyvista as pv
    s = run_case(name, tmp_path)
    assert s["status"] == "ok"
    assert s["measured_over_theory"] == pytest.approx(1.0, abs=0.01)
    f = sorted((tmp_path / name / "vtu").glob("*.vtu"))[-1]
    g = pv.read(f)
    assert g.n_cells == s["n_elements"] and set(g.celltypes) == {pv.CellType.QUADRATIC_TRIANGLE}
    assert g.n_points == s["n_nodes"]
    m = meshio.read(f)
    assert [b.type for b in m.cells] == ["triangle6"] and len(m.cell_data["damage"][0]) == s["n_elements"]
    d = m.cell_data["damage"][0]
    assert d.min() > 0 and np.ptp(d) < 1e-12       # the case-1 pattern, the same at every point (linear regime)


def test_plate_impact_case_at_order_2(tmp_path):
    """T6 flyer and target (contact pairs include the midside nodes): the contact stress is
    rho c v / 2 within 1 %, the spall band straddles the flyer's thickness, energy closes."""
    s = run_case("plate_impact", tmp_path, "mesh.ny=200", "mesh.nx=4")
    assert s["status"] == "ok"
    assert s["contact_stress_median_Pa"] / s["contact_stress_theory_Pa"] == pytest.approx(1, abs=0.01)
    assert s["spall_band_m"][0] < s["spall_theory_m"] < s["spall_band_m"][1]
    assert abs(s["energy_balance_error"]) < 2e-3


def test_brazilian_disk_at_order_2_splits_along_the_loaded_diameter(tmp_path):
    """The shipped Brazilian disk on T6 (30 rings): the damage (element means over the points)
    lies along the loaded diameter, over most of it, and nowhere near the sides (measured: 276
    cracked elements within abs(x) < 0.09 R over 1.62 R); the centre is in tension sxx and
    compression syy before it splits; the energy balance closes (1.3e-6)."""
    import csv

    import meshio
    s = run_case("brazilian_disk", tmp_path, "mesh.n_rings=30", "output.every=1.1e-4")
    assert s["status"] == "ok" and abs(s["energy_balance_error"]) < 1e-3
    m = meshio.read(sorted((tmp_path / "brazilian_disk" / "vtu").glob("*.vtu"))[-1])
    d = m.cell_data["damage"][0]
    xy = m.points[m.cells[0].data[:, :3]].mean(axis=1)
    cracked = d > d.min() + 0.1
    R = 0.025
    assert cracked.sum() > 20
    assert np.all(np.abs(xy[cracked, 0]) < 0.2 * R) and np.ptp(xy[cracked, 1]) > 1.0 * R
    rows = list(csv.DictReader(open(tmp_path / "brazilian_disk" / "history.csv")))
    early = rows[len(rows) // 4]
    assert float(early["p0_sxx"]) > 0 > float(early["p0_syy"])


def test_buried_source_case_at_order_2(tmp_path):
    """The buried source on a coarse T6 mesh, a short run: the pulse cracks the rock."""
    s = run_case("buried_source", tmp_path, "mesh.nx=100", "mesh.ny=50", "mesh.holes=[[0.0, -0.5, 0.1]]",
                 "sets.borehole.expr='hypot(x, y + 0.5) < 0.13'", "solver.t_end=6e-5", "output.every=6e-5")
    assert s["status"] == "ok" and s["damaged_elements"] > 0 and abs(s["energy_balance_error"]) < 0.05


def test_order_key_is_checked(tmp_path):
    """[mesh] order: 1 or 2 (else the key is named); a 6-node file mesh with order = 1 is refused."""
    from continuum import case, runner
    from continuum.case import CaseError
    with pytest.raises(CaseError, match=r"\[mesh\] key 'order'.*one of \[1, 2\]"):
        case.load(ROOT / "cases" / "plane_wave_p", ["mesh.order=3"])
    import meshio
    m = mesh.to_quadratic(mesh.rectangle(0, 1, 0, 1, 2, 2))
    meshio.write(tmp_path / "q.vtu", meshio.Mesh(np.column_stack([m.X, np.zeros(m.n_nodes)]), [("triangle6", m.tri)]))
    (tmp_path / "case.toml").write_text('[mesh]\nkind = "file"\nfile = "q.vtu"\norder = 1\n'
                                        '[material]\nmodel = "elastic"\ndensity = 2000.0\nE = 1e9\nnu = 0.25\n'
                                        '[solver]\nt_end = 1e-6\n')
    with pytest.raises(CaseError, match=r"key 'order': the mesh file has 6-node triangles"):
        runner.build(case.load(tmp_path))


def test_unstable_t6_run_stops_with_message(mat):
    """Twice the element bound's step: the per-point check (or a non-finite state) stops the run
    with the step and time named, not a silent blow-up."""
    m = mesh.to_quadratic(mesh.rectangle(0, 0.01, 0, 0.01, 6, 6))
    sim = solver.Solver(m, mat, safety=2.5)
    sim.set_velocity(np.arange(m.n_nodes), (0.0, 0.0))
    sim.v[:] = np.random.default_rng(7).standard_normal(sim.v.shape)
    with pytest.raises(solver.InstabilityError, match=r"unstable at step \d+, t = "):
        sim.run(1e-3, every=20)


def test_mixed_triangle_orders_in_a_file_are_refused(tmp_path):
    import meshio
    m = mesh.to_quadratic(mesh.rectangle(0, 1, 0, 1, 1, 1))
    f = tmp_path / "mixed.vtu"
    meshio.write(f, meshio.Mesh(np.column_stack([m.X, np.zeros(m.n_nodes)]),
                                [("triangle6", m.tri[:1]), ("triangle", m.tri[1:, :3])]))
    with pytest.raises(mesh.MeshError, match="both 3-node and 6-node triangles"):
        mesh.read(f)


@pytest.mark.parametrize("kind", ["case1", "case2"])
def test_time_step_below_the_true_critical_step_under_anisotropic_damage(kind):
    """The granular law at the T6 points with the two damage cones of test_continuum_trust
    turned by 0, 45, 90, 135 degrees (the step factor s per point from the damaged moduli): the
    step at safety 1 stays below the assembled system's critical step (measured: 0.55-0.78 of it
    for case 1, 0.45-0.81 for case 2), and above 0.4 of it (not timid)."""
    from test_continuum_trust import GRANULAR, cone

    from continuum import case, runner
    ratios = []
    for psi in (0, 45, 90, 135):
        raw = {"case": {"name": "block"},
               "mesh": {"kind": "rectangle", "x_max": 6e-3, "y_max": 6e-3, "nx": 6, "ny": 6, "order": 2},
               "material": dict(GRANULAR, damage=cone(kind, psi), shear=True),
               "solver": {"t_end": 1e-5, "b1": 0.0, "b2": 0.0, "safety": 1.0}, "output": {"vtu": False}}
        sim = runner.build(case.from_dict(raw, base_dir="."))[0]
        ratios.append(sim.dt / critical_step_of_operator(sim))
    assert max(ratios) <= 1.0 and min(ratios) > 0.4, ratios


def test_one_and_two_chunk_t6_runs_agree(mat):
    """T6 with one element chunk and with two (two force arrays summed by the node stage, where
    numba has two threads), bulk viscosity and a velocity condition on: the same run to 1e-9."""
    from continuum import bcs
    m = mesh.to_quadratic(mesh.rectangle(0, 0.02, 0, 0.02, 10, 10))
    out = []
    for threads in (1, 2):
        sim = solver.Solver(m, mat, threads=threads, bulk_viscosity=(0.06, 1.2))
        sim.v[:, 0] = 3.0 * np.sin(np.pi * m.X[:, 1] / 0.02)
        sim.velocity_bc(np.flatnonzero(m.X[:, 1] < 1e-9), "y", bcs.ramp(-1.0, 2e-6))
        sim.run(4e-6, every=7)
        out.append((sim.u.copy(), sim.energies()))
    assert np.allclose(out[0][0], out[1][0], rtol=1e-9, atol=1e-9 * np.abs(out[0][0]).max())
    for k in ("kinetic", "internal", "viscous", "external"):
        assert out[0][1][k] == pytest.approx(out[1][1][k], rel=1e-9)
    assert out[0][1]["viscous"] > 0


def print_dispersion_and_convergence():
    """The figures of docs/continuum.md (6-node triangles): Bloch phase speeds per elements per
    wavelength, and the standing wave's L2 errors and orders."""
    mat = materials.Elastic(E, NU, RHO)
    h = 1e-3
    print("phase speed / c, plane waves along x (lumped-mass unit cell, Bloch)")
    print("elements per wavelength      2       4       8      16")
    for order in (1, 2):
        for wave in "ps":
            c = np.sqrt((mat.C[0, 0] if wave == "p" else mat.C[2, 2]) / RHO)
            row = []
            for per_wavelength in (2, 4, 8, 16):
                k = 2 * np.pi / (per_wavelength * h)
                lam, _, px = bloch_modes(order, h, mat.C, k)
                j = [i for i in np.argsort(lam) if (px[i] > 0.5) == (wave == "p")][0]
                row.append(np.sqrt(lam[j]) / k / c)
            print(f"{'P1' if order == 1 else 'T6'} {wave}                   " + "  ".join(f"{x:.4f}" for x in row))
    print("standing p-wave, relative L2 error after a quarter period (ny = 5, 10, 20, 40) and orders")
    for order in (1, 2):
        e = np.array([standing_wave_l2_error(mat, order, n) for n in (5, 10, 20, 40)])
        print(f"{'P1' if order == 1 else 'T6'}", " ".join(f"{x:.3g}" for x in e), "orders",
              " ".join(f"{x:.2f}" for x in np.log2(e[:-1] / e[1:])))


if __name__ == "__main__":
    print_dispersion_and_convergence()


@pytest.mark.parametrize("corners, expected", [
    ([[0, 0], [1, 0], [0, 1]], (0.3832, 0.3664)),                      # the rectangle's right isosceles
    ([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]], (0.3649, 0.3300)),        # the disk's near-equilateral
    ([[0, 0], [1, 0], [0.9, 0.3]], (0.3506, 0.3465))])                  # a slender right triangle (3 : 1)
def test_t6_factor_is_below_the_element_bound(corners, expected):
    """The element bound of the lumped T6, 2 / sqrt(lambda_max(M_e^-1 K_e)) over h / c (h the
    smallest corner height, c the p-wave speed), from the independent element of the dispersion
    test and the HRZ masses 3/57, 16/57: the figures quoted by solver.T6_FACTOR's comment at
    nu = 0.25 and 0.49, all above T6_FACTOR = 0.32."""
    Xc = np.array(corners, dtype=float)
    Xe = np.vstack([Xc, 0.5 * (Xc + Xc[[1, 2, 0]])])
    for nu, want in zip((0.25, 0.49), expected):
        C = materials.Elastic(E, nu, RHO).C
        K, area = lagrange_element(Xe, C)
        m = np.repeat(np.array([3, 3, 3, 16, 16, 16]) / 57 * RHO * area, 2)
        lam = np.linalg.eigvalsh(K / np.sqrt(np.outer(m, m))).max()
        longest = max(np.linalg.norm(Xc[(i + 1) % 3] - Xc[i]) for i in range(3))
        ratio = 2 / np.sqrt(lam) / ((2 * area / longest) / np.sqrt(C[0, 0] / RHO))
        assert ratio == pytest.approx(want, abs=1e-4)
        assert ratio > solver.T6_FACTOR


def test_folded_triangle6_in_a_file_is_refused(tmp_path):
    """A midside node moved across its element folds the quadratic map: the file is refused with
    its name and the element, not run."""
    import meshio
    m = mesh.to_quadratic(mesh.rectangle(0, 1, 0, 1, 2, 2))
    X = m.X.copy()
    e = 3
    a, b, mid = m.tri[e, 0], m.tri[e, 1], m.tri[e, 3]
    X[mid] = 0.5 * (X[a] + X[b]) + 0.9 * (X[m.tri[e, 2]] - 0.5 * (X[a] + X[b]))    # next to the opposite corner
    f = tmp_path / "folded.vtu"
    meshio.write(f, meshio.Mesh(np.column_stack([X, np.zeros(len(X))]), [("triangle6", m.tri)]))
    with pytest.raises(mesh.MeshError, match=r"folded\.vtu: .* fold over .*first element"):
        mesh.read(f)
