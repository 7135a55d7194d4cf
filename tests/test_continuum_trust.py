"""The explicit solver under anisotropic damage: the time step it takes is below the true critical
step of the assembled system (power iteration), and its absorbing boundary uses the impedance of
the damaged moduli, so a damaged block's non-reflecting side reflects almost nothing."""
import numpy as np
import pytest

from constitutive import law, theory
from continuum import case, kernels, materials, runner


GRANULAR = {"model": "granular", "density": 2070.0, "alpha": 0.5, "delta": 0.1, "R": 0.5e-3, "E_b": 5e9,
            "nu_b": 0.2, "coordination": 5.58, "solid_fraction": 0.78, "n_theta": 36, "griffith": "off"}


def cone(kind, psi):
    """The two cone patterns turned by psi: case 2 keeps bonds intact only within +-20 degrees,
    case 1 cracks them nearly through (beta 0.45 of alpha 0.5) within +-20 degrees."""
    of = ({"kind": "case2", "beta0": 0.5, "beta1": 0.0, "phi_deg": 20.0} if kind == "case2"
          else {"kind": "case1", "beta0": 0.05, "beta1": 0.45, "phi_deg": 20.0})
    return {"kind": "rotated", "psi_deg": float(psi), "of": of}


def block(damage, n=10, shear=True, griffith="off", **extra):
    raw = {"case": {"name": "block"},
           "mesh": {"kind": "rectangle", "x_max": 1e-3 * n, "y_max": 1e-3 * n, "nx": n, "ny": n},
           "sets": {"left": {"x_max": 0.5e-3 * n}},
           "material": dict(GRANULAR, damage=damage, shear=shear, griffith=griffith),
           "solver": {"t_end": 1e-5, "b1": 0.0, "b2": 0.0}, "output": {"vtu": False}}
    raw.update(extra)
    return runner.build(case.from_dict(raw, base_dir="."))[0]


def critical_step_power_iteration(sim, iterations=400):
    """2 / omega_max of the assembled lumped-mass system, omega_max^2 the largest eigenvalue of
    M^-1 K by power iteration (K u from the solver's own internal forces at a tiny displacement,
    where the total-Lagrangian forces are linear)."""
    sim._prepare()
    x = np.random.default_rng(0).standard_normal(sim.u.shape) * 1e-9
    lam = 0.0
    for _ in range(iterations):
        sim.u[:] = x
        sim._run(0)
        y = -sim.fT[0] * sim.minv[:, None]
        lam = np.sum(x * y) / np.sum(x * x)
        x = y / np.linalg.norm(y) * 1e-9
    sim.u[:] = 0.0
    sim._run(0)
    return 2.0 / np.sqrt(lam)


def test_mandel_eigenvalue_bounds_every_wave_modulus():
    """kernels.mandel_max_eigenvalue equals numpy's eigenvalue of the Mandel matrix, and no
    plane-wave modulus of the tensor (any direction) exceeds it (random SPD tensors, seeded)."""
    rng = np.random.default_rng(7)
    r2 = np.sqrt(2.0)
    for _ in range(200):
        B = rng.standard_normal((3, 3))
        Cm = B @ B.T * 1e10                                   # SPD in Mandel form
        C = Cm / np.array([[1, 1, r2], [1, 1, r2], [r2, r2, 2]])   # back to engineering-shear Voigt
        lam = kernels.mandel_max_eigenvalue(C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2])
        assert lam == pytest.approx(np.linalg.eigvalsh(Cm)[-1], rel=1e-9)
        assert materials.max_p_modulus(C, n_dir=720) <= lam * (1 + 1e-12)


def test_intact_block_keeps_the_intact_step():
    """No damage: dt = safety * 0.95 h_min / c_p with c_p^2 = C11 / rho of the intact Eq. 8 tensor
    (isotropic fabric, no bond shear: C11 is the largest p-wave modulus in every direction)."""
    sim = block({"kind": "isotropic", "beta0": 0.0}, shear=False)
    C = sim.material.law.voigt_max
    M = theory.moduli_tensor(sim.material.law.fabric, np.zeros(36))
    assert C[0, 0] == pytest.approx(theory.voigt(M)[0, 0], rel=1e-9)
    c_p = np.sqrt(C[0, 0] / GRANULAR["density"])
    assert sim.dt == pytest.approx(0.8 * 0.95 * sim.h.min() / c_p, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["case1", "case2"])
