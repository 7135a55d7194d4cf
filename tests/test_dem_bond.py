"""DEM cement bonds: stiffness as constitutive/ says, objectivity, time-step stability."""
import math

import numpy as np
import pytest

from constitutive.bond import pair_stiffnesses
from dem_validation import kernels as K
from dem_validation.dem import DEM
from dem_validation.errors import TimeStepError, UnstableRunError
from dem_validation.materials import Material

MAT = Material()


def bonded_pair(R1=1.0e-3, R2=0.85e-3, gap=0.3e-3, theta=0.7, beta=0.1, material=MAT):
    d = R1 + R2 + gap
    pos = np.array([[0.0, d * math.cos(theta)], [0.0, d * math.sin(theta)]])
    dem = DEM(pos, np.array([R1, R2]), material)
    dem.add_bonds([0], [1], beta=beta)
    dem.prm[K.P_DT] = 1e-9
    return dem, d, np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])


def forces(dem):
    """One evaluation of the bond stage (no time integration)."""
    dem.frc[:] = 0.0
    dem.trq[:] = 0.0
    K.bond_forces(dem.pos, dem.vel, dem.rot, dem.omg, dem.frc, dem.trq, dem.bidx, dem.bflt, dem.prm, dem.ctr)
    return dem.frc.copy(), dem.trq.copy()


@pytest.mark.parametrize("stiffness", ["exact", "linear"])
@pytest.mark.parametrize("R2,gap", [(0.85e-3, 0.3e-3), (1.0e-3, 0.2e-3), (1.1e-3, 0.01e-3)])
def test_measured_stiffnesses_equal_constitutive(R2, gap, stiffness):
    """Normal, shear and bending stiffness measured on a bonded pair are constitutive's
    pair_stiffnesses at the crack ("exact", the default) or the intact ones times
    (alpha - beta) / alpha ("linear"); the last case is below delta_min: the stiffness uses the floor."""
    R1, beta = 1.0e-3, 0.1
    mat = Material(stiffness=stiffness)
    dem, d, n, t = bonded_pair(R1, R2, gap, beta=beta, material=mat)
    rmin = min(R1, R2)
    d_eff = max(d, R1 + R2 + 2 * MAT.delta_min * rmin)
    if stiffness == "exact":
        kn, ks, kb = pair_stiffnesses(MAT.alpha, beta, R1, R2, d_eff, MAT.E_b, MAT.nu_b)
    else:
        kn, ks, kb = (k * (MAT.alpha - beta) / MAT.alpha
                      for k in pair_stiffnesses(MAT.alpha, 0.0, R1, R2, d_eff, MAT.E_b, MAT.nu_b))
    u = 1e-9
    # normal: stretch the pair along n
    dem.pos[:, 1] += u * n
    f, _ = forces(dem)
    assert f[:, 0] @ n == pytest.approx(kn * u, rel=1e-6)
    np.testing.assert_allclose(f[:, 0], -f[:, 1], rtol=0, atol=1e-12 * kn * u)
    dem.pos[:, 1] -= u * n
    # shear: move j along t during one step of dt (u_s accumulates from the velocity)
    dem.vel[:, 1] = u / dem.dt * t
    f, tq = forces(dem)
    dem.vel[:] = 0.0
    assert f[:, 0] @ t == pytest.approx(ks * u, rel=1e-9)
    # the shear force acts at the midpoint: torque d/2 F_s on both disks
    assert tq[0] == pytest.approx(0.5 * d * ks * u, rel=1e-9)
    assert tq[1] == pytest.approx(0.5 * d * ks * u, rel=1e-9)
    dem.bflt[K.B_US] = 0.0
    # bending: relative rotation
    dem.rot[1] += 1e-6
    f, tq = forces(dem)
    assert tq[0] == pytest.approx(kb * 1e-6, rel=1e-12)
    assert tq[1] == pytest.approx(-kb * 1e-6, rel=1e-12)
    assert np.abs(f).max() == 0.0


