"""Checkpoints of a distributed run (docs/parallel.md section 5): the counterpart of
continuum.restart for `mpiexec -n N python -m continuum run`, with the same write / read calls,
used by runner.run through Distributed.checkpoints.

A checkpoint at step STEP is N parts and a manifest in OUT/restart/:
- NAME_STEP.rank{r}of{N}.npz, written by rank r (atomically, continuum.restart.save): its
  Solver's state (continuum.restart.solver_arrays), the rank's own step counter and a JSON
  header (format and code version, name, step, rank, rank count, partition hash, threads); rank
  0's part also holds the runner's state (continuum.restart.runner_arrays: history rows, the
  .pvd entries, next output times, contact history, initial damage and energies, wave samples);
- NAME_STEP.json, written by rank 0 (atomically) only after every rank has reported its part
  written (a gather of the ranks' answers), so a manifest never names a missing part: the
  serial checkpoint's header (format and code version, the resolved case and its hash, mesh and
  material hashes, history columns, series and file lists), the rank count, the partition
  (sha256 of the element -> rank array, and its method) and each part's file name, size and
  sha256.

`--restart OUT/restart/NAME_STEP.json` continues on the same rank count and partition: rank 0
checks the manifest against the case, the mesh, the material, the rank count and the partition
and that every part is there; then every rank checks its part (its sha256 against the
manifest's, its header, every member's dtype and shape against its own Solver) and loads it.
Every refusal, of any rank, is gathered to rank 0 and raised there as one CaseError, before a
step is taken: the whole job exits 2.
"""
import hashlib
import json
import os
import re
import stat
from pathlib import Path

import numpy as np

from .. import restart
from ..case import CaseError

SUBDIR = restart.SUBDIR
KIND = "distributed"
HEX64 = re.compile(r"[0-9a-f]{64}")


def part_name(name, step, rank, ranks):
    return f"{name}_{step:09d}.rank{rank}of{ranks}.npz"


def manifest_name(name, step):
    return f"{name}_{step:09d}.json"


def partition_hash(parts):
    """sha256 of the element -> rank array (int64)."""
    return restart.array_digest(np.asarray(parts, dtype=np.int64))


def file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class _Where:
    """CaseError raiser naming the file (the _Reader interface of continuum.restart)."""

    def __init__(self, path):
        self.where = f"--restart {str(path)!r}"

    def fail(self, what):
        raise CaseError(f"{self.where}: {what}")


# --- every rank: its part ------------------------------------------------------------------------

def write_part(rank, folder, name, phash, lead=None):
    """Rank `rank` (distributed.Rank) writes its part into folder; lead: rank 0's runner arrays.
    Returns the manifest's entry of the part (file, bytes, sha256)."""
    sim = rank.sim
    arrays = restart.solver_arrays(sim)
    arrays["rank_counters"] = np.array([rank.since_dt_check], dtype=np.int64)
    arrays.update(lead or {})
    import constitutive
    meta = {"format_version": restart.FORMAT_VERSION, "code_version": constitutive.__version__, "kind": KIND,
            "name": name, "step": int(sim.step), "rank": rank.rank, "ranks": rank.size, "partition_hash": phash,
            "threads": int(sim.fT.shape[0])}
    path = restart.save(Path(folder) / part_name(name, sim.step, rank.rank, rank.size), arrays, meta)
    return {"file": path.name, "bytes": path.stat().st_size, "sha256": file_digest(path)}


def read_part(rank, folder, manifest, lead=None):
    """Rank `rank` checks its part of the checkpoint `manifest` and loads it into its Solver;
    lead (rank 0): (the global element count, the recorders) to load the runner's state too,
    returned as the runner's loop (None on the other ranks).  CaseError naming the part."""
    entry = manifest["parts"][rank.rank]
    path = Path(folder) / entry["file"]
    w = _Where(path)
    try:
        digest = file_digest(path)
    except OSError as exc:
        w.fail(f"cannot read this part of the checkpoint ({exc.strerror or exc})")
    if digest != entry["sha256"]:
        w.fail(f"its sha256 {digest[:16]}... is not the manifest's {entry['sha256'][:16]}...: the part is corrupt, "
               "truncated or from another checkpoint")
    r = restart._Reader(path)
    meta = restart.read_header(r)
    import constitutive
    want = {"format_version": restart.FORMAT_VERSION, "code_version": constitutive.__version__, "kind": KIND,
            "name": manifest["name"], "step": manifest["step"], "rank": rank.rank, "ranks": rank.size,
            "partition_hash": manifest["partition_hash"]}
    for k, v in want.items():
        if meta.get(k) != v:
            r.fail(f"its header's {k} is {meta.get(k)!r}; expected {v!r} (rank {rank.rank} of {rank.size})")
    threads = meta.get("threads")
    if not (type(threads) is int and 1 <= threads <= restart.MAX_CHUNKS):
        r.fail(f"threads {threads!r}: expected an integer 1..{restart.MAX_CHUNKS}")
    arrays, scalars = restart.load_solver(r, threads, manifest["rows"], rank.case, rank.sim)
    if scalars["step"] != manifest["step"]:
        r.fail(f"its solver is at step {scalars['step']}; the manifest's checkpoint at step {manifest['step']}")
    since = int(r.get("rank_counters", np.int64, (1,))[0])
    if since < 0:
        r.fail(f"'rank_counters' {since}: expected >= 0")
    loop = None
    if lead is not None:
        n_el, rec = lead
        loop = restart.load_runner(r, manifest, n_el, rec, pieces=True)
    rank.sim.load_state(arrays, scalars)
    rank.since_dt_check = since
    return loop


