"""What bench/bench_fe.py times is what its table says: the growing regime's cracks grow in every
bin of every element over the timed steps (no bin severs, none stops), and the fast regime's
elements stay below the Griffith bound (no bin grows).  Small meshes; no timing is asserted."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import bench_fe  # noqa: E402


@pytest.mark.parametrize("kind", ["granular-growing", "granular-nonlocal"])
def test_growing_regime_grows_every_bin_of_every_element_while_timed(kind):
    sim = bench_fe.build_case(bench_fe.peer_mesh(12, 12), kind, threads=1)
    sim.advance(4)                                   # the benchmark's warm-up and probe calls
    gl = sim.material.law
    for _ in range(3):                               # three timed calls, the longest the cap allows
        before = gl.beta.copy()
        sim.advance(bench_fe.GROWING_TIMED_STEPS // 3)
        assert np.all(gl.beta > before)
    assert np.all(gl.beta < gl.fabric.alpha)


def test_fast_regime_grows_nothing():
    sim = bench_fe.build_case(bench_fe.peer_mesh(12, 12), "granular-36", threads=1)
    before = sim.material.law.beta.copy()
    sim.advance(40)
    assert np.array_equal(sim.material.law.beta, before)
