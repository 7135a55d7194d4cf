"""The explicit solver: arrays assembled from a mesh, a material and boundary conditions, and a
time loop that runs many compiled steps between Python callbacks (output, progress, checks).

    from continuum import mesh, solver, materials
    m = mesh.rectangle(0, 1, 0, 1, 64, 64)
    sim = solver.Solver(m, materials.Elastic(20e9, 0.25, 2300.0))
    sim.velocity_bc(nodes, "y", table)           # see bcs.py for the time tables
    sim.run(1e-4, every=200, callback=fn)

Time-step: dt = safety * 0.95 min_e h_e / (c_max sqrt(s_e)) (h_e the element's smallest height,
c_max the largest p-wave speed over all directions of the intact moduli, s_e <= 1 a bound of the
element's largest wave modulus over directions relative to the intact one: the largest
eigenvalue of its current moduli in Mandel form, which bounds every plane-wave modulus of any
anisotropic tensor; kernels.wave_modulus_ratio), times (sqrt(1 + b1^2) - b1) with linear bulk
viscosity (Abaqus/Explicit).  Every step each element checks dt against its current critical step
(h_e shrinks at most by sigma_min(F)); at each callback dt is lowered if deformation needs it.
Threads: one contiguous chunk of elements per thread, each adding into its own nodal force
array (kernels.element_stage_scatter).

6-node triangles (a mesh whose tri has 6 columns, mesh.to_quadratic): the same solver with the
T6 element stage (kernels_t6: three integration points, the law at each, law point 3 e + q),
HRZ lumped mass, the step factor T6_FACTOR, consistent edge loads and dashpot weights
(1/6, 1/6, 2/3) and consistent gravity; S, stab and the law's arrays are per integration point.
"""
import functools
import math

import numpy as np

from constitutive import law

from . import kernels, kernels_t6, nonlocal_strain
from .bcs import TableSet


# Critical step of a P1 triangle with lumped mass relative to h/c (h the smallest height):
# the largest eigenvalue of M^-1 K on the structured right-triangle mesh (power iteration,
# nu = 0.25) gives 0.981 h/c; 0.95 keeps a margin for less regular meshes.
CST_FACTOR = 0.95
# The same for the 6-node triangle with HRZ lumped mass, h the smallest height of its corner
# triangle: the element bound 2 / sqrt(lambda_max(M_e^-1 K_e)) over h / c is 0.383 (right
# isosceles), 0.365 (equilateral), 0.351 (a slender right triangle, legs 3 : 1) at nu = 0.25,
# 0.366 / 0.330 / 0.347 at nu = 0.49; the element bound is below the assembled mesh's critical
# step (the largest element eigenvalue bounds the assembled one), so 0.32 is safe for these
# shapes (docs/continuum.md, "6-node triangles"; tests/test_continuum_t6.py).
T6_FACTOR = 0.32
PARALLEL_MIN_ELEMENTS = 25_000     # elements per thread below which extra threads do not pay


class InstabilityError(RuntimeError):
    """The run went unstable; .step and .time say where (the output so far is kept)."""

    def __init__(self, message, step, time):
        super().__init__(message)
        self.step, self.time = step, time


# the time step may fall with deformation to this fraction of the first one; below, an element has
# collapsed (its smallest height near zero: a thousandth of the first step needs it squashed to about
# a thousandth), and lowering dt after it would only slow the run toward a standstill (dt -> 0)
DT_FLOOR = 1e-3


def lowered_step(sim, crit):
    """The time step safety x crit for a deformed mesh whose critical step is crit, or
    InstabilityError if that is below DT_FLOOR of the run's first step (Solver.dt0)."""
    dt = sim.safety * crit
    if not dt >= DT_FLOOR * sim.dt0:
        raise InstabilityError(f"unstable at step {sim.step}, t = {sim.t:.6g} s: the time step would fall to "
                               f"{dt:.4g} s (safety x the critical step {crit:.4g} s), below {DT_FLOOR:g} of the "
                               f"first step ({sim.dt0:.4g} s): an element has collapsed (its smallest height near "
                               "zero)", sim.step, sim.t)
    return dt


# the accumulated energies (Solver.energy, kernels.run_steps' out): "fracture" the central-difference
# release (kernels.fracture_work: it closes "balance" by construction), "released" the work of the
# Griffith driving force summed in the law's growth sub-steps from the bins' own stiffness drops
# and "surface" the surface energy 2 T x crack length charged (law.grow_element_cracks)
ENERGY_KEYS = ("external", "viscous", "fracture", "absorbed", "contact", "released", "surface")
# the law's contact closure's own books (`law.contact_books_total`): friction work, switch-on gain
CLOSURE_BOOKS = ("closure_friction", "closure_switch_on")


