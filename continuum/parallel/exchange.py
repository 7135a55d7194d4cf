"""The halo exchange of a distributed run: the internal forces of the shared nodes summed over
the ranks that hold them, once per step, inside a split step of the solver
(Solver.advance_split: posted once this rank's boundary elements have added into fT, completed
after its interior elements, before the next node stage reads fT).

Each rank posts non-blocking receives and sends (Irecv / Isend) of its partial forces to every
neighbour (post: as soon as the elements touching a shared node are done, so the messages travel
while the rank computes its interior elements), then the allreduce of the step's status
(Iallreduce: the status is known only once every element is done) and waits for them together
(finish).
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
        self.seconds = 0.0         # time spent in post and finish: the exchange's visible share of a step
        self.wait_seconds = 0.0    # of which waiting (Waitall) for the messages and the status
        self.calls = 0
        self._reqs = None          # the requests post() started, until finish()

    def post(self, fT):
        """Post the receives and the sends of this rank's partial forces of the shared nodes
        (fT (chunks, n_nodes, 2): final there, i.e. the elements touching them done; the other
        elements may still add into fT elsewhere while the messages travel)."""
        t0 = time.perf_counter()
        self._reqs = []
        if self.neighbours:
            self._own = fT[:, self.nodes].sum(axis=0)
            for q in self.neighbours:
                self._reqs.append(self.comm.Irecv(self.recv[q], source=q, tag=11))
            for q in self.neighbours:
                self.send[q][:] = self._own[self.pos[q]]
                self._reqs.append(self.comm.Isend(self.send[q], dest=q, tag=11))
        self.seconds += time.perf_counter() - t0

    def finish(self, fT, status):
        """Complete the exchange post() began (posting it first if it was not): the allreduce
        (max) of status (1,) int64, this rank's step status, then the wait for it and the halo
        messages together (one synchronisation a step); on the shared nodes, the sum over all
        holders into fT[0] (the other chunks zeroed there).  Returns the global status."""
        if self._reqs is None:
            self.post(fT)
        t0 = time.perf_counter()
        worst = np.zeros_like(status)
        reqs = [self.comm.Iallreduce(status, worst, op=MPI.MAX)] + self._reqs
        t1 = time.perf_counter()
        MPI.Request.Waitall(reqs)
        self.wait_seconds += time.perf_counter() - t1
        self._reqs = None
        if self.neighbours:
            total = np.zeros_like(self._own)
            for q in self.neighbours:
                if q < self.rank:
                    total[self.pos[q]] += self.recv[q]
            total += self._own
            for q in self.neighbours:
                if q > self.rank:
                    total[self.pos[q]] += self.recv[q]
            fT[:, self.nodes] = 0.0
            fT[0, self.nodes] = total
            self.calls += 1
        self.seconds += time.perf_counter() - t0
        return int(worst[0])

    def sum_forces(self, fT, status):
        """post then finish: the exchange with nothing to overlap (the set-up evaluation, the
        benchmark's exchange alone)."""
        self.post(fT)
        return self.finish(fT, status)


class PointHalo:
    """The ghost law points of a nonlocal driving strain (partition.nonlocal_pieces): each step,
    this rank's own points' strains that other ranks' averages reach are sent (send {q: own
    positions}) and the ghosts' strains received into the extended array (recv {q: positions})."""

    def __init__(self, comm, send, recv):
        self.comm = comm
        self.send_idx, self.recv_idx = send, recv
        self.sbuf = {q: np.zeros((len(i), 3)) for q, i in send.items()}
        self.rbuf = {q: np.zeros((len(i), 3)) for q, i in recv.items()}
        self.seconds = 0.0

    def exchange(self, strains):
        """Fill the ghost rows of strains (n_points_extended, 3) from their owners, sending ours."""
        t0 = time.perf_counter()
        reqs = [self.comm.Irecv(self.rbuf[q], source=q, tag=12) for q in sorted(self.rbuf)]
        for q in sorted(self.sbuf):
            self.sbuf[q][:] = strains[self.send_idx[q]]
            reqs.append(self.comm.Isend(self.sbuf[q], dest=q, tag=12))
        MPI.Request.Waitall(reqs)
        for q, i in self.recv_idx.items():
            strains[i] = self.rbuf[q]
        self.seconds += time.perf_counter() - t0
