"""Producers about the project as a whole: the test count and the case-file schema."""
import re

from .registry import producer

TOTAL_RE = re.compile(r"^(\d+) tests? collected", re.M)


@producer("test_count", "python -m pytest --collect-only -q", reproducible=True)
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


@producer("case_schema", "continuum.case.schema_markdown()", reproducible=True)
def case_schema(ctx):
    """Every case-file key, its type, default and meaning, from the validating schema."""
    from continuum import case
    md = case.schema_markdown()
    print(f"  {md.count(chr(10)) + 1} lines")
    return {"markdown": md}
