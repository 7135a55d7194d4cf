"""Contacts and neighbour search: cell lists equal brute force, Coulomb friction, a severed
bond hands the pair over to contact."""
import numpy as np
import pytest

from dem_validation import kernels as K
from dem_validation.dem import DEM
from dem_validation.materials import Material

MAT = Material()


def test_cell_list_pairs_equal_brute_force_periodic():
    rng = np.random.default_rng(2)
    n, W = 400, 0.04
    pos = np.stack([rng.uniform(0, W, n), rng.uniform(0, 0.03, n)])
    rad = rng.uniform(0.8e-3, 1.2e-3, n)
    dem = DEM(pos, rad, MAT, width=W)
    dem.refresh_neighbours()
    got = {(i, int(j)) for i in range(n) for j in dem.nl_j[dem.nl_ptr[i]:dem.nl_ptr[i + 1]]}
    i, j = np.triu_indices(n, 1)
    dx = pos[0, j] - pos[0, i]
    dx -= W * np.floor(dx / W + 0.5)
    d = np.hypot(dx, pos[1, j] - pos[1, i])
    want = {(int(a), int(b)) for a, b, dd in zip(i, j, d) if dd < rad[a] + rad[b] + dem.prm[K.P_SKIN]}
    assert got == want and len(want) > n


def contact_pair(overlap=1e-6):
    R = 1.0e-3
    dem = DEM(np.array([[0.0, 2 * R - overlap], [0.0, 0.0]]), np.array([R, R]), MAT)
    dem.prm[K.P_DT] = 1e-8
    dem.refresh_neighbours()
    return dem


def contact_step(dem):
    dem.frc[:] = 0.0
    dem.trq[:] = 0.0
    K.contact_forces(dem.pos, dem.vel, dem.omg, dem.rad, dem.frc, dem.trq, dem.bflt, dem.nl_ptr, dem.nl_j, dem.nl_b,
                     dem.nl_ut, dem.prm[K.P_KCN], dem.prm[K.P_KCT], dem.prm[K.P_MU], dem.prm[K.P_DT], 0.0)
    return dem.frc.copy()


def test_contact_normal_spring_and_coulomb_limit():
    ov = 1e-6
    dem = contact_pair(ov)
    kcn, kct, mu = dem.prm[K.P_KCN], dem.prm[K.P_KCT], dem.prm[K.P_MU]
    f = contact_step(dem)
    assert f[0, 0] == pytest.approx(-kcn * ov) and f[0, 1] == pytest.approx(kcn * ov)
    # tangential slip of disk 1 (+y) in steps: elastic kct*u up to mu*Fn, then sliding
    dem.vel[1, 1] = 1e-9 / dem.dt                   # 1e-9 m of slip per step
    hist = [contact_step(dem)[1, 0] for _ in range(2000)]
    hist = np.array(hist)
    assert hist[0] == pytest.approx(kct * 1e-9)     # disk 0 dragged along +y
    # a neighbour rebuild keeps the contact's tangential spring
    ut = dem.nl_ut[:dem.nl_ptr[-1]].copy()
    dem.invalidate_neighbours()
    dem.refresh_neighbours()
    np.testing.assert_array_equal(dem.nl_ut[:dem.nl_ptr[-1]], ut)
    assert hist.max() == pytest.approx(mu * kcn * ov, rel=1e-12)
    assert np.all(hist <= mu * kcn * ov * (1 + 1e-12))
    # separating resets the history
    dem.vel[:] = 0.0
    dem.pos[0, 1] += 2 * ov
    assert np.abs(contact_step(dem)).max() == 0.0 and np.abs(dem.nl_ut).max() == 0.0


def test_friction_work_is_the_coulomb_force_times_the_slip():
    """A contact sheared at a fixed overlap: the friction work contact_forces returns, summed over
    the steps, is mu F_n times the slip, the shear displacement less the spring's stretch at the
    Coulomb limit, mu F_n / k_t; none while the spring is still elastic."""
    ov, du, steps = 1e-6, 1e-9, 2000
    dem = contact_pair(ov)
    kcn, kct, mu = dem.prm[K.P_KCN], dem.prm[K.P_KCT], dem.prm[K.P_MU]
    contact_step(dem)
    dem.vel[1, 1] = du / dem.dt
    args = (dem.pos, dem.vel, dem.omg, dem.rad, dem.frc, dem.trq, dem.bflt, dem.nl_ptr, dem.nl_j, dem.nl_b, dem.nl_ut,
            kcn, kct, mu, dem.dt, 0.0)
    work = [K.contact_forces(*args) for _ in range(steps)]
    fmax = mu * kcn * ov
    elastic = int(fmax / kct / du)                     # steps before the spring reaches the limit
    assert elastic > 10 and sum(work[:elastic]) == 0.0
    assert sum(work) == pytest.approx(fmax * (steps * du - fmax / kct), rel=1e-9)


def test_severed_bond_leaves_the_pair_to_contact():
    ov = 1e-6
    dem = contact_pair(ov)
    dem.add_bonds([0], [1], beta=0.1)
    dem.refresh_neighbours()
    assert np.abs(contact_step(dem)).max() == 0.0   # intact bond: no contact force
    dem.bflt[K.B_BETA, 0] = dem.bflt[K.B_ALPHA, 0]  # severed
    f = contact_step(dem)
    assert f[0, 1] == pytest.approx(dem.prm[K.P_KCN] * ov)
