"""Triangle meshes for the explicit solver: generation (scikit-fem), reading (meshio), named
node / edge / element sets (physical groups or geometric predicates), periodic pairing and the
splitting of a mesh into bodies that touch at an interface (for contact).

A Mesh is plain arrays (scikit-fem style): X (n_nodes, 2) float64, tri (n_el, 3) int32,
counter-clockwise; node_sets / edge_sets / elem_sets are dicts of index arrays.

Order 2 (6-node triangles, T6): tri (n_el, 6) in the VTK / gmsh order, corners c0, c1, c2
(counter-clockwise), then the midside nodes mid(c0, c1), mid(c1, c2), mid(c2, c0); its edges,
and its edge sets, are (k, 3) rows (a, b, mid).  `to_quadratic` makes one from a P1 mesh.
"""
import ast
from dataclasses import dataclass, field

import numpy as np


class MeshError(ValueError):
    """Bad mesh input or set definition (the message names what and where)."""


@dataclass
class Mesh:
    X: np.ndarray
    tri: np.ndarray
    node_sets: dict = field(default_factory=dict)
    edge_sets: dict = field(default_factory=dict)
    elem_sets: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)   # e.g. empty physical groups of a mesh file

    def __post_init__(self):
        self.X = np.ascontiguousarray(self.X[:, :2], dtype=np.float64)
        self.tri = np.ascontiguousarray(self.tri, dtype=np.int32)
        orient_ccw(self.X, self.tri)

    @property
    def order(self):
        """1 for 3-node, 2 for 6-node triangles (the number of columns of tri decides)."""
        return 2 if self.tri.shape[1] == 6 else 1

    @property
    def n_nodes(self):
        return self.X.shape[0]

    @property
    def n_elements(self):
        return self.tri.shape[0]

    def centroids(self):
        """(n_el, 2) corner means, one coordinate column at a time (no (n_el, 3, 2) gather)."""
        t = self.tri
        c = np.empty((t.shape[0], 2))
        for d in range(2):
            x = self.X[:, d]
            c[:, d] = (x[t[:, 0]] + x[t[:, 1]] + x[t[:, 2]]) / 3.0
        return c

    def boundary_edges(self):
        return boundary_edges(self.tri)


def orient_ccw(X, tri):
    """Make every triangle counter-clockwise (positive reference area), in place (a 6-node
    triangle swaps c1, c2 and so mid(c0, c1), mid(c2, c0))."""
    if tri.shape[1] not in (3, 6):
        raise MeshError(f"triangles need 3 or 6 nodes, got {tri.shape[1]} columns")
    p = X[tri[:, :3]]
    a2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    if np.any(a2 == 0.0):
        raise MeshError(f"mesh has {int(np.sum(a2 == 0))} degenerate (zero-area) triangles")
    flip = a2 < 0
    tri[flip, 1], tri[flip, 2] = tri[flip, 2].copy(), tri[flip, 1].copy()
    if tri.shape[1] == 6:
        tri[flip, 3], tri[flip, 5] = tri[flip, 5].copy(), tri[flip, 3].copy()


# the element edges as local node indices (a, b) and, for 6-node triangles, their midside node
EDGE_CORNERS = ((0, 1), (1, 2), (2, 0))
EDGE_MID = (3, 4, 5)


def element_edges(tri):
    """All element edges, (3 n_el, 2) corner pairs (a, b) or (3 n_el, 3) rows (a, b, mid) for
    6-node triangles, edge k of element e at row k n_el + e."""
    cols = [[a, b] + ([m] if tri.shape[1] == 6 else []) for (a, b), m in zip(EDGE_CORNERS, EDGE_MID)]
    return np.concatenate([tri[:, c] for c in cols])