def _on_solver_threads(method):
    """Run a Solver method with numba's thread count set to the solver's (Solver.threads), so that
    the small parallel kernels of the callbacks (time step, energies) follow the small-problem rule
    too: a parallel region costs 5-120 us to start on a busy 2-core machine."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        import numba
        before = numba.get_num_threads()
        numba.set_num_threads(self.threads)
        try:
            return method(self, *args, **kwargs)
        finally:
            numba.set_num_threads(before)
    return wrapper


def band_regularisation(granular_law, area, n_points):
    """The crack-band regularisation (docs/model.md section 6): with [material.griffith]
    band_length = L, every law point of an element of reference area A_e gets the ratio
    L / h_e, h_e = sqrt(2 A_e) (the side of the square two right triangles of area A_e make: the
    grid spacing of a "diagonal" rectangle mesh; a measure of the element's size that does not
    depend on the band's direction), so that its bins soften along the R-curve of
    `griffith.crack_band_factor` and an element band dissipates per unit crack length what a band
    of width L would, at Eq. 2's strength.  Returns the number of law points larger than L (they
    keep the brittle drop and dissipate more: the runner warns), 0 without a band."""
    g = granular_law.griffith
    if g is None or g.band_length is None:
        return 0
    h = np.sqrt(2.0 * np.asarray(area, dtype=np.float64))
    return granular_law.set_crack_band(np.repeat(g.band_length / h, n_points))


def nonlocal_setup(material, mesh, area, order, slaves, G):
    """(nl, Ed) of kernels.run_steps: with [material.griffith] nonlocal_radius R the bell weights
    over R between the law points (the centroids of 3-node triangles with their areas, the three
    integration points of 6-node ones with their quadrature weights, from G), across the periodic sides' offset
    when `slaves` pairs them, and a (n_points, 3) driving strain; nonlocal_strain.off() and an
    empty one otherwise."""
    g = material.law.griffith if material.kind == kernels.GRANULAR else None
    radius = getattr(g, "nonlocal_radius", None)
    if radius is None:
        return nonlocal_strain.off(), np.zeros((0, 3))
    if order == 1:
        points, weights = mesh.centroids(), area
    else:
        points = kernels_t6.point_positions(mesh.X, mesh.tri)
        weights = np.ascontiguousarray(kernels_t6.point_weights(G)).ravel()     # point 3 e + q: row e, column q
    period = float(np.median(mesh.X[slaves[:, 1], 0] - mesh.X[slaves[:, 0], 0])) if slaves.size else None
    nl = nonlocal_strain.build(points, weights, float(radius), period)
    return nl, np.zeros((points.shape[0], 3))


def with_balances(d):
    """Add to an energies dict (J/m) "balance" = kinetic + internal + viscous + fracture + absorbed +
    contact - external, constant by construction of "fracture", and "residual", the same with the
    law's "released" in place of "fracture": computed from the bins' stiffness drops in the growth
    sub-steps, it is a check of the time integration and of the law's consistency (its change from
    t = 0 is O(dt) where cracks grow).  Under the law's contact closure both also count its
    contacts' friction work and less their switch-on gain ("closure_friction",
    "closure_switch_on", `law.contact_books_total`), first-order sums: the balance is then a check
    too, no longer constant by construction."""
    rest = d["kinetic"] + d["internal"] + d["viscous"] + d["absorbed"] + d["contact"] - d["external"]
    friction, switch_on = (d.get(k, 0.0) for k in CLOSURE_BOOKS)
    rest += friction - switch_on
    d["balance"] = rest + d["fracture"]
    d["residual"] = rest + d["released"]
    return d


class Solver:
    """Explicit total-Lagrangian solver of a 2D plane-strain body (P1 triangles, lumped mass,
    central difference): the paper's cycle stress divergence -> velocity -> strain -> constitutive
    update, compiled for many steps per call.

    Arguments: mesh (continuum.mesh.Mesh: X (n, 2) m, tri (m, 3), or (m, 6) for 6-node triangles,
    whose law points are the 3 m integration points); material
    (materials.Elastic or materials.Granular); periodic (left and right sides tied, plane-wave
    conditions); bulk_viscosity (b1, b2), the linear and quadratic coefficients; safety, the
    fraction of the critical step taken; gravity (gx, gy) in m/s^2; initial_stress (n_el, 3)
    second Piola-Kirchhoff (S11, S22, S12) in Pa added to the material's; threads (default: one
    per 25,000 elements, at most NUMBA_NUM_THREADS).  periodic may also be the (k, 2) array of
    (master, slave) node pairs itself (a rank's sub-mesh of a distributed run, continuum.parallel,
    whose pairs come from the whole mesh).

    Boundary conditions, before the first step: velocity_bc, fixed, nodal_loads (point forces,
    N per m of thickness), traction, pressure, dashpots (non-reflecting), contact, set_velocity;
    time functions come from continuum.bcs (constant, ramp, pulse, table).  Then run(t_end,
    every, callback) or advance(n_steps); velocity_now(), energies(), cauchy_stress() and
    contact_force() read the state between calls; dt, t and step are attributes.  An unstable
    step raises InstabilityError with the step and time; the state up to it is kept.
    """

    def __init__(self, mesh, material, *, periodic=False, bulk_viscosity=(0.0, 0.0), safety=0.8,
                 gravity=(0.0, 0.0), initial_stress=None, threads=None, nonlocal_lists=None):
        self.mesh = mesh
        self.material = material
        self.n_nodes, self.n_el = mesh.n_nodes, mesh.n_elements
        X, tri = mesh.X, mesh.tri.copy()
        # 6-node triangles: three integration points per element, each a point of the law
        self.order = 2 if tri.shape[1] == 6 else 1
        self.n_points = kernels_t6.N_POINTS if self.order == 2 else 1
        if self.order == 2:
            # one (n_el, 40) row per element: the gradients and weights of the three points, 1/h^2
            G = kernels_t6.reference_geometry(X, tri)
            gx = np.stack([G[:, 13 * q:13 * q + 6] for q in range(3)], axis=1)        # (n_el, 3, 6)
            gy = np.stack([G[:, 13 * q + 6:13 * q + 12] for q in range(3)], axis=1)
            area = kernels_t6.element_areas(G)
            h = kernels_t6.corner_heights(X, tri)
        else:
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
        self._to_master = np.arange(self.n_nodes)     # node -> the node it acts through
        given = isinstance(periodic, np.ndarray)
        if given or periodic:
            from .mesh import periodic_pairs
            pairs = periodic.astype(np.int64).reshape(-1, 2) if given else periodic_pairs(mesh)
            self._to_master[pairs[:, 1]] = pairs[:, 0]
            # corner nodes: bottom-right -> bottom-left etc. (already covered by the pairs)
            tri = self._to_master[tri].astype(np.int32)
            self.slaves = pairs
        self.tri, self.G, self.gx, self.gy, self.area, self.h = tri, G, gx, gy, area, h
        rho = material.density
        if self.order == 2:
            # HRZ: the consistent mass's diagonal scaled to the element mass (row sums give the corners 0)
            self.mass = kernels_t6.hrz_mass(X, mesh.tri, np.full(self.n_el, rho), self.n_nodes, nodes=tri)
            self.ptr, self.idx = np.zeros(1, np.int64), np.zeros(0, np.int32)
        else:
            self.mass = kernels.lumped_mass(tri, area, np.full(self.n_el, rho), self.n_nodes)
            self.ptr, self.idx = kernels.node_incidence_csr(tri, self.n_nodes)
        self.minv = np.where(self.mass > 0, 1.0 / np.where(self.mass > 0, self.mass, 1.0), 0.0)
        self.u = np.zeros((self.n_nodes, 2))
        self.v = np.zeros((self.n_nodes, 2))
        self.fe = np.zeros((3 * self.n_el if self.order == 1 else 0, 2))
        # second Piola-Kirchhoff stress at the law's points: per element (P1), per integration point (T6)
        self.S = np.zeros((self.n_points * self.n_el, 3))
        self.vold = np.zeros((self.n_nodes, 2))
        self.gravity = np.array(gravity, dtype=np.float64)
        self.S0 = np.zeros((0, 3)) if initial_stress is None else np.ascontiguousarray(initial_stress, dtype=np.float64)
        if self.S0.shape[0] not in (0, self.n_el, self.n_points * self.n_el):
            per_point = f" or ({self.n_points * self.n_el}, 3) (per integration point)" if self.order == 2 else ""
            raise ValueError(f"initial stress must have shape ({self.n_el}, 3){per_point}")
        if self.order == 2 and self.S0.shape[0] == self.n_el:
            self.S0 = np.repeat(self.S0, self.n_points, axis=0)      # the element's value at its three points
        self.b1, self.b2 = float(bulk_viscosity[0]), float(bulk_viscosity[1])
        self.safety = float(safety)
        # numba threads: at most NUMBA_NUM_THREADS; small meshes run on one thread, since a parallel
        # region costs 5-120 us to start on this (shared) 2-core machine, more than a step of 1e4 elements
        import numba
        self.threads = min(int(threads) if threads else max(1, self.n_el // PARALLEL_MIN_ELEMENTS),
                           numba.config.NUMBA_NUM_THREADS)
        # the time loop's nodal forces: one array per element chunk (= thread), summed by the node stage
        self.fT = np.zeros((self.threads, self.n_nodes, 2))
        # law points larger than the crack band's length (they dissipate more than the band)
        self.band_coarse = band_regularisation(material.law, area, self.n_points) \
            if material.kind == kernels.GRANULAR else 0
        # the nonlocal driving strain of the Griffith growth (continuum.nonlocal_strain), if any
        # (nonlocal_lists: a distributed piece's, built by rank 0 over the whole mesh with its ghost
        # points, continuum.parallel.partition.nonlocal_pieces; its own points' Ed rows)
        self.nl, self.Ed = (nonlocal_setup(material, mesh, area, self.order, self.slaves, G) if nonlocal_lists is None
                            else (nonlocal_lists, np.zeros((self.n_points * self.n_el, 3))))
        self._no_driving = np.zeros((0, 3))
        self.M_max = _max_p_modulus(material.voigt_max())
        self.c_max = math.sqrt(self.M_max / rho)
        # per element: the bound s_e of its largest wave modulus over the intact M_max (the step
        # goes as 1/sqrt(s_e); kernels.wave_modulus_ratio), refreshed by the kernels as cracks grow
        self.stab = np.ones(self.n_points * self.n_el if material.kind == kernels.GRANULAR else 1)
        self.refresh_wave_moduli()
        self.visc_factor = math.sqrt(1.0 + self.b1 ** 2) - self.b1
        self.dt = self.safety * self.critical_step()
        self.dt0 = self.dt
        self.t = 0.0
        self.step = 0
        self.energy = np.zeros(len(ENERGY_KEYS))
        self.tables = TableSet()
        self._tr, self._dp, self._vb = [], [], []
        self._ct = None
        self._prepared = False
        if self.order == 2 and np.any(self.gravity):
            self._consistent_gravity(mesh.tri, tri)
        # steps between re-evaluations of the critical step of the deformed mesh (kernels.critical_length);
        # between them every element still checks its own critical step every step
        self.dt_check_every = 200
        self._since_dt_check = 0

    # --- set-up ---------------------------------------------------------------------------------
    @_on_solver_threads
    def refresh_wave_moduli(self):
        """Recompute every element's wave-modulus ratio s_e from its current moduli (after the
        damage state was changed from outside the compiled loop, e.g. by hand in a script)."""
        if self.material.kind == kernels.GRANULAR:
            closure = bool(self.material.law.params[law.P_CLOSURE] > 0.5)
            kernels.wave_modulus_ratios(self.material.law.voigt, closure, 1.0 / self.M_max, self.stab)

    @_on_solver_threads
    def critical_step(self):
        """CST_FACTOR min_e h_e sigma_min(F_e) / (c_max sqrt(s_e)), with the bulk-viscosity
        reduction (one compiled pass, kernels.critical_length): h_e the element's smallest
        reference height, sigma_min(F_e) the most it can have shrunk, c_max the intact material's
        largest p-wave speed over all directions and s_e <= 1 the bound of the element's largest
        wave modulus relative to the intact one (kernels.wave_modulus_ratio).  An undamaged
        block gets the intact step; damage can only lengthen it, never beyond what the stiffest
        direction of any element allows."""
        if self.order == 2:
            crit = kernels_t6.critical_length(self.tri, self.G, self.u, self.material.kind, self.stab)
        else:
            crit = kernels.critical_length(self.tri, self.G, self.u, self.h, self.material.kind, self.stab)
        return self.step_factor * float(crit) / self.c_max * self.visc_factor

    @property
    def step_factor(self):
        """The critical step of an intact element over h / c_max: CST_FACTOR (P1), T6_FACTOR (T6)."""
        return T6_FACTOR if self.order == 2 else CST_FACTOR

    def _F(self, elements=slice(None)):
        """F at the law's points of the elements: one per element (P1); three per element, in the
        order 3 e + q, for T6."""
        ue = self.u[self.tri[elements]]             # (n_el, nodes, 2)
        gx, gy = self.gx[elements], self.gy[elements]
        sub = "ea" if self.order == 1 else "eqa"
        F11 = 1 + np.einsum(f"ea,{sub}->e" + sub[1:-1], ue[:, :, 0], gx).ravel()
        F12 = np.einsum(f"ea,{sub}->e" + sub[1:-1], ue[:, :, 0], gy).ravel()
        F21 = np.einsum(f"ea,{sub}->e" + sub[1:-1], ue[:, :, 1], gx).ravel()
        F22 = 1 + np.einsum(f"ea,{sub}->e" + sub[1:-1], ue[:, :, 1], gy).ravel()
        return F11, F12, F21, F22

    def law_points(self, elements):
        """The law's point indices of the given elements, (k, n_points): e (P1), 3 e + q (T6)."""
        e = np.asarray(elements, dtype=np.int64).reshape(-1, 1)
        return self.n_points * e + np.arange(self.n_points)

    def element_mean(self, values):
        """The mean over each element's points of a per-point array (identity for P1)."""
        values = np.asarray(values)
        if self.n_points == 1:
            return values
        return values.reshape(-1, self.n_points, *values.shape[1:]).mean(axis=1)

    def material_fields(self):
        """Per element: damage, damage direction (rad), effective moduli (n_el, 6), for output.
        T6: the damage and moduli are the means over the element's integration points, the
        direction is the most damaged point's."""
        dmg, ddir, moduli = self.material.fields(self.n_points * self.n_el)
        if self.n_points == 1:
            return dmg, ddir, moduli
        dmg = np.asarray(dmg, dtype=np.float64).reshape(-1, self.n_points)
        pick = np.argmax(dmg, axis=1)
        ddir = np.asarray(ddir, dtype=np.float64).reshape(-1, self.n_points)[np.arange(self.n_el), pick]
        return dmg.mean(axis=1), ddir, self.element_mean(moduli)

    def element_damage(self, elements):
        """The damage scalar of the given elements (T6: the mean over their points)."""
        pts = self.law_points(elements)
        return np.asarray(self.material.damage(pts.ravel()), dtype=np.float64).reshape(pts.shape).mean(axis=1)

    def _master(self, nodes):
        """Periodic slaves act through their masters."""
        nodes = np.asarray(nodes, dtype=np.int64)
        if self.slaves.size == 0:
            return nodes
        return np.unique(self._to_master[nodes])

    def _consistent_gravity(self, tri_geometry, tri_nodes):
        """T6 gravity: the node stage accelerates every node by g (force m_a g with the HRZ mass);
        the consistent body force is rho g int N_a dA (corners 0, midside nodes rho g A / 3 for a
        straight element).  Their difference, which sums to zero (the same total weight), is
        added as dead nodal loads, so that a geostatic stress (linear in depth, at the
        integration points) is in equilibrium with the weight."""
        w = kernels_t6.consistent_nodal_weights(self.mesh.X, tri_geometry, nodes=tri_nodes)
        d = self.material.density * w - self.mass
        nodes = np.flatnonzero(np.abs(d) > 1e-14 * self.mass.max())
        self.nodal_loads(nodes, d[nodes, None] * self.gravity[None, :], ([0.0], [1.0]))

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
        nodes = self._to_master[np.asarray(nodes, dtype=np.int64)]     # periodic slaves act through their masters
        f = np.asarray(vectors, dtype=np.float64).reshape(-1, 2)
        self._tr.extend(zip(nodes.tolist(), f[:, 0].tolist(), f[:, 1].tolist(), [k] * len(nodes)))

    def traction(self, edges, vector, table):
        """Traction (Pa) on boundary edges, lumped half to each end node (T6 edges (a, b, mid):
        the consistent loads 1/6, 1/6, 2/3 of the edge's)."""
        nodes, loads = _edge_lumped(self.mesh.X, edges, lambda n, l: np.asarray(vector, dtype=float) * l[:, None])
        self.nodal_loads(nodes, loads, table)

    def pressure(self, edges, p, table):
        """Pressure (Pa, positive pushes inward) on boundary edges: traction -p n (reference normal)."""
        nodes, loads = _edge_lumped(self.mesh.X, edges, lambda n, l: -p * n * l[:, None])
        self.nodal_loads(nodes, loads, table)

    def dashpots(self, edges):
        """Non-reflecting boundary on edges: f = -Z v with Z = sqrt(rho A(n)) per unit length, A(n)
        the acoustic tensor for waves along the edge's outward normal of the CURRENT moduli of the
        element on that edge (kernels.christoffel_impedance: rho c_p normal and rho c_s tangential,
        Lysmer-Kuhlemeyer, for an isotropic element; the full matrix for an anisotropic one).  The
        compiled loop recomputes Z every step, so the boundary follows damage as it grows."""
        self._dp.append(np.asarray(edges, dtype=np.int64).reshape(-1, 3 if self.order == 2 else 2))

    def _dashpot_arrays(self):
        """(dp_node, (loc, normal, length, moduli row), workspace) for kernels.apply_dashpots."""
        if not self._dp:
            return np.zeros(0, np.int64), (np.zeros((0, 2), np.int64), np.zeros((0, 2)), np.zeros(0),
                                           np.zeros(0, np.int64)), np.zeros((0, 3))
        edges = np.concatenate(self._dp)
        X = self.mesh.X
        d = X[edges[:, 1]] - X[edges[:, 0]]
        length = np.linalg.norm(d, axis=1)
        normal = np.column_stack([d[:, 1], -d[:, 0]]) / length[:, None]
        row = np.zeros(len(edges), dtype=np.int64)
        if self.material.kind == kernels.GRANULAR:
            row = _edge_elements(self.mesh.tri, edges)
        if self.order == 2:
            edges, normal, length, row = _t6_dashpot_edges(self.mesh.tri, edges, normal, length, row,
                                                           self.material.kind == kernels.GRANULAR)
        # periodic slaves act through their masters
        nodes, loc = np.unique(self._to_master[edges.ravel()], return_inverse=True)
        loc = loc.reshape(-1, 2).astype(np.int64)
        return (nodes.astype(np.int64), (loc, np.ascontiguousarray(normal), length, row),
                np.zeros((nodes.size, 3)))

    def contact(self, pairs, normals):
        """Unilateral, frictionless node-to-node contact of coincident pairs (a, b), n from a to b."""
        pairs = np.asarray(pairs, dtype=np.int64)
        keep = ~np.isin(pairs[:, 0], self.slaves[:, 1]) if self.slaves.size else np.ones(len(pairs), bool)
        a, b = self._to_master[pairs[keep, 0]], self._to_master[pairs[keep, 1]]
        self._ct = (np.ascontiguousarray(a), np.ascontiguousarray(b),
                    np.ascontiguousarray(np.asarray(normals, dtype=np.float64)[keep]))

    def set_velocity(self, nodes, vector):
        self.v[self._master(nodes)] = np.asarray(vector, dtype=np.float64)

    @_on_solver_threads
    def _prepare(self):
        tp, tt, tv = self.tables.arrays()
        tr = self._tr
        tr_node = np.array([r[0] for r in tr], dtype=np.int64)
        tr_vec = np.array([[r[1], r[2]] for r in tr], dtype=np.float64).reshape(-1, 2)
        tr_tab = np.array([r[3] for r in tr], dtype=np.int64)
        dp_node, dp_edges, dp_mat = self._dashpot_arrays()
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
        self.bc = (tp, tt, tv, np.zeros(max(len(tp) - 1, 1)), fix_nodes, tr_node, tr_vec, tr_tab, dp_node, dp_edges, dp_mat,
                   ct_a, ct_b, ct_n, self.ct_open, self.ct_force, vb_node, vb_dir, vb_tab,
                   np.zeros(vb_node.shape[0]))
        self._vb_arrays = (vb_node, vb_dir, vb_tab)
        # the nodes whose integer-step velocity a boundary fix-up changes (energies() treats them apart)
        self._fix_nodes = np.unique(np.concatenate([tr_node, vb_node, ct_a, ct_b])).astype(np.int64)
        self._tr_arrays = (tr_node, tr_vec, tr_tab)
        self.mat_arrays = self.material.kernel_arrays(self.n_points * self.n_el)
        self._prepared = True
        # the initial stress state (fe, S) before the first step
        self._run(0)

    def _tuples(self):
        voigt, beta, gvoigt, bound, params, cs, sn, w = self.mat_arrays
        c_eff = self.c_max / (self.visc_factor * self.step_factor)
        mat = (self.material.kind, voigt, beta, gvoigt, bound, params, cs, sn, w, self.S0,
               float(self.material.density), self.c_max, self.b1, self.b2, (c_eff * self.dt) ** 2,
               self.stab, 1.0 / self.M_max, self.Ed)
        geo = (self.tri, self.G, self.minv, self.mass, self.mesh.X, self.gravity, self.nl)
        state = (self.u, self.v, self.fT, self.S, self.vold)
        return geo, state, mat

    def _element_stage(self, dt, lo, hi):
        """The element stage of the elements lo:hi at the current u, v, forces added into fT (one
        compiled call of the order's element_stage_scatter): (status, viscous power, fracture work,
        the law's released energy, the surface energy charged)."""
        geo, _, mat = self._tuples()
        stage = kernels_t6.element_stage_scatter if self.order == 2 else kernels.element_stage_scatter
        return stage(*geo[:2], self.u, self.v, self.fT, *mat[:10], dt, *mat[10:], self.S, True, lo, hi)

    def _run(self, n, hi=None, driving=True):
        """n compiled steps whose element stages run on the elements 0:hi (all by default);
        driving=False leaves the nonlocal driving strain to the caller (advance_split)."""
        if n == 0 and self.order == 2:
            # one constitutive evaluation at the current state (no time advance) into fT
            self.fT[:] = 0.0
            return 0, self._element_stage(0.0, 0, self.n_el)[0]
        geo, state, mat = self._tuples()
        if n == 0:
            # one constitutive evaluation at the current state (no time advance), both force forms
            if self.Ed.shape[0]:
                kernels.driving_strains(self.tri, self.G, self.u, self.nl, mat[3], self.Ed)
            st, *_ = kernels.element_stage(*geo[:2], self.u, self.v, self.fe, *mat[:10], 0.0, *mat[10:],
                                               self.S, True)
            self.fT[:] = 0.0
            kernels.nodal_forces(self.ptr, self.idx, self.fe, self.fT[0])
            return 0, st
        if not driving:
            mat = mat[:-1] + (self._no_driving,)          # run_steps averages only when Ed has rows
        return kernels.run_steps(n, self.t, self.dt, geo, state, mat, self.bc, self.energy, 0,
                                 self.n_el if hi is None else hi)

    # --- running -------------------------------------------------------------------------------
    @_on_solver_threads
    def advance(self, n):
        """Run n steps (one compiled call).  Raises InstabilityError with the step and time."""
        if not self._prepared:
            self._prepare()
        done, status = self._run(int(n))
        return self._account(done, status)

    @_on_solver_threads
    def advance_split(self, split, between, strains=None):
        """One step, as advance(1), whose element stage runs in two compiled calls: the node
        stage, the fix-ups and the elements 0:split (run_steps on that range), then between()
        (a distributed run posts its halo exchange there: those elements hold every force of
        the shared nodes), then the elements split:n_el.  With one thread the forces, stresses
        and the law's state are bitwise advance(1)'s (the same elements added in the same
        order); the viscous, fracture, released and surface energies add the two parts' sums.

        strains (a nonlocal driving strain in a distributed run): the node stage and the fix-ups
        run alone first, then strains() (the rank's own points' strains, the ghosts' received,
        the averages into self.Ed: Rank.nonlocal_strains), then the elements 0:split."""
        split = int(split)
        if not 0 <= split <= self.n_el:
            raise ValueError(f"advance_split: split {split} is not an element count 0..{self.n_el}")
        if not self._prepared:
            self._prepare()
        if strains is None:
            done, status = self._run(1, split)
        else:
            done, _ = self._run(1, 0, driving=False)
            strains()
            status = self._element_stage_energies(0, split)
        between()
        rest = self._element_stage_energies(split, self.n_el)
        return self._account(done, status if status == kernels.NOT_FINITE or rest == kernels.OK else rest)

    def _element_stage_energies(self, lo, hi):
        """The element stage of lo:hi at the step's dt, its energies added; returns its status."""
        status, pv, wf, wr, ws = self._element_stage(self.dt, lo, hi)
        self.energy[1] += pv * self.dt
        self.energy[2] += wf
        self.energy[5] += wr
        self.energy[6] += ws
        return status

    def _account(self, done, status):
        """After a compiled call of `done` steps: time, step, periodic slaves, the instability
        checks and the time step's re-evaluation (advance's bookkeeping)."""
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
        # deformation may have shortened the critical step: keep the safety margin, re-evaluated
        # every dt_check_every steps whatever the callback cadence, so that the sequence of steps
        # (and so the results) does not depend on how often a caller looks at the state
        self._since_dt_check += done
        if self._since_dt_check >= self.dt_check_every and np.any(self.u):
            self._since_dt_check = 0
            crit = self.critical_step()
            if self.dt > self.safety * crit:
                self.dt = lowered_step(self, crit)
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
    def _integer_step(self, nodes=None):
        """v^n = v^{n-1/2} + dt/2 a^n (BLM Box 6.1), prescribed components at t^n; with the
        internal and traction forces at t^n.  For all nodes, or only for `nodes` (sorted unique
        indices; a probe's cost then does not grow with the mesh): returns (vn, f, ft) of those."""
        if not self._prepared:
            self._prepare()
        idx = np.arange(self.n_nodes) if nodes is None else np.asarray(nodes, dtype=np.int64)
        if self._ct is not None and nodes is not None:
            idx = np.union1d(idx, np.concatenate(self._ct[:2]))   # tied pairs need both sides
        f = self.fT[:, idx].sum(axis=0)        # the element chunks' nodal forces of the last step
        ft = np.zeros((idx.size, 2))
        tv = self.tables.values(self.t)
        tr_node, tr_vec, tr_tab = self._tr_arrays
        pos, inside = _positions(idx, tr_node)
        if inside.any():
            np.add.at(ft, pos[inside], (tr_vec * tv[tr_tab][:, None])[inside])
        a = (f + ft) * self.minv[idx, None] + self.gravity * (self.mass[idx] > 0)[:, None]
        vn = self.v[idx] + 0.5 * self.dt * a
        if self._ct is not None:
            # tied contact pairs move together: the common normal velocity (momentum-weighted)
            ca, cb, n = self._ct
            tied = self.ct_force > 0
            ca, cb, n = _positions(idx, ca[tied])[0], _positions(idx, cb[tied])[0], n[tied]
            ma, mb = self.mass[idx[ca]], self.mass[idx[cb]]
            va, vb = np.sum(vn[ca] * n, axis=1), np.sum(vn[cb] * n, axis=1)
            vc = (ma * va + mb * vb) / (ma + mb)
            vn[ca] += (vc - va)[:, None] * n
            vn[cb] += (vc - vb)[:, None] * n
        vb_node, vb_dir, vb_tab = self._vb_arrays
        pos, inside = _positions(idx, vb_node)
        if inside.any():
            vn[pos[inside], vb_dir[inside]] = tv[vb_tab][inside]
        if nodes is not None and idx.size != len(nodes):
            keep = _positions(idx, np.asarray(nodes, dtype=np.int64))[0]
            vn, f, ft = vn[keep], f[keep], ft[keep]
        return vn, f, ft

    def velocity_now(self, nodes=None):
        """Nodal velocities at the current (integer) time step: all nodes, or the given ones."""
        if nodes is None:
            return self._integer_step()[0]
        nodes = np.asarray(nodes, dtype=np.int64)
        uniq, inv = np.unique(nodes, return_inverse=True)
        return self._integer_step(uniq)[0][inv]

    @_on_solver_threads
    def energies(self):
        """kinetic, internal (stored), and the accumulated external work, viscous, fracture,
        absorbed (dashpots) and contact-dissipated energy, the law's released and surface
        energies, with the balance and the residual (`with_balances`).

        The accumulated work runs to the last half step; the half step to t^n is added here
        (reactions and tractions at t^n times the mean of v^{n-1/2} and v^n over dt/2), which
        keeps the balance second-order accurate with the integer-step kinetic energy."""
        if not self._prepared:
            self._prepare()
        # one compiled pass over all nodes with the interior formula v^n = v + dt/2 a; the few
        # boundary nodes whose v^n the fix-ups change (tractions, prescribed velocities, contact)
        # are then recomputed exactly by _integer_step on them alone
        ke_all, ke_fix_plain, work_g = kernels.kinetic_energy_interior(self.fT, self.minv, self.mass, self.v,
                                                                       self.u, self.gravity, self.dt,
                                                                       self._fix_nodes)
        fix = self._fix_nodes
        vn, f, ft = self._integer_step(fix)
        ke = ke_all - ke_fix_plain + 0.5 * float(np.sum(self.mass[fix, None] * vn * vn))
        ie = self.stored_energy()
        d = dict(zip(ENERGY_KEYS, (float(x) for x in self.energy)))
        v = self.v[fix]
        half = 0.25 * self.dt
        d["external"] += float(np.sum(ft * (v + vn))) * half
        vb_node, vb_dir, _ = self._vb_arrays
        if vb_node.size:
            i, k = _positions(fix, vb_node)[0], vb_dir
            m = self.mass[vb_node]
            r = m * (vn[i, k] - v[i, k]) * 2.0 / self.dt - f[i, k] - ft[i, k] - m * self.gravity[k]
            d["external"] += float(np.sum(r * 0.5 * (v[i, k] + vn[i, k]))) * 0.5 * self.dt
        d["external"] += work_g
        d["kinetic"], d["internal"] = ke, ie
        gl = self._contact_law()
        if gl is not None:
            d.update(zip(CLOSURE_BOOKS, law.contact_books_total(self.point_weights(), gl.kbins)))
        return with_balances(d)

    def _contact_law(self):
        """The granular law if it runs the contact closure, else None."""
        gl = getattr(self.material, "law", None)
        return gl if gl is not None and gl.params[law.P_CLOSURE] > 1.5 else None

    def point_weights(self):
        """Each law point's reference area (a 6-node element's integration weights), in the law's row order."""
        return self.area if self.order == 1 else np.ascontiguousarray(kernels_t6.point_weights(self.G)).ravel()

    def stored_energy(self):
        """The body's stored energy (J/m): the secant sum A S:E/2 over the law points (exact for
        the elastic law and for the granular law, linear in E at fixed damage, per bin with the
        intact closure); with the contact closure and no initial stress the springs' own energy
        instead (`law.contact_energy`: a slipped contact's is not its secant one)."""
        gl = self._contact_law()
        if gl is not None and self.S0.shape[0] == 0:
            strains = np.empty((self.n_points * self.n_el, 3))
            kernels.own_strains(self.tri, self.G, self.u, strains)
            return float(law.contact_energy_total(strains, self.point_weights(), gl.beta, gl.voigt, gl.kbins, gl.params, gl.cos,
                                                  gl.sin, gl.weights))
        energy = kernels_t6.strain_energy_total if self.order == 2 else kernels.strain_energy_total
        return float(energy(self.tri, self.G, self.u, self.S))

    def contact_force(self):
        """Total compressive normal force (N per m) across the contact interface this step."""
        return float(np.sum(self.ct_force)) if self._ct is not None else 0.0

    def cauchy_stress(self, elements=None):
        """Cauchy stress sigma = F S F^T / J per element, all or the given ones: (s11, s22, s12)
        (T6: the mean over the element's integration points)."""
        els = slice(None) if elements is None else np.asarray(elements, dtype=np.int64)
        F11, F12, F21, F22 = self._F(els)
        J = F11 * F22 - F12 * F21
        pts = slice(None) if elements is None else self.law_points(els).ravel()
        S11, S22, S12 = self.S[pts, 0], self.S[pts, 1], self.S[pts, 2]
        # F S
        A11 = F11 * S11 + F12 * S12
        A12 = F11 * S12 + F12 * S22
        A21 = F21 * S11 + F22 * S12
        A22 = F21 * S12 + F22 * S22
        s11 = (A11 * F11 + A12 * F12) / J
        s22 = (A21 * F21 + A22 * F22) / J
        s12 = (A11 * F21 + A12 * F22) / J
        return self.element_mean(np.column_stack([s11, s22, s12]))

    # --- checkpoint (continuum.restart) -------------------------------------------------------
    def state_arrays(self):
        """The arrays the rest of a run depends on, by name: the live arrays the time loop writes
        in place (nodal state, the element chunks' nodal forces fT, stress, energies, the
        elements' step factors, the law's mutable state, contact state and the boundary
        workspaces the loop carries between steps)."""
        if not self._prepared:
            self._prepare()
        bc = self.bc
        d = {"u": self.u, "v": self.v, "fT": self.fT, "S": self.S, "vold": self.vold, "energy": self.energy,
             "stab": self.stab, "tabval": bc[3], "dp_mat": bc[10], "ct_open": self.ct_open,
             "ct_force": self.ct_force, "vb_old": bc[19]}
        if self.material.kind == kernels.GRANULAR:
            d["beta"], d["gvoigt"], d["bound"] = self.mat_arrays[1:4]
        return d

    def state_scalars(self):
        return {"t": self.t, "dt": self.dt, "step": self.step, "since_dt_check": self._since_dt_check}

    def load_state(self, arrays, scalars):
        """Copy a state_arrays() / state_scalars() pair back in place (shapes checked by the caller)."""
        for k, a in self.state_arrays().items():
            a[...] = arrays[k]
        self.t, self.dt = float(scalars["t"]), float(scalars["dt"])
        self.step, self._since_dt_check = int(scalars["step"]), int(scalars["since_dt_check"])


