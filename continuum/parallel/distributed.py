"""The distributed run: rank 0 leads, the other ranks follow its commands.

Rank 0 reads and validates the case and runs the ordinary runner.run (the same loop, history,
output and summary as a serial run) on a Distributed stand-in for the Solver: its methods
broadcast a command (advance n steps, energies, probes, a snapshot, ...) that every rank carries
out on its own piece, an ordinary Solver of its elements, and combine the answers.  The global
Solver that runner.build makes on rank 0 gives the mesh, the material, the boundary conditions
(already mapped to the periodic masters), the lumped mass and the time step; each rank receives
its elements with their nodes, the global mass of those nodes and its boundary conditions
(pieces of partition.pieces).

A step is one Solver.advance_split per rank: the node stage, the fix-ups and the element stage
of the rank's boundary elements (those touching a shared node: partition.pieces puts them first
in the rank's element order), then the halo messages of the shared nodes' forces are posted
(exchange.Halo.post), then the interior elements are computed while they travel, then the
allreduce of the step's status and the wait (Halo.finish: the shared nodes' forces summed), so
an unstable rank stops every rank at the same step.  Per-element answers (stress, damage,
fields, pieces, checkpoints) map the local order back to global numbers through `elements`.
With a nonlocal driving strain ([material.griffith] nonlocal_radius) each piece also holds its
ghost law points, the other ranks' points within the radius of its own (partition.nonlocal_pieces:
the global neighbour lists, restricted and renumbered, so each average is the serial one bit for
bit): its step runs the node stage alone, then its points' strains, their exchange with the
neighbours (exchange.PointHalo, one more message a neighbour and step), the averages, and the two
element stages as above.
The critical step is re-evaluated as the serial Solver does (every dt_check_every steps once
anything moved), with the global minimum.

Any failure of a rank inside a command (an exception, e.g. a piece it cannot write) prints
"error: rank R: ..." and aborts the world (MPI.COMM_WORLD.Abort).  Checkpoints and restarts
(checkpoint.py) are commands too, whose refusals and write failures every rank reports to rank 0
instead: a refused restart exits 2 on every rank, a part not written stops the run (exit 3).
"""
import signal
import sys
import time
import traceback

import numpy as np
from constitutive import law

from .. import kernels, materials, nonlocal_strain, restart, runner
from ..case import CaseError, relaxed_tensors_of
from ..mesh import Mesh
from ..solver import CLOSURE_BOOKS, InstabilityError, Solver, lowered_step, with_balances
from . import checkpoint, partition
from .exchange import Halo, PointHalo

STATE = ("u", "v", "S", "fT", "vold", "fe", "energy", "ct_force", "ct_open", "stab", "bc",   # on the ranks only
         "state_arrays", "state_scalars", "load_state")
ENERGY_ORDER = ("kinetic", "internal", "external", "viscous", "fracture", "absorbed", "contact", "released", "surface")


ABORT_GRACE_S = 1.0


def _abort(comm, exc):
    print(f"error: rank {comm.Get_rank()} of {comm.Get_size()}: {type(exc).__name__}: {exc}", file=sys.stderr,
          flush=True)
    if not isinstance(exc, OSError):             # a file that cannot be written needs no traceback
        traceback.print_exc(file=sys.stderr)
    sys.stderr.flush()
    # the abort kills the world at once, and mpiexec drops what it has not yet forwarded of a
    # rank's stderr: seen under load, the message was lost; a pause lets it pass on first
    time.sleep(ABORT_GRACE_S)
    comm.Abort(1)


# --- rank 0: the pieces ---------------------------------------------------------------------------