def test_time_step_below_true_critical_step_under_anisotropic_damage(kind):
    """Both cones turned every 15 degrees: the step the solver takes at safety 1 stays below
    2 / omega_max of the assembled system.  (The former trace-based bound took up to 1.6x the
    critical step here.)"""
    ratios = []
    for psi in range(0, 180, 15):
        sim = block(cone(kind, psi), solver={"t_end": 1e-5, "b1": 0.0, "b2": 0.0, "safety": 1.0})
        ratios.append(sim.dt / critical_step_power_iteration(sim))
    assert max(ratios) < 1.0, ratios
    # and it is not timid: damage lengthens the step where the stiffest direction allows it
    assert min(ratios) > 0.5, ratios


def test_reproducer_half_block_moving_stays_stable():
    """20 x 20 block, bonds intact only in a +-20 degree cone turned by 135 degrees, half the block
    given an initial velocity: 150 steps at the default safety run without a time-step failure
    (the trace-based step failed at step 14) and the kinetic energy stays bounded by the initial."""
    sim = block(cone("case2", 135.0), n=20, initial=[{"set": "left", "velocity": [0.3, 0.2]}])
    ke0 = sim.energies()["kinetic"]
    sim.run(150 * sim.dt, every=10)
    e = sim.energies()
    assert sim.step >= 150
    assert e["kinetic"] + e["internal"] <= ke0 * (1 + 1e-3)


def test_wave_modulus_ratio_refreshes_when_cracks_grow():
    """An element whose bins crack in the compiled loop gets its step factor recomputed: after a
    tensile pulse with Griffith on, every element's stab equals wave_modulus_ratio of its moduli."""
    sim = block({"kind": "isotropic", "beta0": 0.05}, n=8, griffith={"T": 0.05, "v_max": 300.0},
                initial=[{"set": "left", "velocity": [-4.0, 0.0]}])
    m = sim.material.law
    before = sim.stab.copy()
    sim.run(60 * sim.dt, every=20)
    assert np.any(m.beta > 0.05 + 1e-9), "the pulse should crack some bins"
    expect = np.array([kernels.wave_modulus_ratio(m.voigt, e, False, 1.0 / sim.M_max) for e in range(sim.n_el)])
    assert np.allclose(sim.stab, expect, rtol=1e-12)
    assert np.any(sim.stab < before - 1e-6)


def acoustic_tensor_from_definition(C, n):
    """A_ik = C_ijkl n_j n_l with the fourth-order tensor built from the Voigt matrix (engineering
    shear: index pair 12 is Voigt 2, and S12 = C[2, :] [E11, E22, 2 E12])."""
    voigt = {(0, 0): 0, (1, 1): 1, (0, 1): 2, (1, 0): 2}
    A = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            for k in range(2):
                for m in range(2):
                    A[i, k] += C[voigt[i, j], voigt[k, m]] * n[j] * n[m]
    return A


def test_christoffel_impedance_is_the_square_root_of_rho_A():
    """Z^2 = rho A(n) for anisotropic moduli and any normal; isotropic: diag(rho c_p, rho c_s)."""
    rng = np.random.default_rng(3)
    rho = 2000.0
    for _ in range(50):
        B = rng.standard_normal((3, 3))
        C = B @ B.T * 1e10
        a = rng.uniform(0, np.pi)
        n = np.array([np.cos(a), np.sin(a)])
        z11, z22, z12 = kernels.christoffel_impedance(C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2],
                                                      n[0], n[1], rho)
        Z = np.array([[z11, z12], [z12, z22]])
        assert np.allclose(Z @ Z, rho * acoustic_tensor_from_definition(C, n), rtol=1e-9, atol=1e-6 * rho * 1e10)
        assert np.allclose(materials.christoffel(C, a), acoustic_tensor_from_definition(C, n), rtol=1e-12)
        assert np.all(np.linalg.eigvalsh(Z) >= -1e-9 * np.abs(Z).max())
    C = law.elastic_voigt(20e9, 0.25)
    z11, z22, z12 = kernels.christoffel_impedance(C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2], 0.0, 1.0, rho)
    assert (z22, z11, z12) == pytest.approx((np.sqrt(rho * C[1, 1]), np.sqrt(rho * C[2, 2]), 0.0))


