"""The two tables of the figure machinery.

PRODUCERS: name -> Producer.  A producer runs a real command or public function of the
project and returns a JSON-able dict of what it measured (`values`); regenerate.py stores it in
docs/figures.json with the command, the date and the environment.
BLOCKS: name -> Block.  A block renderer turns the figures.json entries it names (`sources`)
into the Markdown between `<!-- figures:NAME -->` and `<!-- /figures:NAME -->`.
"""
from dataclasses import dataclass, field
from typing import Callable

PRODUCERS = {}
BLOCKS = {}


@dataclass(frozen=True)
class Producer:
    name: str
    func: Callable
    command: str
    expensive: bool = False          # run only when named (--only) or with --all
    retest: bool = False             # cheap and deterministic: tests/test_docs.py re-runs it and compares
    after: tuple = ()                # producers to run right after this one (they read its output)
    volatile: tuple = field(default=("timing",))   # value keys that are not compared on a re-run

    @property
    def summary(self):
        """The first paragraph of the producer function's docstring, on one line."""
        return " ".join((self.func.__doc__ or "").strip().split("\n\n")[0].split())


@dataclass(frozen=True)
class Block:
    name: str
    func: Callable
    sources: tuple


def producer(name, command, **kw):
    """Register fn(ctx) -> values as the producer `name` (command: what it runs, for the reader)."""
    def deco(fn):
        if name in PRODUCERS:
            raise ValueError(f"producer {name!r} registered twice")
        PRODUCERS[name] = Producer(name, fn, command, **kw)
        return fn
    return deco


def block(name, *sources):
    """Register fn(*entries) -> Markdown as the renderer of block `name`; entries are the
    figures.json entries of `sources`, in that order."""
    def deco(fn):
        if name in BLOCKS:
            raise ValueError(f"block {name!r} registered twice")
        BLOCKS[name] = Block(name, fn, tuple(sources))
        return fn
    return deco


def load_all():
    """Import every producer and renderer module (they register themselves)."""
    from . import (p_bench, p_compare, p_constitutive, p_continuum, p_dem, p_fracture, p_longwave,  # noqa: F401
                   p_project, r_bench, r_compare, r_constitutive, r_continuum, r_dem, r_fracture, r_longwave,
                   r_project)
    return PRODUCERS, BLOCKS
