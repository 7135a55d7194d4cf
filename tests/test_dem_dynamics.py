"""DEM dynamics: energy conservation, wave speed of a bonded chain, Griffith cracking."""
import math

import numpy as np
import pytest
from scipy import integrate

from constitutive.bond import pair_stiffnesses
from constitutive.griffith import bond_griffith_ratio
from continuum.picking import measure_wave_speed
from dem_validation import kernels as K
from dem_validation.dem import DEM
from dem_validation.materials import Material
from dem_validation.sample import SampleSettings, build_sample

MAT = Material()


def conserved_energy(dem):
    """Central differences' conserved energy PE(x_m) + 1/2 v_(m-1/2) . M v_(m+1/2)."""
    v0, w0 = dem.vel.copy(), dem.omg.copy()
    pe = dem.potential_energy()
    dem.run(1)
    return pe + 0.5 * (np.sum(dem.mass * (v0 * dem.vel).sum(axis=0)) + np.sum(w0 * dem.omg / dem.iinv))


def test_undamped_bonded_sample_conserves_energy():
    """A bonded 120-disk sample, random small velocities, no gravity/damping/wall: the
    energy stays within 1e-5 of its initial value over 4000 steps at the default dt."""
    smp = build_sample(SampleSettings(n=120, width_diameters=10.0, seed=7))
    dem = smp.to_dem(MAT, beta=0.1)
    dem.set_gravity(0.0)
    dem.set_damping(0.0)
    dem.set_wall(False)
    rng = np.random.default_rng(0)
    dem.vel[:] = 1e-3 * rng.standard_normal(dem.vel.shape)
    dem.omg[:] = 1.0 * rng.standard_normal(dem.n)
    dem.set_time_step()
    e = [conserved_energy(dem)]
    for _ in range(8):
        dem.run(499)
        e.append(conserved_energy(dem))
    e = np.array(e)
    assert np.all(dem.intact)
    assert np.abs(e - e[0]).max() < 1e-5 * e[0]


def chain(n, R=1.0e-3, delta=0.2, beta=0.05):
    y = np.arange(n) * 2.0 * R * (1.0 + delta)
    dem = DEM(np.stack([np.zeros(n), y]), np.full(n, R), MAT)
    dem.add_bonds(np.arange(n - 1), np.arange(1, n), beta=beta)
    return dem


def test_bonded_chain_carries_p_wave_at_analytic_speed():
    """A chain of disks of mass m at spacing d joined by normal springs k_n: the long-wave
    equation m u_tt = k_n d^2 u_yy gives c = d sqrt(k_n / m) (Brillouin 1946, ch. 1).
    The bottom disk moves for 20 transit times; arrivals picked at half the first peak."""
    n = 240
    dem = chain(n)
    d = dem.bflt[K.B_D0, 0]
    kn = dem.bflt[K.B_KN, 0]
    c = d * math.sqrt(kn / dem.mass[0])
    dt = dem.set_time_step()
    t0 = 20 * d / c
    dem.drive(np.arange(n) == 0, (0.0, -1e-3), t0)
    slab = np.arange(n) - 1                      # one slab per disk, the driven one excluded
    steps = int((t0 + 0.9 * n * d / c) / dt)
    dem.record(slab, n - 1, steps, every=1, component=1)
    dem.run(steps)
    t, sig = dem.recorded()
    res = measure_wave_speed(t, sig, dem.pos[1, 1:], fraction=0.5, interior=(0.1, 0.7))
    # the dispersive chain's step front: its half-height point travels at c (within 1 %)
    assert res["speed"] == pytest.approx(c, rel=0.01)


def pulled_pair(beta0=0.1, R=1.0e-3, delta=0.2, dbeta_max=1e-3):
    mat = Material(dbeta_max=dbeta_max)
    d = 2 * R * (1 + delta)
    dem = DEM(np.array([[0.0, 0.0], [0.0, d]]), np.array([R, R]), mat)
    dem.add_bonds([0], [1], beta=beta0)
    return dem, mat, d


