"""The explicit solver: arrays assembled from a mesh, a material and boundary conditions, and a
time loop that runs many compiled steps between Python callbacks (output, progress, checks).

    from continuum import mesh, solver, materials
    m = mesh.rectangle(0, 1, 0, 1, 64, 64)
    sim = solver.Solver(m, materials.Elastic(20e9, 0.25, 2300.0))
    sim.velocity_bc(nodes, "y", table)           # see bcs.py for the time tables
    sim.run(1e-4, every=200, callback=fn)

Time-step: dt = safety * 0.95 min_e h_e / c_max (h_e the element's smallest height, c_max the
largest p-wave speed over directions of the stiffest moduli, for the granular law its intact
moduli; damage only softens), times (sqrt(1 + b1^2) - b1) with linear bulk viscosity
(Abaqus/Explicit).  Every step each element checks dt against its current critical step
(h_e shrinks at most by sigma_min(F)); at each callback dt is lowered if deformation needs it.
Threads: one contiguous chunk of elements per thread, each adding into its own nodal force
array (kernels.element_stage_scatter).
"""
import math

import numpy as np

from . import kernels
from .bcs import TableSet


# Critical step of a P1 triangle with lumped mass relative to h/c (h the smallest height):
# the largest eigenvalue of M^-1 K on the structured right-triangle mesh (power iteration,
# nu = 0.25) gives 0.981 h/c; 0.95 keeps a margin for less regular meshes.
CST_FACTOR = 0.95
PARALLEL_MIN_ELEMENTS = 25_000     # elements per thread below which extra threads do not pay


class InstabilityError(RuntimeError):
    """The run went unstable; .step and .time say where (the output so far is kept)."""

    def __init__(self, message, step, time):
        super().__init__(message)
        self.step, self.time = step, time


ENERGY_KEYS = ("external", "viscous", "fracture", "absorbed", "contact")


