"""Physics checks of the explicit solver (elastic material; small meshes)."""
import numpy as np
import pytest

from continuum import bcs, kernels, mesh, materials, picking, probes, solver

E, NU, RHO = 20e9, 0.25, 2300.0
H = 1e-3


@pytest.fixture(scope="module")
def mat():
    return materials.Elastic(E, NU, RHO)


def c_p(mat):
    return np.sqrt(mat.C[1, 1] / RHO)


def column(ny, nx=4):
    """A periodic column nx x ny elements of size H (plane-wave conditions)."""
    return mesh.rectangle(0, nx * H, 0, ny * H, nx, ny)


def bottom(m):
    return np.nonzero(m.X[:, 1] < 1e-9 * H)[0]


def test_patch_test_affine_deformation(mat):
    """A homogeneous finite deformation of an irregular mesh: every element has the exact
    S = C E(F), and the internal forces of interior nodes vanish (to round-off)."""
    m = mesh.rectangle(0, 1, 0, 1, 8, 8)
    rng = np.random.default_rng(1)
    inner = (m.X[:, 0] > 0) & (m.X[:, 0] < 1) & (m.X[:, 1] > 0) & (m.X[:, 1] < 1)
    m.X[inner] += rng.uniform(-0.04, 0.04, (inner.sum(), 2))
    sim = solver.Solver(m, mat)
    F = np.array([[1.05, 0.12], [-0.03, 0.97]])
    sim.u[:] = m.X @ (F - np.eye(2)).T
    sim._prepare()
    Eg = 0.5 * (F.T @ F - np.eye(2))
    S = mat.C @ np.array([Eg[0, 0], Eg[1, 1], 2 * Eg[0, 1]])
    assert np.allclose(sim.S, S, rtol=1e-12, atol=1e-12 * np.abs(S).max())
    f = np.zeros((m.n_nodes, 2))
    kernels.nodal_forces(sim.ptr, sim.idx, sim.fe, f)
    assert np.abs(f[inner]).max() < 1e-9 * np.abs(f[~inner]).max()
    # the boundary forces are the exact tractions P N of the uniform first Piola-Kirchhoff stress
    P = F @ np.array([[S[0], S[2]], [S[2], S[1]]])
    top = np.abs(m.X[:, 1] - 1) < 1e-12
    assert np.isclose(-f[top, 1].sum(), P[1, 1] * 1.0, rtol=1e-10)   # fe is the force on the node


def energy_history(mat, safety, n_windows=40):
    m = mesh.rectangle(0, 0.04, 0, 0.02, 40, 20)
    sim = solver.Solver(m, mat, safety=safety)
    x, y = m.X[:, 0] / 0.04, m.X[:, 1] / 0.02
    sim.v[:, 0] = 2.0 * np.sin(np.pi * x) * np.cos(np.pi * y)
    sim.v[:, 1] = -1.0 * np.cos(np.pi * x) * np.sin(2 * np.pi * y)
    sim._prepare()
    e0 = sim.energies()["balance"]
    bal, internal = [], []
    while sim.t < 4e-3:                      # ~ 15 periods of the slowest mode
        sim.advance(40)
        e = sim.energies()
        bal.append(e["balance"] / e0 - 1)
        internal.append(e["internal"] / e0)
    return np.array(bal), np.array(internal)


def test_energy_conserved_without_viscosity(mat):
    """Free elastic body, smooth initial velocity, no viscosity: no drift (< 0.1 % between the
    first and last tenth of ~15 periods); the bounded central-difference error is O(dt^2)."""
    bal, internal = energy_history(mat, 0.8)
    assert internal.max() > 0.3               # the energy really moves between kinetic and strain
    n = bal.size // 10
    assert abs(bal[-n:].mean() - bal[:n].mean()) < 1e-3
    assert np.abs(bal).max() < 5e-3
    bal_half, _ = energy_history(mat, 0.4)
    ratio = np.abs(bal).max() / np.abs(bal_half).max()
    assert 3.0 < ratio < 5.5                  # halving dt quarters the error


def test_plane_wave_speed_elastic(mat):
    """p-wave in a periodic column: the picked speed is sqrt(M/rho) within 0.5 %."""
    m = column(200)
    sim = solver.Solver(m, mat, periodic=True)
    c = c_p(mat)
    rise = 10 * H / c
    sim.velocity_bc(bottom(m), "y", bcs.pulse(-0.01, 3 * rise, rise))
    sim.fixed(bottom(m), "x")
    rec = probes.SlabRecorder(sim, 40, "y")
    sim.run(0.9 * 200 * H / c, every=5, callback=rec)
    r = picking.measure_wave_speed(rec.times, rec.signals, rec.positions, 0.2, (0.2, 0.8))
    assert abs(r["speed"] / c - 1) < 5e-3


