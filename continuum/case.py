"""The case file (CASE_DIR/case.toml): schema, validation and --set overrides.

Every key is checked: unknown keys, keys that do not apply to the chosen kind / type / model,
wrong types, missing required keys, non-finite numbers (also inside lists) and out-of-range
values raise CaseError naming the file, the key and what was expected.  The whole schema is the
SCHEMA table below; docs/continuum.md describes it for users.  The size of a generated mesh and
the memory it needs are estimated here, before anything is allocated (`check_size`).
"""
import copy
import hashlib
import math
import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from constitutive import damage, fabric, nonaffine

from .picking import PICK_FRACTION


class CaseError(ValueError):
    """A bad case file: the message names the file, the key and what was expected."""


NUM = (int, float)
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"     # a run name is a file name: no path, no glob characters
MAX_CASE_BYTES = 1 << 20                             # a case file is a page of text
MAX_NESTING = 32                                     # tables / lists inside each other
COORD = (-1e6, 1e6)                                  # m: the range of generated mesh coordinates
MIN_RESOLUTION = 1e-9                                # element size / coordinate magnitude (float64 resolves it)
MAX_ELEMENTS = 4_000_000                             # default of [mesh] max_elements
MEMORY_FRACTION = 0.8                                # default of [mesh] max_memory_gb: this share of the RAM
# bytes of a run (measured peak RSS of runner.run, 2e4 and 1e5 elements): the interpreter and
# libraries, then per element (its nodes included) for the elastic law, plus per bin and element
# for the granular law (beta, the bin stiffnesses, the output's copies)
BASE_BYTES, ELEMENT_BYTES, BIN_BYTES = 250e6, 700, 36


@dataclass(frozen=True)
class Key:
    types: tuple
    default: object = None
    required: bool = False
    doc: str = ""
    choices: tuple = ()
    positive: bool = False
    nonneg: bool = False
    length: int = 0            # for lists: exact length (0: any)
    range: tuple = ()          # (lo, hi): lo <= value <= hi (a physical range)
    items: str = "number"      # for lists: "number", "point" [x, y], "circle" [x, y, r > 0], "table"
    max_items: int = 0         # for lists: at most this many entries (0: any)
    pattern: str = ""          # for strings: a regular expression the whole value must match


def K(types, default=None, doc="", **kw):
    return Key(types if isinstance(types, tuple) else (types,), default, doc=doc, **kw)


def R(types, doc="", **kw):
    return Key(types if isinstance(types, tuple) else (types,), None, required=True, doc=doc, **kw)


FUNCTION = {  # time functions (continuum.bcs)
    "kind": K(str, "constant", "constant | ramp | pulse | table", choices=("constant", "ramp", "pulse", "table")),
    "value": K(NUM, None, "amplitude (constant, ramp, pulse)"),
    "t_rise": K(NUM, None, "ramp: rise time (s)", positive=True),
    "duration": K(NUM, None, "pulse: total duration (s)", positive=True),
    "rise": K(NUM, 0.0, "pulse: rise and fall time (s), at most duration / 2; 0 = rectangular", nonneg=True),
    "t": K(list, None, "table: times (s), non-decreasing"),
    "values": K(list, None, "table: values"),
}
FUNCTION_NEEDS = {"constant": ("value",), "ramp": ("value", "t_rise"), "pulse": ("value", "duration"),
                  "table": ("t", "values")}
FUNCTION_KEYS = {"constant": ("value",), "ramp": ("value", "t_rise"), "pulse": ("value", "duration", "rise"),
                 "table": ("t", "values")}

DAMAGE = {  # constitutive.damage.from_spec
    "kind": R(str, "isotropic | case1 | case2 | tabulated | rotated",
              choices=("isotropic", "case1", "case2", "tabulated", "rotated")),
    "beta0": K(NUM, None, "crack half-width over R (isotropic, case1, case2); every beta < alpha", nonneg=True),
    "beta1": K(NUM, None, "case1: cos^2 amplitude (Eq. 9); case2: the beta of |theta| < phi (Eq. 10)", nonneg=True),
    "phi_deg": K(NUM, None, "case1/case2 angle (degrees)", range=(-360.0, 360.0)),
    "theta_deg": K(list, None, "tabulated: bond angles (degrees)"),
    "beta": K(list, None, "tabulated: beta at theta_deg"),
    "of": K(dict, None, "rotated: the pattern to rotate"),
    "psi_deg": K(NUM, None, "rotated: counter-clockwise rotation (degrees)", range=(-360.0, 360.0)),
}
DAMAGE_NEEDS = {"isotropic": ("beta0",), "case1": ("beta0", "beta1"), "case2": ("beta0", "beta1", "phi_deg"),
                "tabulated": ("theta_deg", "beta"), "rotated": ("of", "psi_deg")}
DAMAGE_KEYS = dict(DAMAGE_NEEDS, case1=("beta0", "beta1", "phi_deg"))

GRIFFITH = {
    "T": R(NUM, "surface energy of the cement (J/m^2), Eq. 2", positive=True),
    "v_max": R(NUM, "crack growth speed limit (m/s)", positive=True),
    "dbeta_max": K(NUM, 0.01, "largest beta change per sub-step", positive=True),
    "band_length": K(NUM, None, "crack-band regularisation length L (m): an element of size h_e = sqrt(2 A_e) "
                     "< L softens along an R-curve (Eq. 2's threshold and strength, then a tail) whose work through "
                     "failure is L / h_e times the brittle drop's, so the energy per unit crack length does not "
                     "grow as the mesh is refined (docs/model.md section 6); default none (the brittle drop)",
                     positive=True, range=(1e-9, 1e6)),
    "band_tail": K(NUM, 0.25, "crack band: the fraction of the threshold force where the brittle drop arrests "
                   "and the tail starts", range=(1e-3, 0.749)),
    "nonlocal_radius": K(NUM, None, "nonlocal regularisation radius R (m): Eq. 2 in an element is driven by the "
                         "bell-weighted average of the strain over the elements within R, so a band's width is set by "
                         "R, not by the element size (under MPI each rank averages over its ghost points; exclusive with band_length; "
                         "docs/model.md section 6); default none (each element's own strain)",
                         positive=True, range=(1e-9, 1e6)),
    "concentration": K(NUM, 1.0, "force concentration c: Eq. 2 sees c times a bin's mean-field bond force (the "
                       "most loaded bond of a granular network's force chains; docs/model.md section 6)",
                       range=(1.0, 100.0)),
}

