"""Element partition of a distributed run and each rank's piece of the mesh.

The elements are cut by METIS (pymetis.part_graph, k-way) on the element dual graph: two
elements are neighbours when they share an edge, so METIS minimises the cut edges, i.e. the
shared nodes the ranks exchange every step.  Without pymetis, recursive coordinate bisection
(rcb_parts) of the element centroids cuts along the longer extent at the count-weighted median,
recursively.

Boundary nodes stay inside one rank: every element that touches a node carrying a boundary
fix-up (prescribed velocity, traction, dashpot, contact pair) goes to one rank, the one most of
the group's elements had (element_parts).  Groups are the connected sets of such nodes through
their elements and contact pairs, so a whole absorbing boundary, one element thick, lands on one
rank.  Then a shared node never carries a fix-up: the dashpot impedance of a node sums edges of
local elements only, the contact pairs are local, and each boundary energy term is counted once.
The price is the load of that strip (about 2 n_boundary elements) on one rank; see docs/parallel.md.

Shared nodes are counted on the connectivity with the periodic slaves mapped to their masters
(the solver's own tri), so the periodic sides are an interface like any other.
"""
import numpy as np


class PartitionError(ValueError):
    """The mesh cannot be cut into the asked number of non-empty pieces."""


def dual_graph(tri):
    """CSR (xadj, adjncy) of the element dual graph: elements sharing an edge."""
    tri = np.asarray(tri, dtype=np.int64)
    n_el = tri.shape[0]
    a = tri[:, [0, 1, 2]].ravel()
    b = tri[:, [1, 2, 0]].ravel()
    key = np.minimum(a, b) * (int(tri.max()) + 1) + np.maximum(a, b)
    el = np.repeat(np.arange(n_el), 3)
    order = np.argsort(key, kind="stable")
    key, el = key[order], el[order]
    same = np.flatnonzero(key[1:] == key[:-1])          # an inner edge: two consecutive equal keys
    src = np.concatenate([el[same], el[same + 1]])
    dst = np.concatenate([el[same + 1], el[same]])
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    xadj = np.zeros(n_el + 1, dtype=np.int64)
    np.add.at(xadj, src + 1, 1)
    return np.cumsum(xadj), dst


def metis_parts(tri, n_parts):
    """METIS k-way partition of the element dual graph (pymetis.part_graph)."""
    import pymetis
    xadj, adjncy = dual_graph(tri)
    _, membership = pymetis.part_graph(int(n_parts), xadj=xadj, adjncy=adjncy)
    return np.asarray(membership, dtype=np.int64)


def rcb_parts(points, n_parts):
    """Recursive coordinate bisection: split along the longer extent so that the two sides hold
    elements in proportion to the parts they get (n // 2 and n - n // 2), recursively."""
    points = np.asarray(points, dtype=np.float64)
    parts = np.zeros(points.shape[0], dtype=np.int64)
    stack = [(np.arange(points.shape[0]), 0, int(n_parts))]
    while stack:
        idx, first, n = stack.pop()
        if n == 1:
            parts[idx] = first
            continue
        p = points[idx]
        axis = int(np.argmax(np.ptp(p, axis=0))) if idx.size else 0
        order = idx[np.lexsort((idx, p[:, axis]))]
        n_left = n // 2
        cut = (idx.size * n_left) // n
        stack.append((order[:cut], first, n_left))
        stack.append((order[cut:], first + n_left, n - n_left))
    return parts


def have_metis():
    try:
        import pymetis  # noqa: F401
    except ImportError:
        return False
    return True


def _groups(tri, bc_nodes, pairs, n_nodes):
    """Component label per boundary node (-1 elsewhere): boundary nodes joined through their
    elements and through the contact pairs (union-find with path halving)."""
    parent = np.arange(n_nodes)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    on = np.zeros(n_nodes, dtype=bool)
    on[bc_nodes] = True
    links = [np.asarray(pairs, dtype=np.int64).reshape(-1, 2)]
    hit = on[tri]
    for a, b in ((0, 1), (1, 2), (0, 2)):
        both = hit[:, a] & hit[:, b]
        links.append(np.column_stack([tri[both, a], tri[both, b]]))
    for i, j in np.concatenate(links):
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    label = np.full(n_nodes, -1, dtype=np.int64)
    for i in np.flatnonzero(on):
        label[i] = find(i)
    return label


def keep_boundary_groups(parts, tri, bc_nodes, pairs=()):
    """Move every element that touches a boundary node to one rank per group of boundary nodes:
    the rank most of the group's elements had (lowest on a tie).  Returns the new parts."""
    tri = np.asarray(tri, dtype=np.int64)
    parts = np.array(parts, dtype=np.int64)
    bc_nodes = np.unique(np.asarray(bc_nodes, dtype=np.int64))
    if bc_nodes.size == 0:
        return parts
    label = _groups(tri, bc_nodes, pairs, int(tri.max()) + 1)
    lab = label[tri]                                           # (n_el, 3)
    el_group = lab.max(axis=1)                                 # an element touches at most one group
    touched = np.flatnonzero(el_group >= 0)
    groups, inv = np.unique(el_group[touched], return_inverse=True)
    n_parts = int(parts.max()) + 1
    votes = np.zeros((groups.size, n_parts), dtype=np.int64)
    np.add.at(votes, (inv, parts[touched]), 1)
    parts[touched] = np.argmax(votes, axis=1)[inv]
    return parts


