"""Sample preparation: determinism, bonding rule, statistics, save/load, tiling, exports."""
import os

import numpy as np
import pytest

from dem_validation.errors import DEMInputError
from dem_validation.lammps_io import read_lammps_counts, write_lammps_data
from dem_validation.materials import Material
from dem_validation.sample import (Sample, SampleSettings, bond_geometry, bonded_pairs, build_sample)
from dem_validation.vtk_io import write_state

SMALL = SampleSettings(n=150, width_diameters=12.0, delta_max=0.5, seed=3)


@pytest.fixture(scope="module")
def small():
    return build_sample(SMALL)


def test_same_seed_same_sample(small):
    again = build_sample(SMALL)
    np.testing.assert_array_equal(again.pos, small.pos)
    np.testing.assert_array_equal(again.bonds, small.bonds)
    other = build_sample(SampleSettings(**{**SMALL.__dict__, "seed": 4}))
    assert other.pos.shape == small.pos.shape and not np.allclose(other.pos, small.pos)


def test_settled_and_bonded_by_the_delta_rule(small):
    info = small.info
    assert info["settle_converged"]
    # at rest on the wall: no disk below the wall by more than the soft-contact overlap
    assert (small.pos[1] - small.rad).min() > -0.01 * small.rad.mean()
    _, _, delta = bond_geometry(small)
    assert delta.max() <= SMALL.delta_max + 1e-12
    # every pair with delta <= delta_max is bonded (brute force over all pairs, minimum image)
    i, j = np.triu_indices(small.n, 1)
    dx = small.pos[0, j] - small.pos[0, i]
    dx -= small.width * np.floor(dx / small.width + 0.5)
    d = np.hypot(dx, small.pos[1, j] - small.pos[1, i])
    dl = 0.5 * (d - small.rad[i] - small.rad[j]) / np.minimum(small.rad[i], small.rad[j])
    assert np.count_nonzero(dl <= SMALL.delta_max) == small.n_bonds
    # a dense random packing: coordination between 4 and 6.5, porosity 15-30 %
    assert 4.0 < info["coordination"] < 6.5
    assert 0.15 < info["porosity"] < 0.30
    assert sum(info["bin_counts"]) == small.n_bonds


def test_save_load_roundtrip(small, tmp_path):
    p = tmp_path / "s.npz"
    small.save(p)
    back = Sample.load(p)
    np.testing.assert_array_equal(back.pos, small.pos)
    np.testing.assert_array_equal(back.bonds, small.bonds)
    assert back.info == small.info and back.settings == small.settings
    bad = tmp_path / "bad.npz"
    np.savez(bad, pos=small.pos)
    with pytest.raises(DEMInputError, match="bad.npz"):
        Sample.load(bad)


def test_tiling_preserves_bond_geometry(small):
    big = small.tiled(3)
    assert big.n == 3 * small.n and big.n_bonds == 3 * small.n_bonds
    t0, d0, _ = bond_geometry(small)
    t1, d1, _ = bond_geometry(big)
    np.testing.assert_allclose(np.sort(np.tile(d0, 3)), np.sort(d1), rtol=1e-12)
    # the tiled bonds are exactly the delta rule applied to the tiled assembly
    np.testing.assert_array_equal(bonded_pairs(big.pos, big.rad, big.width, SMALL.delta_max), big.bonds)


def test_lammps_export_parses(small, tmp_path):
    p = tmp_path / "sample.data"
    write_lammps_data(small, p, scale=0.5 / small.rad.mean())
    assert read_lammps_counts(p) == (small.n, small.n_bonds)
    text = p.read_text()
    assert "Atoms # bpm/sphere" in text and "\nBonds\n" in text


def test_vtk_reads_back_with_pyvista(small, tmp_path):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv
    dem = small.to_dem(Material())
    dem.vel[0] = np.linspace(0, 1, dem.n)
    pp, bp = write_state(dem, str(tmp_path / "state"))
    parts = pv.read(pp)
    bonds = pv.read(bp)
    assert parts.n_points == small.n
    np.testing.assert_allclose(parts.point_data["radius"], small.rad)
    np.testing.assert_allclose(parts.point_data["velocity"][:, 0], dem.vel[0])
    assert bonds.n_cells == small.n_bonds
    np.testing.assert_allclose(bonds.cell_data["beta"], dem.beta)
