"""The cemented-granular law in the explicit solver: plane-wave speeds of an anisotropic damaged
medium against the theory (Eq. 8 moduli, Christoffel), and crack growth in a tensile wave."""
import numpy as np
import pytest

from constitutive import damage, law, theory
from continuum import bcs, materials, mesh, picking, probes, solver

RHO = 2070.0
H = 2.5e-3
NY = 160
FABRIC = theory.BondFabric(alpha=0.5, delta=0.1, R=0.5e-3, E_b=5e9, nu_b=0.2,
                           bond_density=5.58 * 0.78 / (2 * np.pi * 0.5e-3 ** 2))


def quasi_mode(pattern, wave):
    """Theory speed and polarization of the vertically travelling quasi-p or quasi-s wave."""
    _, bb = pattern.bins(36)
    M = theory.moduli_tensor(FABRIC, bb)
    cp, cs = theory.wave_speeds(M, RHO, 90.0)
    lam, vec = np.linalg.eigh(np.einsum("ijkl,j,l->ik", M, [0.0, 1.0], [0.0, 1.0]))
    return (cp, vec[:, 1]) if wave == "p" else (cs, vec[:, 0])


def measured_speed(pattern, wave, griffith=None, amplitude=0.01):
    m = mesh.rectangle(0, 4 * H, 0, NY * H, 4, NY)
    g = law.GranularLaw(FABRIC, m.n_elements, pattern, n_theta=36, griffith=griffith)
    c, pol = quasi_mode(pattern, wave)
    sim = solver.Solver(m, materials.Granular(g, RHO), periodic=True)
    bottom = np.nonzero(m.X[:, 1] < 1e-9)[0]
    rise = 10 * H / c
    # drive along the mode's polarization so that one quasi-mode travels
    for d, comp in enumerate("xy"):
        sim.velocity_bc(bottom, comp, bcs.pulse(-amplitude * pol[d], 3 * rise, rise))
    rec = probes.SlabRecorder(sim, 40, pol)
    sim.run(0.9 * NY * H / c, every=4, callback=rec)
    r = picking.measure_wave_speed(rec.times, rec.signals, rec.positions, 0.2, (0.2, 0.8))
    return r["speed"], c, sim


@pytest.mark.parametrize("psi,wave", [(0, "p"), (30, "p"), (60, "p"), (90, "p"), (0, "s"), (60, "s")])
def test_plane_wave_speed_anisotropic_damage(psi, wave):
    """Paper case 1 (beta0 0.05, beta1 0.40) turned by psi: the picked speed is the theory's
    sqrt(M/rho) within 0.5 % (the speeds span 1130..2950 m/s over these directions)."""
    pat = damage.case1(0.05, 0.40, 0.0).rotated(psi)
    speed, c, _ = measured_speed(pat, wave)
    assert abs(speed / c - 1) < 5e-3, (speed, c)


def test_speed_follows_density():
    """rho x 2 -> c / sqrt(2) (nothing is hard-coded: the speed comes from the run)."""
    pat = damage.case2(0.05, 0.40, 45.0)
    s1, c1, _ = measured_speed(pat, "p")
    global RHO
    rho0 = RHO
    try:
        RHO = 2 * rho0
        s2, c2, _ = measured_speed(pat, "p")
    finally:
        RHO = rho0
    assert abs(c1 / c2 - np.sqrt(2)) < 1e-12
    assert abs((s1 / s2) / np.sqrt(2) - 1) < 2e-3


def tensile_pulse(eps_over_crit, safety=0.8):
    """An upward-travelling tensile pulse as the initial state: u_y = g(y - c t),
    v_y = -c g', strain g' = eps0 sin^2 over 40 elements, eps0 a multiple of the Griffith
    threshold strain of the vertical bonds (from the law's bound A: f = A eps^2)."""
    m = mesh.rectangle(0, 4 * H, 0, NY * H, 4, NY)
    g = law.GriffithParams(T=0.5, v_max=300.0, dbeta_max=0.01)
    gl = law.GranularLaw(FABRIC, m.n_elements, damage.isotropic(0.05), n_theta=36, griffith=g)
    c, _ = quasi_mode(damage.isotropic(0.05), "p")
    eps0 = eps_over_crit / np.sqrt(gl.voigt[0, 6])
    sim = solver.Solver(m, materials.Granular(gl, RHO), periodic=True, safety=safety)
    y0, L = 10 * H, 40 * H
    y = np.clip((m.X[:, 1] - y0) / L, 0, 1)
    sim.u[:, 1] = eps0 * L * (y / 2 - np.sin(2 * np.pi * y) / (4 * np.pi))   # g, with g' = eps0 sin^2(pi y)
    sim.v[:, 1] = -c * eps0 * np.sin(np.pi * y) ** 2
    sim._prepare()
    e0 = sim.energies()
    sim.run(0.6 * NY * H / c, every=20)
    return sim, e0, gl


def test_tensile_wave_grows_cracks_and_balances_energy():
    """A tensile pulse above the Griffith threshold of the vertical bonds: they crack where the
    pulse exceeds the threshold (rate-limited growth, Eq. 2 subcycled) and the element softens
    into a crack band that severs; the bonds at right angles to the pull (|theta| < 5 deg, no
    normal strain) stay intact; the released energy is counted and the balance closes (the
    release is the discrete one consistent with the central-difference work)."""
    sim, e0, gl = tensile_pulse(1.3)
    beta0 = damage.isotropic(0.05).bins(36)[1]
    grown = gl.beta - beta0
    vertical = np.abs(np.abs(gl.theta) - np.pi / 2) < np.pi / 12
    horizontal = np.abs(gl.theta) < np.radians(5)
    assert grown[:, vertical].max() > 0.4                      # severed (alpha - beta0 = 0.45)
    assert np.abs(grown[:, horizontal]).max() < 1e-12
    rows = sim.mesh.centroids()[grown.max(axis=1) > 1e-9, 1] / H
    assert rows.min() > 10 and rows.max() < 50                 # inside the pulse's initial extent
    e = sim.energies()
    assert e["fracture"] > 0.1 * e0["balance"]
    assert abs(e["balance"] - e0["balance"]) < 1e-3 * e0["balance"]


def test_sub_threshold_pulse_leaves_bonds_intact():
    sim, e0, gl = tensile_pulse(0.9)
    assert np.array_equal(gl.beta, np.tile(damage.isotropic(0.05).bins(36)[1], (sim.n_el, 1)))
    assert sim.energies()["fracture"] == 0.0