def boundary_nodes(g):
    """The nodes (periodic masters) that carry a boundary fix-up in the global Solver g, and the
    contact pairs."""
    lists = [np.array([r[0] for r in g._vb], dtype=np.int64), np.array([r[0] for r in g._tr], dtype=np.int64)]
    if g._dp:
        lists.append(g._to_master[np.concatenate(g._dp).ravel()])
    pairs = np.zeros((0, 2), np.int64)
    if g._ct is not None:
        pairs = np.column_stack([g._ct[0], g._ct[1]])
        lists.append(pairs.ravel())
    return np.unique(np.concatenate(lists)), pairs


def payload(c, g, piece):
    """What rank r needs to make its Solver: its piece of the mesh and of every global array."""
    nodes, els = piece["nodes"], piece["elements"]
    g2l = np.full(g.n_nodes, -1, dtype=np.int64)
    g2l[nodes] = np.arange(nodes.size)
    vb = [(int(g2l[i]), d, k) for i, d, k in g._vb if g2l[i] >= 0]
    tr = [(int(g2l[i]), fx, fy, k) for i, fx, fy, k in g._tr if g2l[i] >= 0]
    dp = []
    for edges in g._dp:
        loc = g2l[edges]
        dp.append(loc[(loc >= 0).all(axis=1)])
    ct = None
    if g._ct is not None:
        a, b, n = g._ct
        keep = (g2l[a] >= 0) & (g2l[b] >= 0)
        ct = (g2l[a[keep]], g2l[b[keep]], n[keep])
    # the law's state and the initial stress live per integration point: one per P1 element,
    # three per 6-node element (point q of element e is row 3 e + q)
    rows = runner.law_points(els, 1 if g.tri.shape[1] == 3 else 3)
    beta = g.material.law.beta[rows] if g.material.kind == 1 else None
    # each point's force concentration ([[material.concentration_region]]): not in the case's spec
    conc = g.material.law.voigt[rows, law.V_CONC] if g.material.kind == 1 else None
    return dict(piece, X=g.mesh.X[nodes], mass=g.mass[nodes], minv=g.minv[nodes], v=g.v[nodes], dt=g.dt,
                S0=g.S0[rows] if g.S0.shape[0] else None, beta=beta, conc=conc, tables=list(g.tables._tabs),
                vb=vb, tr=tr, dp=dp, ct=ct)


def local_solver(c, p):
    """Rank r's ordinary Solver of its piece p (payload), with the global mass, time step and
    its boundary conditions."""
    mat = c["material"]
    if mat["model"] == "elastic":
        material = materials.Elastic(mat["E"], mat["nu"], mat["density"])
    else:
        gl = materials.granular_from_spec(mat, p["beta"].shape[0], p["beta"], relaxed_tensors_of(c))
        if mat.get("concentration_region"):
            gl.set_concentration(p["conc"])
        material = materials.Granular(gl, mat["density"])
    sol = c["solver"]
    nl = p.get("nl_piece")
    sim = Solver(Mesh(p["X"], p["tri"]), material, periodic=p["slaves"] if len(p["slaves"]) else False,
                 bulk_viscosity=(sol["b1"], sol["b2"]), safety=sol["safety"],
                 gravity=sol.get("gravity") or (0.0, 0.0), initial_stress=p["S0"],
                 nonlocal_lists=None if nl is None else nl["nl"])
    sim.mass, sim.minv, sim.dt = p["mass"], p["minv"], p["dt"]
    sim.dt0 = sim.dt
    sim.v[:] = p["v"]
    for tab in p["tables"]:
        sim.tables.add(tab)
    sim._vb, sim._tr, sim._dp = list(p["vb"]), list(p["tr"]), [d for d in p["dp"] if len(d)]
    if p["ct"] is not None and len(p["ct"][0]):
        sim._ct = tuple(np.ascontiguousarray(x) for x in p["ct"])
    sim.dt_check_every = np.iinfo(np.int64).max     # the global check is Rank.advance's
    return sim


# --- every rank: a piece and the commands ---------------------------------------------------------

