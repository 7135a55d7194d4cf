"""The case file (CASE_DIR/case.toml): schema, validation and --set overrides.

Every key is checked: unknown keys, wrong types, missing required keys and out-of-range values
raise CaseError naming the file, the key and what was expected.  The whole schema is the
SCHEMA table below; docs/continuum.md describes it for users.
"""
import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from constitutive import fabric

from .picking import PICK_FRACTION

class CaseError(ValueError):
    """A bad case file: the message names the file, the key and what was expected."""


NUM = (int, float)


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


def K(types, default=None, doc="", **kw):
    return Key(types if isinstance(types, tuple) else (types,), default, doc=doc, **kw)


def R(types, doc="", **kw):
    return Key(types if isinstance(types, tuple) else (types,), None, required=True, doc=doc, **kw)


FUNCTION = {  # time functions (continuum.bcs)
    "kind": K(str, "constant", "constant | ramp | pulse | table", choices=("constant", "ramp", "pulse", "table")),
    "value": K(NUM, None, "amplitude (constant, ramp, pulse)"),
    "t_rise": K(NUM, None, "ramp: rise time (s)", positive=True),
    "duration": K(NUM, None, "pulse: total duration (s)", positive=True),
    "rise": K(NUM, 0.0, "pulse: rise and fall time (s); 0 = rectangular", nonneg=True),
    "t": K(list, None, "table: times (s)"),
    "values": K(list, None, "table: values"),
}
FUNCTION_NEEDS = {"constant": ("value",), "ramp": ("value", "t_rise"), "pulse": ("value", "duration"),
                  "table": ("t", "values")}

DAMAGE = {  # constitutive.damage.from_spec
    "kind": R(str, "isotropic | case1 | case2 | tabulated | rotated",
              choices=("isotropic", "case1", "case2", "tabulated", "rotated")),
    "beta0": K(NUM, None, "crack half-width over R (isotropic, case1, case2)", nonneg=True),
    "beta1": K(NUM, None, "case1: cos^2 amplitude (Eq. 9); case2: the beta of |theta| < phi (Eq. 10)", nonneg=True),
    "phi_deg": K(NUM, None, "case1/case2 angle (degrees)"),
    "theta_deg": K(list, None, "tabulated: bond angles (degrees)"),
    "beta": K(list, None, "tabulated: beta at theta_deg"),
    "of": K(dict, None, "rotated: the pattern to rotate"),
    "psi_deg": K(NUM, None, "rotated: counter-clockwise rotation (degrees)"),
}

GRIFFITH = {
    "T": R(NUM, "surface energy of the cement (J/m^2), Eq. 2", positive=True),
    "v_max": R(NUM, "crack growth speed limit (m/s)", positive=True),
    "dbeta_max": K(NUM, 0.01, "largest beta change per sub-step", positive=True),
}