def test_rigid_motion_gives_no_bond_force():
    """A finite rigid rotation plus translation of a bonded triangle, and a rigid velocity
    field (translation + spin), leave bond forces and moments at zero."""
    R = np.array([1.0e-3, 0.9e-3, 1.1e-3])
    pos = np.array([[0.0, 2.2e-3, 1.0e-3], [0.0, 0.1e-3, 2.0e-3]])
    dem = DEM(pos, R, MAT)
    dem.add_bonds([0, 1, 0], [1, 2, 2], beta=0.05)
    dem.prm[K.P_DT] = 1e-8
    c = pos.mean(axis=1, keepdims=True)
    phi = 0.8
    Q = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    dem.pos[:] = Q @ (pos - c) + c + np.array([[3e-3], [-1e-3]])
    dem.rot[:] += phi
    f, tq = forces(dem)
    scale = dem.bflt[K.B_KN].max() * 1e-3   # force of a 1 micron stretch... over 1 mm
    assert np.abs(f).max() < 1e-9 * scale and np.abs(tq).max() < 1e-9 * scale * 1e-3
    # rigid velocity field: v = V + w x (x - c), every disk spinning at w
    w, V = 50.0, np.array([0.3, -0.2])
    rel = dem.pos - dem.pos.mean(axis=1, keepdims=True)
    dem.vel[:] = V[:, None] + w * np.stack([-rel[1], rel[0]])
    dem.omg[:] = w
    forces(dem)
    us = dem.bflt[K.B_US]
    assert np.abs(us).max() < 1e-12 * abs(w) * dem.dt * 2e-3


def pair_dt_exact(dem):
    """2/sqrt(lambda_max) of the pair's exact 6x6 mass-scaled stiffness matrix."""
    i, j = 0, 1
    dx, dy, d = dem.pair_vectors(0, 1)
    n = np.array([dx, dy]) / d
    t = np.array([-n[1], n[0]])
    kn, ks, kb = dem.bflt[K.B_KN, 0], dem.bflt[K.B_KS, 0], dem.bflt[K.B_KB, 0]
    a = np.r_[-n, 0, n, 0]
    b = np.r_[-t, -d / 2, t, -d / 2]
    c = np.r_[0, 0, -1, 0, 0, 1]
    Km = kn * np.outer(a, a) + ks * np.outer(b, b) + kb * np.outer(c, c)
    minv = np.r_[dem.minv[i], dem.minv[i], dem.iinv[i], dem.minv[j], dem.minv[j], dem.iinv[j]]
    s = np.sqrt(minv)
    lam = np.linalg.eigvalsh(s[:, None] * Km * s[None, :]).max()
    return 2.0 / math.sqrt(lam)


def total_energy_history(dem, n_steps, every=50):
    """Leapfrog's conserved energy every `every` steps: PE(x_m) + 1/2 v_(m-1/2) . M v_(m+1/2)
    (exactly conserved by central differences for a linear system; Hairer et al. 2006)."""
    out = []
    for _ in range(n_steps // every):
        dem.run(every - 1)               # now x_m and v_(m-1/2)
        v0, w0 = dem.vel.copy(), dem.omg.copy()
        pe = dem.potential_energy()
        dem.run(1)                       # v_(m+1/2)
        ke = 0.5 * (np.sum(dem.mass * (v0 * dem.vel).sum(axis=0)) + np.sum(w0 * dem.omg / dem.iinv))
        out.append(pe + ke)
    return np.array(out)


def test_time_step_bound_is_safe_and_larger_is_refused():
    dem, *_ = bonded_pair()
    crit = dem.critical_time_step()
    exact = pair_dt_exact(dem)
    # the Gershgorin bound never exceeds the exact critical step
    assert crit <= exact and crit > 0.3 * exact
    with pytest.raises(TimeStepError, match="exceeds the stability bound"):
        dem.set_time_step(1.01 * crit)
    for factor, stable in ((0.95, True), (1.05, False)):
        dem, *_ = bonded_pair()
        dem.vel[:, 1] = [1e-3, 2e-3]
        dem.omg[:] = [3.0, -1.0]
        dem.set_griffith(False)                   # elastic: the bond must not break
        dem.prm[K.P_DT] = factor * exact          # bypass the check on purpose
        e0 = dem.kinetic_energy()
        if stable:
            e = total_energy_history(dem, 4000, every=100)
            assert e.max() < 3 * e0
        else:
            try:
                e = total_energy_history(dem, 4000, every=100)
                assert e.max() > 1e6 * e0
            except UnstableRunError as exc:      # grew to overflow: stopped cleanly
                assert "non-finite" in str(exc)


def test_set_time_step_default_runs_stably():
    dem, *_ = bonded_pair()
    dt = dem.set_time_step()
    assert dt < 0.8 * pair_dt_exact(dem)        # below the exact stability limit, with the 0.8 safety
    dem.set_griffith(False)
    dem.vel[:, 1] = [1e-3, 2e-3]
    dem.omg[:] = [3.0, -1.0]
    e = total_energy_history(dem, 20000, every=500)
    # central differences conserve their modified energy: drift ~1e-7 measured (bound 1e-5)
    assert np.ptp(e) < 1e-5 * e.mean()