class Rank:
    """One rank's part of the run: its Solver, its halo and the commands rank 0 sends."""
    overlap = True      # the split step (advance_split); False: advance(1), then the whole exchange (bench_mpi's A/B)

    def __init__(self, comm, case, n_nodes):
        self.comm, self.case, self.n_nodes = comm, case, n_nodes      # n_nodes: of the whole mesh
        self.rank, self.size = comm.Get_rank(), comm.Get_size()
        self.sim = None
        self.lead = None        # rank 0, during a checkpoint: the runner's part of it (Distributed.save_parts)

    def setup(self, payloads=None):
        p = self.comm.scatter(payloads, root=0)
        self.sim = local_solver(self.case, p)
        self.nodes, self.elements, self.owned = p["nodes"], p["elements"], p["owned"]
        self.n_boundary = int(p["n_boundary"])
        # the local element order is boundary-first, not ascending: a sorted copy to look global numbers up
        self.element_order = np.argsort(self.elements, kind="stable")
        self.elements_sorted = self.elements[self.element_order]
        self.owned_mass = np.where(self.owned, self.sim.mass, 0.0)
        self.halo = Halo(self.comm, p["halo"])
        self.point_halo = None
        if p.get("nl_piece") is not None:        # the nonlocal driving strain over this piece and its ghosts
            self.point_halo = PointHalo(self.comm, p["nl_piece"]["send"], p["nl_piece"]["recv"])
        self.since_dt_check = 0
        self.dt_check_every = self.case["solver"]["chunk"]
        return {"shared_nodes": int(self.halo.nodes.size), "neighbours": len(self.halo.neighbours)}

    def _sum(self, x, op="SUM"):
        from mpi4py import MPI
        out = np.zeros_like(x)
        self.comm.Allreduce(x, out, op=getattr(MPI, op))
        return out

    def prepare(self, _=None):
        self.sim._prepare()
        self.halo.sum_forces(self.sim.fT, np.zeros(1, dtype=np.int64))

    def advance(self, n):
        """n steps, each exchanged; returns None or the first unstable rank's message."""
        sim = self.sim
        status = np.zeros(1, dtype=np.int64)
        t0 = sim.t
        for s in range(int(n)):
            message = None
            # the time of step s as run_steps has it in one call of n steps, t0 + s dt (not a sum of
            # dt's: a time table is read at that time, and one ulp can change the run)
            sim.t = t0 + s * sim.dt
            try:
                if self.point_halo is not None:
                    sim.advance_split(self.n_boundary, lambda: self.halo.post(sim.fT), strains=self.nonlocal_strains)
                elif self.overlap:
                    sim.advance_split(self.n_boundary, lambda: self.halo.post(sim.fT))
                else:
                    sim.advance(1)
            except InstabilityError as exc:
                message = str(exc)
            sim.t = t0 + (s + 1) * sim.dt
            status[0] = message is not None
            if self.halo.finish(sim.fT, status):
                return next(m for m in self.comm.allgather(message) if m is not None)
        self.since_dt_check += int(n)
        if self.since_dt_check >= self.dt_check_every and self._sum(np.array([np.any(sim.u)]), "LOR")[0]:
            self.since_dt_check = 0
            crit = self._sum(np.array([sim.critical_step()]), "MIN")[0]
            if sim.dt > sim.safety * crit:
                try:
                    sim.dt = lowered_step(sim, crit)      # every rank the same crit: all raise or none
                except InstabilityError as exc:
                    return str(exc)
        return None

    def nonlocal_strains(self):
        """The step's nonlocal driving strain of this rank's points (Solver.advance_split's
        strains): its own points' strains, the ghosts' from their ranks, then the averages."""
        sim = self.sim
        kernels.own_strains(sim.tri, sim.G, sim.u, sim.nl[6])
        self.point_halo.exchange(sim.nl[6])
        nonlocal_strain.driving_strains(sim.nl[6], sim.nl, sim.mat_arrays[2], sim.Ed)

    def energies(self, _=None):
        """Solver.energies of the nodes this rank owns (the others' mass counts zero there) and its
        elements, summed over the ranks."""
        sim = self.sim
        full = sim.mass
        sim.mass = self.owned_mass
        try:
            e = sim.energies()
        finally:
            sim.mass = full
        keys = ENERGY_ORDER + tuple(k for k in CLOSURE_BOOKS if k in e)     # every rank runs the same law
        total = self._sum(np.array([e[k] for k in keys]))
        d = dict(zip(keys, (float(x) for x in total)))
        return with_balances(d)

    def contact_force(self, _=None):
        return float(self._sum(np.array([self.sim.contact_force()]))[0])

    def _gather(self, ids, mine, values):
        """Rank 0 assembles the answers: values are the rows of ids[mine], this rank's."""
        parts = self.comm.gather((np.flatnonzero(mine), values), root=0)
        if self.rank != 0:
            return None
        width = next(v.shape[1:] for _, v in parts if len(v)) if any(len(v) for _, v in parts) else ()
        out = np.zeros((len(ids),) + tuple(width))
        for where, v in parts:
            out[where] = v
        return out

    def _mine(self, ids, table, owned=None, order=None):
        """ids (global numbers), their local positions and which of them this rank answers for:
        table sorted ascending (nodes), or table[order] (elements, in the local order)."""
        ids = np.asarray(ids, dtype=np.int64)
        pos = np.minimum(np.searchsorted(table, ids), table.size - 1)
        mine = table[pos] == ids
        if order is not None:
            pos = order[pos]
        if owned is not None:
            mine &= owned[pos]
        return ids, pos, mine

    def velocity_now(self, nodes):
        ids = np.arange(self.n_nodes) if nodes is None else nodes
        ids, pos, mine = self._mine(ids, self.nodes, self.owned)
        return self._gather(ids, mine, self.sim.velocity_now(pos[mine]) if mine.any() else np.zeros((0, 2)))

    def cauchy_stress(self, elements):
        ids, pos, mine = self._mine(elements, self.elements_sorted, order=self.element_order)
        return self._gather(ids, mine, self.sim.cauchy_stress(pos[mine]) if mine.any() else np.zeros((0, 3)))

    def damage(self, elements):
        """Solver.element_damage of the given (global) elements, on rank 0."""
        ids, pos, mine = self._mine(elements, self.elements_sorted, order=self.element_order)
        vals = self.sim.element_damage(pos[mine]) if mine.any() else np.zeros(0)
        return self._gather(ids, mine, np.asarray(vals, dtype=np.float64))

    def fields(self, _=None):
        """Solver.material_fields (damage, direction, moduli per element) of every element, on rank 0."""
        dmg, ddir, moduli = self.sim.material_fields()
        everyone = self.comm.gather((self.elements, np.asarray(dmg, np.float64), np.asarray(ddir, np.float64),
                                     np.asarray(moduli, np.float64)), root=0)
        if self.rank != 0:
            return None
        n = sum(len(e) for e, *_ in everyone)
        out = (np.zeros(n), np.zeros(n), np.zeros((n, 6)))
        for els, *vals in everyone:
            for o, v in zip(out, vals):
                o[els] = v
        return out

    def write_piece(self, args):
        from .. import output
        out_dir, names = args
        grid = output.piece_grid(self.sim, self.nodes, self.elements)
        output.save_piece(grid, out_dir / names[self.rank])
        return grid

    def save_part(self, args):
        """Write this rank's part of a checkpoint (checkpoint.write_part); rank 0 gets every
        rank's manifest entry, or {"error": ...} of a rank that could not write it."""
        folder, name, phash = args
        try:
            entry = checkpoint.write_part(self, folder, name, phash, self.lead)
        except OSError as exc:
            entry = {"error": f"cannot write its part in {folder!r}: {exc}"}
        return self.comm.gather(entry, root=0)

    def load_part(self, args):
        """Check and load this rank's part of a checkpoint (checkpoint.read_part); rank 0 gets
        (every rank's refusal, the runner's loop)."""
        folder, manifest = args
        loop, error = None, None
        try:
            loop = checkpoint.read_part(self, folder, manifest, self.lead)
        except CaseError as exc:
            error = str(exc)
        errors = self.comm.gather(error, root=0)
        return ([e for e in errors if e], loop) if self.rank == 0 else None

    def exchange_seconds(self, _=None):
        ghosts = self.point_halo.seconds if self.point_halo is not None else 0.0
        return self.comm.gather((self.halo.seconds + ghosts, self.halo.calls, self.halo.wait_seconds), root=0)