CONTACT = {
    "kn": R(NUM, "normal spring stiffness of a grain contact, per bond (N/m per unit thickness)", range=(0.0, 1e15)),
    "kt": R(NUM, "tangential spring stiffness of a grain contact, per bond (N/m per unit thickness)",
            range=(0.0, 1e15)),
    "friction": R(NUM, "Coulomb friction coefficient of a grain contact", range=(0.0, 10.0)),
    "touching_fraction": K(NUM, 1.0, "fraction of the bonded pairs whose grains touch (the others carry nothing once "
                           "severed)", range=(0.0, 1.0)),
}

SCHEMA = {
    "case": {
        "name": K(str, "", "a name for the run, used in file names: letters, digits, _ . - (at most 64, starting "
                  "with a letter or digit); default: the case directory's name", pattern=f"(|{NAME_PATTERN})"),
        "description": K(str, "", "free text"),
    },
    "mesh": {
        "kind": R(str, "rectangle | disk | file", choices=("rectangle", "disk", "file")),
        "x_min": K(NUM, 0.0, "rectangle (m)", range=COORD), "x_max": K(NUM, None, "rectangle (m)", range=COORD),
        "y_min": K(NUM, 0.0, "rectangle (m)", range=COORD), "y_max": K(NUM, None, "rectangle (m)", range=COORD),
        "nx": K(int, None, "rectangle: squares along x", positive=True),
        "ny": K(int, None, "rectangle: squares along y", positive=True),
        "pattern": K(str, "diagonal", "rectangle: diagonal (two triangles per square, one diagonal) | crossed "
                     "(four per square, both diagonals and a centre node: no preferred diagonal)",
                     choices=("diagonal", "crossed")),
        "radius": K(NUM, None, "disk radius (m)", positive=True, range=(1e-6, COORD[1])),
        "n_rings": K(int, None, "disk: rings of elements", positive=True),
        "x0": K(NUM, 0.0, "disk centre x (m)", range=COORD), "y0": K(NUM, 0.0, "disk centre y (m)", range=COORD),
        "file": K(str, None, "file: mesh path relative to the case directory and inside it (.msh, .vtu, ...)"),
        "holes": K(list, None, "circular cavities [[xc, yc, r], ...]: elements with their centroid inside removed",
                   items="circle"),
        "order": K(int, None, "element order: 1 (3-node triangles) or 2 (6-node triangles, a midside node on every "
                   "edge, three integration points each); default 1 for a generated mesh, the file's own order for "
                   "a file mesh (2 turns a 3-node file mesh into 6-node)", choices=(1, 2)),
        "max_elements": K(int, MAX_ELEMENTS, "refuse a mesh with more elements than this (2 nx ny for a rectangle, "
                          "6 n_rings^2 for a disk, checked before the mesh is made)", positive=True),
        "max_memory_gb": K(NUM, None, "refuse a run whose estimated memory exceeds this (GB); default "
                           f"{MEMORY_FRACTION:.0%} of this machine's RAM", positive=True),
    },
    "sets": "SETS",
    "material": {
        "model": R(str, "elastic | granular", choices=("elastic", "granular")),
        "density": R(NUM, "mass density (kg/m^3)", positive=True, range=(0.1, 1e5)),
        "E": K(NUM, None, "elastic: Young's modulus (Pa)", positive=True, range=(1e3, 1e13)),
        "nu": K(NUM, None, "elastic: Poisson ratio, -1 < nu < 0.5"),
        "alpha": K(NUM, None, "granular: cement half-width over R, 0 < alpha < 1", positive=True),
        "delta": K(NUM, None, "granular: half gap over R", range=(1e-6, 10.0)),
        "R": K(NUM, None, "granular: grain radius (m)", range=(1e-9, 10.0)),
        "E_b": K(NUM, None, "granular: cement Young's modulus (Pa)", positive=True, range=(1e3, 1e13)),
        "nu_b": K(NUM, None, "granular: cement Poisson ratio, -1 < nu_b < 0.5"),
        "bond_density": K(NUM, None, "granular: bonds per m^2 (or coordination + solid_fraction)", positive=True),
        "coordination": K(NUM, None, "granular: bonds per grain", range=(1e-3, 20.0)),
        "solid_fraction": K(NUM, None, "granular: area fraction of grains", range=(1e-3, 1.0)),
        "n_theta": K(int, 36, "granular: orientation bins", range=(4, 3600)),
        "stiffness": K(str, "linear", "granular: linear (Eq. 8) | exact (Eq. 1)", choices=("linear", "exact")),
        "shear": K(bool, False, "granular: bond shear stiffness on"),
        "fabric_weights": K(list, None, "granular: bond fraction per bin (n_theta values >= 0, not all 0; "
                            "default isotropic)"),
        "fabric_sample": K(str, None, "granular: a DEM sample file (sample.npz of python -m dem_validation sample, "
                           "path relative to the case directory and inside it) whose bond orientations give the "
                           "fabric weights"),
        "damage": K(dict, None, "granular: initial damage pattern (table, see [material.damage])"),
        "griffith": K((str, dict), "off", "granular: \"off\" or {T, v_max, dbeta_max}"),
        "crack_closure": K(bool, False, "granular: compressed cracked bonds carry intact stiffness (or, with "
                           "[material.contact], a severed compressed bin carries a frictional grain contact)"),
        "contact": K(dict, None, "granular with crack_closure = true: {kn, kt, friction, touching_fraction}: the "
                     "contact closure (see [material.contact]; docs/model.md section 6)"),
        "stiffness_model": K(str, "affine", "granular: the moduli: affine (Eq. 8's bin sum, every bond follows the "
                             "mean strain) | relaxed (a DEM sample's relaxed strain-concentration tensors, "
                             "relaxed_tensors; with crack_closure only under the contact closure)", choices=("affine", "relaxed")),
        "relaxed_tensors": K(str, None, "granular, stiffness_model = \"relaxed\" only (and then required): the "
                             "tensor file (nonaffine_tensors_*.npz of python -m dem_validation.longwave or "
                             "python -m dem_validation.case_tensors; path relative to the case directory and inside "
                             "it), with n_theta bins and the case's alpha and stiffness"),
        "damage_region": K(list, None, "granular: [[material.damage_region]] set = name, damage = {...}",
                           items="table"),
        "concentration_region": K(list, None, "granular with [material.griffith]: [[material.concentration_region]] "
                                  "set = name, concentration = c: that element set's force concentration, in place "
                                  "of [material.griffith] concentration (a heterogeneous strength; a later region "
                                  "wins where sets overlap; docs/model.md section 6)", items="table"),
    },
    "solver": {
        "t_end": R(NUM, "end time (s)", positive=True),
        "safety": K(NUM, 0.8, "time step / critical step", positive=True, range=(1e-6, 2.0)),
        "b1": K(NUM, 0.06, "linear bulk viscosity (0 = off)", range=(0.0, 10.0)),
        "b2": K(NUM, 1.2, "quadratic bulk viscosity (0 = off)", range=(0.0, 100.0)),
        "periodic": K(bool, False, "pair the x_min and x_max sides (rectangle or file meshes with straight sides)"),
        "gravity": K(list, None, "[g_x, g_y] (m/s^2)", length=2),
        "chunk": K(int, 200, "steps per compiled call between callbacks", positive=True),
        "max_steps": K(int, 50_000_000, "refuse a run whose t_end / dt (dt the initial, largest step) exceeds this "
                       "before it starts, and stop (error) beyond this many steps", positive=True),
    },
    "bc": "BC",
    "initial": "INITIAL",
    "initial_stress": {
        "kind": R(str, "uniform | geostatic", choices=("uniform", "geostatic")),
        "stress": K(list, None, "uniform: [s11, s22, s12] (Pa)", length=3),
        "surface_y": K(NUM, None, "geostatic: y of the free surface (m)", range=COORD),
        "k0": K(NUM, 1.0, "geostatic: horizontal / vertical stress ratio", nonneg=True, range=(0.0, 100.0)),
    },
    "contact": {
        "body": R(str, "element set that may separate from the rest (tension-free interface)"),
    },
    "output": {
        "every": K(NUM, None, "time between .vtu outputs (s); default t_end / 10", positive=True),
        "history_every": K(NUM, None, "time between history rows (s); default every / 10", positive=True),
        "energy_every": K(NUM, None, "time between the history rows that carry the energies (s; the other rows "
                          "leave those columns empty); default the larger of history_every and every / 10",
                          positive=True),
        "vtu": K(bool, True, "write .vtu + .pvd"),
        "png": K(bool, False, "render PNG snapshots (pyvista, needs EGL/OSMesa)"),
        "png_field": K(str, "von_mises", "cell or point field to render"),
        "probes": K(list, [], "points [[x, y], ...]: velocity, stress and damage in history.csv", items="point",
                    max_items=1000),
        "max_outputs": K(int, 10_000, "refuse more output times (t_end / every) than this, and more checkpoints "
                         "(t_end / restart_every)", positive=True),
        "restart_every": K(NUM, None, "time between checkpoints (s of simulated time) in OUT/restart/NAME_STEP.npz, "
                           "written at the end of the first compiled call past each multiple (so the steps do not "
                           "change), and one where an interrupted run stops; `run --restart FILE` continues from one; "
                           "default none", positive=True),
    },
    "wave": {
        "type": R(str, "p | s", choices=("p", "s")),
        "n_slabs": K(int, 40, "horizontal slabs", range=(2, 100_000)),
        "fraction": K(NUM, PICK_FRACTION, "pick at this fraction of the first peak (the project protocol, shared with "
                      "the DEM), 0 < fraction <= 1", range=(1e-6, 1.0)),
        "interior": K(list, [0.2, 0.8], "slab range used in the fit (fractions of the height)", length=2),
        "direction_deg": K(NUM, 90.0, "propagation direction for the theory speed (degrees from x)",
                           range=(-360.0, 360.0)),
    },
}
MESH_KEYS = {"rectangle": ("x_min", "x_max", "y_min", "y_max", "nx", "ny", "pattern"), "disk": ("radius", "n_rings", "x0", "y0"),
             "file": ("file",)}
