"""Producers about the project as a whole: the test count and the case-file schema."""
import re

from .registry import producer

TOTAL_RE = re.compile(r"^(\d+) tests? collected", re.M)


@producer("test_count", "python -m pytest --collect-only -q", retest=True)
def test_count(ctx):
    """Tests collected, in total and per file."""
    out = ctx.run(["-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"])
    per_file = {}
    for line in out.splitlines():
        if "::" in line:
            f = line.split("::")[0]
            per_file[f] = per_file.get(f, 0) + 1
    m = TOTAL_RE.search(out)
    if not m or int(m.group(1)) != sum(per_file.values()):
        raise ValueError(f"pytest --collect-only: cannot read the count from:\n{out[-500:]}")
    groups = {g: sum(n for f, n in per_file.items() if f.startswith(f"tests/test_{g}_"))
              for g in ("continuum", "dem")}
    print(f"  {m.group(1)} tests; {groups}")
    return {"total": int(m.group(1)), "per_file": dict(sorted(per_file.items())), "groups": groups}


@producer("case_schema", "continuum.case.schema_markdown()", retest=True)
def case_schema(ctx):
    """Every case-file key, its type, default and meaning, from the validating schema."""
    from continuum import case
    md = case.schema_markdown()
    print(f"  {md.count(chr(10)) + 1} lines")
    return {"markdown": md}


EXCERPT_CASE = "cases/plane_wave_p/case.toml"
EXCERPT_SECTIONS = ("[mesh]", "[sets.bottom]", "[material]", "[[bc]]")


@producer("case_excerpt", f"the {', '.join(EXCERPT_SECTIONS)} sections of {EXCERPT_CASE} (first of each)",
          retest=True)
def case_excerpt(ctx):
    """The README's case-file excerpt, cut from the shipped file (so it cannot drift from it)."""
    lines = (ctx.root / EXCERPT_CASE).read_text().splitlines()
    chunks, cur, seen = [], None, set()
    for line in lines:
        head = line.strip()
        if head.startswith("["):
            cur = [line] if head in EXCERPT_SECTIONS and head not in seen else None
            if cur is not None:
                seen.add(head)
                chunks.append(cur)
        elif cur is not None and head:
            cur.append(line)
    missing = set(EXCERPT_SECTIONS) - seen
    if missing:
        raise ValueError(f"{EXCERPT_CASE}: sections {sorted(missing)} not found")
    return {"file": EXCERPT_CASE, "toml": "\n\n".join("\n".join(c) for c in chunks)}
