"""The halo exchange of a distributed run: the internal forces of the shared nodes summed over
the ranks that hold them, once per step, between two one-step calls of the solver (after the
element stage has added this rank's elements into fT, before the next node stage reads it).

Each rank posts non-blocking receives and sends (Irecv / Isend) of its partial forces to every
neighbour and the allreduce of the step's status (Iallreduce), then waits for them together.
The sum runs over the holders in ascending rank order starting from
zero, on every holder, so the copies of a shared node stay bitwise equal on all its ranks
(they then compute the same velocity and displacement, as the one node of a serial run).
"""
import time

import numpy as np
from mpi4py import MPI


class Halo:
    """The shared nodes of one rank and their neighbours: halo {rank q: local indices of the
    nodes shared with q, in the global order both sides use}."""

    def __init__(self, comm, halo):
        self.comm = comm
        self.rank = comm.Get_rank()
        self.neighbours = sorted(halo)
        self.nodes = np.unique(np.concatenate([halo[q] for q in self.neighbours])) if halo else np.zeros(0, np.int64)
        # positions in self.nodes of each neighbour's list
        self.pos = {q: np.searchsorted(self.nodes, halo[q]) for q in self.neighbours}
        self.send = {q: np.zeros((halo[q].size, 2)) for q in self.neighbours}
        self.recv = {q: np.zeros((halo[q].size, 2)) for q in self.neighbours}
        self.idx = {q: halo[q] for q in self.neighbours}
        self.seconds = 0.0         # time spent in exchanges (for the benchmark's communication share)
        self.calls = 0

    def sum_forces(self, fT, status):
        """fT (chunks, n_nodes, 2), this rank's element forces: on the shared nodes, the sum
        over all holders into fT[0] (the other chunks zeroed there).  status (1,) int64, this
        rank's step status, is reduced (max) over all ranks at the same time (one
        non-blocking allreduce waited for with the halo messages: one synchronisation a step);
        returns the global status."""
        t0 = time.perf_counter()
        worst = np.zeros_like(status)
        reqs = [self.comm.Iallreduce(status, worst, op=MPI.MAX)]
        if not self.neighbours:
            MPI.Request.Waitall(reqs)
            self.seconds += time.perf_counter() - t0
            return int(worst[0])
        own = fT[:, self.nodes].sum(axis=0)
        for q in self.neighbours:
            reqs.append(self.comm.Irecv(self.recv[q], source=q, tag=11))
        for q in self.neighbours:
            self.send[q][:] = own[self.pos[q]]
            reqs.append(self.comm.Isend(self.send[q], dest=q, tag=11))
        total = np.zeros_like(own)
        lower = [q for q in self.neighbours if q < self.rank]
        MPI.Request.Waitall(reqs)
        for q in lower:
            total[self.pos[q]] += self.recv[q]
        total += own
        for q in self.neighbours:
            if q > self.rank:
                total[self.pos[q]] += self.recv[q]
        fT[:, self.nodes] = 0.0
        fT[0, self.nodes] = total
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return int(worst[0])
