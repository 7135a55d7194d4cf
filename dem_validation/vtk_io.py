"""VTK output of DEM states through meshio (ParaView, pyvista read it back).

particles: vtkUnstructuredGrid of vertex cells with point data radius, velocity, rotation,
angular_velocity; bonds: line cells between disk centres with cell data beta, beta_over_alpha,
normal_force, shear_force, moment, intact.  Bonds across the periodic side are drawn from
each particle's image (the line has both ends at the minimum-image positions).
"""
import meshio
import numpy as np

from . import kernels as K


def _points3(pos):
    return np.column_stack([pos[0], pos[1], np.zeros(pos.shape[1])])


def write_particles_vtu(dem, path):
    pts = _points3(dem.pos)
    cells = [("vertex", np.arange(dem.n).reshape(-1, 1))]
    vel3 = np.column_stack([dem.vel[0], dem.vel[1], np.zeros(dem.n)])
    meshio.write(path, meshio.Mesh(pts, cells, point_data={
        "radius": dem.rad, "velocity": vel3, "rotation": dem.rot, "angular_velocity": dem.omg}))


def write_bonds_vtu(dem, path):
    i, j = dem.bidx
    dx, dy, _ = dem.pair_vectors(i, j)
    a = dem.pos[:, i]
    b = a + np.stack([dx, dy])
    pts = np.concatenate([_points3(a), _points3(b)])
    nb = dem.n_bonds
    lines = np.stack([np.arange(nb), nb + np.arange(nb)], axis=1)
    f = dem.bflt
    fn, fs, m = dem.bond_loads()
    cd = {"beta": f[K.B_BETA], "beta_over_alpha": f[K.B_BETA] / f[K.B_ALPHA], "normal_force": fn,
          "shear_force": fs, "moment": m, "intact": dem.intact.astype(np.float64)}
    meshio.write(path, meshio.Mesh(pts, [("line", lines)], cell_data={k: [v] for k, v in cd.items()}))


def write_state(dem, prefix):
    """prefix_particles.vtu and prefix_bonds.vtu; returns the two paths."""
    p, b = f"{prefix}_particles.vtu", f"{prefix}_bonds.vtu"
    write_particles_vtu(dem, p)
    write_bonds_vtu(dem, b)
    return p, b