MESH_NEEDS = {"rectangle": ("x_max", "y_max", "nx", "ny"), "disk": ("radius", "n_rings"), "file": ("file",)}
MESH_COMMON = ("holes", "order", "max_elements", "max_memory_gb")

SETS_ENTRY = {
    "x_min": K(NUM, None, "box bound"), "x_max": K(NUM, None, "box bound"),
    "y_min": K(NUM, None, "box bound"), "y_max": K(NUM, None, "box bound"),
    "expr": K(str, None, "restricted expression in x, y, e.g. \"hypot(x, y) < 0.1\""),
}

BC = {
    "set": K(str, None, "node/edge set name (from [sets] or the mesh's physical groups); required except for a "
             "point_force given `at`"),
    "type": R(str, "velocity | fixed | traction | pressure | nonreflecting | point_force",
              choices=("velocity", "fixed", "traction", "pressure", "nonreflecting", "point_force")),
    "component": K(str, "both", "velocity/fixed: x | y | both", choices=("x", "y", "both")),
    "function": K(dict, None, "time function (velocity: m/s; traction/pressure/point_force: a factor, default 1)"),
    "vector": K(list, None, "traction: [t_x, t_y] (Pa); point_force: [F_x, F_y] (N per m thickness), the total "
                "force, shared equally by the set's nodes", length=2),
    "value": K(NUM, None, "pressure (Pa, positive pushes inward)"),
    "at": K(list, None, "point_force: [x, y] (m), the force acts on the nearest node (within one element size)",
            length=2),
}
BC_KEYS = {"velocity": ("set", "component", "function"), "fixed": ("set", "component"),
           "traction": ("set", "vector", "function"), "pressure": ("set", "value", "function"),
           "nonreflecting": ("set",), "point_force": ("set", "at", "vector", "function")}
BC_NEEDS = {"velocity": ("set", "function"), "fixed": ("set",), "traction": ("set", "vector"),
            "pressure": ("set", "value"), "nonreflecting": ("set",), "point_force": ("vector",)}
