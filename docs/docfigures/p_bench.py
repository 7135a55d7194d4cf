"""Producers for the benchmarks: `bench` parses the newest raw output file
docs/benchmarks-DATE.txt (what bench/*.py printed, each command after a `$ ` line);
`bench_run` runs the three scripts and writes a new raw file (expensive: many minutes, and the
peers must be installed)."""
import datetime
import re
import subprocess
import sys

from .registry import producer

BENCH_COMMANDS = (("python bench/bench_law.py", {}),
                  ("python bench/bench_fe.py --repeats 3 --peer", {}),
                  ("NUMBA_NUM_THREADS=1 python bench/bench_dem.py --repeats 3 --peer", {"NUMBA_NUM_THREADS": "1"}),
                  ("NUMBA_NUM_THREADS=1 python bench/bench_output.py --repeats 3", {"NUMBA_NUM_THREADS": "1"}))

LAW_RE = re.compile(r"^law regime=(\w+)\s+threads=(\d+) elements=(\d+) median_s=\S+ "
                    r"element_updates_per_s=(\S+) ns_per_update=(\S+)", re.M)
FE_RE = re.compile(r"^(elastic|granular-36|granular-bins|granular-growing|granular-nonlocal)\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+)\s", re.M)
FE_NOT_RUN_RE = re.compile(r"^(granular-nonlocal)\s+(\d+)\s+(\d+) not run: its neighbour lists need about (\S+) entries, "
                           r"more than the solver's cap of (\S+)$", re.M)
AKANTU_RE = re.compile(r"^akantu_explicit (\d+)x\d+ \((\d+) triangles, (\d+) steps\), 1 core: ([\d.]+) ns", re.M)
DEM_RE = re.compile(r"^\s+(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+)\s+(\S+)\s+(\S+)\s+(\d+)\s*$", re.M)
TABLES_RE = re.compile(r"^tables: 42 wave runs, (\d+) workers, wall ([\d.]+) s", re.M)
LAMMPS_RE = re.compile(r"^LAMMPS BPM on our (\d+)-disk assembly: (\S+) bond-updates/s \(median\); ours (\S+); "
                       r"ratio ([\d.]+)x", re.M)
# the raw files of 2026-12-16 and before compared one assembly only (the smallest)
LAMMPS_OLD_RE = re.compile(r"^LAMMPS BPM on our assembly: (\S+) bond-updates/s \(median\); ours (\S+); ratio ([\d.]+)x",
                           re.M)
CRACK_RE = re.compile(r"^cracking: (\d+) particles, (\d+) bonds, (\d+) steps, wall ([\d.]+) s, (\S+) bond-updates/s, "
                      r"(\d+) growth events \(([\d.]+) % of the bond updates\), (\d+) bonds severed", re.M)
CRACK_PEER_RE = re.compile(r"^cracking against LAMMPS BPM \(elastic\) on the (\d+)-disk assembly: ours (\S+), "
                           r"LAMMPS (\S+); ratio ([\d.]+)x", re.M)
NUMBA_RE = re.compile(r"^numba (\S+), NUMBA_NUM_THREADS=(\d+), medians of (\d+), load average ([\d.]+)", re.M)
LOAD_END_RE = re.compile(r"^load average at the end ([\d.]+)", re.M)
OUTPUT_RE = re.compile(r"^elements (\d+), t_end (\S+) s, (\d+) runs each\n"
                       r"no history rows\s+: ([\d.]+) s.*\n4 probes every 2 us\s+: ([\d.]+) s.*\n"
                       r"history overhead\s+: (-?[\d.]+) %", re.M)


def latest_raw_file(root):
    files = sorted((root / "docs").glob("benchmarks-*.txt"))
    if not files:
        raise FileNotFoundError("no docs/benchmarks-*.txt: run python docs/regenerate.py --only bench_run")
    return files[-1]


def sections(text):
    """{command: output} of a raw file, split at its `$ command` lines."""
    out, cur = {}, None
    for line in text.splitlines():
        if line.startswith("$ "):
            cur = line[2:].strip()
            out[cur] = []
        elif cur is not None:
            out[cur].append(line)
    return {k: "\n".join(v) for k, v in out.items()}


