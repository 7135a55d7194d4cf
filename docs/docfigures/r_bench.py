"""Blocks from the benchmark raw file (README, docs/continuum.md, docs/dem.md).

The aims quoted here are the project's targets, not measurements: elastic FE cycle at most
0.2 x Akantu's, the 36-bin law faster than Akantu's elastic cycle, the DEM at least 10 x LAMMPS
BPM per core at every size and 4 x while cracks grow, the 42 DEM wave runs under a minute."""
from .fmt import sci, table, thousands
from .registry import block

LAW_LABELS = {"fast": "Griffith on, no bond can crack (cached moduli + exact Griffith bound)",
              "bins": "crack closure on: the 36-bin sum in every update",
              "contact": "the contact closure, half the bins severed and compressed: the bin sum with their contacts",
              "growing": "every element cracking: bins + subcycled growth + moduli refresh"}
FE_LABELS = {"elastic": "elastic", "granular-36": "granular, 36 bins, Griffith on (fast path)",
             "granular-bins": "granular, 36-bin loop in every element (crack closure on)",
             "granular-growing": "granular, cracks growing in every bin of every element (Griffith subcycling)",
             "granular-nonlocal": "the same with nonlocal_radius = 3 element sides (the strain's bell average in every element)"}
AIM_ELASTIC = 0.2       # elastic cycle / Akantu's, at most
AIM_DEM = 10.0          # DEM bond-updates/s / LAMMPS BPM's, at least, at every size
AIM_DEM_CRACKING = 4.0  # ... while cracks grow (against LAMMPS's elastic loop)
AIM_TABLES_S = 60.0     # the 42 wave runs, wall time at most
AIM_GROWING_OVER_BINS = 10.0   # the law's growing-crack update over its 36-bin update, at most
AIM_OUTPUT_PCT = 5.0    # history rows every 2 us, extra wall time at most


def src(e):
    return f"raw output: `{e['values']['file']}`"


def _fe(v, law, nx, th):
    return next((r["ns"] for r in v["fe"] if r["law"] == law and r["nx"] == nx and r["threads"] == th), None)


def _akantu(v, nx):
    return next((r["ns"] for r in v["akantu"] if r["nx"] == nx), None)


def met(ok):
    return "met" if ok else "NOT met"


@block("bench_law_table", "bench")
def bench_law_table(e):
    v = e["values"]
    rows = []
    for regime in ("fast", "bins", "contact", "growing"):
        if not any(x["regime"] == regime for x in v["law"]):
            continue                           # an older benchmark file without the regime
        cells = []
        for th in (1, 2):
            r = next(x for x in v["law"] if x["regime"] == regime and x["threads"] == th)
            cells.append(f"{sci(r['updates_per_s'])} ({r['ns_per_update']:.1f} ns)")
        rows.append([LAW_LABELS[regime]] + cells)
    sizes = sorted({r["elements"] for r in v["law"]}, reverse=True)
    ns = {x["regime"]: x["ns_per_update"] for x in v["law"] if x["threads"] == 1}
    ratio = ns["growing"] / ns["bins"]
    return ("\n**Law kernel** (`python bench/bench_law.py`, " + " / ".join(thousands(n) for n in sizes)
            + f" elements, the smaller for the cracking case; {src(e)}):\n\n"
            + table(("regime (N_theta = 36)", "1 thread: updates/s", "2 threads"), rows)
            + f"\n\nA growing-crack update costs {ratio:.1f}x a 36-bin update on one thread (aim: at most "
            f"{AIM_GROWING_OVER_BINS:g}x, {met(ratio <= AIM_GROWING_OVER_BINS)}).\n")