def boundary_edges(tri):
    """Edges (k, 2) that belong to a single triangle, oriented as in that (ccw) triangle, so the
    outward normal of edge (i, j) is (y_j - y_i, x_i - x_j) / length; (k, 3) rows (a, b, mid)
    for 6-node triangles."""
    e = element_edges(tri)
    if e.shape[0] == 0:
        return np.ascontiguousarray(e)
    # one int64 key per undirected edge, sorted once: an edge is on the boundary when its key
    # differs from both sorted neighbours' (a 1D sort, not a row-wise unique of pairs)
    a, b = e[:, 0].astype(np.int64), e[:, 1].astype(np.int64)
    key = np.minimum(a, b) * (int(max(a.max(), b.max())) + 1) + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    k = key[order]
    single = np.ones(k.size, dtype=bool)
    same = k[1:] == k[:-1]
    single[1:] &= ~same
    single[:-1] &= ~same
    keep = np.zeros(k.size, dtype=bool)
    keep[order[single]] = True
    return np.ascontiguousarray(e[keep])


def to_quadratic(mesh):
    """The 6-node mesh of a 3-node one: one new node at the middle of each unique edge
    (vectorised: one sort of the edge keys), numbered after the corner nodes.  Node and element
    sets are carried over (a node set gains the midside nodes of the edges with both ends in it,
    an edge set's rows become (a, b, mid)); a mesh of order 2 is returned as it is."""
    if mesh.order == 2:
        return mesh
    tri = mesh.tri.astype(np.int64)
    n, n_el = mesh.n_nodes, mesh.n_elements
    a = tri[:, [0, 1, 2]].ravel()
    b = tri[:, [1, 2, 0]].ravel()
    key = np.minimum(a, b) * n + np.maximum(a, b)
    uniq, inv = np.unique(key, return_inverse=True)
    lo, hi = uniq // n, uniq % n
    X = np.concatenate([mesh.X, 0.5 * (mesh.X[lo] + mesh.X[hi])])
    mid = (n + inv).reshape(n_el, 3)
    out = Mesh(X, np.column_stack([tri, mid]), warnings=list(mesh.warnings))

    def mid_of(p, q):
        k = np.minimum(p, q) * n + np.maximum(p, q)
        pos = np.minimum(np.searchsorted(uniq, k), uniq.size - 1)
        ok = uniq[pos] == k
        return n + pos, ok

    for nm, ed in mesh.edge_sets.items():
        ed = np.asarray(ed, dtype=np.int64).reshape(-1, 2)
        m, ok = mid_of(ed[:, 0], ed[:, 1])
        if not ok.all():
            raise MeshError(f"edge set {nm!r}: ({ed[~ok][0, 0]}, {ed[~ok][0, 1]}) is not an edge of any element")
        out.edge_sets[nm] = np.column_stack([ed, m])
    for nm, s in mesh.node_sets.items():
        inside = np.zeros(n, dtype=bool)
        inside[np.asarray(s, dtype=np.int64)] = True
        extra = n + np.flatnonzero(inside[lo] & inside[hi])
        out.node_sets[nm] = np.concatenate([np.asarray(s, dtype=np.int64), extra])
    out.elem_sets = dict(mesh.elem_sets)
    return out


# --- generators -----------------------------------------------------------------------------

RECTANGLE_PATTERNS = ("diagonal", "crossed")


def rectangle(x0, x1, y0, y1, nx, ny, pattern="diagonal"):
    """nx x ny squares (rectangles): "diagonal", two triangles each, all cut along the same
    diagonal (scikit-fem MeshTri.init_tensor); "crossed", four each, cut by both diagonals with a
    node added at the centre (no preferred diagonal: the mesh is symmetric under x -> -x and
    y -> -y, so a crack band has no 45-degree mesh line to follow on one side only)."""
    if pattern not in RECTANGLE_PATTERNS:
        raise MeshError(f"rectangle pattern must be one of {RECTANGLE_PATTERNS}, got {pattern!r}")
    import skfem
    xs, ys = np.linspace(x0, x1, int(nx) + 1), np.linspace(y0, y1, int(ny) + 1)
    if pattern == "diagonal":
        m = skfem.MeshTri.init_tensor(xs, ys)
        return Mesh(m.p.T.copy(), m.t.T.copy())
    return crossed_rectangle(xs, ys)