def test_bond_under_growing_stretch_cracks_by_eq2_and_severs():
    """Both disks driven apart at constant speed: the crack first grows in the step in which
    Eq. 2's ratio f reaches 1, then runs to severance; the bond then carries nothing."""
    dem, mat, d = pulled_pair()
    kn = dem.bflt[K.B_KN, 0]
    ks = dem.bflt[K.B_KS, 0]
    R = 1.0e-3
    # stretch at which f = 1 (pure tension, beta0 = 0.1)
    u_star = 1.0 / (kn * math.sqrt(dem.bflt[K.B_GN, 0]))
    assert bond_griffith_ratio(u_star, 0.0, kn, ks, mat.alpha, 0.1, R, mat.E_b, mat.nu_b, mat.T) == pytest.approx(1.0)
    v = 0.05                                             # both disks pulled apart: u_n = 2 v t
    dt = 1e-8
    dem.prm[K.P_DT] = dt
    first = None
    for step in range(200000):
        dem.pos[1, 0] -= v * dt
        dem.pos[1, 1] += v * dt
        dem.frc[:] = 0.0
        dem.trq[:] = 0.0
        K.bond_forces(dem.pos, dem.vel, dem.rot, dem.omg, dem.frc, dem.trq, dem.bidx, dem.bflt, dem.prm, dem.ctr)
        un = dem.pos[1, 1] - dem.pos[1, 0] - d
        if first is None and dem.beta[0] > 0.1:
            first = un
        if dem.beta[0] >= mat.alpha:
            break
    assert first is not None
    # growth starts within one step's stretch increment after f reaches 1
    assert u_star <= first <= u_star + 2 * v * dt + 1e-18
    assert dem.beta[0] == mat.alpha and not dem.intact[0]
    assert dem.ctr[K.C_SEVERED] == 1
    np.testing.assert_array_equal(dem.frc, 0.0)


def test_crack_at_fixed_stretch_severs_at_the_rate_laws_pace():
    """At a fixed stretch just above f = 1 the crack grows unstably (f stays above 1 as beta
    grows): the time to severance is int R dbeta / (v_max (1 - 1/f(beta))) with f from constitutive's code."""
    beta0 = 0.1
    dem, mat, d = pulled_pair(beta0=beta0, dbeta_max=2e-4)
    R = 1.0e-3
    kn = dem.bflt[K.B_KN, 0]
    u = 1.05 / (kn * math.sqrt(dem.bflt[K.B_GN, 0]))     # f(beta0) = 1.05^2
    dem.pos[1, 1] += u
    dem.set_griffith(True)
    dem.prm[K.P_DT] = 2e-8
    t = 0.0
    while dem.beta[0] < mat.alpha and t < 1.0:
        K.bond_forces(dem.pos, dem.vel, dem.rot, dem.omg, dem.frc, dem.trq, dem.bidx, dem.bflt, dem.prm, dem.ctr)
        t += dem.prm[K.P_DT]

    def f_of(beta):
        kn_b, ks_b, _ = pair_stiffnesses(mat.alpha, beta, R, R, d, mat.E_b, mat.nu_b)
        return bond_griffith_ratio(u, 0.0, kn_b, ks_b, mat.alpha, beta, R, mat.E_b, mat.nu_b, mat.T)

    betas = np.linspace(beta0, mat.alpha - 1e-12, 4001)
    fs = np.array([f_of(b) for b in betas])
    assert np.all(fs > 1.0)                              # unstable all the way
    t_exact = integrate.simpson(R / (mat.v_max * (1.0 - 1.0 / fs)), x=betas)
    # forward Euler sub-steps of 2e-4 in beta, one time step (0.4 %) of resolution; 0.2 % measured
    assert t == pytest.approx(t_exact, rel=0.01)
