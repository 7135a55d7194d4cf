"""Run output: a VTK .vtu per output time and a .pvd collection (rewritten after every file so
an interrupted run keeps a readable series), history.csv, summary.json, and optional PNG
snapshots rendered with pyvista off screen.

Fields and units (SI, per unit out-of-plane thickness; docs/continuum.md section 3):
    point data   velocity (m/s), displacement (m): 3 components, z = 0
    cell data    stress_xx, stress_yy, stress_xy (Cauchy, Pa), pressure (Pa), von_mises (Pa),
                 damage (1: fabric-weighted mean beta/alpha), damage_direction_deg (degrees),
                 moduli (Pa): 6 components named C11, C22, C33, C12, C13, C23 of the Voigt
                 matrix [S11, S22, S12] = C [E11, E22, 2 E12]

A distributed run (continuum.parallel) writes one .vtu piece per rank and snapshot
(vtu/NAME_00000_r0001.vtu: that rank's elements and nodes, with their global numbers in the
arrays element_id and node_id; a shared node is in every piece that holds it) and a .pvtu that
references them (vtu/NAME_00000.pvtu); the .pvd lists the .pvtu files, and a reader (ParaView,
pyvista.read) sees one mesh.

The output folder keeps a manifest (`manifest.json`) of the files this writer produced; a new
run in the same folder deletes exactly the files the manifest lists (and only plain files at
the places this writer puts them), never files found by a pattern built from the case name.
"""
import csv
import json
import os
from pathlib import Path, PurePosixPath

import numpy as np

MODULI_COMPONENTS = ("C11", "C22", "C33", "C12", "C13", "C23")
# the energy columns of history.csv, in order (keys of Solver.energies)
HISTORY_ENERGIES = ("kinetic", "internal", "fracture", "viscous", "absorbed", "contact", "external", "balance",
                    "released", "surface", "residual")
MANIFEST = "manifest.json"
_SUBDIRS = {"vtu": (".vtu", ".pvtu"), "png": (".png",)}


def history_columns(probe_cols=()):
    return ["time", *HISTORY_ENERGIES, "contact_stress", "dt", *probe_cols]


def cell_fields(sim):
    """Cell data: Cauchy stress components, pressure, in-plane von Mises, damage, damage
    direction and the effective moduli (C11, C22, C33, C12, C13, C23 of [S] = C [E, 2E12])."""
    s = sim.cauchy_stress()
    s11, s22, s12 = s[:, 0], s[:, 1], s[:, 2]
    dmg, ddir, moduli = sim.material_fields()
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


def check_name(name):
    """The run name becomes part of file names: one plain path component, nothing else."""
    if (not isinstance(name, str) or not name or name in (".", "..") or name.startswith(".")
            or any(ch in name for ch in "/\\\0")):
        raise ValueError(f"output name {name!r}: expected a plain file name (no path separators, "
                         "not starting with '.')")
    return name


def _own_file(out_dir, rel):
    """The path of a manifest entry if it is a place this writer writes to (NAME.pvd at the top,
    vtu/X.vtu, png/X.png), else None; a hand-edited manifest cannot point anywhere else."""
    if not isinstance(rel, str):
        return None
    p = PurePosixPath(rel)
    parts = p.parts
    if any(q in ("", ".", "..") for q in parts) or p.is_absolute():
        return None
    ok = (len(parts) == 1 and p.suffix == ".pvd") or (len(parts) == 2 and p.suffix in _SUBDIRS.get(parts[0], ()))
    if not ok:
        return None
    path = Path(out_dir, *parts)
    return path if path.is_file() and not path.is_symlink() else None


def remove_previous(out_dir, keep=()):
    """Delete the files an earlier run of this writer listed in out_dir's manifest (except `keep`)."""
    man = Path(out_dir) / MANIFEST
    if not man.is_file():
        return []
    try:
        listed = json.loads(man.read_text()).get("files", [])
    except (ValueError, AttributeError, UnicodeDecodeError):
        listed = []
    removed = []
    for rel in listed if isinstance(listed, list) else []:
        path = None if rel in keep else _own_file(out_dir, rel)
        if path is not None:
            path.unlink()
            removed.append(rel)
    return removed