def crossed_rectangle(xs, ys):
    """The "crossed" pattern of `rectangle` on the grid lines xs, ys: corner nodes first (row by
    row), then one centre node per square; each square's four triangles (corner, corner, centre),
    counter-clockwise."""
    nx, ny = xs.size - 1, ys.size - 1
    gx, gy = np.meshgrid(xs, ys)
    cx, cy = np.meshgrid(0.5 * (xs[1:] + xs[:-1]), 0.5 * (ys[1:] + ys[:-1]))
    X = np.concatenate([np.column_stack([gx.ravel(), gy.ravel()]), np.column_stack([cx.ravel(), cy.ravel()])])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    i, j = i.ravel(), j.ravel()
    sw, se = j * (nx + 1) + i, j * (nx + 1) + i + 1
    nw, ne = sw + nx + 1, se + nx + 1
    c = (ny + 1) * (nx + 1) + j * nx + i
    tri = np.concatenate([np.column_stack(t) for t in ((sw, se, c), (se, ne, c), (ne, nw, c), (nw, sw, c))])
    return Mesh(X, tri)


def remove_elements(mesh, drop):
    """A new mesh without the elements flagged in `drop` (and without the nodes left unused)."""
    keep = ~np.asarray(drop, dtype=bool)
    tri = mesh.tri[keep]
    used = np.zeros(mesh.n_nodes, dtype=bool)
    used[tri.ravel()] = True
    new_id = np.cumsum(used) - 1
    return Mesh(mesh.X[used], new_id[tri])


def cut_holes(mesh, holes):
    """Remove the elements whose centroid lies in any circle (xc, yc, r) (a staircase cavity on a
    structured mesh, e.g. an explosive's borehole)."""
    c = mesh.centroids()
    drop = np.zeros(mesh.n_elements, dtype=bool)
    for xc, yc, r in holes:
        drop |= (c[:, 0] - xc) ** 2 + (c[:, 1] - yc) ** 2 < r * r
    if drop.all():
        raise MeshError("holes remove every element")
    return remove_elements(mesh, drop)


def disk(radius, n_rings, x0=0.0, y0=0.0):
    """Structured polar disk: n_rings rings, ring k has 6 k nodes (near-equilateral triangles
    of size radius / n_rings everywhere), triangulated ring by ring."""
    n_rings = int(n_rings)
    if n_rings < 1:
        raise MeshError(f"disk needs n_rings >= 1, got {n_rings}")
    pts = [np.zeros((1, 2))]
    for k in range(1, n_rings + 1):
        a = 2 * np.pi * np.arange(6 * k) / (6 * k)
        pts.append(k / n_rings * radius * np.column_stack([np.cos(a), np.sin(a)]))
    X = np.concatenate(pts) + np.array([x0, y0])
    import scipy.spatial
    tri = scipy.spatial.Delaunay(X).simplices
    return Mesh(X, tri)


_READ_TYPES = ("triangle", "line", "triangle6", "line3", "vertex")   # cell blocks read; any other is refused
_DIMS = {"line": 1, "line3": 1, "triangle": 2, "triangle6": 2, "vertex": 0}