INITIAL = {
    "set": K(str, "all", "element or node set (\"all\": every node)"),
    "velocity": R(list, "[v_x, v_y] (m/s)", length=2),
}
STRESS_KEYS = {"uniform": ("stress",), "geostatic": ("surface_y", "k0")}
STRESS_NEEDS = {"uniform": ("stress",), "geostatic": ("surface_y",)}
MATERIAL_KEYS = {"elastic": ("density", "E", "nu"),
                 "granular": tuple(k for k in SCHEMA["material"] if k not in ("model", "E", "nu"))}
MATERIAL_NEEDS = {"elastic": ("E", "nu"), "granular": ("alpha", "delta", "R", "E_b", "nu_b", "damage")}

TOP = {"case", "mesh", "sets", "material", "solver", "bc", "initial", "initial_stress", "contact", "output", "wave"}
REQUIRED_TOP = ("mesh", "material", "solver")


def _type_name(types):
    names = {int: "integer", float: "number", str: "string", bool: "boolean", list: "list", dict: "table"}
    t = [names.get(x, x.__name__) for x in types]
    if "integer" in t and "number" in t:
        t.remove("integer")
    return " or ".join(t)


def is_number(v):
    """A finite int or float (not a bool; an int too large for a float is not finite)."""
    if isinstance(v, bool) or not isinstance(v, NUM):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _check_items(v, key, k, where, file):
    """The entries of a list: numbers, points [x, y], circles [x, y, r > 0] (returned as floats)
    or tables (returned as they are); all finite."""
    bad = f"{file}: [{where}] key {k!r}"
    if key.max_items and len(v) > key.max_items:
        raise CaseError(f"{bad}: at most {key.max_items} entries, got {len(v)}")
    if key.items == "table":
        for i, x in enumerate(v):
            if not isinstance(x, dict):
                raise CaseError(f"{bad}: entry {i} must be a table, got {x!r}")
        return v
    if key.items == "number":
        for i, x in enumerate(v):
            if not is_number(x):
                raise CaseError(f"{bad}: expected a list of finite numbers, entry {i} is {x!r}")
        return [float(x) for x in v]
    n, form = {"point": (2, "[x, y]"), "circle": (3, "[xc, yc, r] with r > 0")}[key.items]
    for i, x in enumerate(v):
        if not (isinstance(x, list) and len(x) == n and all(is_number(y) for y in x)) or (
                key.items == "circle" and not x[2] > 0):
            raise CaseError(f"{bad}: entry {i} must be {form} of finite numbers, got {x!r}")
    return [[float(y) for y in x] for x in v]


def check_table(table, schema, where, file):
    """Validate a TOML table against a schema dict; returns it with defaults filled in."""
    if not isinstance(table, dict):
        raise CaseError(f"{file}: [{where}] must be a table, got {type(table).__name__}")
    for k in table:
        if k not in schema:
            raise CaseError(f"{file}: [{where}] unknown key {k!r}; expected one of {sorted(schema)}")
    out = {}
    for k, key in schema.items():
        if k not in table:
            if key.required:
                raise CaseError(f"{file}: [{where}] missing required key {k!r} ({key.doc})")
            if key.default is not None:
                out[k] = copy.deepcopy(key.default)
            continue
        v = table[k]
        ok = isinstance(v, key.types) and not (isinstance(v, bool) and bool not in key.types)
        if not ok:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected {_type_name(key.types)} ({key.doc}), "
                            f"got {v!r}")
        if isinstance(v, NUM) and not isinstance(v, bool) and not is_number(v):
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a finite number, got {v!r}")
        if key.choices and v not in key.choices:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected one of {list(key.choices)}, got {v!r}")
        if key.positive and isinstance(v, NUM) and not v > 0:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a positive value ({key.doc}), got {v!r}")
        if key.nonneg and isinstance(v, NUM) and not v >= 0:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a value >= 0 ({key.doc}), got {v!r}")
        if key.range and isinstance(v, NUM) and not key.range[0] <= v <= key.range[1]:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected {key.range[0]:g} <= {k} <= {key.range[1]:g} "
                            f"({key.doc}), got {v!r}")
        if key.pattern and isinstance(v, str) and not re.fullmatch(key.pattern, v):
            raise CaseError(f"{file}: [{where}] key {k!r}: {v!r} is not allowed: expected {key.doc}")
        if key.length and isinstance(v, list) and len(v) != key.length:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a list of {key.length} values, got {v!r}")
        if isinstance(v, list):
            v = _check_items(v, key, k, where, file)
        elif float in key.types and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)                       # numpy takes a float; a Python int beyond 2**63 it does not
        out[k] = v
    return out


def _need(tab, keys, where, file, why):
    for k in keys:
        if tab.get(k) is None:
            raise CaseError(f"{file}: [{where}] missing key {k!r} (required {why})")


def _by_kind(tab, given, field, keys, needs, where, file, common=()):
    """Keys that depend on tab[field] (a kind, type or model): the needed ones must be given, any
    other given key must apply to it (like an unknown key), defaults of the other kinds go."""
    kind = tab[field]
    _need(tab, needs[kind], where, file, f"for {field} = {kind!r}")
    allowed = {field, *keys[kind], *common}
    extra = sorted(k for k in given if k not in allowed)
    if extra:
        raise CaseError(f"{file}: [{where}] key {extra[0]!r} does not apply to {field} = {kind!r}; "
                        f"expected {sorted(allowed)}")
    for k in list(tab):
        if k not in allowed:
            del tab[k]
    return tab


def check_function(f, where, file):
    given = f if isinstance(f, dict) else {}
    f = _by_kind(check_table(f, FUNCTION, where, file), given, "kind", FUNCTION_KEYS, FUNCTION_NEEDS, where, file)
    if f["kind"] == "pulse" and f["rise"] > 0.5 * f["duration"]:
        raise CaseError(f"{file}: [{where}] key 'rise': expected rise <= duration / 2 = {0.5 * f['duration']:g} "
                        f"(rise and fall must fit in the pulse), got {f['rise']!r}")
    if f["kind"] == "table":
        if len(f["t"]) != len(f["values"]) or not f["t"]:
            raise CaseError(f"{file}: [{where}] t and values must be non-empty lists of equal length")
        if any(b < a for a, b in zip(f["t"], f["t"][1:])):
            raise CaseError(f"{file}: [{where}] key 't': times must be non-decreasing")
    return f


