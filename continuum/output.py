"""Run output: VTK .vtu per output time (meshio) and a .pvd collection (written here, rewritten
after every file so a crashed run keeps a readable series), history.csv, summary.json, and
optional PNG snapshots rendered with pyvista off screen."""
import csv
import json
import os
from pathlib import Path

import numpy as np


def cell_fields(sim):
    """Cell data: Cauchy stress components, pressure, in-plane von Mises, damage, damage
    direction and the effective moduli (C11, C22, C33, C12, C13, C23 of [S] = C [E, 2E12])."""
    s = sim.cauchy_stress()
    s11, s22, s12 = s[:, 0], s[:, 1], s[:, 2]
    dmg, ddir, moduli = sim.material.fields(sim.n_el)
    return {
        "stress_xx": s11, "stress_yy": s22, "stress_xy": s12,
        "pressure": -0.5 * (s11 + s22),
        # in-plane von Mises with s_zz = 0 (the 2D bond law has no out-of-plane stress)
        "von_mises": np.sqrt(np.maximum(s11 ** 2 - s11 * s22 + s22 ** 2 + 3 * s12 ** 2, 0.0)),
        "damage": np.asarray(dmg, dtype=np.float64),
        "damage_direction_deg": np.degrees(np.asarray(ddir, dtype=np.float64)),
        "moduli": np.asarray(moduli, dtype=np.float64),
    }


def point_fields(sim):
    z = np.zeros((sim.n_nodes, 1))
    return {"velocity": np.hstack([sim.velocity_now(), z]), "displacement": np.hstack([sim.u, z])}


def write_pvd(path, entries):
    """ParaView collection: entries = [(time, relative file name)]."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    for t, f in entries:
        lines.append(f'    <DataSet timestep="{t:.9e}" group="" part="0" file="{f}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    tmp = Path(str(path) + ".tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, path)


class Output:
    def __init__(self, out_dir, sim, name="run", vtu=True, png=False, png_field="von_mises", probe_cols=()):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.sim, self.name, self.vtu, self.png, self.png_field = sim, name, vtu, png, png_field
        self.entries = []
        self.png_error = None
        self.pngs = []
        # files of an earlier run of this case in the same folder would mix into the series
        for sub, ext in (("vtu", "vtu"), ("png", "png")):
            for f in (self.dir / sub).glob(f"{name}_*.{ext}") if (self.dir / sub).is_dir() else ():
                f.unlink()
        if vtu:
            (self.dir / "vtu").mkdir(exist_ok=True)
        self._hist = open(self.dir / "history.csv", "w", newline="")
        self._csv = csv.writer(self._hist)
        self.columns = ["time", "kinetic", "internal", "fracture", "viscous", "absorbed", "contact",
                        "external", "balance", "contact_stress", "dt"] + list(probe_cols)
        self._csv.writerow(self.columns)

    def history(self, row):
        self._csv.writerow([f"{x:.10e}" if isinstance(x, float) else x for x in row])
        self._hist.flush()

    def snapshot(self):
        """One .vtu (and PNG if asked) at the current time; the .pvd is rewritten."""
        import meshio
        sim = self.sim
        k = len(self.entries)
        rel = f"vtu/{self.name}_{k:05d}.vtu"
        pts = np.hstack([sim.mesh.X, np.zeros((sim.n_nodes, 1))])
        cells = cell_fields(sim)
        mesh = meshio.Mesh(pts, [("triangle", sim.mesh.tri.astype(np.int64))], point_data=point_fields(sim),
                           cell_data={k_: [v] for k_, v in cells.items()})
        if self.vtu:
            meshio.write(self.dir / rel, mesh, binary=True)
            self.entries.append((sim.t, rel))
            write_pvd(self.dir / f"{self.name}.pvd", self.entries)
        if self.png and self.png_error is None:
            self._render(mesh, cells, k)

    def _render(self, mesh, cells, k):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        try:
            import pyvista as pv
            grid = pv.from_meshio(mesh)
            field = self.png_field
            if field not in grid.cell_data and field not in grid.point_data:
                raise ValueError(f"png_field {field!r} is not an output field")
            p = pv.Plotter(off_screen=True, window_size=(900, 700))
            p.add_mesh(grid, scalars=field, cmap="viridis", show_edges=False)
            p.add_text(f"{field}  t = {self.sim.t:.4g} s", font_size=10)
            p.view_xy()
            f = self.dir / "png" / f"{self.name}_{k:05d}.png"
            f.parent.mkdir(exist_ok=True)
            p.screenshot(str(f))
            p.close()
            self.pngs.append(str(f))
        except Exception as exc:  # rendering depends on the OS (EGL / OSMesa)
            self.png_error = (f"PNG rendering failed ({type(exc).__name__}: {exc}); pyvista needs EGL or OSMesa "
                              "from the OS (VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow); continuing without PNGs")
            print(self.png_error)

    def close(self):
        self._hist.close()

    def summary(self, data):
        tmp = self.dir / "summary.json.tmp"
        tmp.write_text(json.dumps(data, indent=2, default=_jsonable))
        os.replace(tmp, self.dir / "summary.json")


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    return str(x)
