"""Nonlocal driving strain of the Griffith growth ([material.griffith] nonlocal_radius R;
docs/model.md section 6): the strain that drives Eq. 2 in element e is

    E_bar(e) = sum_j w_ej E(j),   w_ej = A_j (1 - (r_ej / R)^2)^2 / sum_j A_j (1 - (r_ej / R)^2)^2,

over the elements j whose centroid lies within R of e's (r_ej the centroids' distance, across
the periodic sides when the mesh has them; the bell weights of integral nonlocal damage models,
normalised per element so that a uniform strain is its own average, the boundary's elements
included).  The stress stays that of the element's own strain.  A band then softens over a
width set by R, whatever the element size: the regularisation needs R to span a few elements.

Cost: the average is a sparse product, one pass over each element's neighbours, so it runs only
where the growth could start.  The elements are sorted into square cells of side >= R; every
neighbour of e lies in the 3 x 3 cells around e's.  E_bar's largest principal strain and Mohr
radius are at most the largest of its neighbours' own (both are convex in the strain and the
weights are a convex combination), so with the cells' maxima of those two, an element whose
Griffith bound (law.griffith_bound, its own A and B) stays below 1 over them cannot grow: it
keeps its own strain (whose bound is lower still) and skips the average.

The neighbour lists are sized before they are built (`estimate_entries`); a radius that would
need more than MAX_ENTRIES entries is refused with the figure.
"""
import math

import numpy as np
from numba import njit, prange

MAX_ENTRIES = 50_000_000          # neighbour entries (12 bytes each): ~600 MB


class NonlocalError(ValueError):
    """A nonlocal radius that this mesh cannot take (too many neighbours, wrong element kind)."""


def estimate_entries(area, radius):
    """Neighbour entries of the bell average over a mesh of element areas `area`: n_el x the
    number of elements of mean area in a disk of the radius (plus the element itself)."""
    return int(area.shape[0] * (math.pi * radius * radius / float(np.mean(area)) + 1.0))