def function_table(f):
    """(t, v) table of a validated function spec (continuum.bcs)."""
    from . import bcs
    k = f["kind"]
    if k == "constant":
        return bcs.constant(f["value"])
    if k == "ramp":
        return bcs.ramp(f["value"], f["t_rise"])
    if k == "pulse":
        return bcs.pulse(f["value"], f["duration"], f.get("rise", 0.0))
    return bcs.table(f["t"], f["values"])


def check_damage(d, where, file, alpha=None):
    """A damage pattern table; with alpha, no bond's beta may exceed alpha (beta = alpha is a
    severed bond, zero stiffness; a larger beta has no meaning and used to be clipped silently)."""
    given = d if isinstance(d, dict) else {}
    d = _by_kind(check_table(d, DAMAGE, where, file), given, "kind", DAMAGE_KEYS, DAMAGE_NEEDS, where, file)
    if d["kind"] == "rotated":
        d["of"] = check_damage(d["of"], where + ".of", file)
    try:
        pat = damage.from_spec(d)
        theta = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 3601)
        top = float(np.max(pat(theta)))
    except ValueError as exc:
        raise CaseError(f"{file}: [{where}] {exc}") from None
    if alpha is not None and not top <= alpha * (1 + 1e-12):
        raise CaseError(f"{file}: [{where}] beta reaches {top:.6g}, expected beta <= alpha = {alpha:g} for every bond "
                        "(beta = alpha is a severed bond; a crack cannot be wider than the cement)")
    return d


def _check_sets(sets, file):
    from .mesh import MeshError, parse_expression
    if not isinstance(sets, dict):
        raise CaseError(f"{file}: [sets] must be a table of named sets")
    out = {}
    for name, spec in sets.items():
        w = f"sets.{name}"
        s = check_table(spec, SETS_ENTRY, w, file)
        if not s:
            raise CaseError(f"{file}: [{w}] needs a box bound (x_min, x_max, y_min, y_max) or expr")
        if "expr" in s and len(s) > 1:
            raise CaseError(f"{file}: [{w}] give either expr or box bounds, not both")
        for lo, hi in (("x_min", "x_max"), ("y_min", "y_max")):
            if lo in s and hi in s and s[lo] > s[hi]:
                raise CaseError(f"{file}: [{w}] key {lo!r}: expected {lo} <= {hi}, got {s[lo]!r} > {s[hi]!r}")
        if "expr" in s:
            try:
                parse_expression(s["expr"], f"{file}: [{w}] key 'expr'")(np.zeros(2), np.ones(2))
            except MeshError as exc:
                raise CaseError(str(exc)) from None
        out[name] = s
    return out


def _check_bcs(bcl, file):
    if not isinstance(bcl, list):
        raise CaseError(f"{file}: bc must be an array of tables ([[bc]])")
    out = []
    for i, b in enumerate(bcl):
        w = f"bc.{i}"
        given = b if isinstance(b, dict) else {}
        b = _by_kind(check_table(b, BC, w, file), given, "type", BC_KEYS, BC_NEEDS, w, file)
        if b["type"] in ("traction", "pressure", "point_force"):
            b["function"] = b.get("function", {"kind": "constant", "value": 1.0})
        if "function" in b:
            b["function"] = check_function(b["function"], w + ".function", file)
        if b["type"] == "point_force" and ("set" in b) == ("at" in b):
            raise CaseError(f"{file}: [{w}] type = 'point_force' needs either 'set' (a node set) or 'at' ([x, y]), "
                            "not both")
        out.append(b)
    return out


def _check_names(c, file):
    """Sets named by the boundary conditions, initial conditions and contact exist (a mesh file's
    physical groups are checked when it is read)."""
    names = set(c["sets"])
    if c["mesh"]["kind"] == "file":
        return
    for i, b in enumerate(c["bc"]):
        if "set" in b and b["set"] not in names:
            raise CaseError(f"{file}: [bc.{i}] key 'set': unknown set {b['set']!r}; defined: {sorted(names)}")
    for i, b in enumerate(c["initial"]):
        if b["set"] != "all" and b["set"] not in names:
            raise CaseError(f"{file}: [initial.{i}] key 'set': unknown set {b['set']!r}; defined: {sorted(names)}")
    if "contact" in c and c["contact"]["body"] not in names:
        raise CaseError(f"{file}: [contact] key 'body': unknown set {c['contact']['body']!r}")


