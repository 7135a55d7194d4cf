"""Blocks from the project-wide producers: test counts, the case schema."""
from .registry import block


@block("test_total", "test_count")
def test_total(e):
    return f"{e['values']['total']} tests"


@block("test_count_continuum", "test_count")
def test_count_continuum(e):
    v = e["values"]
    return f"{v['groups']['continuum']} tests"


@block("test_count_dem", "test_count")
def test_count_dem(e):
    return f"{e['values']['groups']['dem']} tests"


@block("case_schema", "case_schema")
def case_schema(e):
    return "\n" + e["values"]["markdown"] + "\n"


@block("case_excerpt", "case_excerpt")
def case_excerpt(e):
    v = e["values"]
    return f"\nAn excerpt of `{v['file']}`:\n\n```toml\n{v['toml']}\n```\n"


@block("producer_commands")
def producer_commands():
    """Every producer of docs/figures.json with the command it runs (the captions name the long
    ones by their regenerate line only)."""
    from .registry import PRODUCERS
    lines = []
    for name, p in PRODUCERS.items():
        flag = " (expensive: runs only with --only or --all)" if p.expensive else ""
        lines.append(f"- **{name}**{flag}: {p.summary}\n\n  `{p.command}`")
    return "\n" + "\n".join(lines) + "\n"