# --- rank 0: the manifest --------------------------------------------------------------------------

def write(out, c, sim, rec, loop):
    """runner.run's checkpoint of the distributed run sim (distributed.Distributed): every rank
    writes its part, then rank 0 the manifest (atomically); returns the manifest's path.
    OSError (the run's results cannot be written) when a rank could not write its part."""
    folder = out.dir / SUBDIR
    folder.mkdir(exist_ok=True)
    run, meta = restart.runner_arrays(out, rec, loop)
    answers = sim.save_parts(folder, out.name, run)
    bad = [(r, a["error"]) for r, a in enumerate(answers) if "error" in a]
    if bad:
        raise OSError(f"the checkpoint at step {sim.step} is not written (no manifest): "
                      + "; ".join(f"rank {r}: {e}" for r, e in bad))
    meta.update(restart.case_header(c, restart.mesh_hash(sim), sim.material_digest),
                threads=int(sim.threads), kind=KIND, step=int(sim.step), t=float(sim.t), ranks=sim.ranks,
                partition_hash=sim.partition_hash, partition=sim.info["partition"], parts=answers)
    text = json.dumps(meta).encode()
    return restart.atomic_write(folder / manifest_name(out.name, sim.step), lambda f: f.write(text))


def read_manifest(path):
    """The manifest at `path` (a regular file from continuum.restart.locate) as a dict."""
    w = _Where(path)
    if Path(path).suffix != ".json":
        w.fail("a distributed run continues from the manifest NAME_STEP.json of a distributed checkpoint; a serial "
               "checkpoint (.npz) continues only in a serial run (scattering it over ranks is not supported)")
    size = os.stat(path).st_size
    if size > restart.META_MAX_BYTES:
        w.fail(f"a manifest of {size:,} bytes; at most {restart.META_MAX_BYTES:,}")
    try:
        m = json.loads(Path(path).read_bytes().decode("utf-8"))
        if not isinstance(m, dict):
            raise ValueError("not a JSON object")
    except (UnicodeDecodeError, ValueError, RecursionError, OSError) as exc:
        w.fail(f"not a readable manifest (corrupt or truncated: {exc})")
    return m


def check_manifest(path, m, c, sim, columns):
    """The manifest against the case, mesh, material, rank count and partition of the run sim,
    and its parts' entries (names, digests) against the files in its folder."""
    import constitutive
    w = _Where(path)
    restart._check_meta(w, m, c, restart.mesh_hash(sim), sim.material_digest, columns, constitutive.__version__)
    if m.get("kind") != KIND:
        w.fail(f"kind {m.get('kind')!r}; expected {KIND!r}")
    if m.get("ranks") != sim.ranks:
        w.fail(f"written by a run on {m.get('ranks')!r} ranks, this one has {sim.ranks}: a distributed checkpoint "
               f"continues only on the rank count that wrote it (mpiexec -n {m.get('ranks')!r})")
    if m.get("partition_hash") != sim.partition_hash:
        w.fail(f"written for the partition {str(m.get('partition_hash'))[:16]}... ({m.get('partition')!r}), this "
               f"run's is {sim.partition_hash[:16]}... ({sim.info['partition']!r}): a distributed checkpoint "
               "continues only on the partition that wrote it (was pymetis installed or removed?)")
    step = m.get("step")
    if not (type(step) is int and step >= 0 and Path(path).name == manifest_name(m["name"], step)):
        w.fail(f"step {step!r}: expected the step of its name {Path(path).name!r}")
    if not isinstance(m.get("t"), float):
        w.fail(f"t {m.get('t')!r}: expected a number")
    parts = m.get("parts")
    if not (isinstance(parts, list) and len(parts) == sim.ranks):
        w.fail(f"'parts': expected a list of {sim.ranks} entries, one per rank")
    for r, e in enumerate(parts):
        want = part_name(m["name"], step, r, sim.ranks)
        if not (isinstance(e, dict) and e.get("file") == want and isinstance(e.get("sha256"), str)
                and HEX64.fullmatch(e["sha256"])):
            w.fail(f"part {r}: {json.dumps(e)[:120]}; expected {{'file': {want!r}, 'sha256': 64 hex digits, ...}}")
        p = Path(path).parent / want
        try:
            mode = os.lstat(p).st_mode
        except OSError:
            w.fail(f"its part {want!r} of rank {r} is missing from {str(p.parent)!r}")
        if not stat.S_ISREG(mode):
            w.fail(f"its part {want!r} of rank {r} is not a regular file")


def read(path, c, sim, rec, columns):
    """runner.run's restart of the distributed run sim from the manifest at `path`: checked by
    rank 0, then every rank checks and loads its part; every refusal gathered into one
    CaseError on rank 0.  Returns the runner's loop (continuum.restart.read's)."""
    m = read_manifest(path)
    check_manifest(path, m, c, sim, columns)
    errors, loop = sim.load_parts(Path(path).parent, m, rec)
    if errors:
        raise CaseError("; ".join(errors))
    loop["threads_saved"] = m["threads"]
    return loop