def triangle_grid(X, tri):
    """A pyvista UnstructuredGrid of the reference mesh (z = 0): linear triangles, or quadratic
    ones (VTK_QUADRATIC_TRIANGLE, the mesh's node order) for 6-node elements."""
    import pyvista as pv
    pts = np.hstack([X, np.zeros((X.shape[0], 1))])
    k = tri.shape[1]
    cells = np.hstack([np.full((tri.shape[0], 1), k, dtype=np.int64), tri.astype(np.int64)]).ravel()
    kind = pv.CellType.QUADRATIC_TRIANGLE if k == 6 else pv.CellType.TRIANGLE
    return pv.UnstructuredGrid(cells, np.full(tri.shape[0], kind, dtype=np.uint8), pts)


def fill_grid(grid, cells, points):
    """Put the fields on the grid; the moduli components get their names (ParaView shows them)."""
    for k, v in points.items():
        grid.point_data[k] = v
    for k, v in cells.items():
        grid.cell_data[k] = v
    arr = grid.GetCellData().GetArray("moduli")
    for i, n in enumerate(MODULI_COMPONENTS):
        arr.SetComponentName(i, n)
    return grid


def piece_grid(sim, node_ids, element_ids):
    """One rank's piece of a snapshot: its sub-mesh with the fields and the global numbers."""
    grid = fill_grid(triangle_grid(sim.mesh.X, sim.mesh.tri), cell_fields(sim), point_fields(sim))
    grid.point_data["node_id"] = np.asarray(node_ids, dtype=np.int64)
    grid.cell_data["element_id"] = np.asarray(element_ids, dtype=np.int64)
    return grid


def save_piece(grid, path):
    """Write a piece; OSError when the file is not there afterwards (VTK only logs a failure)."""
    path = Path(path)
    grid.save(str(path), binary=True)
    if not path.is_file() or path.stat().st_size == 0:
        raise OSError(f"cannot write the piece {str(path)!r}")


_VTK_TYPES = {"float64": "Float64", "float32": "Float32", "int64": "Int64", "int32": "Int32", "uint8": "UInt8"}


def _pdata(name, arr, component_names=()):
    arr = np.asarray(arr)
    comps = 1 if arr.ndim == 1 else arr.shape[1]
    names = "".join(f' ComponentName{i}="{n}"' for i, n in enumerate(component_names))
    return f'      <PDataArray type="{_VTK_TYPES[arr.dtype.name]}" Name="{name}" NumberOfComponents="{comps}"{names}/>'


