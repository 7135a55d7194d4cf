"""Recorders of a run: slab-mean velocities (the wave-speed protocol of docs/model.md section 5,
picked by continuum.picking) and point probes (nearest node / containing element)."""
import numpy as np


class SlabRecorder:
    """Mean velocity component of the nodes in n_slabs horizontal slabs (or along `axis`),
    sampled at every call; node masses weight the mean (the momentum per slab).  component:
    "x", "y", or a unit vector (the velocity projected on it, e.g. a quasi-mode's polarization)."""

    def __init__(self, sim, n_slabs, component, axis=1):
        X = sim.mesh.X[:, axis]
        lo, hi = X.min(), X.max()
        edges = np.linspace(lo, hi, int(n_slabs) + 1)
        slab = np.clip(np.searchsorted(edges, X, side="right") - 1, 0, int(n_slabs) - 1)
        live = sim.mass > 0
        self.slab = slab
        self.live = live
        self.weight = np.bincount(slab[live], weights=sim.mass[live], minlength=int(n_slabs))
        self.positions = 0.5 * (edges[1:] + edges[:-1])
        if isinstance(component, str) or np.isscalar(component):
            component = np.eye(2)[{"x": 0, "y": 1, 0: 0, 1: 1}[component]]
        self.direction = np.asarray(component, dtype=np.float64)
        self.t, self.rows = [], []

    def __call__(self, sim):
        v = sim.velocity_now() @ self.direction
        m = sim.mass
        s = np.bincount(self.slab[self.live], weights=(m * v)[self.live], minlength=self.weight.size)
        self.t.append(sim.t)
        self.rows.append(s / np.where(self.weight > 0, self.weight, 1.0))

    @property
    def signals(self):
        return np.array(self.rows)

    @property
    def times(self):
        return np.array(self.t)


def nearest_nodes(X, points):
    """Index of the row of X nearest each point (the first of equals)."""
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    x, y = np.ascontiguousarray(X[:, 0]), np.ascontiguousarray(X[:, 1])
    out = np.empty(len(points), dtype=np.int64)
    d = np.empty(x.shape[0])
    for k, (px, py) in enumerate(points):
        np.subtract(x, px, out=d)
        d *= d
        e = y - py
        e *= e
        d += e
        out[k] = int(np.argmin(d))
    return out


def nearest_elements(centroids, points):
    return nearest_nodes(centroids, points)