SCHEMA = {
    "case": {
        "name": K(str, "", "a name for the run"),
        "description": K(str, "", "free text"),
    },
    "mesh": {
        "kind": R(str, "rectangle | disk | file", choices=("rectangle", "disk", "file")),
        "x_min": K(NUM, 0.0, "rectangle (m)"), "x_max": K(NUM, None, "rectangle (m)"),
        "y_min": K(NUM, 0.0, "rectangle (m)"), "y_max": K(NUM, None, "rectangle (m)"),
        "nx": K(int, None, "rectangle: squares along x", positive=True),
        "ny": K(int, None, "rectangle: squares along y", positive=True),
        "radius": K(NUM, None, "disk radius (m)", positive=True),
        "n_rings": K(int, None, "disk: rings of elements", positive=True),
        "x0": K(NUM, 0.0, "disk centre x (m)"), "y0": K(NUM, 0.0, "disk centre y (m)"),
        "file": K(str, None, "file: mesh path relative to the case directory (.msh, .vtu, ...)"),
        "holes": K(list, None, "circular cavities [[xc, yc, r], ...]: elements with their centroid inside removed"),
    },
    "sets": "SETS",
    "material": {
        "model": R(str, "elastic | granular", choices=("elastic", "granular")),
        "density": R(NUM, "mass density (kg/m^3)", positive=True),
        "E": K(NUM, None, "elastic: Young's modulus (Pa)", positive=True),
        "nu": K(NUM, None, "elastic: Poisson ratio"),
        "alpha": K(NUM, None, "granular: cement half-width over R", positive=True),
        "delta": K(NUM, None, "granular: half gap over R", positive=True),
        "R": K(NUM, None, "granular: grain radius (m)", positive=True),
        "E_b": K(NUM, None, "granular: cement Young's modulus (Pa)", positive=True),
        "nu_b": K(NUM, None, "granular: cement Poisson ratio"),
        "bond_density": K(NUM, None, "granular: bonds per m^2 (or coordination + solid_fraction)", positive=True),
        "coordination": K(NUM, None, "granular: bonds per grain", positive=True),
        "solid_fraction": K(NUM, None, "granular: area fraction of grains", positive=True),
        "n_theta": K(int, 36, "granular: orientation bins", positive=True),
        "stiffness": K(str, "linear", "granular: linear (Eq. 8) | exact (Eq. 1)", choices=("linear", "exact")),
        "shear": K(bool, False, "granular: bond shear stiffness on"),
        "fabric_weights": K(list, None, "granular: bond fraction per bin (n_theta values; default isotropic)"),
        "fabric_sample": K(str, None, "granular: a DEM sample file (sample.npz of python -m dem_validation sample, "
                           "path relative to the case directory) whose bond orientations give the fabric weights"),
        "damage": K(dict, None, "granular: initial damage pattern (table, see [material.damage])"),
        "griffith": K((str, dict), "off", "granular: \"off\" or {T, v_max, dbeta_max}"),
        "crack_closure": K(bool, False, "granular: compressed cracked bonds carry intact stiffness"),
        "damage_region": K(list, None, "granular: [[material.damage_region]] set = name, damage = {...}"),
    },
    "solver": {
        "t_end": R(NUM, "end time (s)", positive=True),
        "safety": K(NUM, 0.8, "time step / critical step", positive=True),
        "b1": K(NUM, 0.06, "linear bulk viscosity (0 = off)", nonneg=True),
        "b2": K(NUM, 1.2, "quadratic bulk viscosity (0 = off)", nonneg=True),
        "periodic": K(bool, False, "pair the x_min and x_max sides"),
        "gravity": K(list, None, "[g_x, g_y] (m/s^2)", length=2),
        "chunk": K(int, 200, "steps per compiled call between callbacks", positive=True),
        "max_steps": K(int, 50_000_000, "stop (error) beyond this many steps", positive=True),
    },
    "bc": "BC",
    "initial": "INITIAL",
    "initial_stress": {
        "kind": R(str, "uniform | geostatic", choices=("uniform", "geostatic")),
        "stress": K(list, None, "uniform: [s11, s22, s12] (Pa)", length=3),
        "surface_y": K(NUM, None, "geostatic: y of the free surface (m)"),
        "k0": K(NUM, 1.0, "geostatic: horizontal / vertical stress ratio", nonneg=True),
    },
    "contact": {
        "body": R(str, "element set that may separate from the rest (tension-free interface)"),
    },
    "output": {
        "every": K(NUM, None, "time between .vtu outputs (s); default t_end / 10", positive=True),
        "history_every": K(NUM, None, "time between history rows (s); default every / 10", positive=True),
        "vtu": K(bool, True, "write .vtu + .pvd"),
        "png": K(bool, False, "render PNG snapshots (pyvista, needs EGL/OSMesa)"),
        "png_field": K(str, "von_mises", "cell or point field to render"),
        "probes": K(list, [], "points [[x, y], ...]: velocity, stress and damage in history.csv"),
    },
    "wave": {
        "type": R(str, "p | s", choices=("p", "s")),
        "n_slabs": K(int, 40, "horizontal slabs", positive=True),
        "fraction": K(NUM, PICK_FRACTION, "pick at this fraction of the first peak (the project protocol, shared with the DEM)", positive=True),
        "interior": K(list, [0.2, 0.8], "slab range used in the fit (fractions of the height)", length=2),
        "direction_deg": K(NUM, 90.0, "propagation direction for the theory speed (degrees from x)"),
    },
}

SETS_ENTRY = {
    "x_min": K(NUM, None, "box bound"), "x_max": K(NUM, None, "box bound"),
    "y_min": K(NUM, None, "box bound"), "y_max": K(NUM, None, "box bound"),
    "expr": K(str, None, "restricted expression in x, y, e.g. \"hypot(x, y) < 0.1\""),
}