def write_pvtu(path, pieces, grid):
    """The .pvtu of a distributed snapshot: the arrays of `grid` (one of the pieces, all have the
    same) and the piece files, relative to the .pvtu's folder."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="PUnstructuredGrid" version="0.1" byte_order="LittleEndian">',
             '  <PUnstructuredGrid GhostLevel="0">', "    <PPointData>"]
    lines += [_pdata(k, grid.point_data[k]) for k in grid.point_data.keys()]
    lines += ["    </PPointData>", "    <PCellData>"]
    lines += [_pdata(k, grid.cell_data[k], MODULI_COMPONENTS if k == "moduli" else ())
              for k in grid.cell_data.keys()]
    lines += ["    </PCellData>", "    <PPoints>", _pdata("Points", grid.points), "    </PPoints>"]
    lines += [f'    <Piece Source="{f}"/>' for f in pieces]
    lines += ["  </PUnstructuredGrid>", "</VTKFile>", ""]
    tmp = Path(str(path) + ".tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, path)


def write_json(path, data):
    """data as JSON in path, written to a temporary file first (a reader never sees half of it)."""
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_jsonable))
    os.replace(tmp, path)


class Output:
    def __init__(self, out_dir, sim, name="run", vtu=True, png=False, png_field="von_mises", probe_cols=(), keep=()):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.sim, self.name, self.vtu, self.png, self.png_field = sim, check_name(name), vtu, png, png_field
        self.entries = []
        self.png_error = None
        self.pngs = []
        self._grid = None
        # files of an earlier run in the same folder would mix into the series: remove exactly those
        remove_previous(self.dir, keep)
        self.written = list(keep)
        self._manifest()
        if vtu:
            (self.dir / "vtu").mkdir(exist_ok=True)
        self._hist = open(self.dir / "history.csv", "w", newline="")
        self._csv = csv.writer(self._hist)
        self.columns = history_columns(probe_cols)
        self._csv.writerow(self.columns)

    def _manifest(self, rel=None):
        if rel is not None and rel not in self.written:
            self.written.append(rel)
        tmp = self.dir / (MANIFEST + ".tmp")
        tmp.write_text(json.dumps({"writer": "continuum.output", "files": self.written}, indent=1))
        os.replace(tmp, self.dir / MANIFEST)

    def history(self, row):
        self._csv.writerow([f"{x:.10e}" if isinstance(x, float) else x for x in row])
        self._hist.flush()

    def snapshot(self):
        """One .vtu (and PNG if asked) at the current time; the .pvd is rewritten."""
        sim = self.sim
        k = len(self.entries)
        if getattr(sim, "ranks", 1) > 1:
            return self._pieces(k)
        rel = f"vtu/{self.name}_{k:05d}.vtu"
        if not self.vtu and not (self.png and self.png_error is None):
            return                                   # nothing to write: the fields are not computed
        if self._grid is None:
            self._grid = triangle_grid(sim.mesh.X, sim.mesh.tri)
        cells = cell_fields(sim)
        grid = fill_grid(self._grid, cells, point_fields(sim))
        if self.vtu:
            self._manifest(rel)                      # listed before it exists: an interrupted write is cleaned too
            grid.save(str(self.dir / rel), binary=True)
            self.entries.append((sim.t, rel))
            self._manifest(f"{self.name}.pvd")
            write_pvd(self.dir / f"{self.name}.pvd", self.entries)
        if self.png and self.png_error is None:
            self._render(grid, k)

    def _pieces(self, k):
        """A distributed snapshot: every rank writes its piece, this one the .pvtu and the .pvd;
        the PNG is rendered from the .pvtu read back as one mesh."""
        sim = self.sim
        if not self.vtu:
            if self.png and self.png_error is None:
                self.png_error = "PNG snapshots of a distributed run are rendered from its .pvtu files: set [output] vtu = true"
                print(self.png_error)
            return
        rel = f"vtu/{self.name}_{k:05d}.pvtu"
        names = [f"vtu/{self.name}_{k:05d}_r{r:04d}.vtu" for r in range(sim.ranks)]
        for f in names + [rel]:
            self._manifest(f)
        grid = sim.write_pieces(self.dir, names)
        write_pvtu(self.dir / rel, [PurePosixPath(f).name for f in names], grid)
        self.entries.append((sim.t, rel))
        self._manifest(f"{self.name}.pvd")
        write_pvd(self.dir / f"{self.name}.pvd", self.entries)
        if self.png and self.png_error is None:
            import pyvista as pv
            self._render(pv.read(str(self.dir / rel)), k)

    def _render(self, grid, k):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
        try:
            import pyvista as pv
            field = self.png_field
            if field not in grid.cell_data and field not in grid.point_data:
                raise ValueError(f"png_field {field!r} is not an output field")
            p = pv.Plotter(off_screen=True, window_size=(900, 700))
            p.add_mesh(grid.copy(), scalars=field, cmap="viridis", show_edges=False)
            p.add_text(f"{field}  t = {self.sim.t:.4g} s", font_size=10)
            p.view_xy()
            rel = f"png/{self.name}_{k:05d}.png"
            f = self.dir / rel
            f.parent.mkdir(exist_ok=True)
            self._manifest(rel)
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
        write_json(self.dir / "summary.json", data)


    def resume(self, entries, png_error, history_rows):
        """Continue a series from a checkpoint (continuum.restart): its .pvd entries, the PNG
        state and the history rows (CSV text after the header) written before it."""
        self.entries, self.png_error = [tuple(e) for e in entries], png_error
        self.pngs = [str(self.dir / rel) for rel in self.written if rel.startswith("png/")]
        self._hist.write(history_rows)
        self._hist.flush()
        if self.vtu:
            write_pvd(self.dir / f"{self.name}.pvd", self.entries)


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    return str(x)