def validate(raw, file="case.toml", base_dir=None):
    """Check a parsed case dict; returns the resolved case (defaults filled in).  Files the case
    names (fabric_sample) resolve inside base_dir (default: the case file's folder)."""
    if not isinstance(raw, dict):
        raise CaseError(f"{file}: expected a TOML document of tables, got {type(raw).__name__}")
    _check_nesting(raw, file)
    base_dir = Path(file).parent if base_dir is None else Path(base_dir)
    for k in raw:
        if k not in TOP:
            raise CaseError(f"{file}: unknown section [{k}]; expected one of {sorted(TOP)}")
    for k in REQUIRED_TOP:
        if k not in raw:
            raise CaseError(f"{file}: missing section [{k}]")
    c = {}
    for sec in ("case", "mesh", "material", "solver", "initial_stress", "contact", "output", "wave"):
        if sec in raw or sec in ("case", "output"):
            c[sec] = check_table(raw.get(sec, {}), SCHEMA[sec], sec, file)
    m = _by_kind(c["mesh"], raw["mesh"], "kind", MESH_KEYS, MESH_NEEDS, "mesh", file, MESH_COMMON)
    if m["kind"] == "rectangle":
        if not (m["x_max"] > m["x_min"] and m["y_max"] > m["y_min"]):
            raise CaseError(f"{file}: [mesh] expected x_max > x_min and y_max > y_min")
        h = min((m["x_max"] - m["x_min"]) / m["nx"], (m["y_max"] - m["y_min"]) / m["ny"])
        scale = max(abs(m[k]) for k in ("x_min", "x_max", "y_min", "y_max"))
    elif m["kind"] == "disk":
        h, scale = m["radius"] / m["n_rings"], max(abs(m["x0"]), abs(m["y0"])) + m["radius"]
    if m["kind"] != "file" and h < MIN_RESOLUTION * scale:
        raise CaseError(f"{file}: [mesh] elements of {h:.3g} m at coordinates up to {scale:.3g} m: below the "
                        f"resolution of the numbers ({MIN_RESOLUTION:g} of the coordinates); expected larger "
                        "elements or coordinates nearer the origin")
    if c["solver"]["periodic"] and m["kind"] == "disk":
        raise CaseError(f"{file}: [solver] key 'periodic': a disk has no straight x_min and x_max sides to pair; "
                        "expected periodic = false, or a rectangle or file mesh")
    c["sets"] = _check_sets(raw.get("sets", {}), file)
    _check_material(c["material"], raw["material"], file, base_dir)
    c["bc"] = _check_bcs(raw.get("bc", []), file)
    c["initial"] = []
    il = raw.get("initial", [])
    if not isinstance(il, list):
        raise CaseError(f"{file}: initial must be an array of tables ([[initial]])")
    for i, b in enumerate(il):
        c["initial"].append(check_table(b, INITIAL, f"initial.{i}", file))
    if "initial_stress" in c:
        s = _by_kind(c["initial_stress"], raw["initial_stress"], "kind", STRESS_KEYS, STRESS_NEEDS,
                     "initial_stress", file)
        if s["kind"] == "geostatic" and not c["solver"].get("gravity"):
            raise CaseError(f"{file}: [initial_stress] kind = 'geostatic' needs [solver] gravity")
    o = c["output"]
    n_out = c["solver"]["t_end"] / o["every"] if o.get("every") else 10
    if n_out > o["max_outputs"]:
        raise CaseError(f"{file}: [output] key 'every': t_end / every = {n_out:.4g} output times, more than "
                        f"max_outputs = {o['max_outputs']} (raise [output] max_outputs to allow it)")
    n_ck = c["solver"]["t_end"] / o["restart_every"] if o.get("restart_every") else 0
    if n_ck > o["max_outputs"]:
        raise CaseError(f"{file}: [output] key 'restart_every': t_end / restart_every = {n_ck:.4g} checkpoints, more "
                        f"than max_outputs = {o['max_outputs']} (raise [output] max_outputs to allow it)")
    if "wave" in c:
        lo, hi = c["wave"]["interior"]
        if not 0 <= lo < hi <= 1:
            raise CaseError(f"{file}: [wave] key 'interior': expected 0 <= lo < hi <= 1, got {[lo, hi]}")
    _check_names(c, file)
    size = generated_size(m)
    if size is not None:
        check_size(c, *size, file)
    return c


def _check_material(mat, given, file, base_dir):
    model = mat["model"]
    _by_kind(mat, given, "model", MATERIAL_KEYS, MATERIAL_NEEDS, "material", file)
    key = "nu" if model == "elastic" else "nu_b"
    if not -1 < mat[key] < 0.5:
        raise CaseError(f"{file}: [material] key {key!r}: expected -1 < {key} < 0.5, got {mat[key]!r}")
    if model == "elastic":
        return
    if "bond_density" not in mat and not ("coordination" in mat and "solid_fraction" in mat):
        raise CaseError(f"{file}: [material] needs bond_density, or coordination and solid_fraction")
    if not 0 < mat["alpha"] < 1:
        raise CaseError(f"{file}: [material] key 'alpha': expected 0 < alpha < 1, got {mat['alpha']!r}")
    mat["damage"] = check_damage(mat["damage"], "material.damage", file, mat["alpha"])
    g = mat["griffith"]
    if isinstance(g, str):
        if g != "off":
            raise CaseError(f"{file}: [material] key 'griffith': expected \"off\" or a table {{T, v_max}}, got {g!r}")
    else:
        mat["griffith"] = g = check_table(g, GRIFFITH, "material.griffith", file)
        if g.get("band_length") is not None and g.get("nonlocal_radius") is not None:
            raise CaseError(f"{file}: [material.griffith] keys 'band_length' and 'nonlocal_radius': two "
                            "regularisations of one band; expected one of them")
    if mat.get("contact") is not None:
        if not mat["crack_closure"]:
            raise CaseError(f"{file}: [material.contact]: a contact closure needs crack_closure = true, which is false")
        mat["contact"] = check_table(mat["contact"], CONTACT, "material.contact", file)
    if mat.get("fabric_sample"):
        if mat.get("fabric_weights") is not None:
            raise CaseError(f"{file}: [material] give fabric_weights or fabric_sample, not both")
        path = inside(base_dir, mat["fabric_sample"], f"{file}: [material] key 'fabric_sample'")
        try:
            w = fabric.weights_from_sample_file(path, mat["n_theta"])
        except ValueError as exc:
            raise CaseError(f"{file}: [material] key 'fabric_sample': {exc}") from None
        mat["fabric_weights"] = w.tolist()   # the resolved case records the weights used
    fw = mat.get("fabric_weights")
    if fw is not None:
        if len(fw) != mat["n_theta"]:
            raise CaseError(f"{file}: [material] key 'fabric_weights': expected {mat['n_theta']} values (n_theta), "
                            f"got {len(fw)}")
        if min(fw) < 0 or not sum(fw) > 0:
            raise CaseError(f"{file}: [material] key 'fabric_weights': expected values >= 0 with a positive sum "
                            f"(bond fractions), got min {min(fw)!r} and sum {sum(fw)!r}")
    _check_relaxed(mat, file, base_dir)
    regs = []
    for i, r in enumerate(mat.get("damage_region") or []):
        w = f"material.damage_region.{i}"
        r = check_table(r, {"set": R(str, "element set"), "damage": R(dict, "damage pattern")}, w, file)
        r["damage"] = check_damage(r["damage"], w + ".damage", file, mat["alpha"])
        regs.append(r)
    if regs:
        mat["damage_region"] = regs
    conc = []
    for i, r in enumerate(mat.get("concentration_region") or []):
        w = f"material.concentration_region.{i}"
        if mat["griffith"] == "off":
            raise CaseError(f"{file}: [{w}]: a force concentration scales Eq. 2's bond force; it needs "
                            "[material.griffith] (crack growth), which is off")
        conc.append(check_table(r, {"set": R(str, "element set"),
                                    "concentration": R(NUM, GRIFFITH["concentration"].doc, range=(1.0, 100.0))},
                                w, file))
    if conc:
        mat["concentration_region"] = conc