class Solver:
    def __init__(self, mesh, material, *, periodic=False, bulk_viscosity=(0.0, 0.0), safety=0.8,
                 gravity=(0.0, 0.0), initial_stress=None, threads=None):
        self.mesh = mesh
        self.material = material
        self.n_nodes, self.n_el = mesh.n_nodes, mesh.n_elements
        X, tri = mesh.X, mesh.tri.copy()
        # the element loops read one (n_el, 4) gradient row per element (kernels.element_geometry
        # derives grad N2, A and 1/h^2 from it); gx, gy, area here are the same numbers, for the
        # Python-side diagnostics and the mass
        G = kernels.packed_gradients(*kernels.reference_gradients(X, tri)[:2])
        gx = np.column_stack([G[:, 0], G[:, 1], -(G[:, 0] + G[:, 1])])
        gy = np.column_stack([G[:, 2], G[:, 3], -(G[:, 2] + G[:, 3])])
        area = kernels.element_areas(G)
        h = kernels.smallest_heights(X, tri, area)
        # periodic sides: the right side's nodes are the left side's (u is periodic, so the
        # element kinematics with the merged node and the original reference gradients is exact)
        self.slaves = np.empty((0, 2), dtype=np.int64)
        if periodic:
            from .mesh import periodic_pairs
            pairs = periodic_pairs(mesh)
            remap = np.arange(self.n_nodes)
            remap[pairs[:, 1]] = pairs[:, 0]
            # corner nodes: bottom-right -> bottom-left etc. (already covered by the pairs)
            tri = remap[tri].astype(np.int32)
            self.slaves = pairs
        self.tri, self.G, self.gx, self.gy, self.area, self.h = tri, G, gx, gy, area, h
        rho = material.density
        self.mass = kernels.lumped_mass(tri, area, np.full(self.n_el, rho), self.n_nodes)
        self.minv = np.where(self.mass > 0, 1.0 / np.where(self.mass > 0, self.mass, 1.0), 0.0)
        self.ptr, self.idx = kernels.node_incidence_csr(tri, self.n_nodes)
        self.u = np.zeros((self.n_nodes, 2))
        self.v = np.zeros((self.n_nodes, 2))
        self.fe = np.zeros((3 * self.n_el, 2))
        self.S = np.zeros((self.n_el, 3))
        self.vold = np.zeros((self.n_nodes, 2))
        self.gravity = np.array(gravity, dtype=np.float64)
        self.S0 = np.zeros((0, 3)) if initial_stress is None else np.ascontiguousarray(initial_stress, dtype=np.float64)
        if self.S0.shape[0] not in (0, self.n_el):
            raise ValueError(f"initial stress must have shape ({self.n_el}, 3)")
        self.b1, self.b2 = float(bulk_viscosity[0]), float(bulk_viscosity[1])
        self.safety = float(safety)
        self.M_max = _max_p_modulus(material.voigt_max())
        Cm = material.voigt_max()
        self.trace0 = float(Cm[0, 0] + Cm[1, 1] + 2 * Cm[2, 2])   # intact stiffness (Mandel trace)
        self.c_max = math.sqrt(self.M_max / rho)
        self.visc_factor = math.sqrt(1.0 + self.b1 ** 2) - self.b1
        self.dt = self.safety * self.critical_step()
        self.t = 0.0
        self.step = 0
        self.energy = np.zeros(5)
        self.tables = TableSet()
        self._tr, self._dp, self._vb = [], [], []
        self._ct = None
        self._prepared = False
        # numba threads: at most NUMBA_NUM_THREADS; small meshes run on one thread, since a parallel
        # region costs 5-120 us to start on this (shared) 2-core machine, more than a step of 1e4 elements
        import numba
        self.threads = int(threads) if threads else min(numba.config.NUMBA_NUM_THREADS,
                                                        max(1, self.n_el // PARALLEL_MIN_ELEMENTS))
        # the time loop's nodal forces: one array per element chunk (= thread), summed by the node stage
        self.fT = np.zeros((min(self.threads, numba.config.NUMBA_NUM_THREADS), self.n_nodes, 2))

    # --- set-up ---------------------------------------------------------------------------------
    def critical_step(self):
        """CST_FACTOR min_e h_e sigma_min(F_e) / c_max, with the bulk-viscosity reduction
        (one compiled pass, kernels.critical_length)."""
        if self.material.kind == kernels.GRANULAR:
            gvoigt = self.material.law.voigt
        else:
            gvoigt = np.zeros((1, 8))
        crit = kernels.critical_length(self.tri, self.G, self.u, self.h, self.material.kind, gvoigt, self.trace0)
        return CST_FACTOR * float(crit) / self.c_max * self.visc_factor

    def _F(self):
        ue = self.u[self.tri]                       # (n_el, 3, 2)
        F11 = 1 + np.einsum("ea,ea->e", ue[:, :, 0], self.gx)
        F12 = np.einsum("ea,ea->e", ue[:, :, 0], self.gy)
        F21 = np.einsum("ea,ea->e", ue[:, :, 1], self.gx)
        F22 = 1 + np.einsum("ea,ea->e", ue[:, :, 1], self.gy)
        return F11, F12, F21, F22

    def _master(self, nodes):
        """Periodic slaves act through their masters."""
        nodes = np.asarray(nodes, dtype=np.int64)
        if self.slaves.size == 0:
            return nodes
        remap = np.arange(self.n_nodes)
        remap[self.slaves[:, 1]] = self.slaves[:, 0]
        return np.unique(remap[nodes])

    def velocity_bc(self, nodes, component, table):
        """Prescribed velocity component ('x' or 'y', 0 or 1) of nodes with a time table (t, v)."""
        d = {"x": 0, "y": 1, 0: 0, 1: 1}[component]
        k = self.tables.add(table)
        for i in self._master(nodes):
            self._vb.append((i, d, k))

    def fixed(self, nodes, component):
        self.velocity_bc(nodes, component, ([0.0], [0.0]))

    def nodal_loads(self, nodes, vectors, table):
        """Dead nodal loads vectors (k, 2) (N per m thickness) scaled by the time table."""
        k = self.tables.add(table)
        for i, f in zip(np.asarray(nodes), np.asarray(vectors)):
            self._tr.append((self._master([i])[0], f[0], f[1], k))

    def traction(self, edges, vector, table):
        """Traction (Pa) on boundary edges, lumped half to each end node."""
        nodes, loads = _edge_lumped(self.mesh.X, edges, lambda n, l: np.asarray(vector, dtype=float) * l[:, None])
        self.nodal_loads(nodes, loads, table)

    def pressure(self, edges, p, table):
        """Pressure (Pa, positive pushes inward) on boundary edges: traction -p n (reference normal)."""
        nodes, loads = _edge_lumped(self.mesh.X, edges, lambda n, l: -p * n * l[:, None])
        self.nodal_loads(nodes, loads, table)

    def dashpots(self, edges, rho, C=None):
        """Lysmer-Kuhlemeyer non-reflecting boundary: f = -rho l (c_p v_n n + c_s v_t t), with c_p, c_s
        the plane-wave speeds normal to each edge for moduli C (default: the material's intact)."""
        from .materials import wave_moduli
        C = self.material.voigt_max() if C is None else C

        def coef(n, l):
            out = np.empty_like(n)
            for k in range(n.shape[0]):
                Mp, Ms = wave_moduli(C, math.atan2(n[k, 1], n[k, 0]))
                cp, cs = math.sqrt(Mp / rho), math.sqrt(Ms / rho)
                # diagonal part of rho l (cp n n + cs t t): exact for edges along x or y
                out[k, 0] = rho * l[k] * (cp * n[k, 0] ** 2 + cs * n[k, 1] ** 2)
                out[k, 1] = rho * l[k] * (cp * n[k, 1] ** 2 + cs * n[k, 0] ** 2)
            return out

        nodes, c = _edge_lumped(self.mesh.X, edges, coef)
        for i, cc in zip(nodes, c):
            self._dp.append((self._master([i])[0], cc[0], cc[1]))

    def contact(self, pairs, normals):
        """Unilateral, frictionless node-to-node contact of coincident pairs (a, b), n from a to b."""
        pairs = np.asarray(pairs, dtype=np.int64)
        keep = ~np.isin(pairs[:, 0], self.slaves[:, 1]) if self.slaves.size else np.ones(len(pairs), bool)
        a, b = pairs[keep, 0], pairs[keep, 1]
        if self.slaves.size:
            remap = np.arange(self.n_nodes)
            remap[self.slaves[:, 1]] = self.slaves[:, 0]
            a, b = remap[a], remap[b]
        self._ct = (np.ascontiguousarray(a), np.ascontiguousarray(b),
                    np.ascontiguousarray(np.asarray(normals, dtype=np.float64)[keep]))

    def set_velocity(self, nodes, vector):
        self.v[self._master(nodes)] = np.asarray(vector, dtype=np.float64)

    def _prepare(self):
        tp, tt, tv = self.tables.arrays()
        tr = self._tr
        tr_node = np.array([r[0] for r in tr], dtype=np.int64)
        tr_vec = np.array([[r[1], r[2]] for r in tr], dtype=np.float64).reshape(-1, 2)
        tr_tab = np.array([r[3] for r in tr], dtype=np.int64)
        # combine dashpot entries per node
        dp = {}
        for i, cx, cy in self._dp:
            a = dp.setdefault(int(i), [0.0, 0.0])
            a[0] += cx
            a[1] += cy
        dp_node = np.array(sorted(dp), dtype=np.int64)
        dp_coef = np.array([dp[i] for i in sorted(dp)], dtype=np.float64).reshape(-1, 2)
        vb = {}
        for i, d, k in self._vb:
            vb[(int(i), d)] = k            # the last condition given for a component wins
        keys = sorted(vb)
        vb_node = np.array([k[0] for k in keys], dtype=np.int64)
        vb_dir = np.array([k[1] for k in keys], dtype=np.int64)
        vb_tab = np.array([vb[k] for k in keys], dtype=np.int64)
        if self._ct is None:
            ct_a = ct_b = np.zeros(0, dtype=np.int64)
            ct_n = np.zeros((0, 2))
        else:
            ct_a, ct_b, ct_n = self._ct
        self.ct_force = np.zeros(ct_a.shape[0])
        self.ct_open = np.zeros(ct_a.shape[0], dtype=np.int64)
        fix_nodes = np.unique(np.concatenate([tr_node, dp_node, ct_a, ct_b])).astype(np.int64)
        self.bc = (tp, tt, tv, np.zeros(max(len(tp) - 1, 1)), fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_coef,
                   ct_a, ct_b, ct_n, self.ct_open, self.ct_force, vb_node, vb_dir, vb_tab,
                   np.zeros(vb_node.shape[0]))
        self._vb_arrays = (vb_node, vb_dir, vb_tab)
        self._tr_arrays = (tr_node, tr_vec, tr_tab)
        self.mat_arrays = self.material.kernel_arrays(self.n_el)
        self._prepared = True
        # the initial stress state (fe, S) before the first step
        self._run(0)

    def _tuples(self):
        voigt, beta, gvoigt, bound, params, cs, sn, w = self.mat_arrays
        c_eff = self.c_max / (self.visc_factor * CST_FACTOR)
        mat = (self.material.kind, voigt, beta, gvoigt, bound, params, cs, sn, w, self.S0,
               float(self.material.density), self.c_max, self.b1, self.b2, (c_eff * self.dt) ** 2,
               self.trace0)
        geo = (self.tri, self.G, self.minv, self.mass, self.mesh.X, self.gravity)
        state = (self.u, self.v, self.fT, self.S, self.vold)
        return geo, state, mat

    def _run(self, n):
        geo, state, mat = self._tuples()
        if n == 0:
            # one constitutive evaluation at the current state (no time advance), both force forms
            st, pv, wf = kernels.element_stage(*geo[:2], self.u, self.v, self.fe, *mat[:10], 0.0, *mat[10:],
                                               self.S, True)
            self.fT[:] = 0.0
            kernels.nodal_forces(self.ptr, self.idx, self.fe, self.fT[0])
            return 0, st
        return kernels.run_steps(n, self.t, self.dt, geo, state, mat, self.bc, self.energy)

    # --- running -------------------------------------------------------------------------------
    def advance(self, n):
        """Run n steps (one compiled call).  Raises InstabilityError with the step and time."""
        if not self._prepared:
            self._prepare()
        import numba
        before = numba.get_num_threads()
        numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
        try:
            done, status = self._run(int(n))
        finally:
            numba.set_num_threads(before)
        self.t += done * self.dt
        self.step += done
        self._sync_slaves()
        if status != kernels.OK:
            why = {kernels.NOT_FINITE: "non-finite strain or an inverted element (J <= 0)",
                   kernels.DT_UNSTABLE: "the time step exceeds an element's current critical step"}[status]
            raise InstabilityError(f"unstable at step {self.step}, t = {self.t:.6g} s: {why} "
                                   f"(dt = {self.dt:.4g} s)", self.step, self.t)
        if not np.isfinite(self.v).all():
            raise InstabilityError(f"unstable at step {self.step}, t = {self.t:.6g} s: non-finite velocity",
                                   self.step, self.t)
        # deformation may have shortened the critical step: keep the safety margin
        if np.any(self.u):
            crit = self.critical_step()
            if self.dt > self.safety * crit:
                self.dt = self.safety * crit
        return done

    def run(self, t_end, every=200, callback=None):
        """Advance to t_end in compiled chunks of `every` steps, calling callback(self) after each."""
        if not self._prepared:
            self._prepare()
        while self.t < t_end * (1 - 1e-12):
            n = min(int(every), max(1, int(math.ceil((t_end - self.t) / self.dt - 1e-9))))
            self.advance(n)
            if callback is not None:
                callback(self)

    def _sync_slaves(self):
        if self.slaves.size:
            self.u[self.slaves[:, 1]] = self.u[self.slaves[:, 0]]
            self.v[self.slaves[:, 1]] = self.v[self.slaves[:, 0]]

    # --- diagnostics ---------------------------------------------------------------------------
    def _integer_step(self):
        """v^n = v^{n-1/2} + dt/2 a^n (BLM Box 6.1), prescribed components at t^n; with the
        internal and traction forces at t^n."""
        f = self.fT.sum(axis=0)        # the element chunks' nodal forces of the last step
        ft = np.zeros((self.n_nodes, 2))
        tr_node, tr_vec, tr_tab = self._tr_arrays
        if tr_node.size:
            tv = self.tables.values(self.t)
            np.add.at(ft, tr_node, tr_vec * tv[tr_tab][:, None])
        a = (f + ft) * self.minv[:, None] + self.gravity * (self.mass > 0)[:, None]
        vn = self.v + 0.5 * self.dt * a
        if self._ct is not None:
            # tied contact pairs move together: the common normal velocity (momentum-weighted)
            a, b, n = self._ct
            tied = self.ct_force > 0
            a, b, n = a[tied], b[tied], n[tied]
            ma, mb = self.mass[a], self.mass[b]
            va, vb = np.sum(vn[a] * n, axis=1), np.sum(vn[b] * n, axis=1)
            vc = (ma * va + mb * vb) / (ma + mb)
            vn[a] += (vc - va)[:, None] * n
            vn[b] += (vc - vb)[:, None] * n
        vb_node, vb_dir, vb_tab = self._vb_arrays
        if vb_node.size:
            vn[vb_node, vb_dir] = self.tables.values(self.t)[vb_tab]
        return vn, f, ft

    def velocity_now(self):
        """Nodal velocities at the current (integer) time step."""
        if not self._prepared:
            self._prepare()
        return self._integer_step()[0]

    def energies(self):
        """kinetic, internal (stored), and the accumulated external work, viscous, fracture,
        absorbed (dashpots) and contact-dissipated energy, with the balance error.

        The accumulated work runs to the last half step; the half step to t^n is added here
        (reactions and tractions at t^n times the mean of v^{n-1/2} and v^n over dt/2), which
        keeps the balance second-order accurate with the integer-step kinetic energy."""
        vn, f, ft = self._integer_step()
        ke = 0.5 * float(np.sum(self.mass[:, None] * vn * vn))
        ie = float(kernels.strain_energy_total(self.tri, self.G, self.u, self.S))
        d = dict(zip(ENERGY_KEYS, (float(x) for x in self.energy)))
        vmid = 0.5 * (self.v + vn)
        half = 0.25 * self.dt
        d["external"] += float(np.sum(ft * (self.v + vn))) * half
        vb_node, vb_dir, _ = self._vb_arrays
        if vb_node.size:
            i, k = vb_node, vb_dir
            r = self.mass[i] * (vn[i, k] - self.v[i, k]) * 2.0 / self.dt - f[i, k] - ft[i, k] - self.mass[i] * self.gravity[k]
            d["external"] += float(np.sum(r * vmid[i, k])) * 0.5 * self.dt
        if np.any(self.gravity):
            d["external"] += float(np.sum(self.mass[:, None] * self.gravity * self.u))
        d["kinetic"], d["internal"] = ke, ie
        d["balance"] = ke + ie + d["viscous"] + d["fracture"] + d["absorbed"] + d["contact"] - d["external"]
        return d

    def contact_force(self):
        """Total compressive normal force (N per m) across the contact interface this step."""
        return float(np.sum(self.ct_force)) if self._ct is not None else 0.0

    def cauchy_stress(self):
        """Cauchy stress sigma = F S F^T / J per element: (s11, s22, s12)."""
        F11, F12, F21, F22 = self._F()
        J = F11 * F22 - F12 * F21
        S11, S22, S12 = self.S[:, 0], self.S[:, 1], self.S[:, 2]
        # F S
        A11 = F11 * S11 + F12 * S12
        A12 = F11 * S12 + F12 * S22
        A21 = F21 * S11 + F22 * S12
        A22 = F21 * S12 + F22 * S22
        s11 = (A11 * F11 + A12 * F12) / J
        s22 = (A21 * F21 + A22 * F22) / J
        s12 = (A11 * F21 + A12 * F22) / J
        return np.column_stack([s11, s22, s12])


def _max_p_modulus(C):
    from .materials import max_p_modulus
    return max_p_modulus(C)


def _edge_lumped(X, edges, per_edge):
    """Lump a per-edge quantity per_edge(normals (k,2), lengths (k,)) half to each end node."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    d = X[edges[:, 1]] - X[edges[:, 0]]
    length = np.linalg.norm(d, axis=1)
    n = np.column_stack([d[:, 1], -d[:, 0]]) / length[:, None]
    q = np.asarray(per_edge(n, length))
    nodes = np.concatenate([edges[:, 0], edges[:, 1]])
    vals = 0.5 * np.concatenate([q, q])
    uniq, inv = np.unique(nodes, return_inverse=True)
    out = np.zeros((uniq.size, 2))
    np.add.at(out, inv.ravel(), vals)
    return uniq, out