def read(path):
    """Any 2D triangle mesh meshio reads (.msh with physical groups, .vtu, ...).  Physical
    groups become sets: lines -> edge and node sets, triangles -> element sets, points -> node sets.

    6-node triangles ("triangle6", with "line3" physical groups: (a, b, mid) edge rows) give an
    order-2 mesh.  Refused (MeshError): cells other than 3- or 6-node triangles, lines and points
    (quads, tetrahedra are not silently dropped), 3- and 6-node triangles mixed in one file,
    points off a plane z = const, non-finite
    coordinates, node indices outside the point list.  A named physical group without cells is
    reported in mesh.warnings."""
    import meshio
    try:
        m = meshio.read(str(path))
    except Exception as exc:  # meshio raises several types
        raise MeshError(f"{path}: cannot read mesh: {exc}") from None
    points = np.asarray(m.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] == 0 or points.shape[1] < 2:
        raise MeshError(f"{path}: expected 2D or 3D point coordinates, got an array of shape {points.shape}")
    if not np.isfinite(points).all():
        raise MeshError(f"{path}: {int(np.sum(~np.isfinite(points).all(axis=1)))} points have non-finite coordinates")
    if points.shape[1] > 2:
        z = points[:, 2:]
        span = max(float(np.ptp(points[:, 0])), float(np.ptp(points[:, 1])))
        if np.ptp(z, axis=0).max() > 1e-9 * max(span, 1e-300):
            raise MeshError(f"{path}: the points are not in a plane z = const (z from {z.min():.6g} to {z.max():.6g}); "
                            "only 2D meshes (plane strain, x-y plane) are supported")
    other = sorted({b.type for b in m.cells if b.type not in _READ_TYPES})
    if other:
        counts = {t: sum(len(b.data) for b in m.cells if b.type == t) for t in other}
        raise MeshError(f"{path}: cells of type {', '.join(f'{t!r} ({counts[t]})' for t in other)} are not supported: "
                        "only 3- or 6-node triangles (with lines and points for physical groups); "
                        "mesh with triangles, e.g. gmsh -2 -order 1 (or 2) without recombination")
    kinds = sorted({b.type for b in m.cells if b.type in ("triangle", "triangle6") and len(b.data)})
    if len(kinds) > 1:
        raise MeshError(f"{path}: both 3-node and 6-node triangles in one mesh; expected one element order")
    n_pts = points.shape[0]
    for b in m.cells:
        d = np.asarray(b.data)
        if d.size and (d.min() < 0 or d.max() >= n_pts):
            bad = int(d.min()) if d.min() < 0 else int(d.max())
            raise MeshError(f"{path}: a {b.type} refers to node index {bad}, outside the {n_pts} points (0..{n_pts - 1})")
    names = {}
    for name, (tag, dim) in (m.field_data or {}).items():
        names[(int(dim), int(tag))] = name
    phys = m.cell_data.get("gmsh:physical")
    tris, tri_tags, line_sets, node_sets = [], [], {}, {}
    used_tags = set()
    n_tri = 0
    for b, block in enumerate(m.cells):
        tags = phys[b] if phys is not None else None
        if tags is not None:
            used_tags |= {(_DIMS[block.type], int(t)) for t in np.unique(tags)}
        if block.type in ("triangle", "triangle6"):
            tris.append(block.data)
            if tags is not None:
                tri_tags.append((n_tri, tags))
            n_tri += len(block.data)
        elif block.type in ("line", "line3") and tags is not None:
            for tag in np.unique(tags):
                nm = names.get((1, int(tag)), f"line_{int(tag)}")
                line_sets.setdefault(nm, []).append(block.data[tags == tag])
        elif block.type == "vertex" and tags is not None:
            for tag in np.unique(tags):
                nm = names.get((0, int(tag)), f"point_{int(tag)}")
                node_sets.setdefault(nm, []).append(block.data[tags == tag].ravel())
    if not tris:
        raise MeshError(f"{path}: no triangles in the mesh (only 3- and 6-node triangles are supported)")
    mesh = Mesh(points, np.concatenate(tris))
    if mesh.order == 2:
        from .kernels_t6 import inverted_elements
        bad = inverted_elements(mesh.X, mesh.tri)
        if bad.size:
            raise MeshError(f"{path}: {bad.size} 6-node triangles fold over (the map from the reference triangle has a "
                            f"non-positive Jacobian), the first element {int(bad[0])}; expected midside nodes between "
                            "their corners")
    for (dim, tag), nm in sorted(names.items()):
        if (dim, tag) not in used_tags:
            mesh.warnings.append(f"{path}: physical group {nm!r} (dimension {dim}, tag {tag}) has no cells")
    for off, tags in tri_tags:
        for tag in np.unique(tags):
            nm = names.get((2, int(tag)), f"region_{int(tag)}")
            mesh.elem_sets[nm] = np.concatenate([mesh.elem_sets.get(nm, np.empty(0, int)),
                                                 off + np.nonzero(tags == tag)[0]])
    for nm, parts in line_sets.items():
        ed = np.concatenate(parts)
        mesh.edge_sets[nm] = _orient_edges(mesh, ed)
        mesh.node_sets[nm] = np.unique(ed)
    for nm, parts in node_sets.items():
        mesh.node_sets[nm] = np.unique(np.concatenate(parts))
    return mesh


