"""Figure blocks in Markdown: `<!-- figures:NAME -->` ... `<!-- /figures:NAME -->`.

A block may sit on its own lines (its text then starts and ends with a newline) or inside a
sentence.  Everything between the markers belongs to the renderer of NAME."""
import re
from pathlib import Path

from .context import ROOT

BLOCK_RE = re.compile(r"<!-- figures:([A-Za-z0-9_]+) -->(.*?)<!-- /figures:\1 -->", re.S)
OPEN_RE = re.compile(r"<!-- (/?)figures:([A-Za-z0-9_]+) -->")


class BlockError(ValueError):
    """A malformed or unknown block, or a block whose figures are missing."""


def doc_files(root=ROOT):
    """README.md and every Markdown file in docs/."""
    return [root / "README.md"] + sorted((root / "docs").glob("*.md"))


def blocks_in(text, where="<text>"):
    """[(name, content)] of the blocks in text; unbalanced markers are an error."""
    found = BLOCK_RE.findall(text)
    n_markers = len(OPEN_RE.findall(text))
    if n_markers != 2 * len(found):
        raise BlockError(f"{where}: {n_markers} figure markers but {len(found)} complete blocks "
                         "(every <!-- figures:NAME --> needs its <!-- /figures:NAME -->)")
    return found


def render_block(name, figures, blocks):
    """The text of block `name` from the figures.json dict."""
    if name not in blocks:
        raise BlockError(f"no renderer for block {name!r} (known: {', '.join(sorted(blocks))})")
    b = blocks[name]
    missing = [s for s in b.sources if s not in figures]
    if missing:
        raise BlockError(f"block {name!r} needs figures.json entries {missing}: run "
                         f"python docs/regenerate.py --only {' '.join(missing)}")
    text = b.func(*[dict(figures[s], name=s) for s in b.sources])
    if "<!--" in text:
        raise BlockError(f"block {name!r} rendered a marker")
    return text


def render_text(text, figures, blocks, where="<text>"):
    """text with every block re-rendered."""
    blocks_in(text, where)
    return BLOCK_RE.sub(lambda m: f"<!-- figures:{m.group(1)} -->{render_block(m.group(1), figures, blocks)}"
                                  f"<!-- /figures:{m.group(1)} -->", text)


def render_files(figures, blocks, root=ROOT, write=True):
    """Re-render every doc file; returns {path: (old, new)} of the files that change."""
    changed = {}
    for p in doc_files(Path(root)):
        old = p.read_text()
        new = render_text(old, figures, blocks, str(p.relative_to(root)))
        if new != old:
            changed[p] = (old, new)
            if write:
                p.write_text(new)
    return changed