def bell_weights(centroids, area, radius, period_x=None):
    """CSR (ptr, idx, wts) of the normalised bell weights w_ej (module docstring) over the
    elements within `radius` of each element's centroid, across x = 0 / period_x when given.
    Raises NonlocalError when the lists would exceed MAX_ENTRIES."""
    import scipy.spatial
    n = centroids.shape[0]
    need = estimate_entries(area, radius)
    if need > MAX_ENTRIES:
        raise NonlocalError(f"a nonlocal radius of {radius:g} m needs about {need:.3g} neighbour entries on this mesh "
                            f"({n} elements), more than the {MAX_ENTRIES:.3g} allowed: take a smaller radius")
    P = np.array(centroids, dtype=np.float64)
    box = None
    if period_x is not None:
        lo = P[:, 1].min()
        P[:, 0] = np.mod(P[:, 0] - P[:, 0].min(), period_x)
        P[:, 1] -= lo
        box = (period_x, 2.0 * (P[:, 1].max() + radius) + 1.0)   # periodic in x only: y's box far wider
    tree = scipy.spatial.cKDTree(P, boxsize=box)
    pairs = tree.sparse_distance_matrix(tree, radius, output_type="coo_matrix")
    i, j, r = pairs.row.astype(np.int64), pairs.col.astype(np.int64), pairs.data
    # the element itself once (the coo output holds the diagonal, a dok one would drop it)
    other = i != j
    i, j, r = i[other], j[other], r[other]
    i = np.concatenate([i, np.arange(n)])
    j = np.concatenate([j, np.arange(n)])
    r = np.concatenate([r, np.zeros(n)])
    order = np.lexsort((j, i))
    i, j, r = i[order], j[order], r[order]
    w = area[j] * (1.0 - (r / radius) ** 2) ** 2
    total = np.bincount(i, weights=w, minlength=n)
    ptr = np.zeros(n + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(np.bincount(i, minlength=n))
    return ptr, j.astype(np.int32), np.ascontiguousarray(w / total[i])


def cells(centroids, radius, period_x=None):
    """The screening's cells: (cell_of (n_el,) int64, grid = [nx, ny, wrap_x]) with square-ish
    cells of sides >= radius over the centroids' box (nx cells exactly tiling the period when
    periodic, so that the 3 x 3 block wraps), and no more cells than points: a radius far below
    the spacing takes larger cells (the screen stays valid, only looser)."""
    P = np.asarray(centroids, dtype=np.float64)
    x0, y0 = P.min(axis=0)
    span_x = period_x if period_x is not None else max(float(np.ptp(P[:, 0])), radius)
    span_y = max(float(np.ptp(P[:, 1])), radius)
    nx = min(span_x / radius, float(P.shape[0]))
    ny = min(span_y / radius, float(P.shape[0]))
    shrink = min(1.0, math.sqrt(P.shape[0] / max(nx * ny, 1.0)))
    nx = max(1, int(nx * shrink))
    ny = max(1, int(ny * shrink))
    ix = np.minimum(((P[:, 0] - x0) / (span_x / nx)).astype(np.int64), nx - 1)
    iy = np.minimum(((P[:, 1] - y0) / (span_y / ny)).astype(np.int64), ny - 1)
    return np.ascontiguousarray(iy * nx + ix), np.array([nx, ny, 1 if period_x is not None else 0], dtype=np.int64)


def build(centroids, area, radius, period_x=None):
    """The nonlocal tuple kernels.run_steps takes in geo: (ptr, idx, wts, cell_of, grid, cell
    maxima (n_cells, 2), own strains (n_el, 3), own (e1+, Mohr radius) (n_el, 2))."""
    ptr, idx, wts = bell_weights(centroids, area, radius, period_x)
    cell_of, grid = cells(centroids, radius, period_x)
    n = centroids.shape[0]
    return (ptr, idx, wts, cell_of, grid, np.zeros((int(grid[0] * grid[1]), 2)), np.zeros((n, 3)), np.zeros((n, 2)))


def local_tuple(nl, rows, n_global):
    """A distributed piece's nonlocal tuple from the global one `nl` (`build`): its own points
    `rows` (global numbers, in the piece's order) first, then its ghost points, the other points
    their neighbourhoods reach, ascending; each own point's neighbour list is the global one, in
    the same order and with the same weights (so a piece's averages are the serial run's, bit for
    bit), renumbered into that extended order.  Returns (tuple, ghosts (global numbers))."""
    ptr, idx, wts, cell_of, grid = nl[:5]
    rows = np.asarray(rows, dtype=np.int64)
    lens = ptr[rows + 1] - ptr[rows]
    start = np.repeat(ptr[rows], lens)
    offset = np.arange(int(lens.sum())) - np.repeat(np.cumsum(lens) - lens, lens)
    take = start + offset
    nbr = idx[take].astype(np.int64)
    mine = np.zeros(n_global, dtype=bool)
    mine[rows] = True
    ghosts = np.unique(nbr[~mine[nbr]])
    ext = np.concatenate([rows, ghosts])
    g2x = np.full(n_global, -1, dtype=np.int64)
    g2x[ext] = np.arange(ext.size)
    lptr = np.zeros(rows.size + 1, dtype=np.int64)
    lptr[1:] = np.cumsum(lens)
    m = ext.size
    return ((lptr, g2x[nbr].astype(np.int32), np.ascontiguousarray(wts[take]), np.ascontiguousarray(cell_of[ext]),
             grid.copy(), np.zeros_like(nl[5]), np.zeros((m, 3)), np.zeros((m, 2))), ghosts)


def off():
    """The nonlocal tuple of a local law (every array empty; one compiled signature for both)."""
    z = np.zeros((0, 2))
    return (np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros(0), np.zeros(0, np.int64), np.zeros(3, np.int64),
            z, np.zeros((0, 3)), z)


@njit(cache=True, inline="always")
def principal_and_radius(E11, E22, G12):
    """(max(e1, 0), r): the largest principal strain's tensile part and Mohr's radius."""
    m = 0.5 * (E11 + E22)
    r = math.sqrt(0.25 * (E11 - E22) ** 2 + 0.25 * G12 * G12)
    return max(m + r, 0.0), r


@njit(cache=True, inline="always")
def neighbourhood_maxima(c, grid, cmax):
    """The largest cell maxima (e1+, r) over the 3 x 3 cells around cell c."""
    nx, ny, wrap = grid[0], grid[1], grid[2]
    cx, cy = c % nx, c // nx
    m1 = 0.0
    m2 = 0.0
    for dy in range(-1, 2):
        y = cy + dy
        if y < 0 or y >= ny:
            continue
        for dx in range(-1, 2):
            x = cx + dx
            if wrap == 1:
                x %= nx
            elif x < 0 or x >= nx:
                continue
            k = y * nx + x
            m1 = max(m1, cmax[k, 0])
            m2 = max(m2, cmax[k, 1])
    return m1, m2


@njit(cache=True, parallel=True)
def driving_strains(own, nl, gvoigt, Ed):
    """E_bar into Ed (n_el, 3) from the elements' own strains `own` (module docstring): the cells'
    maxima first (serial, one pass), then per element either its own strain (its bound over the
    neighbourhood maxima is below 1) or the bell average over its neighbours.

    `own` may hold more points than Ed, its first Ed.shape[0] rows being Ed's: a distributed run's
    piece keeps its ghost points (other ranks' points within the radius of its own, received each
    step, `local_tuple`) after its own; they enter the averages and the cells' maxima, and get no
    driving strain of their own."""
    ptr, idx, wts, cell_of, grid, cmax, _, er = nl
    n = own.shape[0]
    for e in prange(n):
        er[e, 0], er[e, 1] = principal_and_radius(own[e, 0], own[e, 1], own[e, 2])
    cmax[:] = 0.0
    for e in range(n):
        c = cell_of[e]
        cmax[c, 0] = max(cmax[c, 0], er[e, 0])
        cmax[c, 1] = max(cmax[c, 1], er[e, 1])
    for e in prange(Ed.shape[0]):
        m1, m2 = neighbourhood_maxima(cell_of[e], grid, cmax)
        A, B = gvoigt[e, 6], gvoigt[e, 7]
        if A * m1 * m1 < 1.0 and B * m2 * m2 < 1.0:
            Ed[e, 0], Ed[e, 1], Ed[e, 2] = own[e, 0], own[e, 1], own[e, 2]
            continue
        s11 = s22 = s12 = 0.0
        for p in range(ptr[e], ptr[e + 1]):
            j = idx[p]
            wj = wts[p]
            s11 += wj * own[j, 0]
            s22 += wj * own[j, 1]
            s12 += wj * own[j, 2]
        Ed[e, 0], Ed[e, 1], Ed[e, 2] = s11, s22, s12