def follow(comm):
    """A follower rank: carry out rank 0's commands until it says stop; returns the exit code."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)        # rank 0 decides how a run stops
    me = None
    while True:
        cmd, arg = comm.bcast(None, root=0)
        if cmd == "stop":
            return arg
        if cmd == "error":
            return 2
        try:
            if cmd == "case":
                me = Rank(comm, *arg)
                continue
            getattr(me, cmd)(arg)
        except Exception as exc:  # noqa: BLE001 -- any failure of a rank stops the world
            _abort(comm, exc)


# --- rank 0: the stand-in for the Solver --------------------------------------------------------

class Distributed:
    """What runner.run sees as its Solver on rank 0: the global Solver g for the mesh, sets,
    masses and boundary conditions; stepping, energies, probes, snapshots and checkpoints by
    every rank."""
    checkpoints = checkpoint              # runner.run's checkpoint writer and reader for this run

    def __init__(self, comm, g, me, info, parts):
        self.comm, self.g, self.me = comm, g, me
        self.ranks = comm.Get_size()
        self.material = g.material         # its fixed parts (kind, law parameters, moduli); fields come from the ranks
        self.info = info
        self.t, self.step = 0.0, 0
        # what a checkpoint must match: the partition, and the material's fixed arrays as a serial run has them
        self.partition_hash = checkpoint.partition_hash(parts)
        self.material_digest = restart.material_hash(g, g.material.kernel_arrays(g.n_points * g.n_el))

    def __getattr__(self, name):             # mesh, n_el, n_nodes, mass, slaves, _ct, threads, ...
        if name in STATE:
            raise AttributeError(f"the distributed run's {name!r} lives on the ranks (no global copy); "
                                 "ask for it through a Distributed method")
        return getattr(self.g, name)

    def command(self, cmd, arg=None):
        self.comm.bcast((cmd, arg), root=0)
        try:
            return getattr(self.me, cmd)(arg)
        except Exception as exc:  # noqa: BLE001 -- as on the followers: the world stops
            _abort(self.comm, exc)

    @property
    def dt(self):
        return self.me.sim.dt

    @property
    def dt_check_every(self):
        return self.me.dt_check_every

    @dt_check_every.setter
    def dt_check_every(self, n):
        self.me.dt_check_every = int(n)

    def _prepare(self):
        self.command("prepare")

    def advance(self, n):
        message = self.command("advance", int(n))
        self.t, self.step = self.me.sim.t, self.me.sim.step
        if message is not None:
            raise InstabilityError(message, self.step, self.t)
        return n

    def energies(self):
        return self.command("energies")

    def contact_force(self):
        return self.command("contact_force")

    def velocity_now(self, nodes=None):
        return self.command("velocity_now", None if nodes is None else np.asarray(nodes, dtype=np.int64))

    def cauchy_stress(self, elements=None):
        return self.command("cauchy_stress", np.arange(self.g.n_el) if elements is None
                            else np.asarray(elements, dtype=np.int64))

    def material_fields(self):
        return self.command("fields")

    def element_damage(self, elements):
        return self.command("damage", np.asarray(elements, dtype=np.int64))

    def write_pieces(self, out_dir, names):
        """Every rank writes its piece (names[r], relative to out_dir); returns rank 0's grid."""
        return self.command("write_piece", (out_dir, names))

    def save_parts(self, folder, name, run):
        """Every rank writes its part of a checkpoint, rank 0's with the runner's arrays `run`;
        returns the ranks' manifest entries (checkpoint.write)."""
        self.me.lead = run
        try:
            return self.command("save_part", (str(folder), name, self.partition_hash))
        finally:
            self.me.lead = None

    def load_parts(self, folder, manifest, rec):
        """Every rank checks and loads its part of the checkpoint `manifest`: (the refusals, the
        runner's loop) (checkpoint.read)."""
        self.me.lead = (self.g.n_el, rec)
        try:
            errors, loop = self.command("load_part", (str(folder), manifest))
        finally:
            self.me.lead = None
        self.t, self.step = self.me.sim.t, self.me.sim.step
        return errors, loop