BC = {
    "set": R(str, "node/edge set name (from [sets] or the mesh's physical groups)"),
    "type": R(str, "velocity | fixed | traction | pressure | nonreflecting",
              choices=("velocity", "fixed", "traction", "pressure", "nonreflecting")),
    "component": K(str, "both", "velocity/fixed: x | y | both", choices=("x", "y", "both")),
    "function": K(dict, None, "time function (velocity: m/s; traction/pressure: a factor)"),
    "vector": K(list, None, "traction: [t_x, t_y] (Pa)", length=2),
    "value": K(NUM, None, "pressure (Pa, positive pushes inward)"),
}
INITIAL = {
    "set": K(str, "all", "element or node set (\"all\": every node)"),
    "velocity": R(list, "[v_x, v_y] (m/s)", length=2),
}

TOP = {"case", "mesh", "sets", "material", "solver", "bc", "initial", "initial_stress", "contact", "output", "wave"}
REQUIRED_TOP = ("mesh", "material", "solver")


def _type_name(types):
    names = {int: "integer", float: "number", str: "string", bool: "boolean", list: "list", dict: "table"}
    t = [names.get(x, x.__name__) for x in types]
    if "integer" in t and "number" in t:
        t.remove("integer")
    return " or ".join(t)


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
        if isinstance(v, float) and not math.isfinite(v):
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a finite number, got {v!r}")
        if key.choices and v not in key.choices:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected one of {list(key.choices)}, got {v!r}")
        if key.positive and isinstance(v, NUM) and not v > 0:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a positive value ({key.doc}), got {v!r}")
        if key.nonneg and isinstance(v, NUM) and not v >= 0:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a value >= 0 ({key.doc}), got {v!r}")
        if key.length and isinstance(v, list) and len(v) != key.length:
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a list of {key.length} values, got {v!r}")
        if isinstance(v, list) and k not in ("damage_region", "probes", "holes") and not all(
                isinstance(x, NUM) and not isinstance(x, bool) for x in v):
            raise CaseError(f"{file}: [{where}] key {k!r}: expected a list of numbers, got {v!r}")
        out[k] = v
    return out


def _need(tab, keys, where, file, why):
    for k in keys:
        if tab.get(k) is None:
            raise CaseError(f"{file}: [{where}] missing key {k!r} (required {why})")


def check_function(f, where, file):
    f = check_table(f, FUNCTION, where, file)
    _need(f, FUNCTION_NEEDS[f["kind"]], where, file, f"for kind = {f['kind']!r}")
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


def check_damage(d, where, file):
    d = check_table(d, DAMAGE, where, file)
    needs = {"isotropic": ("beta0",), "case1": ("beta0", "beta1"), "case2": ("beta0", "beta1", "phi_deg"),
             "tabulated": ("theta_deg", "beta"), "rotated": ("of", "psi_deg")}[d["kind"]]
    _need(d, needs, where, file, f"for kind = {d['kind']!r}")
    allowed = set(needs) | {"kind", "phi_deg"} if d["kind"] == "case1" else set(needs) | {"kind"}
    extra = [k for k in d if k not in allowed]
    if extra:
        raise CaseError(f"{file}: [{where}] key {extra[0]!r} does not apply to kind = {d['kind']!r}; "
                        f"expected {sorted(allowed)}")
    if d["kind"] == "rotated":
        d["of"] = check_damage(d["of"], where + ".of", file)
    try:
        from constitutive import damage
        damage.from_spec(d)
    except ValueError as exc:
        raise CaseError(f"{file}: [{where}] {exc}") from None
    return d


