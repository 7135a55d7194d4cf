"""History output: what a row costs follows what it records, and how often a run writes rows does
not change the run."""
from pathlib import Path

import numpy as np
import pytest

from continuum import case, runner

ROOT = Path(__file__).resolve().parents[1]


def run(tmp_path, name, overrides):
    c = case.load(ROOT / "cases" / "plane_wave_p", ["solver.t_end=6e-5", "output.vtu=false"] + overrides)
    out = tmp_path / name
    summary = runner.run(c, out, progress=False)
    hist = np.genfromtxt(out / "history.csv", delimiter=",", names=True)
    return summary, hist


def test_output_cadence_does_not_change_the_run(tmp_path):
    """Dense probe rows (every 2e-7 s) and sparse ones (every 6e-6 s): the same steps, the same
    final state (the time step is re-evaluated on its own cadence, not at every row), and the
    same energies and probe velocities wherever both runs wrote a row."""
    dense, hd = run(tmp_path, "dense", ["output.history_every=2e-7", "output.energy_every=2e-7"])
    sparse, hs = run(tmp_path, "sparse", ["output.history_every=6e-6", "output.energy_every=6e-6"])
    assert dense["steps"] == sparse["steps"]
    assert dense["t_final_s"] == pytest.approx(sparse["t_final_s"], rel=1e-12)
    for col in ("kinetic", "internal", "external", "p0_vy"):
        a = np.interp(hs["time"], hd["time"], hd[col])
        assert np.allclose(a, hs[col], rtol=1e-9, atol=1e-12 * np.abs(hs[col]).max()), col


def test_energy_columns_at_their_own_interval(tmp_path):
    """With rows every 2e-7 s and energies every 2e-6 s, one row in about ten carries the energies
    (the others leave those cells empty), the first and the last always do, and the probe columns
    are in every row."""
    _, h = run(tmp_path, "e", ["output.history_every=2e-7", "output.energy_every=2e-6"])
    has = np.isfinite(h["kinetic"])
    assert has[0] and has[-1]
    assert np.all(np.isfinite(h["p0_vy"]))
    t = h["time"][has]
    assert 25 <= has.sum() <= 35
    # an energy row is the first row at or past each multiple of 2e-6 s: one step late at most
    late = t[1:-1] - np.floor(t[1:-1] / 2e-6 + 1e-9) * 2e-6
    assert np.all((late > -1e-12) & (late < h["dt"].max() * (1 + 1e-9)))