def element_parts(tri, centroids, n_parts, bc_nodes=(), pairs=(), method="auto"):
    """The rank of every element: METIS ("metis"), coordinate bisection ("rcb"), or METIS when
    pymetis is installed ("auto"); boundary groups kept whole (keep_boundary_groups).
    Returns (parts, the method used)."""
    if method == "auto":
        method = "metis" if have_metis() else "rcb"
    n_el = np.asarray(tri).shape[0]
    if n_el < n_parts:
        raise PartitionError(f"{n_el} elements cannot be shared by {n_parts} ranks")
    parts = metis_parts(tri, n_parts) if method == "metis" else rcb_parts(centroids, n_parts)
    parts = keep_boundary_groups(parts, tri, bc_nodes, pairs)
    empty = np.setdiff1d(np.arange(n_parts), parts)
    if empty.size:
        raise PartitionError(f"rank {int(empty[0])} gets no element of the {n_el} ({method} partition with the "
                             f"boundary groups kept whole); run with fewer ranks")
    return parts, method


def node_holders(tri, parts):
    """(node, rank) pairs, sorted and unique, of the ranks whose elements hold each node of the
    connectivity tri."""
    n_parts = int(parts.max()) + 1
    nodes = np.asarray(tri, dtype=np.int64).ravel()
    ranks = np.repeat(np.asarray(parts, dtype=np.int64), np.asarray(tri).shape[1])
    pair = np.unique(nodes * n_parts + ranks)
    return pair // n_parts, pair % n_parts


def boundary_first(els, tri_solver, shared):
    """The elements els in the order of a rank's Solver: those touching a shared node (of the
    boolean array `shared`) first, then the interior ones, each group in ascending global number;
    returns (the ordered elements, the count of the first group)."""
    touch = shared[tri_solver[els]].any(axis=1)
    return np.concatenate([els[touch], els[~touch]]), int(np.count_nonzero(touch))


def pieces(tri, tri_solver, slaves, parts):
    """Each rank's piece: dict(elements (global ids in the local order: boundary_first),
    n_boundary (the first n_boundary of them touch a shared node), nodes (global ids, sorted),
    tri (local, reference connectivity), slaves (local (master, slave) pairs), owned (local
    bool: this rank is the lowest of the node's holders), halo {rank q: local indices of the
    nodes shared with q, in global order}).  Slaves are local wherever their element is and
    never shared: they move with their master (Solver._sync_slaves)."""
    tri = np.asarray(tri, dtype=np.int64)
    tri_solver = np.asarray(tri_solver, dtype=np.int64)
    n_nodes = int(max(tri.max(), tri_solver.max())) + 1
    n_parts = int(parts.max()) + 1
    h_node, h_rank = node_holders(tri_solver, parts)
    shared = np.bincount(h_node, minlength=n_nodes)[h_node] > 1
    # the owner: the lowest rank holding the node (a slave through its own elements)
    a_node, a_rank = node_holders(np.concatenate([tri, tri_solver], axis=1), np.asarray(parts))
    owner = np.full(n_nodes, n_parts, dtype=np.int64)
    np.minimum.at(owner, a_node, a_rank)
    out = []
    for r in range(n_parts):
        mine = h_node[shared & (h_rank == r)]
        shared_here = np.zeros(n_nodes, dtype=bool)
        shared_here[mine] = True
        els, n_boundary = boundary_first(np.flatnonzero(parts == r), tri_solver, shared_here)
        nodes = np.unique(np.concatenate([tri[els].ravel(), tri_solver[els].ravel()]))
        g2l = np.full(n_nodes, -1, dtype=np.int64)
        g2l[nodes] = np.arange(nodes.size)
        sl = slaves[(g2l[slaves[:, 1]] >= 0)] if len(slaves) else np.zeros((0, 2), np.int64)
        halo = {}
        for q in range(n_parts):
            if q != r:
                both = np.intersect1d(mine, h_node[shared & (h_rank == q)])
                if both.size:
                    halo[q] = g2l[both]
        out.append({"elements": els, "n_boundary": n_boundary, "nodes": nodes, "tri": g2l[tri[els]].astype(np.int32),
                    "slaves": g2l[sl].reshape(-1, 2), "owned": owner[nodes] == r, "halo": halo})
    return out


def nonlocal_pieces(nl, parts, pcs, n_points):
    """Each piece's share of the nonlocal driving strain (continuum.nonlocal_strain): its own law
    points' neighbour lists over its points and its ghost points (`nonlocal_strain.local_tuple`),
    and the exchange that fills the ghosts' strains each step: recv {rank q: positions in the
    piece's extended point order of the ghosts q owns}, send {rank q: positions in the piece's own
    point order of the points q's ghosts are}, both in ascending global number.  n_points: law
    points per element (1, or 3 for 6-node triangles; point k of element e is n_points e + k)."""
    from ..nonlocal_strain import local_tuple
    parts = np.asarray(parts, dtype=np.int64)
    n_global = parts.size * n_points
    rows = [(n_points * np.asarray(p["elements"], dtype=np.int64)[:, None] + np.arange(n_points)).ravel() for p in pcs]
    owner = np.repeat(parts, n_points)                   # the rank of every law point
    orders = [np.argsort(rw, kind="stable") for rw in rows]     # to look global numbers up in each piece
    out = [{"send": {}, "recv": {}} for _ in pcs]
    for r, rw in enumerate(rows):
        out[r]["nl"], ghosts = local_tuple(nl, rw, n_global)
        for q in np.unique(owner[ghosts]):
            q = int(q)
            gids = ghosts[owner[ghosts] == q]            # ascending
            out[r]["recv"][q] = rw.size + np.searchsorted(ghosts, gids)
            out[q]["send"][r] = orders[q][np.searchsorted(rows[q], gids, sorter=orders[q])]
    return out