def impact_run(mat, ny_t=100, ny_f=30, v0=10.0):
    m = column(ny_t + ny_f)
    flyer = np.nonzero(m.centroids()[:, 1] > ny_t * H)[0]
    m2, pairs, nrm = mesh.split_body(m, flyer)
    sim = solver.Solver(m2, mat, periodic=True)
    sim.contact(pairs, nrm)
    sim.set_velocity(np.unique(m2.tri[flyer]), (0.0, -v0))
    sim.p0 = float(np.sum(sim.mass * sim.v[:, 1]))
    ts, fs = [], []
    sim.balance = []

    def rec(s):
        ts.append(s.t)
        fs.append(s.contact_force() / (4 * H))
        if len(ts) % 20 == 0:
            s.balance.append(s.energies()["balance"])

    sim.run(2.6 * ny_f * H / c_p(mat), every=1, callback=rec)
    return np.array(ts), np.array(fs), sim


def test_symmetric_impact_stress_and_separation(mat):
    """Flyer on an identical target: interface stress rho c v / 2 within 1 %, and the flyer
    separates (tension-free contact) when its release wave returns, at t = 2 h_f / c;
    momentum is conserved and the energy balance (with the contact's dissipation) holds."""
    ny_f, v0 = 30, 10.0
    ts, fs, sim = impact_run(mat, ny_f=ny_f, v0=v0)
    c = c_p(mat)
    theory = RHO * c * v0 / 2
    t_release = 2 * ny_f * H / c
    plateau = (ts > 0.2 * t_release) & (ts < 0.9 * t_release)
    assert abs(fs[plateau].mean() / theory - 1) < 0.01
    assert np.abs(fs[plateau] / theory - 1).max() < 0.02
    assert np.all(fs[ts > 1.1 * t_release] == 0.0)
    # momentum conserved across the contact (no external forces)
    assert sim.p0 < 0
    assert np.isclose(np.sum(sim.mass * sim.v[:, 1]), sim.p0, rtol=1e-9)
    # energy: kinetic + strain + the nodal collision at first touch is constant, through separation
    b = np.array(sim.balance)
    assert np.abs(b / b[0] - 1).max() < 1e-3


def test_free_surface_doubles_particle_velocity(mat):
    """A p-pulse of particle velocity v0 reflects at the free top: the surface moves at 2 v0."""
    ny = 120
    m = column(ny)
    sim = solver.Solver(m, mat, periodic=True)
    c = c_p(mat)
    v0 = 0.01
    rise = 10 * H / c
    sim.velocity_bc(bottom(m), "y", bcs.pulse(v0, 6 * rise, rise))
    sim.fixed(bottom(m), "x")
    top = np.nonzero(m.X[:, 1] > (ny - 1e-6) * H)[0]
    mid = np.nonzero(np.abs(m.X[:, 1] - 0.5 * ny * H) < 1e-6 * H)[0]
    ts, vt, vm = [], [], []

    def rec(s):
        vn = s.velocity_now()
        ts.append(s.t)
        vt.append(vn[top, 1].mean())
        vm.append(vn[mid, 1].mean())

    sim.run(1.4 * ny * H / c, every=2, callback=rec)
    ts, vt, vm = np.array(ts), np.array(vt), np.array(vm)

    def plateau(v, t_arrive):
        """median over the pulse's hold (rise .. 5 rise after the arrival)"""
        return np.median(v[(ts > t_arrive + 1.5 * rise) & (ts < t_arrive + 4.5 * rise)])

    assert abs(plateau(vm, 0.5 * ny * H / c) / v0 - 1) < 0.01      # the incident particle velocity
    assert abs(plateau(vt, ny * H / c) / (2 * v0) - 1) < 0.01


def standing_wave_error(mat, ny):
    """u_y = A sin(pi y / L) sin(w t): one quarter period, max nodal error over the amplitude."""
    L = 0.1
    m = mesh.rectangle(0, 2 * L / ny, 0, L, 2, ny)
    sim = solver.Solver(m, mat, periodic=True, safety=0.5)
    ends = np.nonzero((m.X[:, 1] < 1e-9) | (m.X[:, 1] > L * (1 - 1e-9)))[0]
    sim.fixed(ends, "y")
    sim.fixed(np.arange(m.n_nodes), "x")
    c = c_p(mat)
    w = np.pi * c / L
    V = 1e-3
    shape = np.sin(np.pi * m.X[:, 1] / L)
    # start the half-step velocity at t = -dt/2 so the scheme is second-order from the start
    sim.v[:, 1] = V * shape * np.cos(-0.5 * sim.dt * w)
    T = 0.25 * 2 * np.pi / w
    sim.run(T, every=50)
    exact = V / w * shape * np.sin(w * sim.t)
    return np.abs(sim.u[:, 1] - exact).max() / (V / w)