@block("bench_fe_table", "bench")
def bench_fe_table(e):
    v = e["values"]
    sizes = sorted({r["nx"] for r in v["fe"]})
    n_el = {r["nx"]: r["elements"] for r in v["fe"]}
    head = ["law"]
    for nx in sizes:
        head += [f"{thousands(n_el[nx])} el., 1 thread", "2 threads"]
    rows = []
    for law in [k for k in FE_LABELS if _fe(v, k, sizes[0], 1) is not None]:
        row = [FE_LABELS[law]]
        for nx in sizes:
            one, two, ak = _fe(v, law, nx, 1), _fe(v, law, nx, 2), _akantu(v, nx)
            row += ["" if one is None else f"{one:.1f}" + (f" ({one / ak:.2f}x)" if ak else ""),
                    f"{two:.1f}" if two else ""]
        rows.append(row)
    if v["akantu"]:
        row = ["Akantu elastic, 1 core, same session"]
        for nx in sizes:
            ak = _akantu(v, nx)
            row += [f"{ak:.1f}" if ak else "", ""]
        rows.append(row)
    el_ok = all(_fe(v, "elastic", nx, 1) <= AIM_ELASTIC * _akantu(v, nx) for nx in sizes if _akantu(v, nx))
    g36_ok = all(_fe(v, "granular-36", nx, 1) < _akantu(v, nx) for nx in sizes if _akantu(v, nx))
    bins_ok = all(_fe(v, "granular-bins", nx, 1) < _akantu(v, nx) for nx in sizes if _akantu(v, nx))
    s = v.get("fe_setup", {})
    load = f"; load average {s['load_start']:.2f} at the start, {s['load_end']:.2f} at the end" if "load_end" in s else ""
    e1, e3 = _fe(v, "elastic", sizes[0], 1), _fe(v, "elastic", sizes[-1], 1)
    skipped = "".join(f" The nonlocal law was not run at {thousands(r['elements'])} elements: its neighbour lists "
                      f"would need about {r['entries']:.3g} entries, more than the solver's cap of {r['cap']:.3g}, "
                      f"which refuses such a case." for r in v.get("fe_not_run", []))
    return ("\n**Explicit FE cycle** (`python bench/bench_fe.py --repeats 3 --peer`; ns per element-cycle, the "
            f"ratio to Akantu's elastic cycle on the same mesh in brackets; {src(e)}{load}). Aims: elastic <= "
            f"{AIM_ELASTIC}x Akantu, {met(el_ok)} at every size; the 36-bin law faster than Akantu's elastic cycle, "
            f"{met(g36_ok)}" + (" (also when every element runs its bin loop)" if bins_ok else
                                 "; with every element in its bin loop, not at every size") + ":\n\n"
            + table(head, rows)
            + f"\n\nThe elastic cost per element-cycle on one thread goes from {e1:.1f} ns at "
            f"{thousands(n_el[sizes[0]])} elements to {e3:.1f} ns at {thousands(n_el[sizes[-1]])} "
            f"({e3 / e1:.2f}x)" + (": the largest mesh no longer fits in the caches (docs/continuum.md section 7)."
                                   if e3 / e1 > 1.1 else ": flat, although the largest mesh no longer fits in the "
                                   "caches, so in this session the memory traffic did not set the cost "
                                   "(docs/continuum.md section 7).")
            + skipped + "\n")


@block("bench_dem_table", "bench")
def bench_dem_table(e):
    v = e["values"]
    rows = [(thousands(r["particles"]), thousands(r["bonds"]), r["steps"], sci(r["particle_steps_per_s"]),
             sci(r["bond_updates_per_s"])) for r in v["dem"]]
    out = ("\n**DEM** (`NUMBA_NUM_THREADS=1 python bench/bench_dem.py --repeats 3 --peer`, one core, contacts, "
           "bonds, Griffith checks and neighbour search on; the larger assemblies are the settled 1042 sample "
           f"tiled along its periodic x; {src(e)}):\n\n"
           + table(("particles", "bonds", "steps", "particle-steps/s", "bond-updates/s"), rows) + "\n")
    if "cracking" in v:
        C = v["cracking"]
        out += (f"\nWhile cracks grow (the {thousands(C['particles'])}-disk assembly with a weak cement, "
                f"{C['growth_pct']:.2f} % of the bond updates growing a crack, {thousands(C['severed'])} of "
                f"{thousands(C['bonds'])} bonds severed in {C['steps']} steps): {sci(C['bond_updates_per_s'])} "
                "bond-updates/s.")
    if "lammps" in v:
        parts = ", ".join(f"{thousands(L['particles'])} disks {sci(L['bond_updates_per_s'])} (ours "
                          f"**{L['ratio']:.1f}x**)" for L in v["lammps"])
        ok = all(L["ratio"] >= AIM_DEM for L in v["lammps"])
        out += (f"\nLAMMPS BPM on our exported assemblies, same session, bond-updates/s: {parts} (aim: "
                f"{AIM_DEM:g}x at every size, {met(ok)}).")
        if "ratio" in v.get("cracking", {}):
            C = v["cracking"]
            out += (f" While cracks grow, ours is **{C['ratio']:.1f}x** LAMMPS's elastic rate on the same assembly "
                    f"(its fastest loop; aim: {AIM_DEM_CRACKING:g}x, {met(C['ratio'] >= AIM_DEM_CRACKING)}).")
    if "tables" in v:
        T = v["tables"]
        out += (f" The 42 wave runs of `python -m dem_validation tables` take **{T['wall_s']:.2f} s** on "
                f"{T['workers']} workers (aim: under {AIM_TABLES_S:g} s, {met(T['wall_s'] < AIM_TABLES_S)}).")
    return out + "\n"


@block("bench_output_line", "bench")
def bench_output_line(e):
    v = e["values"]
    if "output" not in v:
        return ""
    o = v["output"]
    return (f"\n**History output** (`NUMBA_NUM_THREADS=1 python bench/bench_output.py --repeats 3`, {thousands(o['elements'])} "
            f"elements, one thread; {src(e)}): four probes with a history row every 2 us take {o['probes_s']:.2f} s "
            f"against {o['quiet_s']:.2f} s with one row at the end, an overhead of {o['overhead_pct']:.1f} % "
            f"(aim: at most {AIM_OUTPUT_PCT:g} %, {met(o['overhead_pct'] <= AIM_OUTPUT_PCT)}; medians of "
            f"{o['repeats']} runs on a shared machine, so a negative figure is noise).\n")