def reflection(name, overrides=(), y_probe=0.4):
    """Largest difference of the slab-mean velocity at y_probe between the shipped case and the same
    case on a column twice as tall (no reflection reaches the probe in time), over the incident peak."""
    def trace(extra):
        c = case.load(f"cases/{name}", list(overrides) + extra)
        sim, _ = runner.build(c)
        probe = np.nonzero(np.abs(sim.mesh.X[:, 1] - y_probe) < 1e-9)[0]
        comp = 1 if c["wave"]["type"] == "p" else 0
        vs = []
        sim.run(c["solver"]["t_end"], every=5, callback=lambda s: vs.append(s.velocity_now()[probe, comp].mean()))
        return np.array(vs)
    v = trace([])
    ref = trace(["mesh.y_max=1.0", "mesh.ny=400", "sets.top.y_min=1.0"])
    n = min(v.size, ref.size)
    return np.abs(v[:n] - ref[:n]).max() / np.abs(ref[:n]).max()


@pytest.mark.slow
@pytest.mark.parametrize("name,overrides", [
    ("plane_wave_p", ()), ("plane_wave_s", ()),
    ("plane_wave_p", ("material.damage.phi_deg=90", "solver.t_end=5e-4")),
    ("plane_wave_s", ("material.damage.phi_deg=90",)),
    ("plane_wave_p", ("material.damage.phi_deg=30",)),     # off-axis: the impedance has off-diagonals
])
def test_non_reflecting_top_in_damaged_rock(name, overrides):
    """The shipped wave cases' absorbing top reflects under 1.5 % of the wave, also with the damage
    pattern turned (the intact-moduli dashpots reflected 6.6 %, 17.4 % and, turned by 90 degrees,
    34.6 % for the p case)."""
    assert reflection(name, overrides) < 0.015


def test_callback_kernels_run_on_the_solvers_threads(monkeypatch):
    """A small mesh runs on one thread (the small-problem rule), and so do the parallel kernels of
    its callbacks (energies, time step), whatever numba's global thread count."""
    import numba
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs numba with at least 2 threads")
    seen = []

    def spy(name):
        original = getattr(kernels, name)

        def wrapper(*args):
            seen.append((name, numba.get_num_threads()))
            return original(*args)
        monkeypatch.setattr(kernels, name, wrapper)

    for name in ("strain_energy_total", "critical_length", "kinetic_energy_interior"):
        spy(name)
    sim = block({"kind": "isotropic", "beta0": 0.05}, n=4)
    assert sim.threads == 1
    numba.set_num_threads(2)
    sim.run(5 * sim.dt, every=2, callback=lambda s: s.energies())
    assert numba.get_num_threads() == 2           # the caller's setting is restored
    assert {n for n, _ in seen} >= {"strain_energy_total", "critical_length"}
    assert all(t == 1 for _, t in seen), seen


def test_a_collapsing_element_stops_the_run_cleanly():
    """An element folded flat drives its critical step toward zero; lowering dt after it would
    slow the run to a standstill and then divide by a zero step.  Once the step would fall below
    solver.DT_FLOOR of the first one the run stops with an InstabilityError that says so: the
    unregularised tension bar on the jittered mesh, h = 0.125 mm, at safety 0.4 (where a severed
    band element folds; before the guard its step went to 2.6e-16 s and the run ended in a
    ZeroDivisionError), and by the guard alone on a state whose critical step is far below."""
    from continuum import objectivity as obj
    from continuum.solver import DT_FLOOR, InstabilityError, lowered_step
    bar = obj.Bar(band_length=None, safety=0.4)
    r = obj.run_bar(obj.bar_mesh("jittered", bar, 0.125e-3), bar, 0.125e-3)
    assert "an element has collapsed" in r["stop"] and r["released"] > 0.0
    sim = block({"kind": "isotropic", "beta0": 0.05}, n=4)
    assert lowered_step(sim, sim.dt0 / sim.safety) == pytest.approx(sim.dt0)
    with pytest.raises(InstabilityError, match="collapsed"):
        lowered_step(sim, 0.5 * DT_FLOOR * sim.dt0 / sim.safety)
    with pytest.raises(InstabilityError, match="collapsed"):
        lowered_step(sim, 0.0)