def _orient_edges(mesh, edges):
    """Orient given boundary edges like the boundary edges of the mesh (outward normal rule);
    (a, b, mid) rows keep their midside node last."""
    bnd = mesh.boundary_edges()
    lookup = {(int(r[0]), int(r[1])): True for r in bnd}
    out = []
    for r in edges:
        a, b = r[0], r[1]
        out.append((a, b, *r[2:]) if (int(a), int(b)) in lookup else (b, a, *r[2:]))
    return np.array(out, dtype=np.int64).reshape(-1, np.shape(edges)[1] if len(edges) else 2)


# --- sets from predicates -------------------------------------------------------------------

_ALLOWED_FUNCS = {"abs": np.abs, "sqrt": np.sqrt, "hypot": np.hypot, "minimum": np.minimum, "maximum": np.maximum}
_ARITY = {"abs": 1, "sqrt": 1, "hypot": 2, "minimum": 2, "maximum": 2}   # a third positional of a ufunc is `out`
_ALLOWED_NODES = (ast.Expression, ast.BoolOp, ast.BinOp, ast.UnaryOp, ast.Compare, ast.Name, ast.Load,
                  ast.Constant, ast.Call, ast.And, ast.Or, ast.Not, ast.Add, ast.Sub, ast.Mult, ast.Div,
                  ast.Pow, ast.USub, ast.UAdd, ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
MAX_EXPRESSION_CHARS = 2000


def parse_expression(text, where="expression"):
    """Check a restricted arithmetic/boolean expression in x, y (numbers, + - * / **, comparisons,
    and/or/not, abs sqrt (one argument), hypot minimum maximum (two)).  Returns a function
    (x, y) -> bool array that evaluates on copies of x and y (the caller's arrays, e.g. the mesh
    coordinates, are never written); any failure, and a result that is not true/false, is a
    MeshError naming `where`."""
    if len(text) > MAX_EXPRESSION_CHARS:
        raise MeshError(f"{where}: expression of {len(text)} characters; at most {MAX_EXPRESSION_CHARS}")
    shown = repr(text) if len(text) <= 80 else repr(text[:77] + "...")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise MeshError(f"{where}: cannot parse {shown}: {exc.msg}") from None
    except (RecursionError, MemoryError, ValueError) as exc:
        raise MeshError(f"{where}: cannot parse {shown}: nested too deeply or too long ({type(exc).__name__})") from None
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED_NODES):
            raise MeshError(f"{where}: {type(node).__name__} is not allowed in {shown}")
        if isinstance(node, ast.Name) and node.id not in ("x", "y") and node.id not in _ALLOWED_FUNCS:
            raise MeshError(f"{where}: unknown name {node.id!r} in {shown} (use x, y, "
                            f"{', '.join(sorted(_ALLOWED_FUNCS))})")
        if isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id in _ALLOWED_FUNCS):
                raise MeshError(f"{where}: only {sorted(_ALLOWED_FUNCS)} may be called in {shown}")
            n = _ARITY[node.func.id]
            if len(node.args) != n or node.keywords:
                raise MeshError(f"{where}: {node.func.id}() takes {n} argument{'s' * (n > 1)}, "
                                f"got {len(node.args) + len(node.keywords)} in {shown}")
        if isinstance(node, ast.Constant) and (isinstance(node.value, bool) or not isinstance(node.value, (int, float))):
            raise MeshError(f"{where}: constant {node.value!r} is not a number in {shown}")

    def ev(node, x, y):
        if isinstance(node, ast.Expression):
            return ev(node.body, x, y)
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return {"x": x, "y": y}[node.id]
        if isinstance(node, ast.UnaryOp):
            o = ev(node.operand, x, y)
            return np.logical_not(o) if isinstance(node.op, ast.Not) else (-o if isinstance(node.op, ast.USub) else o)
        if isinstance(node, ast.BinOp):
            a, b = ev(node.left, x, y), ev(node.right, x, y)
            return {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
                    ast.Pow: np.power}[type(node.op)](a, b)
        if isinstance(node, ast.BoolOp):
            vals = [ev(v, x, y) for v in node.values]
            f = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
            r = vals[0]
            for v in vals[1:]:
                r = f(r, v)
            return r
        if isinstance(node, ast.Compare):
            left = ev(node.left, x, y)
            r = True
            for op, comp in zip(node.ops, node.comparators):
                right = ev(comp, x, y)
                r = np.logical_and(r, {ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater,
                                       ast.GtE: np.greater_equal, ast.Eq: np.equal,
                                       ast.NotEq: np.not_equal}[type(op)](left, right))
                left = right
            return r
        return _ALLOWED_FUNCS[node.func.id](*[ev(a, x, y) for a in node.args])   # ast.Call (checked above)

    def fn(x, y):
        x = np.array(x, dtype=np.float64)          # copies: the expression never sees the caller's arrays
        y = np.array(y, dtype=np.float64)
        try:
            with np.errstate(all="ignore"):        # 1/0 -> inf, sqrt(-1) -> nan: comparisons are then false
                r = np.asarray(ev(tree, x, y))
        except (ArithmeticError, ValueError, TypeError, MemoryError, RecursionError) as exc:
            raise MeshError(f"{where}: evaluating {shown} failed: {type(exc).__name__}: {exc}") from None
        if r.dtype != bool:
            raise MeshError(f"{where}: {shown} gives numbers, not true/false; write a condition, "
                            "e.g. \"hypot(x, y) < 0.1\"")
        return np.broadcast_to(r, np.shape(x)).copy()

    return fn


