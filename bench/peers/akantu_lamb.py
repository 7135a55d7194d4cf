#!/usr/bin/env python3
"""Akantu peer of the Lamb verification case (cases/lamb_line_load): the same problem, run by
Akantu 5.0.7 in the peer venv that ../shared/peers/akantu_explicit.sh installs
(${XDG_CACHE_HOME:-$HOME/.cache}/peers/akantu-venv).

    akantu-venv/bin/python akantu_lamb.py CASE_TOML --nx NX --ny NY --order 1|2 --repeats R [--warmup 0|1] --out FILE.npz

Everything but the mesh size is read from CASE_TOML (tomllib): the rectangle, the material
(plane strain, linear elastic), the point force (its node, vector and time table, linear
between the table's points as in the case format), the probes, t_end and history_every.
Mesh: the case's grid of NX x NY squares cut along the lower-left/upper-right diagonal (the
case's own triangulation), as _triangle_3 (order 1) or _triangle_6 (order 2: a node at every
edge's midpoint), written as a gmsh 2.2 ASCII file by numpy.  Akantu's explicit central
difference with its lumped mass (initFull(_analysis_method=_explicit_lumped_mass)), time step
0.8 * getStableTimeStep(), free boundaries (the case's window is free of reflections without
its dashpots).  The force F(t_{n+1}) is set on the node's external force before each
solveStep(); the probes' velocities are kept every history_every.  The first run is a
warm-up (unless --warmup 0), then R timed runs; each run builds a fresh model, only its loop of solveStep() calls
(with the force update and the probe reads) is timed.  Writes FILE.npz: t (s), v (probes, 2,
times; m/s), x_probe / x_load (the nodes' coordinates), wall_s (the R loop times), dt, steps,
elements, nodes; prints one line.
"""
import argparse
import os
import sys
import tempfile
import time
import tomllib

import numpy as np


def grid(x0, x1, y0, y1, nx, ny):
    """Nodes and counter-clockwise triangles of nx x ny rectangles, each cut along its
    lower-left/upper-right diagonal into (ll, lr, ur) and (ll, ur, ul)."""
    ix, iy = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="xy")
    X = np.column_stack([x0 + (x1 - x0) * ix.ravel() / nx, y0 + (y1 - y0) * iy.ravel() / ny])
    nid = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b = nid[:-1, :-1].ravel(), nid[:-1, 1:].ravel()
    c, d = nid[1:, 1:].ravel(), nid[1:, :-1].ravel()
    return X, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def quadratic(X, tri):
    """6-node triangles: corners, then the midpoints of edges (0,1), (1,2), (2,0) (gmsh order)."""
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key, inv = np.unique(np.sort(edges, axis=1), axis=0, return_inverse=True)
    mid = X.shape[0] + inv.ravel().reshape(3, -1).T
    return np.vstack([X, 0.5 * (X[key[:, 0]] + X[key[:, 1]])]), np.column_stack([tri, mid])


def write_msh(path, X, cells):
    """gmsh 2.2 ASCII: type 2 (3-node) or 9 (6-node triangle), one physical group."""
    kind = {3: 2, 6: 9}[cells.shape[1]]
    n = len(cells)
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 \"body\"\n$EndPhysicalNames\n")
        f.write(f"$Nodes\n{len(X)}\n")
        np.savetxt(f, np.column_stack([np.arange(1, len(X) + 1), X, np.zeros(len(X))]), fmt="%d %.17g %.17g %.17g")
        f.write(f"$EndNodes\n$Elements\n{n}\n")
        el = np.column_stack([np.arange(1, n + 1), np.full(n, kind), np.full(n, 2), np.ones(n, int),
                              np.ones(n, int), cells + 1])
        np.savetxt(f, el, fmt="%d")
        f.write("$EndElements\n")


def table_value(tt, vv, t):
    """The case format's time table: linear between points, first / last value outside."""
    return float(np.interp(t, tt, vv))