def _max_p_modulus(C):
    from .materials import max_p_modulus
    return max_p_modulus(C)


def _positions(idx, items):
    """Positions of items in the sorted index array idx, and which of them are in it."""
    pos = np.minimum(np.searchsorted(idx, items), max(idx.size - 1, 0))
    inside = idx[pos] == items if idx.size else np.zeros(len(items), dtype=bool)
    return pos, inside


def _edge_elements(tri, edges, local=False):
    """The element holding each boundary edge (both its nodes), by a sorted search over the
    elements' edge keys (vectorised: a 1e6-element mesh takes a fraction of a second); with
    local, also the edge's number k in it (corners k, k + 1)."""
    tri = np.asarray(tri, dtype=np.int64)
    n = int(tri.max()) + 1
    a = tri[:, [0, 1, 2]].ravel()
    b = tri[:, [1, 2, 0]].ravel()
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    order = np.argsort(keys, kind="stable")
    want = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    pos = np.minimum(np.searchsorted(keys[order], want), keys.size - 1)
    if not np.all(keys[order][pos] == want):
        bad = edges[np.flatnonzero(keys[order][pos] != want)[0]]
        raise ValueError(f"edge ({bad[0]}, {bad[1]}) is not an edge of any element")
    return (order[pos] // 3, order[pos] % 3) if local else order[pos] // 3


def _t6_dashpot_edges(tri, edges, normal, length, row, granular):
    """A T6 edge (a, b, mid) as the P1 dashpot kernel's two-node edges (half of l Z to each end):
    (a, mid) and (b, mid) of length l/3 and two (mid, mid) of length l/6, so that a and b get
    l/6 and mid 2 l/3 of the edge's impedance (the consistent weights of edge_weights).  The
    impedance of a granular element comes from its integration point nearest each end: the
    point next to corner a for a's share, next to b for b's, and half each for mid's."""
    rows_a = rows_b = row
    if granular:
        e, k = _edge_elements(tri, edges, local=True)
        tri = np.asarray(tri, dtype=np.int64)
        first = tri[e, k] == edges[:, 0]
        la = np.where(first, k, (k + 1) % 3)
        lb = np.where(first, (k + 1) % 3, k)
        rows_a, rows_b = kernels_t6.N_POINTS * e + la, kernels_t6.N_POINTS * e + lb
    a, b, m = edges[:, 0], edges[:, 1], edges[:, 2]
    pairs = np.concatenate([np.column_stack(p) for p in ((a, m), (b, m), (m, m), (m, m))])
    lengths = np.concatenate([length / 3, length / 3, length / 6, length / 6])
    return pairs, np.tile(normal, (4, 1)), lengths, np.concatenate([rows_a, rows_b, rows_a, rows_b])


def _edge_lumped(X, edges, per_edge):
    """Lump a per-edge quantity per_edge(normals (k,2), lengths (k,)) to the edge's nodes: half to
    each end of a 2-node edge, the consistent 1/6, 1/6, 2/3 to (a, b, mid) of a T6 edge."""
    edges = np.asarray(edges, dtype=np.int64)
    edges = edges.reshape(-1, edges.shape[-1] if edges.ndim == 2 else 2)
    d = X[edges[:, 1]] - X[edges[:, 0]]
    length = np.linalg.norm(d, axis=1)
    n = np.column_stack([d[:, 1], -d[:, 0]]) / length[:, None]
    q = np.asarray(per_edge(n, length))
    weights = kernels_t6.edge_weights() if edges.shape[1] == 3 else np.array([0.5, 0.5])
    nodes = edges.T.ravel()
    vals = np.concatenate([w * q for w in weights])
    uniq, inv = np.unique(nodes, return_inverse=True)
    out = np.zeros((uniq.size, 2))
    np.add.at(out, inv.ravel(), vals)
    return uniq, out