AIM_T6_OVER_AKANTU_T6 = 0.25   # time to 2 % L2 of our T6 over Akantu's _triangle_6, at most


@block("accuracy_table", "accuracy")
def accuracy_table(e):
    v = e["values"]
    rows = [(r["code"], r["nx"], f"{r['h_mm']:.3f}", thousands(r["elements"]), thousands(r["nodes"]), r["steps"],
             f"{r['wall_s']:.3f}", f"{1e9 * r['wall_s'] / (r['steps'] * r['elements']):.1f}", f"{r['error_pct']:.3f}")
            for r in v["rows"]]
    t = v["time_to_2pct_s"]
    times = "; ".join(f"{k} {x:.2f} s" for k, x in t.items())
    out = (f"\n**Time to 2 % L2 on Lamb's problem** (`python bench/bench_accuracy.py --peer`, one core each, "
           f"medians of 3 timed runs; load average {v['load'].get('before', float('nan')):.2f} before, "
           f"{v['load'].get('after', float('nan')):.2f} after; {src(e)}):\n\n"
           + table(("code / element", "NX", "h (mm)", "elements", "nodes", "steps", "wall (s)", "ns per element-step",
                    "L2 error (%)"), rows)
           + f"\n\nTime to reach 2 % (log-log between the bracketing meshes): {times}.")
    if "continuum P2" in t and "akantu _triangle_6" in t:
        r = t["continuum P2"] / t["akantu _triangle_6"]
        out += (f" Our 6-node triangles take **{r:.2f}x** Akantu's 6-node time (aim: at most "
                f"{AIM_T6_OVER_AKANTU_T6:g}x, {met(r <= AIM_T6_OVER_AKANTU_T6)})")
        if "continuum P1" in t:
            out += f"; our 3-node triangles {t['continuum P1'] / t['akantu _triangle_6']:.2f}x"
        out += "."
    return out + "\n"


AIM_MPI_STRONG = 1.8    # 2 ranks over 1 at 1e6 elements, at least
AIM_MPI_EXCHANGE = 10.0  # halo exchange, % of a cycle, at most


@block("mpi_nonlocal_table", "mpi_nonlocal")
def mpi_nonlocal_table(e):
    """The granular law with and without the nonlocal driving strain, 1 and 2 ranks."""
    from .p_bench import MPI_NONLOCAL_COMMAND
    v = e["values"]
    by = {r["law"]: r for r in v["rows"]}
    rows = [(r["law"], thousands(r["elements"]), f"{r['ns_1']:.2f}", f"{r['ns_2']:.2f}", f"{r['strong']:.2f}x",
             f"{r['exchange_pct']:.1f} %") for r in v["rows"]]
    g, n = by["granular"], by["granular-nonlocal"]
    return (f"\n(`{MPI_NONLOCAL_COMMAND}`, medians of 3; load average {v['load'].get('before', float('nan')):.2f} "
            f"before, {v['load'].get('after', float('nan')):.2f} after; {src(e)})\n\n"
            + table(("law", "elements", "1 rank ns/el-cycle", "2 ranks ns/el-cycle", "strong", "exchange share"), rows)
            + f"\n\nThe nonlocal driving strain costs {n['ns_1'] / g['ns_1']:.2f}x the local law's step on one rank "
              f"and {n['ns_2'] / g['ns_2']:.2f}x on two.\n")


@block("mpi_table", "mpi")
def mpi_table(e):
    v = e["values"]
    rows = [(r["law"], thousands(r["elements"]), f"{r['ns_1']:.2f}", f"{r['ns_2']:.2f}", f"{r['strong']:.2f}x",
             f"{r['weak_efficiency']:.2f}", f"{r['exchange_pct']:.1f} %", f"{r['speedup_100']:.0f}x",
             f"{r['speedup_1000']:.0f}x") for r in v["rows"]]
    big = [r for r in v["rows"] if r["elements"] >= 900_000]
    ok_s = bool(big) and all(r["strong"] >= AIM_MPI_STRONG for r in big)
    ok_x = bool(big) and all(r["exchange_pct"] < AIM_MPI_EXCHANGE for r in big)
    return (f"\n(`python bench/bench_mpi.py --sizes 100000 1000000 --steps 20`, medians of 3; load average "
            f"{v['load'].get('before', float('nan')):.2f} before, {v['load'].get('after', float('nan')):.2f} after; "
            f"{src(e)})\n\n"
            + table(("law", "elements", "1 rank ns/el-cycle", "2 ranks ns/el-cycle", "strong", "weak eff.",
                     "exchange share", "model: 100 ranks", "1000 ranks"), rows)
            + f"\n\nAims at 1e6 elements: 2 ranks >= {AIM_MPI_STRONG:g}x one rank, {met(ok_s)}; the exchange under "
            f"{AIM_MPI_EXCHANGE:g} % of a step, {met(ok_x)}.\n")