def test_mesh_refinement_converges_second_order(mat):
    errs = np.array([standing_wave_error(mat, n) for n in (10, 20, 40)])
    rates = np.log2(errs[:-1] / errs[1:])
    assert np.all(rates > 1.8) and np.all(rates < 2.3), (errs, rates)


def test_non_reflecting_boundary(mat):
    """A p-pulse meets Lysmer-Kuhlemeyer dashpots at the top: reflected < 5 % (a free top
    reflects it whole, as a check of the measurement)."""
    def reflected(dashpots):
        ny = 120
        m = column(ny)
        sim = solver.Solver(m, mat, periodic=True)
        c = c_p(mat)
        rise = 8 * H / c
        sim.velocity_bc(bottom(m), "y", bcs.pulse(0.01, 4 * rise, rise))
        sim.fixed(bottom(m), "x")
        if dashpots:
            bnd = m.boundary_edges()
            top = bnd[(m.X[bnd[:, 0], 1] > (ny - 1e-6) * H) & (m.X[bnd[:, 1], 1] > (ny - 1e-6) * H)]
            sim.dashpots(top)
        probe = np.nonzero(np.abs(m.X[:, 1] - 0.4 * ny * H) < 1e-6 * H)[0]
        ts, vs = [], []

        def rec(s):
            ts.append(s.t)
            vs.append(s.velocity_now()[probe, 1].mean())

        sim.run(2.0 * ny * H / c, every=2, callback=rec)
        ts, vs = np.array(ts), np.array(vs)
        t_back = (2 * ny - 0.4 * ny) * H / c          # when the reflection reaches the probe
        incident = np.abs(vs[ts < 0.9 * t_back]).max()
        back = np.abs(vs[ts > t_back - 4 * rise]).max()
        return back / incident

    assert reflected(False) > 0.9
    assert reflected(True) < 0.05


def test_unstable_run_stops_with_message(mat):
    m = mesh.rectangle(0, 0.01, 0, 0.01, 8, 8)
    sim = solver.Solver(m, mat, safety=1.6)
    sim.v[:, 0] = 1.0 * m.X[:, 1]
    with pytest.raises(solver.InstabilityError, match="unstable at step 1, t = .*time step exceeds"):
        sim.advance(10)


def test_one_and_two_thread_paths_agree(mat):
    """One element chunk (1 thread) and two chunks (2 threads, two force arrays summed) compute the same run."""
    m = mesh.rectangle(0, 0.02, 0, 0.02, 20, 20)
    out = []
    for threads in (1, 2):
        sim = solver.Solver(m, mat, threads=threads, bulk_viscosity=(0.06, 1.2))
        sim.v[:, 0] = 3.0 * np.sin(np.pi * m.X[:, 1] / 0.02)
        sim.velocity_bc(np.nonzero(m.X[:, 1] < 1e-9)[0], "y", bcs.ramp(-1.0, 2e-6))
        sim.run(4e-6, every=7)
        out.append((sim.u.copy(), sim.energies()))
    assert np.allclose(out[0][0], out[1][0], rtol=1e-9, atol=1e-9 * np.abs(out[0][0]).max())
    for k in ("kinetic", "internal", "viscous", "external"):
        assert out[0][1][k] == pytest.approx(out[1][1][k], rel=1e-9)


def test_traction_impulse_gives_momentum(mat):
    """A traction pulse on a free body: total momentum = the traction's impulse (Newton)."""
    m = mesh.rectangle(0, 0.01, 0, 0.02, 10, 20)
    sim = solver.Solver(m, mat)
    bnd = m.boundary_edges()
    top = bnd[(m.X[bnd[:, 0], 1] > 0.02 - 1e-9) & (m.X[bnd[:, 1], 1] > 0.02 - 1e-9)]
    sim.traction(top, (2e5, -1e6), bcs.pulse(1.0, 3e-6, 1e-6))
    sim.run(5e-6, every=10)
    impulse = np.array([2e5, -1e6]) * 0.01 * 2e-6          # width x trapezoid area (2 us)
    p = (sim.mass[:, None] * sim.velocity_now()).sum(axis=0)
    assert np.allclose(p, impulse, rtol=2e-3)


