"""DEM throughput on one core: bond-updates/s and particle-steps/s with contacts, bonds,
Griffith checks and neighbour search all on, for ~1e3, 1e4, 1e5 particles (the settled
periodic 1042 sample tiled along x); the wall time of the full 42-row tables run; and,
with --peer, LAMMPS BPM (../shared/peers/lammps_bpm.sh) on our exported assembly.

    NUMBA_NUM_THREADS=1 python bench/bench_dem.py [--repeats 3] [--peer] [--sample out/.../sample.npz]

Figures are medians of --repeats runs.  The workload is a p-wave run (bottom layer driven,
no gravity, no damping): the same loop as the tables' wave runs.  The "cracking" row is the
~1e4 assembly with a weak cement (surface energy T = 0.01 J/m^2) under a stronger drive
(0.05 m/s): in its 500 timed steps about 1.7 % of the bond updates grow a crack (Griffith
sub-steps, stiffness updates) and most bonds sever; each repeat starts from the intact
assembly.  With --peer, LAMMPS runs each assembly (the same bonds), and the cracking rate is
compared with LAMMPS's elastic rate on the same assembly (its bonds do not break there: the
fastest LAMMPS loop, so the ratio is a lower bound).
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from dem_validation import kernels as K  # noqa: E402
from dem_validation.materials import Material  # noqa: E402
from dem_validation.sample import Sample, SampleSettings, build_sample  # noqa: E402

LAMMPS_BPM_PER_CORE = 5.89e6      # ../shared/peers/README.md, 2,016 disks, medians of 3


def prepare(smp, material):
    dem = smp.to_dem(material, beta=0.05)
    dem.set_gravity(0.0)
    dem.set_damping(0.0)
    dem.set_wall(False)
    dem.set_griffith(True)
    dem.drive(smp.pos[1] < 1.2 * smp.rad.mean(), (0.0, -0.01), 1.0)
    dem.set_time_step()
    dem.run(10)                     # compile / warm up
    return dem


def prepare_cracking(smp, material):
    from dataclasses import replace
    dem = smp.to_dem(replace(material, T=CRACKING_T), beta=0.05)
    dem.set_gravity(0.0)
    dem.set_damping(0.0)
    dem.set_wall(False)
    dem.set_griffith(True)
    dem.drive(smp.pos[1] < 1.2 * smp.rad.mean(), (0.0, -0.05), 1.0)
    dem.set_time_step()
    return dem


CRACKING_T = 0.01                 # J/m^2: weak enough that the drive cracks most bonds within 500 steps


def time_run(dem, steps):
    t = time.perf_counter()
    dem.run(steps)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sample", help="a sample.npz (default: build the 1042 preset, seed 1)")
    ap.add_argument("--peer", action="store_true", help="also run LAMMPS BPM on the exported assembly")
    ap.add_argument("--skip-tables", action="store_true")
    args = ap.parse_args()
    material = Material()
    smp = Sample.load(args.sample) if args.sample else build_sample(SampleSettings.preset(1042, seed=1))
    print(f"sample: {smp.n} particles, {smp.n_bonds} bonds; NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}")
    print(f"{'particles':>10} {'bonds':>9} {'steps':>7} {'wall_s':>8} {'particle-steps/s':>17} "
          f"{'bond-updates/s':>15} {'rebuilds':>8}  (median of {args.repeats})")
    rates, assemblies = {}, {}
    for nx, steps in ((1, 20000), (10, 2000), (96, 200)):
        big = smp.tiled(nx) if nx > 1 else smp
        dem = prepare(big, material)
        walls = []
        for _ in range(args.repeats):
            r0 = dem.ctr[K.C_REBUILDS]
            walls.append(time_run(dem, steps))
        w = statistics.median(walls)
        rb = int(dem.ctr[K.C_REBUILDS] - r0)
        ps, bu = big.n * steps / w, big.n_bonds * steps / w
        rates[big.n] = bu
        assemblies[big.n] = (big, steps)
        print(f"{big.n:>10} {big.n_bonds:>9} {steps:>7} {w:>8.3f} {ps:>17.3e} {bu:>15.3e} {rb:>8}")
    big = smp.tiled(10)
    walls, grown, severed = [], [], []
    for _ in range(args.repeats):
        dem = prepare_cracking(big, material)
        dem.run(1)                  # compiled already; the first step's set-up out of the timing
        g0, s0 = int(dem.ctr[K.C_GROWTH]), int(dem.ctr[K.C_SEVERED])
        walls.append(time_run(dem, 500))
        grown.append(int(dem.ctr[K.C_GROWTH]) - g0)
        severed.append(int(dem.ctr[K.C_SEVERED]) - s0)
    w = statistics.median(walls)
    crack_rate = big.n_bonds * 500 / w
    print(f"cracking: {big.n} particles, {big.n_bonds} bonds, 500 steps, wall {w:.3f} s, {crack_rate:.3e} bond-updates/s, "
          f"{statistics.median(grown)} growth events ({100 * statistics.median(grown) / (big.n_bonds * 500):.2f} % of "
          f"the bond updates), {statistics.median(severed)} bonds severed (median of {args.repeats})")

    if not args.skip_tables:
        from dem_validation import tables
        walls = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            tables.run_tables(smp, material, workers=2)
            walls.append(time.perf_counter() - t)
        print(f"tables: 42 wave runs, 2 workers, wall {statistics.median(walls):.2f} s (median of {args.repeats}; "
              f"runs {', '.join(f'{w:.2f}' for w in walls)})")

    if args.peer:
        from dem_validation.lammps_io import write_lammps_data
        script = Path(__file__).resolve().parents[2] / "shared" / "peers" / "lammps_bpm.sh"
        peer_rates = {}
        with tempfile.TemporaryDirectory() as tmp:
            for n, (big, steps) in assemblies.items():
                data = Path(tmp) / f"sample_{n}.data"
                write_lammps_data(big, data, rho=1.0, scale=0.5 / float(np.mean(big.rad)))
                peer = []
                for _ in range(args.repeats):
                    out = subprocess.run([str(script), "0", str(steps), str(data)], capture_output=True, text=True,
                                         env=dict(os.environ, BOUNDARY="p s p"))
                    if out.returncode != 0:
                        print("peer failed:", out.stderr[-2000:])
                        return
                    line = out.stdout.strip().splitlines()[-1]
                    print(line)
                    peer.append(float(line.split("bond_updates_per_s=")[1].split()[0]))
                p = statistics.median(peer)
                peer_rates[n] = p
                print(f"LAMMPS BPM on our {n}-disk assembly: {p:.3e} bond-updates/s (median); ours {rates[n]:.3e}; "
                      f"ratio {rates[n] / p:.2f}x (same session)")
        n10 = smp.tiled(10).n
        print(f"cracking against LAMMPS BPM (elastic) on the {n10}-disk assembly: ours {crack_rate:.3e}, LAMMPS "
              f"{peer_rates[n10]:.3e}; ratio {crack_rate / peer_rates[n10]:.2f}x (same session)")


if __name__ == "__main__":
    main()
