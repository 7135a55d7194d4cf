"""numba propagates a caller's fast-math flags to the jitted functions it calls (the flags are
not part of a compiled function's signature), and its cache keeps the first compilation of each
signature: a callee shared between a
fast-math caller and a plain one then runs with the flags of whichever process compiled it first,
and results that amplify the last bit (the fracture tests past their peak) depend on the order in
which a machine first ran things (docs/fracture.md, "the compiled code").  The rule that keeps
every result independent of that order: a function compiled with fastmath calls only jitted
functions inlined into it (inline="always") or compiled with the same fastmath themselves (so
their flags are the same whichever caller compiles them first), never a plain shared one."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("constitutive", "continuum", "dem_validation")


def _njit_options(node):
    """{keyword: value source} of a function's @njit(...) decorator, or None if it has none."""
    for d in node.decorator_list:
        call = d if isinstance(d, ast.Call) else None
        name = (call.func if call else d)
        name = name.attr if isinstance(name, ast.Attribute) else getattr(name, "id", None)
        if name == "njit":
            return {k.arg: ast.unparse(k.value) for k in (call.keywords if call else [])}
    return None


def _called_names(node):
    """The names called in a function's body (f(...) and m.f(...): f), its decorators left out."""
    out = []
    for stmt in node.body:
        for call in ast.walk(stmt):
            if isinstance(call, ast.Call):
                f = call.func
                out.append(f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None))
    return out


def _jitted_functions():
    """{name: (module path, options, node)} of every @njit function of the packages."""
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef):
                    opts = _njit_options(node)
                    if opts is not None:
                        out.setdefault(node.name, []).append((path, opts, node))
    return out


def test_fast_math_functions_call_only_inlined_jitted_functions():
    jitted = _jitted_functions()
    fast = [(name, path, node) for name, defs in jitted.items() for path, opts, node in defs
            if opts.get("fastmath", "False") not in ("False", "None")]
    assert fast, "no fast-math function found: the scan is broken"
    bad = []
    for name, path, node in fast:
        flags = _njit_options(node)["fastmath"]
        for callee in _called_names(node):
            for _, opts, _ in jitted.get(callee, []):
                if opts.get("inline") != "'always'" and opts.get("fastmath") != flags:
                    bad.append(f"{path.relative_to(ROOT)}: {name} (fastmath={flags}) calls {callee}, neither "
                               f"inline='always' nor fastmath={flags}")
    assert not bad, "\n".join(sorted(set(bad)))


def test_the_scan_finds_a_violation():
    """The rule's scan on a module written to break it: a fast-math function calling a shared one."""
    src = ("from numba import njit\n@njit(cache=True)\ndef shared(x):\n    return x + 1.0\n"
           "@njit(cache=True, fastmath=True)\ndef fast(x):\n    return shared(x) * 2.0\n")
    tree = ast.parse(src)
    defs = {n.name: _njit_options(n) for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert defs["fast"]["fastmath"] == "True" and "inline" not in defs["shared"]
    assert _called_names(tree.body[2]) == ["shared"]