def parse(text):
    """The figures of one raw benchmark file."""
    sec = sections(text)
    law = [{"regime": m[0], "threads": int(m[1]), "elements": int(m[2]), "updates_per_s": float(m[3]),
            "ns_per_update": float(m[4])} for m in LAW_RE.findall(sec.get("python bench/bench_law.py", ""))]
    fe_text = next((v for k, v in sec.items() if k.startswith("python bench/bench_fe.py")), "")
    fe = [{"law": m[0], "nx": int(m[1]), "elements": int(m[2]), "threads": int(m[3]), "steps": int(m[4]),
           "ns": float(m[5])} for m in FE_RE.findall(fe_text)]
    akantu = [{"nx": int(m[0]), "elements": int(m[1]), "steps": int(m[2]), "ns": float(m[3])}
              for m in AKANTU_RE.findall(fe_text)]
    dem_text = next((v for k, v in sec.items() if "bench/bench_dem.py" in k), "")
    dem = [{"particles": int(m[0]), "bonds": int(m[1]), "steps": int(m[2]), "wall_s": float(m[3]),
            "particle_steps_per_s": float(m[4]), "bond_updates_per_s": float(m[5])} for m in DEM_RE.findall(dem_text)]
    v = {"commands": list(sec), "law": law, "fe": fe, "akantu": akantu, "dem": dem,
         "fe_not_run": [{"law": m[0], "nx": int(m[1]), "elements": int(m[2]), "entries": float(m[3]), "cap": float(m[4])}
                        for m in FE_NOT_RUN_RE.findall(fe_text)]}
    nm = NUMBA_RE.search(fe_text)
    if nm:
        v["fe_setup"] = {"numba": nm[1], "threads_max": int(nm[2]), "repeats": int(nm[3]), "load_start": float(nm[4])}
    le = LOAD_END_RE.search(fe_text)
    if le:
        v["fe_setup"]["load_end"] = float(le[1])
    t = TABLES_RE.search(dem_text)
    if t:
        v["tables"] = {"workers": int(t[1]), "wall_s": float(t[2])}
    lm = LAMMPS_RE.findall(dem_text)
    if not lm and dem:
        lm = [(dem[0]["particles"],) + m for m in LAMMPS_OLD_RE.findall(dem_text)]
    if lm:
        v["lammps"] = [{"particles": int(m[0]), "bond_updates_per_s": float(m[1]), "ours": float(m[2]),
                        "ratio": float(m[3])} for m in lm]
    cm = CRACK_RE.search(dem_text)
    if cm:
        v["cracking"] = {"particles": int(cm[1]), "bonds": int(cm[2]), "steps": int(cm[3]), "wall_s": float(cm[4]),
                         "bond_updates_per_s": float(cm[5]), "growth_events": int(cm[6]), "growth_pct": float(cm[7]),
                         "severed": int(cm[8])}
    cp = CRACK_PEER_RE.search(dem_text)
    if cp:
        v["cracking"]["lammps_elastic"] = float(cp[3])
        v["cracking"]["ratio"] = float(cp[4])
    out_text = next((v for k, v in sec.items() if "bench/bench_output.py" in k), "")
    om = OUTPUT_RE.search(out_text)
    if om:
        v["output"] = {"elements": int(om[1]), "t_end": float(om[2]), "repeats": int(om[3]),
                       "quiet_s": float(om[4]), "probes_s": float(om[5]), "overhead_pct": float(om[6])}
    if not (law and fe and dem):
        raise ValueError(f"benchmark file: expected law, FE and DEM output, found {len(law)}, {len(fe)}, {len(dem)} rows")
    return v


@producer("bench", "parse docs/benchmarks-DATE.txt (raw output of bench/bench_law.py, bench_fe.py, bench_dem.py)",
          retest=True, volatile=())