def relaxed_tensors(mat, file, base_dir):
    """The NonAffineTensors of a validated [material] with stiffness_model = "relaxed" (its
    relaxed_tensors file inside base_dir); CaseError naming the file, the key and the problem."""
    where = f"{file}: [material] key 'relaxed_tensors'"
    try:
        return nonaffine.load_tensors(inside(base_dir, mat["relaxed_tensors"], where))
    except nonaffine.NonAffineFileError as exc:
        raise CaseError(f"{where}: {exc}") from None


def relaxed_tensors_of(c):
    """The relaxed tensors a validated case's granular law takes (stiffness_model = "relaxed"),
    or None (the affine moduli, or an elastic material)."""
    mat = c["material"]
    if mat["model"] != "granular" or mat["stiffness_model"] != "relaxed":
        return None
    return relaxed_tensors(mat, c["_file"], c["_dir"])


def _check_relaxed(mat, file, base_dir):
    """stiffness_model / relaxed_tensors: the file required with "relaxed" and refused otherwise,
    readable, on the case's n_theta bins, alpha and stiffness; not with crack_closure.  The
    resolved case records the file's SHA-256 (a checkpoint then sees a changed file)."""
    name = mat.get("relaxed_tensors")
    if mat["stiffness_model"] != "relaxed":
        if name is not None:
            raise CaseError(f"{file}: [material] key 'relaxed_tensors': given with stiffness_model = "
                            f"{mat['stiffness_model']!r}; expected it only with stiffness_model = \"relaxed\"")
        return
    if not name:
        raise CaseError(f"{file}: [material] key 'relaxed_tensors': required with stiffness_model = \"relaxed\" "
                        "(a tensor file inside the case folder)")
    if mat["crack_closure"] and mat.get("contact") is None:
        raise CaseError(f"{file}: [material] key 'crack_closure': with stiffness_model = \"relaxed\" expected false "
                        "or the contact closure ([material.contact]): the intact closure's stress is Eq. 8's affine "
                        "bin sum, which relaxed tensors do not split into bins")
    t = relaxed_tensors(mat, file, base_dir)
    where = f"{file}: [material] key 'relaxed_tensors': {name!r}"
    if t.n_bins != mat["n_theta"]:
        raise CaseError(f"{where} has {t.n_bins} orientation bins, the case n_theta = {mat['n_theta']}; expected equal")
    if not math.isclose(t.alpha, mat["alpha"], rel_tol=1e-12):
        raise CaseError(f"{where} has alpha = {t.alpha!r}, the case alpha = {mat['alpha']!r}; expected equal")
    if t.stiffness != mat["stiffness"]:
        raise CaseError(f"{where} has stiffness = {t.stiffness!r}, the case stiffness = {mat['stiffness']!r}; "
                        "expected equal")
    path = inside(base_dir, name, where)
    mat["relaxed_tensors_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()


def _check_nesting(raw, file):
    """Refuse tables / lists nested deeper than MAX_NESTING (iteratively: no recursion limit)."""
    stack = [(raw, 0)]
    while stack:
        v, depth = stack.pop()
        if depth > MAX_NESTING:
            raise CaseError(f"{file}: tables or lists nested deeper than {MAX_NESTING} levels")
        if isinstance(v, dict):
            stack.extend((x, depth + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, depth + 1) for x in v)


# --- sizes, paths, names ---------------------------------------------------------------------

def generated_size(m):
    """(nodes, elements) of a generated mesh from its [mesh] table (None for a file mesh):
    a rectangle has (nx + 1)(ny + 1) nodes and 2 nx ny triangles ("crossed": nx ny more nodes and
    4 nx ny triangles); a disk 1 + 3 n (n + 1) nodes (ring k has 6 k) and 6 n^2 triangles (a
    Delaunay triangulation: 2 nodes - 2 - hull nodes)."""
    if m["kind"] == "rectangle":
        nodes, elements = (m["nx"] + 1) * (m["ny"] + 1), 2 * m["nx"] * m["ny"]
        if m.get("pattern") == "crossed":
            nodes, elements = nodes + m["nx"] * m["ny"], 2 * elements
    elif m["kind"] == "disk":
        n = m["n_rings"]
        nodes, elements = 1 + 3 * n * (n + 1), 6 * n * n
    else:
        return None
    if m.get("order") == 2:
        nodes += nodes + elements - 1      # one midside node per edge: E = V + F - 1 (Euler, one body)
    return nodes, elements


def memory_estimate(c, n_elements):
    """Bytes a run needs: BASE_BYTES + n_el (ELEMENT_BYTES + BIN_BYTES n_theta for the granular law)."""
    mat = c["material"]
    points = 3 if c["mesh"].get("order") == 2 else 1      # 6-node triangles: the law at three points
    per = points * (ELEMENT_BYTES + (BIN_BYTES * mat["n_theta"] if mat["model"] == "granular" else 0))
    return BASE_BYTES + n_elements * per


def machine_memory():
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def check_size(c, n_nodes, n_elements, file):
    """Refuse a mesh beyond [mesh] max_elements, or a run whose memory estimate exceeds
    [mesh] max_memory_gb, with the numbers and the limit."""
    m = c["mesh"]
    what = {"rectangle": f"nx = {m.get('nx')}, ny = {m.get('ny')}", "disk": f"n_rings = {m.get('n_rings')}",
            "file": f"file {m.get('file')!r}"}[m["kind"]]
    if n_elements > m["max_elements"]:
        raise CaseError(f"{file}: [mesh] {what}: {n_elements:,} elements ({n_nodes:,} nodes), more than "
                        f"max_elements = {m['max_elements']:,} (raise [mesh] max_elements to allow it)")
    need = memory_estimate(c, n_elements)
    limit = m.get("max_memory_gb")
    limit_b = limit * 1e9 if limit else MEMORY_FRACTION * machine_memory()
    if need > limit_b:
        src = f"max_memory_gb = {limit:g}" if limit else f"{MEMORY_FRACTION:.0%} of this machine's RAM"
        raise CaseError(f"{file}: [mesh] {what}: {n_elements:,} elements need about {need / 1e9:.3g} GB, more than "
                        f"{src} = {limit_b / 1e9:.3g} GB (set [mesh] max_memory_gb to allow it)")


def inside(base_dir, rel, where):
    """The regular file `rel` resolved (links followed) inside base_dir; CaseError otherwise."""
    base = Path(base_dir).resolve()
    p = (base / rel).resolve()
    if not p.is_relative_to(base):
        raise CaseError(f"{where}: {rel!r} resolves to {str(p)!r}, outside the case folder {str(base)!r}; "
                        "expected a path inside it (the folder alone reproduces the run)")
    try:
        mode = p.stat().st_mode
    except OSError as exc:
        raise CaseError(f"{where}: no such file {str(p)!r} ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        raise CaseError(f"{where}: {str(p)!r} is not a regular file")
    return p


def run_name(c):
    """The run's name (file names of its output): [case] name, or the case directory's name
    with characters outside letters, digits, _ . - replaced by _."""
    name = c["case"].get("name") or re.sub(r"[^A-Za-z0-9_.-]", "_", Path(c["_dir"]).name).lstrip(".-")[:64]
    name = name or "run"
    if not re.fullmatch(NAME_PATTERN, name):
        raise CaseError(f"{c['_file']}: [case] key 'name': {name!r} is not allowed: expected "
                        f"{SCHEMA['case']['name'].doc}")
    return name


# --- overrides and loading -------------------------------------------------------------------

def parse_override(text):
    """'section.key=value' -> (['section', 'key'], value); the value is read as TOML (a number,
    a string in quotes, true/false, a list), or as a bare string."""
    if "=" not in text:
        raise CaseError(f"--set {text!r}: expected section.key=value")
    path, val = text.split("=", 1)
    keys = [p for p in path.strip().split(".") if p]
    if len(keys) < 2:
        raise CaseError(f"--set {text!r}: expected section.key=value")
    try:
        value = tomllib.loads(f"v = {val.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = val.strip()
    except RecursionError:
        raise CaseError(f"--set {text!r}: the value is nested too deeply") from None
    return keys, value


def apply_overrides(raw, overrides):
    raw = copy.deepcopy(raw)
    for text in overrides:
        keys, value = parse_override(text)
        d = raw
        for j, k in enumerate(keys[:-1]):
            if isinstance(d, list):
                try:
                    d = d[int(k)]
                except (ValueError, IndexError):
                    raise CaseError(f"--set {text!r}: {k!r} is not an index of the list "
                                    f"{'.'.join(keys[:j])} ({len(d)} entries)") from None
            else:
                d = d.setdefault(k, {})
            if not isinstance(d, (dict, list)):
                raise CaseError(f"--set {text!r}: {'.'.join(keys[:j + 1])} is a {type(d).__name__} ({d!r}), "
                                "not a table: it has no keys to set")
        if isinstance(d, list):
            raise CaseError(f"--set {text!r}: {'.'.join(keys[:-1])} is a list; set the whole list, "
                            f"e.g. --set {'.'.join(keys[:-1])}=[...], or a key of one of its tables")
        d[keys[-1]] = value
    return raw


def from_dict(raw, base_dir=".", name="<dict>", overrides=()):
    """Validate a case given as a dict (e.g. built by dem_validation for a side-by-side run);
    relative paths resolve against base_dir, errors name `name` as the file."""
    if isinstance(raw, dict):
        _check_nesting(raw, name)
    case = validate(apply_overrides(raw, overrides), name, base_dir)
    case["_dir"] = str(Path(base_dir).resolve())
    case["_file"] = name
    return case


def read_case_text(file):
    """The text of a case file: a regular file (not a directory, FIFO or device) of at most
    MAX_CASE_BYTES of UTF-8."""
    try:
        st = os.stat(file)
    except FileNotFoundError:
        raise CaseError(f"{file}: no such case file") from None
    except OSError as exc:
        raise CaseError(f"{file}: cannot read the case file ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device")
        raise CaseError(f"{file}: the case file is {kind}, expected a regular file (case.toml)")
    if st.st_size > MAX_CASE_BYTES:
        raise CaseError(f"{file}: {st.st_size:,} bytes; a case file has at most {MAX_CASE_BYTES:,}")
    try:
        with open(file, "rb") as f:
            data = f.read(MAX_CASE_BYTES + 1)
    except OSError as exc:
        raise CaseError(f"{file}: cannot read the case file ({exc.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CaseError(f"{file}: not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start}); "
                        "save the case file as UTF-8") from None


def load(case_dir, overrides=()):
    """Read, override and validate CASE_DIR/case.toml (or a .toml path)."""
    p = Path(case_dir)
    file = p / "case.toml" if p.is_dir() else p
    text = read_case_text(file)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{file}: not valid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(f"{file}: not valid TOML: tables or lists nested too deeply") from None
    _check_nesting(raw, file)
    raw = apply_overrides(raw, overrides)
    case = validate(raw, str(file))
    case["_dir"] = str(file.parent.resolve())
    case["_file"] = str(file)
    return case


def schema_markdown():
    """The schema as Markdown tables (docs/continuum.md is generated from this)."""
    def rows(schema):
        out = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
        for k, key in schema.items():
            d = "required" if key.required else ("" if key.default is None else repr(key.default))
            doc = key.doc + (f" (one of {', '.join(map(str, key.choices))})" if key.choices and "|" not in key.doc else "")
            if key.range:
                doc += f" (range {key.range[0]:g} to {key.range[1]:g})"
            if key.max_items:
                doc += f" (at most {key.max_items} entries)"
            out.append(f"| `{k}` | {_type_name(key.types)} | {d} | {doc.replace(chr(124), chr(92) + chr(124))} |")
        return "\n".join(out)
    parts = []
    for sec, schema in SCHEMA.items():
        if schema == "SETS":
            parts.append("### [sets.NAME]\nA named set, one table per set: a box (any of the bounds; nodes on a "
                         "bound count) or an expression.\n\n" + rows(SETS_ENTRY))
        elif schema == "BC":
            parts.append("### [[bc]] (array of tables)\n\n" + rows(BC))
        elif schema == "INITIAL":
            parts.append("### [[initial]] (array of tables)\n\n" + rows(INITIAL))
        else:
            parts.append(f"### [{sec}]\n\n" + rows(schema))
    parts.append("### time functions (`function = {...}`)\n\n" + rows(FUNCTION))
    parts.append("### damage patterns (`damage = {...}`, constitutive.damage.from_spec)\n\n" + rows(DAMAGE))
    parts.append("### [material.griffith]\n\n" + rows(GRIFFITH))
    parts.append("### [material.contact]\n\n" + rows(CONTACT))
    return "\n\n".join(parts)