def build(c, comm, method="auto"):
    """runner.build on rank 0, the partition, and every rank's Solver: (Distributed, recorders)."""
    g, rec = runner.build(c)
    bc_nodes, pairs = boundary_nodes(g)
    try:
        parts, used = partition.element_parts(g.tri, g.mesh.centroids(), comm.Get_size(), bc_nodes, pairs, method)
    except partition.PartitionError as exc:
        raise CaseError(f"{c['_file']}: [mesh] {exc}") from None
    pcs = partition.pieces(g.mesh.tri, g.tri, g.slaves, parts)
    # a nonlocal driving strain: each piece's neighbour lists with its ghost points, from the global ones
    nls = partition.nonlocal_pieces(g.nl, parts, pcs, g.n_points) if g.Ed.shape[0] else [None] * len(pcs)
    me = Rank(comm, c, g.n_nodes)
    comm.bcast(("case", (c, g.n_nodes)), root=0)
    comm.bcast(("setup", None), root=0)
    info = me.setup([dict(payload(c, g, p), nl_piece=n) for p, n in zip(pcs, nls)])
    info.update(partition=used, elements_per_rank=[int(len(p["elements"])) for p in pcs],
                boundary_elements_per_rank=[int(p["n_boundary"]) for p in pcs],
                shared_nodes_per_rank=[int(sum(len(v) for v in p["halo"].values())) for p in pcs])
    return Distributed(comm, g, me, info, parts), rec


