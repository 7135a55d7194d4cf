"""Checkpoint and restart of distributed runs (continuum.parallel.checkpoint), on 2 ranks: a run
continued from its checkpoint's manifest writes the same history.csv, .pvd, .pvtu and .vtu
pieces and summary figures, bit for bit, as the run done in one go (one thread per rank); a
checkpoint of another rank count or partition, a missing, corrupt or foreign part, a manifest
outside the output folder are refused (exit 2, no traceback, before anything is written); a
manifest is written only once every rank has written its part."""
import hashlib
import json
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

from continuum.__main__ import main
from test_mpi import ROOT, _command, _env, _run, needs_mpi

# plate_impact shrunk: periodic sides, contact, Griffith on (the target cracks), two probes;
# checkpoints at t = 8 us (step 211, after impact, before the spall) and 16 us of 20
SETS = ["mesh.nx=4", "mesh.ny=100", "output.restart_every=8e-6"]
NAME = "plate_impact"
TIMING = ("wall_s", "loop_s", "first_call_s", "ns_per_element_cycle", "restarted_from")
EXCHANGE = ("exchange_s", "exchanges")        # this process's own exchanges (a restart counts from it)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The shrunk plate impact on 2 ranks to t_end, with its checkpoints."""
    out = tmp_path_factory.mktemp("drestart") / "A"
    r = _run("plate_impact", out, SETS, ranks=2)
    assert r.returncode == 0, r.stderr
    return out


def _first(folder):
    manifests = sorted((folder / "restart").glob(f"{NAME}_*.json"))
    assert len(manifests) == 2
    return manifests[0]


def _same_run(a, b):
    """history.csv, the .pvd, every .pvtu and piece, and the summary (but its timings and this
    process's exchange counts) of the two output folders are equal."""
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()
    assert (a / f"{NAME}.pvd").read_text() == (b / f"{NAME}.pvd").read_text()
    vtus = sorted(p.name for p in (a / "vtu").iterdir())
    assert vtus == sorted(p.name for p in (b / "vtu").iterdir())
    for f in vtus:                                    # the final fields too: the last snapshot's pieces
        assert (a / "vtu" / f).read_bytes() == (b / "vtu" / f).read_bytes(), f
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sb["status"] == "ok" and sa["max_contact_stress_Pa"] > 0
    for k in set(sa) | set(sb):
        if k == "parallel":
            assert {q: v for q, v in sa[k].items() if q not in EXCHANGE} == \
                   {q: v for q, v in sb[k].items() if q not in EXCHANGE}
        elif k not in TIMING:
            assert sa.get(k) == sb.get(k), k
    return vtus, sa, sb


@needs_mpi
def test_continued_distributed_run_equals_the_run_in_one_go(full, tmp_path):
    a, b = full, tmp_path / "B"
    shutil.copytree(a, b)
    ck = _first(b)
    m = json.loads(ck.read_text())
    assert m["ranks"] == 2 and 0.3 * 2e-5 < m["t"] < 0.6 * 2e-5
    # every part the manifest lists is there, with the digest of its bytes
    for r, e in enumerate(m["parts"]):
        data = (ck.parent / e["file"]).read_bytes()
        assert e["file"] == f"{NAME}_{m['step']:09d}.rank{r}of2.npz" and e["sha256"] == hashlib.sha256(data).hexdigest()
    # the interface carried a stress at the checkpoint: the contact state crossed it
    loaded = [np.load(ck.parent / e["file"], allow_pickle=False) for e in m["parts"]]
    assert any(np.any(z["sim_ct_force"] > 0) or np.any(z["sim_ct_open"] > 0) for z in loaded)
    assert "out_history" in loaded[0] and "out_history" not in loaded[1]      # the runner's state on rank 0
    r = _run("plate_impact", b, SETS, ranks=2, args=["--restart", str(ck)])
    assert r.returncode == 0, r.stderr
    vtus, sa, sb = _same_run(a, b)
    assert len(vtus) == 11 * 3                     # 11 snapshots: a .pvtu and 2 pieces each
    assert sb["restarted_from"] == f"restart/{ck.name}" and sa["damaged_elements"] > 0