def test_geostatic_column_stays_at_rest():
    """Gravity with the geostatic initial stress (s_yy = -rho g depth, s_xx = k0 s_yy), fixed base
    and roller sides: the column is in equilibrium, nothing moves."""
    from continuum import case as case_mod, runner
    import tomllib
    text = """
[mesh]
kind = "rectangle"
x_max = 0.2
y_max = 1.0
nx = 4
ny = 20
[sets.base]
y_max = 0.0
[sets.sides]
expr = "(x < 1e-9) or (x > 0.2 - 1e-9)"
[material]
model = "elastic"
density = 2000.0
E = 1e9
nu = 0.25
[solver]
t_end = 2e-3
b1 = 0.0
b2 = 0.0
gravity = [0.0, -9.81]
[initial_stress]
kind = "geostatic"
surface_y = 1.0
k0 = 0.3333333333333333
[[bc]]
set = "base"
type = "fixed"
[[bc]]
set = "sides"
type = "fixed"
component = "x"
"""
    c = case_mod.from_dict(tomllib.loads(text), name="geostatic.toml")
    sim, _ = runner.build(c)
    sim.run(2e-3, every=200)
    sig = sim.cauchy_stress()
    y = sim.mesh.centroids()[:, 1]
    assert np.abs(sim.v).max() < 1e-3 * 9.81 * 2e-3          # far below free fall over the run
    assert np.allclose(sig[:, 1], -2000 * 9.81 * (1.0 - y), rtol=1e-3, atol=10.0)


def test_gmsh_physical_groups_become_sets(tmp_path):
    """A gmsh 2.2 mesh with named physical lines and surfaces reads into node/edge/element sets."""
    import meshio
    m = mesh.rectangle(0, 1, 0, 1, 4, 4)
    bnd = m.boundary_edges()
    bottom = bnd[(m.X[bnd, 1] < 1e-9).all(axis=1)]
    left_half = np.nonzero(m.centroids()[:, 0] < 0.5)[0]
    tags = np.where(np.isin(np.arange(m.n_elements), left_half), 2, 3)
    pts = np.hstack([m.X, np.zeros((m.n_nodes, 1))])
    mm = meshio.Mesh(pts, [("line", bottom), ("triangle", m.tri)],
                     cell_data={"gmsh:physical": [np.full(len(bottom), 1), tags],
                                "gmsh:geometrical": [np.full(len(bottom), 1), tags]},
                     field_data={"bottom": np.array([1, 1]), "west": np.array([2, 2]), "east": np.array([3, 2])})
    f = tmp_path / "m.msh"
    meshio.write(f, mm, file_format="gmsh22", binary=False)
    r = mesh.read(f)
    assert r.n_elements == m.n_elements
    assert sorted(r.elem_sets) == ["east", "west"] and len(r.elem_sets["west"]) == len(left_half)
    assert len(r.edge_sets["bottom"]) == 4 and np.allclose(r.X[r.node_sets["bottom"], 1], 0.0)


@pytest.mark.parametrize("wave", ["p", "s"])
def test_lumped_p1_dispersion_relation(mat, wave):
    """A plane wave along x on the periodic right-triangle mesh: u = cos(k x) (p: along x; s: along
    y) is an exact eigenvector of M^-1 K, with the lumped-mass linear element's dispersion relation
    omega_h = (2 c / h) sin(k h / 2), so the phase speed is c sin(k h/2) / (k h/2): 4 elements per
    wavelength give 0.900 c, 8 give 0.974 c, 32 give 0.998 c (the error falls as (k h)^2 / 24)."""
    n = 32
    m = mesh.rectangle(0, n * H, 0, 4 * H, n, 4)
    sim = solver.Solver(m, mat, periodic=True)
    sim._prepare()
    c = np.sqrt((mat.C[0, 0] if wave == "p" else mat.C[2, 2]) / RHO)
    comp, amp = (0, 1e-9) if wave == "p" else (1, 1e-13)
    live = sim.mass > 0                       # periodic slaves carry no mass
    for per_wavelength in (4, 8, 16, 32):
        k = 2 * np.pi / (per_wavelength * H)
        u = np.zeros((sim.n_nodes, 2))
        # amplitude: the p mode's error is the round-off of E = (F^T F - I)/2 (~1e-16 / strain), the
        # s mode's the Green-Lagrange term F21 S11 (~ strain): 1e-9 m and 1e-13 m keep both below 1e-6
        u[:, comp] = amp * np.cos(k * m.X[:, 0])
        sim.u[:] = u
        sim._run(0)
        Ku = -sim.fT[0]
        # the mode is an eigenvector: K u = omega^2 M u at every node that carries mass
        ratio = Ku[live, comp] / (sim.mass[live] * u[live, comp])
        big = np.abs(u[live, comp]) > 0.3 * amp
        omega2 = np.median(ratio[big])
        assert np.allclose(ratio[big], omega2, rtol=2e-6)
        # and no force across it, except the reactions a roller would take on the free top and bottom
        inner = live & (m.X[:, 1] > 0.5 * H) & (m.X[:, 1] < 3.5 * H)
        assert np.abs(Ku[inner, 1 - comp]).max() < 1e-8 * np.abs(Ku[live, comp]).max()
        speed = np.sqrt(omega2) / k
        x = k * H / 2
        assert speed / c == pytest.approx(np.sin(x) / x, rel=2e-6)
    sim.u[:] = 0.0