def validate(raw, file="case.toml"):
    """Check a parsed case dict; returns the resolved case (defaults filled in)."""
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
    m = c["mesh"]
    _need(m, {"rectangle": ("x_max", "y_max", "nx", "ny"), "disk": ("radius", "n_rings"),
              "file": ("file",)}[m["kind"]], "mesh", file, f"for kind = {m['kind']!r}")
    if m["kind"] == "rectangle":
        if not (m["x_max"] > m["x_min"] and m["y_max"] > m["y_min"]):
            raise CaseError(f"{file}: [mesh] expected x_max > x_min and y_max > y_min")
    for i, hole in enumerate(m.get("holes") or []):
        if not (isinstance(hole, list) and len(hole) == 3 and all(isinstance(x, NUM) for x in hole) and hole[2] > 0):
            raise CaseError(f"{file}: [mesh] key 'holes': entry {i} must be [xc, yc, r] with r > 0, got {hole!r}")
    sets = raw.get("sets", {})
    if not isinstance(sets, dict):
        raise CaseError(f"{file}: [sets] must be a table of named sets")
    c["sets"] = {}
    for name, spec in sets.items():
        s = check_table(spec, SETS_ENTRY, f"sets.{name}", file)
        if not s:
            raise CaseError(f"{file}: [sets.{name}] needs a box bound (x_min, x_max, y_min, y_max) or expr")
        if "expr" in s and len(s) > 1:
            raise CaseError(f"{file}: [sets.{name}] give either expr or box bounds, not both")
        if "expr" in s:
            from .mesh import MeshError, parse_expression
            try:
                parse_expression(s["expr"], f"{file}: [sets.{name}] key 'expr'")
            except MeshError as exc:
                raise CaseError(str(exc)) from None
        c["sets"][name] = s
    _check_material(c["material"], set(raw["material"]) if isinstance(raw["material"], dict) else set(), file)
    c["bc"] = []
    bcl = raw.get("bc", [])
    if not isinstance(bcl, list):
        raise CaseError(f"{file}: bc must be an array of tables ([[bc]])")
    for i, b in enumerate(bcl):
        w = f"bc.{i}"
        b = check_table(b, BC, w, file)
        if b["type"] in ("velocity", "traction", "pressure"):
            b["function"] = check_function(b.get("function", {"kind": "constant", "value": 1.0}) if b["type"] != "velocity"
                                           else _needed_function(b, w, file), w + ".function", file)
        elif "function" in b:
            raise CaseError(f"{file}: [{w}] key 'function' does not apply to type = {b['type']!r}")
        if b["type"] == "traction":
            _need(b, ("vector",), w, file, "for type = 'traction'")
        if b["type"] == "pressure":
            _need(b, ("value",), w, file, "for type = 'pressure'")
        c["bc"].append(b)
    c["initial"] = []
    il = raw.get("initial", [])
    if not isinstance(il, list):
        raise CaseError(f"{file}: initial must be an array of tables ([[initial]])")
    for i, b in enumerate(il):
        c["initial"].append(check_table(b, INITIAL, f"initial.{i}", file))
    if "initial_stress" in c:
        s = c["initial_stress"]
        _need(s, ("stress",) if s["kind"] == "uniform" else ("surface_y",), "initial_stress", file,
              f"for kind = {s['kind']!r}")
        if s["kind"] == "geostatic" and not c["solver"].get("gravity"):
            raise CaseError(f"{file}: [initial_stress] kind = 'geostatic' needs [solver] gravity")
    o = c["output"]
    for i, p in enumerate(o.get("probes", [])):
        if not (isinstance(p, list) and len(p) == 2 and all(isinstance(x, NUM) for x in p)):
            raise CaseError(f"{file}: [output] key 'probes': entry {i} must be [x, y], got {p!r}")
    if "wave" in c:
        lo, hi = c["wave"]["interior"]
        if not 0 <= lo < hi <= 1:
            raise CaseError(f"{file}: [wave] key 'interior': expected 0 <= lo < hi <= 1, got {[lo, hi]}")
    names = set(c["sets"])
    for i, b in enumerate(c["bc"]):
        if b["set"] not in names and m["kind"] != "file":
            raise CaseError(f"{file}: [bc.{i}] key 'set': unknown set {b['set']!r}; defined: {sorted(names)}")
    for i, b in enumerate(c["initial"]):
        if b["set"] != "all" and b["set"] not in names and m["kind"] != "file":
            raise CaseError(f"{file}: [initial.{i}] key 'set': unknown set {b['set']!r}; defined: {sorted(names)}")
    if "contact" in c and c["contact"]["body"] not in names and m["kind"] != "file":
        raise CaseError(f"{file}: [contact] key 'body': unknown set {c['contact']['body']!r}")
    return c