@needs_mpi
def test_interrupted_distributed_run_continues_bitwise(tmp_path):
    """SIGINT to mpiexec (Ctrl-C) after the first checkpoint: exit 130, a checkpoint where the
    run stopped; continued from it, the run ends as the uninterrupted one."""
    sets = ["mesh.nx=4", "mesh.ny=100", "solver.t_end=1e-4", "output.every=1e-5", "output.restart_every=1e-5"]
    a, b = tmp_path / "A", tmp_path / "B"
    r = _run("plate_impact", a, sets, ranks=2)
    assert r.returncode == 0, r.stderr
    p = subprocess.Popen(_command("plate_impact", b, sets, ranks=2), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=_env())
    try:
        while not list((b / "restart").glob("*.json")) and p.poll() is None:
            time.sleep(0.02)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    s = json.loads((b / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["restart_file"] == f"restart/{NAME}_{s['steps']:09d}.json"
    r = _run("plate_impact", b, sets, ranks=2, args=["--restart", str(b / s["restart_file"])])
    assert r.returncode == 0, r.stderr
    _same_run(a, b)


def _flip_byte(p):
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 1
    p.write_bytes(bytes(data))


def _other_part(ck):
    """rank 1's part replaced by rank 1's part of the other checkpoint (a foreign part)."""
    later = sorted(ck.parent.glob(f"{NAME}_*.rank1of2.npz"))[1]
    shutil.copy(later, ck.parent / f"{ck.stem}.rank1of2.npz")


def _edit_manifest(change):
    def spoil(ck):
        m = json.loads(ck.read_text())
        change(m)
        ck.write_text(json.dumps(m))
    return spoil


# name: (ranks, PYTHONPATH of the run ("hide": without pymetis), what spoils the copy (a function of
# the manifest's path, or one more --set for the continued run), what the one error line says)
REFUSALS = {
    "part outside the folder": (2, (), _edit_manifest(lambda m: m["parts"][1].update(file="../../history.csv")),
                                ["part 1: ", '"../../history.csv"', f"expected {{'file': '{NAME}_000000211.rank1of2.npz'"]),
    "manifest not JSON": (2, (), lambda ck: ck.write_text("{\"parts\": ["), ["not a readable manifest"]),
    "another case": (2, (), "material.griffith.T=0.6",
                     ["written for another case", "[material] griffith.T: 0.5 in the checkpoint, 0.6 here"]),
    "other rank count": (3, (), None, ["written by a run on 2 ranks, this one has 3", "mpiexec -n 2"]),
    "missing part": (2, (), lambda ck: (ck.parent / f"{ck.stem}.rank1of2.npz").unlink(),
                     [f"its part '{NAME}_000000211.rank1of2.npz' of rank 1 is missing"]),
    "corrupt part": (2, (), lambda ck: _flip_byte(ck.parent / f"{ck.stem}.rank1of2.npz"),
                     [f"{NAME}_000000211.rank1of2.npz", "is not the manifest's", "corrupt"]),
    "foreign part": (2, (), _other_part, [f"{NAME}_000000211.rank1of2.npz", "from another checkpoint"]),
    "other partition": (2, "hide", None, ["('metis'), this run's is", "('rcb')"]),
}


@needs_mpi
@pytest.mark.parametrize("what", sorted(REFUSALS))
def test_a_distributed_restart_is_refused(what, full, tmp_path):
    ranks, path, spoil, messages = REFUSALS[what]
    b = tmp_path / "B"
    shutil.copytree(full, b)
    ck = _first(b)
    history = (b / "history.csv").read_bytes()
    sets = SETS
    if isinstance(spoil, str):               # not the file: the case differs
        sets = SETS + [spoil]
    elif spoil:
        spoil(ck)
    if path == "hide":                       # without pymetis: the bisection partition
        path = [tmp_path / "hide"]
        path[0].mkdir()
        (path[0] / "pymetis.py").write_text("raise ImportError('pymetis hidden by the test')\n")
    r = _run("plate_impact", b, sets, ranks=ranks, path=path, args=["--restart", str(ck)])
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("error: ") == 1
    for m in messages:
        assert m in r.stderr, (m, r.stderr)
    assert (b / "history.csv").read_bytes() == history               # refused before anything is written


@needs_mpi
def test_a_manifest_outside_the_output_folder_is_refused(full, tmp_path):
    b = tmp_path / "B"
    shutil.copytree(full, b)
    outside = tmp_path / _first(b).name
    shutil.copy(_first(b), outside)
    r = _run("plate_impact", b, SETS, ranks=2, args=["--restart", str(outside)])
    assert r.returncode == 2 and "outside" in r.stderr and "Traceback" not in r.stderr


@needs_mpi
def test_a_serial_run_refuses_a_distributed_checkpoint_and_says_what_is_supported(full, tmp_path, capsys):
    b = tmp_path / "B"
    shutil.copytree(full, b)
    args = ["run", str(ROOT / "cases" / "plate_impact"), "--out", str(b), "--quiet", "--restart", str(_first(b))]
    for s in SETS:
        args += ["--set", s]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "continues only on the rank count that wrote it" in err and "not supported" in err


@needs_mpi
def test_a_distributed_run_refuses_a_serial_checkpoint(full, tmp_path):
    b = tmp_path / "B"
    shutil.copytree(full, b)
    serial = b / "restart" / f"{NAME}_000000211.npz"
    shutil.copy(b / "restart" / f"{NAME}_000000211.rank0of2.npz", serial)
    r = _run("plate_impact", b, SETS, ranks=2, args=["--restart", str(serial)])
    assert r.returncode == 2 and "continues only in a serial run" in r.stderr and "not supported" in r.stderr


@needs_mpi
def test_no_manifest_when_a_rank_cannot_write_its_part(tmp_path):
    """Rank 1 cannot write its part of the first checkpoint (a directory sits at its name): no
    manifest names it, the run stops with status "failed" (exit 3) and says which rank."""
    (tmp_path / "restart" / f"{NAME}_000000211.rank1of2.npz").mkdir(parents=True)
    # an earlier run's checkpoint of this case goes (a new run is not a restart), another name's stays
    for f in (f"{NAME}_000000999.json", f"{NAME}_000000999.rank0of2.npz", "other_000000001.json"):
        (tmp_path / "restart" / f).write_text("{}")
    r = _run("plate_impact", tmp_path, SETS, ranks=2)
    assert r.returncode == 3, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "failed" and "rank 1: cannot write its part" in s["message"]
    assert "no manifest" in s["message"] and s["steps"] == 211
    assert sorted(p.name for p in (tmp_path / "restart").iterdir()) == [
        "other_000000001.json", f"{NAME}_000000211.rank0of2.npz", f"{NAME}_000000211.rank1of2.npz"]
    assert (tmp_path / "restart" / f"{NAME}_000000211.rank1of2.npz").is_dir()
