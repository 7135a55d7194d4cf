"""Regenerate every figure of README.md and docs/*.md from the commands that measure it.

    python docs/regenerate.py --list                 producers, their commands and last run
    python docs/regenerate.py                        run the cheap producers, re-render every block
    python docs/regenerate.py --only NAME [NAME...]  run these producers (cheap or expensive), re-render
    python docs/regenerate.py --all                  every producer, the expensive ones too
    python docs/regenerate.py --render-only          re-render the blocks from docs/figures.json
    options: --threads N (timed runs, default 2), --work DIR (keep the commands' outputs)

Each producer runs a real command or public function, prints what it measured and stores it in
docs/figures.json with the command, the date and the environment; every
`<!-- figures:NAME -->` ... `<!-- /figures:NAME -->` block is then re-written from that file
(tests/test_docs.py checks that the files equal a fresh rendering).  Expensive producers
(buried_source with 1e6 elements, the six-seed DEM study, running the benchmarks) run only when
named or with --all; their entries keep the date they were run.
"""
import argparse
import datetime
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(1, str(Path(__file__).resolve().parents[1]))

from docfigures import markers, registry  # noqa: E402
from docfigures.context import Context, ProducerError  # noqa: E402

FIGURES = Path(__file__).resolve().parent / "figures.json"


def load_figures(path=FIGURES):
    return json.loads(path.read_text()) if path.exists() else {}


def save_figures(figures, path=FIGURES):
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(dict(sorted(figures.items())), indent=1, sort_keys=False) + "\n")
    os.replace(tmp, path)


def measure(prod, ctx):
    """Run one producer; its figures.json entry."""
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    values = prod.func(ctx)
    return {"command": prod.command, "date": datetime.date.today().isoformat(),
            "expensive": prod.expensive,
            "environment": {"NUMBA_NUM_THREADS_timed": ctx.threads, "cpus": os.cpu_count(),
                            "load_average": [round(load0, 2), round(os.getloadavg()[0], 2)],
                            "producer_wall_s": round(time.perf_counter() - t0, 1)},
            "values": values}


def selected(producers, only, run_all):
    if only:
        unknown = [n for n in only if n not in producers]
        if unknown:
            raise ValueError(f"--only: unknown producer(s) {unknown}; expected names from --list")
        names = list(only)
    else:
        names = [n for n, p in producers.items() if run_all or not p.expensive]
    for n in list(names):                       # dependants read the output of what they follow
        for a in producers[n].after:
            if a not in names:
                names.append(a)
    return names


def list_producers(producers, blocks, figures):
    users = {}
    for b in blocks.values():
        for s in b.sources:
            users.setdefault(s, []).append(b.name)
    for n, p in producers.items():
        e = figures.get(n)
        when = f"last run {e['date']}" if e else "never run"
        flag = " [expensive: --only or --all]" if p.expensive else ""
        print(f"{n}{flag}: {when}\n    {p.command}\n    {p.summary}\n    blocks: {', '.join(users.get(n, [])) or '-'}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python docs/regenerate.py", description=__doc__.split("\n")[0])
    ap.add_argument("--list", action="store_true", help="list producers and exit")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these producers")
    ap.add_argument("--all", action="store_true", help="run every producer, the expensive ones too")
    ap.add_argument("--render-only", action="store_true", help="only re-render the blocks from figures.json")
    ap.add_argument("--threads", type=int, default=2, help="NUMBA_NUM_THREADS of the timed runs (default 2)")
    ap.add_argument("--work", help="folder for the commands' outputs (default: a temporary folder)")
    ap.add_argument("--traceback", action="store_true", help="show the full traceback when a producer fails")
    a = ap.parse_args(argv)
    if a.threads < 1:
        ap.error(f"--threads must be >= 1, got {a.threads}")
    producers, blocks = registry.load_all()
    figures = load_figures()
    if a.list:
        list_producers(producers, blocks, figures)
        return 0
    if not a.render_only:
        try:
            names = selected(producers, a.only, a.all)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        with tempfile.TemporaryDirectory(prefix="regenerate_") as tmp:
            ctx = Context(a.work or tmp, threads=a.threads)
            for n in names:
                print(f"[{n}] {producers[n].command}", flush=True)
                try:
                    figures[n] = measure(producers[n], ctx)
                except Exception as exc:             # a command failed, or its output changed shape
                    if a.traceback:
                        raise
                    kind = "" if isinstance(exc, ProducerError) else f"{type(exc).__name__}: "
                    print(f"error: producer {n}: {kind}{exc} (figures.json keeps its earlier entries; "
                          "--traceback shows where)", file=sys.stderr)
                    return 1
                save_figures(figures)
    try:
        changed = markers.render_files(figures, blocks)
    except markers.BlockError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for p in changed:
        print(f"rewrote {p.relative_to(markers.ROOT)}")
    print(f"{len(changed)} file(s) changed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