def _needed_function(b, where, file):
    if "function" not in b:
        raise CaseError(f"{file}: [{where}] missing key 'function' (required for type = 'velocity')")
    return b["function"]


def _check_material(mat, given, file):
    if mat["model"] == "elastic":
        _need(mat, ("E", "nu"), "material", file, "for model = 'elastic'")
        if not -1 < mat["nu"] < 0.5:
            raise CaseError(f"{file}: [material] key 'nu': expected -1 < nu < 0.5, got {mat['nu']!r}")
        allowed = {"model", "density", "E", "nu"}
    else:
        _need(mat, ("alpha", "delta", "R", "E_b", "nu_b", "damage"), "material", file, "for model = 'granular'")
        if "bond_density" not in mat and not ("coordination" in mat and "solid_fraction" in mat):
            raise CaseError(f"{file}: [material] needs bond_density, or coordination and solid_fraction")
        if not 0 < mat["alpha"] < 1:
            raise CaseError(f"{file}: [material] key 'alpha': expected 0 < alpha < 1, got {mat['alpha']!r}")
        mat["damage"] = check_damage(mat["damage"], "material.damage", file)
        g = mat["griffith"]
        if isinstance(g, str):
            if g != "off":
                raise CaseError(f"{file}: [material] key 'griffith': expected \"off\" or a table {{T, v_max}}, got {g!r}")
        else:
            mat["griffith"] = check_table(g, GRIFFITH, "material.griffith", file)
        if mat.get("fabric_sample"):
            if mat.get("fabric_weights") is not None:
                raise CaseError(f"{file}: [material] give fabric_weights or fabric_sample, not both")
            try:
                w = fabric.weights_from_sample_file(Path(file).parent / mat["fabric_sample"], mat["n_theta"])
            except ValueError as exc:
                raise CaseError(f"{file}: [material] key 'fabric_sample': {exc}") from None
            mat["fabric_weights"] = w.tolist()   # the resolved case records the weights used
        if mat.get("fabric_weights") is not None and len(mat["fabric_weights"]) != mat["n_theta"]:
            raise CaseError(f"{file}: [material] key 'fabric_weights': expected {mat['n_theta']} values (n_theta)")
        regs = []
        for i, r in enumerate(mat.get("damage_region") or []):
            w = f"material.damage_region.{i}"
            r = check_table(r, {"set": R(str, "element set"), "damage": R(dict, "damage pattern")}, w, file)
            r["damage"] = check_damage(r["damage"], w + ".damage", file)
            regs.append(r)
        if regs:
            mat["damage_region"] = regs
        allowed = set(SCHEMA["material"]) - {"E", "nu"}
    for k in sorted(given):
        if k not in allowed:
            raise CaseError(f"{file}: [material] key {k!r} does not apply to model = {mat['model']!r}")
    for k in list(mat):
        if k not in allowed:
            del mat[k]          # defaults of the other model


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
    return keys, value


def apply_overrides(raw, overrides):
    raw = copy.deepcopy(raw)
    for text in overrides:
        keys, value = parse_override(text)
        d = raw
        for k in keys[:-1]:
            if isinstance(d, list):
                try:
                    d = d[int(k)]
                except (ValueError, IndexError):
                    raise CaseError(f"--set {text!r}: {k!r} is not an index of the list") from None
            else:
                d = d.setdefault(k, {})
        if isinstance(d, list):
            raise CaseError(f"--set {text!r}: cannot set an element of a list")
        d[keys[-1]] = value
    return raw


def from_dict(raw, base_dir=".", name="<dict>", overrides=()):
    """Validate a case given as a dict (e.g. built by dem_validation for a side-by-side run);
    relative paths resolve against base_dir, errors name `name` as the file."""
    case = validate(apply_overrides(raw, overrides), name)
    case["_dir"] = str(Path(base_dir).resolve())
    case["_file"] = name
    return case


def load(case_dir, overrides=()):
    """Read, override and validate CASE_DIR/case.toml (or a .toml path)."""
    p = Path(case_dir)
    file = p / "case.toml" if p.is_dir() else p
    if not file.exists():
        raise CaseError(f"{file}: no such case file")
    try:
        raw = tomllib.loads(file.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{file}: not valid TOML: {exc}") from None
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
    return "\n\n".join(parts)
