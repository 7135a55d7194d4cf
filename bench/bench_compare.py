"""Wall time of the full comparison (`python -m dem_validation compare`) on one seeded 1042
sample, stage by stage: the sample (built once, then loaded), the law's tensors at N random
references, the statics of the 21 patterns, and the 42 continuum runs on 1 and 2 workers.

Usage: python bench/bench_compare.py [--refs 256] [--seed 1] [--work DIR]
Prints: compare stage=NAME wall_s=...
"""
import argparse
import shutil
import tempfile
import time
from pathlib import Path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--refs", type=int, default=256)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    from dem_validation import compare
    from dem_validation.__main__ import get_sample
    from dem_validation.materials import Material
    work = Path(a.work or tempfile.mkdtemp(prefix="bench_compare_"))
    work.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    smp = get_sample(work / "sample.npz", 1042, a.seed, {"preset": True, "seed": True})
    print(f"compare stage=sample wall_s={time.perf_counter() - t:.2f} particles={smp.n} bonds={smp.n_bonds}")
    m, rows = Material(), compare.paper_patterns()
    for workers in (1, 2):
        out = work / f"workers_{workers}"
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir()
        res = compare.compare_sample(smp, m, rows, out, a.refs, 11, workers=workers, progress=lambda s: None)
        w = res["wall_s"]
        print(f"compare stage=tensors refs={a.refs} wall_s={w['tensors']:.2f}")
        print(f"compare stage=statics patterns={len({r.name for r in rows})} wall_s={w['statics']:.2f}")
        print(f"compare stage=continuum runs={len(rows)} workers={workers} "
              f"wall_s={w['total'] - w['tensors'] - w['statics']:.2f}")
        print(f"compare stage=total workers={workers} wall_s={w['total']:.2f} "
              f"continuum_vs_law_max_abs_pct={res['continuum_vs_law_max_abs_pct']:.3f}")


if __name__ == "__main__":
    main()