def one_run(aka, msh, element, load_node, force, table, probe_nodes, t_end, every):
    mesh = aka.Mesh(2)
    mesh.read(msh)
    model = aka.SolidMechanicsModel(mesh)
    model.initFull(_analysis_method=aka._explicit_lumped_mass)
    dt = 0.8 * model.getStableTimeStep()
    model.setTimeStep(dt)
    model.assembleMassLumped()
    if not np.all(model.getMass()[:, 0] > 0):
        sys.exit(f"akantu's lumped mass of {element} has non-positive entries")
    fext, vel = model.getExternalForce(), model.getVelocity()
    steps = int(np.ceil(t_end / dt * (1 - 1e-12)))
    stride = max(1, int(round(every / dt)))
    ts, vs = [0.0], [vel[probe_nodes].copy()]
    tt, vv = table
    t0 = time.perf_counter()
    for n in range(1, steps + 1):
        fext[load_node] = force * table_value(tt, vv, n * dt)
        model.solveStep()
        if n % stride == 0 or n == steps:
            ts.append(n * dt)
            vs.append(vel[probe_nodes].copy())
    wall = time.perf_counter() - t0
    if not np.all(np.isfinite(vs[-1])):
        sys.exit(f"akantu run went unstable ({element}, dt = {dt:.4g} s)")
    return wall, dt, steps, np.array(ts), np.transpose(np.array(vs), (1, 2, 0))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case_toml")
    ap.add_argument("--nx", type=int, required=True)
    ap.add_argument("--ny", type=int, required=True)
    ap.add_argument("--order", type=int, choices=(1, 2), default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--warmup", type=int, choices=(0, 1), default=1, help="one untimed run first (default 1)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.nx < 1 or a.ny < 1 or a.repeats < 1:
        sys.exit("--nx, --ny and --repeats must be >= 1")
    with open(a.case_toml, "rb") as f:
        c = tomllib.load(f)
    m, mat, sol = c["mesh"], c["material"], c["solver"]
    load = next(b for b in c["bc"] if b["type"] == "point_force")
    fn = load["function"]
    probes = np.array(c["output"]["probes"], dtype=np.float64)
    every = c["output"].get("history_every", sol["t_end"] / 100)

    import akantu as aka

    X, tri = grid(m.get("x_min", 0.0), m["x_max"], m.get("y_min", 0.0), m["y_max"], a.nx, a.ny)
    if a.order == 2:
        X, tri = quadratic(X, tri)
    element = {1: "_triangle_3", 2: "_triangle_6"}[a.order]
    nearest = [int(np.argmin(np.sum((X - p) ** 2, axis=1))) for p in [load["at"], *probes]]
    walls = []
    with tempfile.TemporaryDirectory(prefix="akantu_lamb.") as tmp:
        msh, matf = os.path.join(tmp, "lamb.msh"), os.path.join(tmp, "material.dat")
        write_msh(msh, X, tri)
        with open(matf, "w") as f:
            f.write(f"material elastic [\n  name = rock\n  rho = {mat['density']!r}\n  E = {mat['E']!r}\n"
                    f"  nu = {mat['nu']!r}\n  Plane_Stress = false\n]\n")
        aka.parseInput(matf)
        for r in range(1 - a.warmup, a.repeats + 1):          # run 0 is the warm-up
            wall, dt, steps, t, v = one_run(aka, msh, element, nearest[0], np.array(load["vector"], dtype=float),
                                            (np.array(fn["t"]), np.array(fn["values"])), nearest[1:],
                                            sol["t_end"], every)
            if r:
                walls.append(wall)
    np.savez(a.out, t=t, v=v, x_load=X[nearest[0]], x_probe=X[nearest[1:]], wall_s=np.array(walls), dt=dt,
             steps=steps, elements=len(tri), nodes=len(X))
    print(f"akantu_lamb {element} nx={a.nx} ny={a.ny} elements={len(tri)} nodes={len(X)} steps={steps} "
          f"dt={dt:.4g} wall_s(median)={float(np.median(walls)):.4g} akantu {aka.getVersion()}")


if __name__ == "__main__":
    main(sys.argv[1:])