def bench(ctx):
    """The law, FE and DEM tables, the peers' figures and the load, from the newest raw file."""
    path = latest_raw_file(ctx.root)
    v = parse(path.read_text())
    v["file"] = str(path.relative_to(ctx.root))
    print(f"  {v['file']}: {len(v['law'])} law, {len(v['fe'])} FE, {len(v['dem'])} DEM rows")
    return v


@producer("bench_run", " && ".join(c for c, _ in BENCH_COMMANDS) + " > docs/benchmarks-DATE.txt",
          expensive=True, after=("bench",))
def bench_run(ctx):
    """Run the benchmarks one after another and keep their raw output."""
    import os
    date = datetime.date.today().isoformat()
    lines = [f"# Raw benchmark output, {date}, {os.cpu_count()} cores, one run after another", ""]
    for cmd, env_extra in BENCH_COMMANDS:
        args = cmd.split("python ", 1)[1].split()
        env = ctx.env(threads=int(env_extra.get("NUMBA_NUM_THREADS", ctx.threads)))
        print(f"  $ {cmd}", flush=True)
        r = subprocess.run([sys.executable] + args, cwd=ctx.root, env=env, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"`{cmd}` exited {r.returncode}: {r.stderr[-2000:]}")
        lines += [f"$ {cmd}", r.stdout.rstrip(), ""]
    path = ctx.root / "docs" / f"benchmarks-{date}.txt"
    path.write_text("\n".join(lines))
    return {"file": str(path.relative_to(ctx.root))}


ACCURACY_COMMAND = "python bench/bench_accuracy.py --peer"
ACC_ROW_RE = re.compile(r"^(continuum P[12]|akantu _triangle_[36])\s+(\d+)\s+([\d.]+)\s+(\d+)\s+(\d+)\s+(\d+)\s+"
                        r"([\d.]+)\s+([\d.]+)\s", re.M)
ACC_TIME_RE = re.compile(r"^time to 2 % L2, (continuum P[12]|akantu _triangle_[36]): ([\d.]+) s", re.M)
ACC_LOAD_RE = re.compile(r"^load average (before|after): ([\d.]+)", re.M)


def latest_file(root, prefix, producer_name):
    """The newest docs/PREFIX-DATE.txt (the raw output a *_run producer kept)."""
    files = sorted((root / "docs").glob(f"{prefix}-*.txt"))
    if not files:
        raise FileNotFoundError(f"no docs/{prefix}-*.txt: run python docs/regenerate.py --only {producer_name}")
    return files[-1]


def parse_latest(ctx, prefix, producer_name, parser):
    """parser(text) of the newest docs/PREFIX-DATE.txt, with the file's name under "file"."""
    path = latest_file(ctx.root, prefix, producer_name)
    return dict(parser(path.read_text()), file=str(path.relative_to(ctx.root)))


def run_raw(ctx, command, prefix):
    """Run `python ...` (command) from the project root on one thread and keep its output as
    docs/PREFIX-DATE.txt, after a `$ command` line."""
    date = datetime.date.today().isoformat()
    r = subprocess.run([sys.executable] + command.split()[1:], cwd=ctx.root, env=ctx.env(threads=1),
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"`{command}` exited {r.returncode}: {r.stderr[-2000:]}")
    path = ctx.root / "docs" / f"{prefix}-{date}.txt"
    path.write_text(f"$ {command}\n{r.stdout}")
    return {"file": str(path.relative_to(ctx.root))}


def parse_accuracy(text):
    """Rows (code, NX, h, elements, nodes, steps, wall, L2 %) and the times to 2 % of one raw file."""
    rows = [{"code": m[0], "nx": int(m[1]), "h_mm": float(m[2]), "elements": int(m[3]), "nodes": int(m[4]),
             "steps": int(m[5]), "wall_s": float(m[6]), "error_pct": float(m[7])} for m in ACC_ROW_RE.findall(text)]
    times = {m[0]: float(m[1]) for m in ACC_TIME_RE.findall(text)}
    load = {m[0]: float(m[1]) for m in ACC_LOAD_RE.findall(text)}
    if not rows or "continuum P1" not in times:
        raise ValueError(f"accuracy file: expected rows and the time to 2 % of continuum P1, found {len(rows)} rows, "
                         f"times {sorted(times)}")
    return {"rows": rows, "time_to_2pct_s": times, "load": load}