BOX_KEYS = ("x_min", "x_max", "y_min", "y_max")


def predicate(spec, where, tol):
    """A set predicate from a case-file spec: {x_min, x_max, y_min, y_max} box (any subset; the
    bounds are widened by tol so that nodes on them count) or {expr = "..."}."""
    if "expr" in spec:
        return parse_expression(spec["expr"], where)

    def fn(x, y):
        m = np.ones(np.shape(x), dtype=bool)
        if "x_min" in spec:
            m &= x >= spec["x_min"] - tol
        if "x_max" in spec:
            m &= x <= spec["x_max"] + tol
        if "y_min" in spec:
            m &= y >= spec["y_min"] - tol
        if "y_max" in spec:
            m &= y <= spec["y_max"] + tol
        return m

    return fn


def typical_size(mesh):
    p = mesh.X[mesh.tri]
    return float(np.median(np.linalg.norm(p[:, 1] - p[:, 0], axis=1)))


def add_set(mesh, name, spec, where):
    """Define node set `name` (and its boundary edges, and the elements whose centroid matches)
    from a predicate spec."""
    fn = predicate(spec, where, 1e-6 * typical_size(mesh))
    nodes = np.nonzero(fn(mesh.X[:, 0], mesh.X[:, 1]))[0]
    c = mesh.centroids()
    elems = np.nonzero(fn(c[:, 0], c[:, 1]))[0]
    bnd = mesh.boundary_edges()
    inside = np.zeros(mesh.n_nodes, dtype=bool)
    inside[nodes] = True
    edges = bnd[inside[bnd[:, 0]] & inside[bnd[:, 1]]]       # by the corners (a 6-node edge keeps its mid)
    if nodes.size == 0 and elems.size == 0:
        raise MeshError(f"{where}: set {name!r} selects no node and no element")
    mesh.node_sets[name] = nodes
    mesh.edge_sets[name] = edges
    mesh.elem_sets[name] = elems