def main(a, report):
    """mpiexec -n N python -m continuum run ...: rank 0 leads (runner.run on a Distributed), the
    others follow; every rank returns the same exit code."""
    from mpi4py import MPI
    from .. import case as case_mod, output
    comm = MPI.COMM_WORLD
    if comm.Get_rank() != 0:
        return follow(comm)
    made = {}

    def builder(c):
        made["run"], rec = build(c, comm)
        return made["run"], rec

    try:
        c = case_mod.load(a.case_dir, a.overrides)
        s = runner.run(c, a.out, progress=not a.quiet, restart=a.restart, builder=builder)
    except CaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        comm.bcast(("error", str(exc)), root=0)
        return 2
    except KeyboardInterrupt:
        print("interrupted before the run started", file=sys.stderr)
        comm.bcast(("stop", 128 + signal.SIGINT), root=0)
        return 128 + signal.SIGINT
    except Exception as exc:  # noqa: BLE001 -- rank 0 failed outside a command: stop the world
        _abort(comm, exc)
    run = made["run"]
    times = run.command("exchange_seconds")
    s["ranks"] = comm.Get_size()
    s["parallel"] = dict(run.info, exchange_s=[t for t, _, _ in times], exchanges=[n for _, n, _ in times])
    output.write_json(runner.prepare_out_dir(a.out if a.out else f"{c['_dir']}/results") / "summary.json", s)
    code = report(a, c, s)
    comm.bcast(("stop", code), root=0)
    return code