def raw_benchmark(name, command, parser, doc, summary):
    """Register the pair of producers of a benchmark kept as raw output: NAME parses the newest
    docs/NAME-DATE.txt (cheap, re-tested), NAME_run runs `command` and writes a new one (expensive)."""
    @producer(name, f"parse docs/{name}-DATE.txt (raw output of {command})", retest=True, volatile=())
    def parse_it(ctx):
        v = parse_latest(ctx, name, name + "_run", parser)
        print(f"  {v['file']}: {summary(v)}")
        return v

    @producer(name + "_run", f"{command} > docs/{name}-DATE.txt", expensive=True, after=(name,))
    def run_it(ctx):
        return run_raw(ctx, command, name)
    parse_it.__doc__, run_it.__doc__ = doc, f"Run `{command}` and keep its output."
    return parse_it, run_it


accuracy, accuracy_run = raw_benchmark(
    "accuracy", ACCURACY_COMMAND, parse_accuracy,
    "Time to 2 % L2 on Lamb's problem for both orders and Akantu's 3- and 6-node triangles.",
    lambda v: f"{len(v['rows'])} rows, times to 2 %: {v['time_to_2pct_s']}")


MPI_COMMAND = "python bench/bench_mpi.py --sizes 100000 1000000 --steps 20"
MPI_ROW_RE = re.compile(r"^([\w-]+)\s+([\d,]+) el: 1 rank ([\d.]+) ns/el-cycle, 2 ranks ([\d.]+) \((\w+), \[([\d, ]+)\] el, "
                        r"(\d+) shared nodes\): strong ([\d.]+)x; weak \(1 rank at [\d,]+\) efficiency ([\d.]+); "
                        r"exchange ([\d.]+) % of a step\n\s+cost model: c_e ([\d.]+) ns/element, exchange alone "
                        r"(\d+) us = c_h (\d+) ns/shared node, c_0 (-?\d+) us/step -> speedup at 100 ranks "
                        r"([\d.]+)x, at 1000 ranks ([\d.]+)x", re.M)
MPI_LOAD_RE = re.compile(r"^load average (before|after): \(([\d.]+),", re.M)


def parse_mpi(text):
    rows = [{"law": m[0], "elements": int(m[1].replace(",", "")), "ns_1": float(m[2]), "ns_2": float(m[3]),
             "partition": m[4], "elements_per_rank": [int(x) for x in m[5].split(",")], "shared_nodes": int(m[6]),
             "strong": float(m[7]),
             "weak_efficiency": float(m[8]), "exchange_pct": float(m[9]), "c_e_ns": float(m[10]),
             "exchange_alone_us": float(m[11]), "c_h_ns": float(m[12]), "c_0_us": float(m[13]),
             "speedup_100": float(m[14]), "speedup_1000": float(m[15])} for m in MPI_ROW_RE.findall(text)]
    if not rows:
        raise ValueError("mpi benchmark file: no rows")
    return {"rows": rows, "load": {m[0]: float(m[1]) for m in MPI_LOAD_RE.findall(text)}}


mpi, mpi_run = raw_benchmark(
    "mpi", MPI_COMMAND, parse_mpi, "Strong and weak scaling 1 -> 2 ranks, the exchange share and the cost model.",
    lambda v: f"{len(v['rows'])} rows")

MPI_NONLOCAL_COMMAND = "python bench/bench_mpi.py --sizes 100000 --laws granular granular-nonlocal --steps 20"
mpi_nonlocal, mpi_nonlocal_run = raw_benchmark(
    "mpi_nonlocal", MPI_NONLOCAL_COMMAND, parse_mpi,
    "The granular law with and without the nonlocal driving strain on 1 and 2 ranks (its ghost points' exchange).",
    lambda v: f"{len(v['rows'])} rows")