# --- periodic sides and bodies --------------------------------------------------------------

def periodic_pairs(mesh, tol=None):
    """Pairs (left, right) of nodes on the mesh's x_min and x_max sides at equal y."""
    tol = 1e-6 * typical_size(mesh) if tol is None else tol
    x = mesh.X[:, 0]
    left = np.nonzero(np.abs(x - x.min()) <= tol)[0]
    right = np.nonzero(np.abs(x - x.max()) <= tol)[0]
    # equal y (nodes duplicated at a contact interface): the lower id first on both sides
    y = mesh.X[:, 1]
    for side, nodes in (("x_min", left), ("x_max", right)):
        # a periodic side is straight and spans the whole height (a disk's extreme points do not)
        if nodes.size < 2 or np.ptp(y[nodes]) < np.ptp(y) - tol:
            raise MeshError(f"periodic sides: the mesh's {side} side is not a straight side over its whole height "
                            f"({nodes.size} nodes at x = {x.min() if side == 'x_min' else x.max():.6g} spanning "
                            f"{np.ptp(y[nodes]) if nodes.size else 0.0:.6g} of a height {np.ptp(y):.6g})")
    left = left[np.lexsort((left, mesh.X[left, 1]))]
    right = right[np.lexsort((right, mesh.X[right, 1]))]
    if left.size != right.size or np.any(np.abs(mesh.X[left, 1] - mesh.X[right, 1]) > tol):
        raise MeshError("periodic sides: the nodes on x_min and x_max do not pair up at equal y "
                        f"({left.size} and {right.size} nodes)")
    return np.column_stack([left, right])


def split_body(mesh, elems):
    """Duplicate the nodes shared by element set `elems` (a body) and the other elements, so the
    body can separate.  Returns (new mesh, pairs (k, 2): (node of the rest, node of the body),
    normals (k, 2) pointing out of the rest into the body)."""
    elems = np.asarray(elems)
    in_body = np.zeros(mesh.n_elements, dtype=bool)
    in_body[elems] = True
    n_rest = np.zeros(mesh.n_nodes, dtype=bool)
    n_body = np.zeros(mesh.n_nodes, dtype=bool)
    n_rest[mesh.tri[~in_body].ravel()] = True
    n_body[mesh.tri[in_body].ravel()] = True
    shared = np.nonzero(n_rest & n_body)[0]
    if shared.size == 0:
        raise MeshError("contact body: the body shares no node with the rest of the mesh")
    new_id = np.arange(mesh.n_nodes)
    new_id[shared] = mesh.n_nodes + np.arange(shared.size)
    tri = mesh.tri.copy()
    tri[in_body] = new_id[tri[in_body]]
    X = np.concatenate([mesh.X, mesh.X[shared]])
    # normals: outward normals of the rest's boundary edges on the interface, averaged per node
    rest_edges = boundary_edges(tri[~in_body])
    on = np.zeros(X.shape[0], dtype=bool)
    on[shared] = True
    ie = rest_edges[on[rest_edges].all(axis=1)]
    nrm = np.zeros((X.shape[0], 2))
    d = X[ie[:, 1]] - X[ie[:, 0]]
    en = np.column_stack([d[:, 1], -d[:, 0]])
    for col in range(ie.shape[1]):          # the end nodes (and a 6-node edge's midside node)
        np.add.at(nrm, ie[:, col], en)
    nn = nrm[shared]
    nn /= np.linalg.norm(nn, axis=1, keepdims=True)
    out = Mesh(X, tri)
    out.X, out.tri = X, tri
    for nm, s in mesh.elem_sets.items():
        out.elem_sets[nm] = s
    for nm, s in mesh.node_sets.items():
        # a set node on the interface belongs to both sides
        extra = new_id[np.intersect1d(s, shared)]
        out.node_sets[nm] = np.concatenate([s, extra])
    for nm, ed in mesh.edge_sets.items():
        out.edge_sets[nm] = ed
    return out, np.column_stack([shared, new_id[shared]]), nn
