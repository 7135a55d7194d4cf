"""The numba caches of the project's compiled kernels, and how to clear them.

numba keys a cached kernel on the source file of the function it compiled, not on the files of
the functions it inlined or called: continuum/kernels.py and dem_validation/kernels.py inline the
law and the Griffith code of constitutive/, so after an edit of constitutive/ alone their caches
still hold the old code (silently: a changed parameter layout reads the wrong slots).
`python -m constitutive clear-cache` deletes every cached kernel of the three packages, in their
__pycache__ folders and, when NUMBA_CACHE_DIR is set, under it; the next run recompiles.
"""
import os
from pathlib import Path

PACKAGES = ("constitutive", "continuum", "dem_validation")
SUFFIXES = (".nbi", ".nbc")


def cache_files(root=None, cache_dir=None):
    """The cached-kernel files (.nbi index, .nbc code) of the packages under `root` (the project
    folder), and under `cache_dir` (default: $NUMBA_CACHE_DIR, if set) those whose names start
    with one of the packages' module names."""
    root = Path(root) if root is not None else Path(__file__).resolve().parents[1]
    found = [p for pkg in PACKAGES for p in (root / pkg).rglob("*") if p.suffix in SUFFIXES]
    cache_dir = cache_dir if cache_dir is not None else os.environ.get("NUMBA_CACHE_DIR")
    if cache_dir and Path(cache_dir).is_dir():
        modules = {p.stem for pkg in PACKAGES for p in (root / pkg).rglob("*.py")}
        found += [p for p in Path(cache_dir).rglob("*") if p.suffix in SUFFIXES and p.name.split(".")[0] in modules]
    return sorted(set(found))


def clear(root=None, cache_dir=None):
    """Delete the cached kernels (`cache_files`); returns how many files went."""
    n = 0
    for p in cache_files(root, cache_dir):
        try:
            p.unlink()
            n += 1
        except FileNotFoundError:       # another process cleared it first
            pass
    return n
