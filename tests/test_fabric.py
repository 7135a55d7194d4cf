"""Bond-orientation fabric of a sample (constitutive.fabric) and its use by a continuum case."""
import numpy as np
import pytest

from constitutive import fabric
from constitutive.damage import bin_centres
from continuum import case
from continuum.case import CaseError
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _lattice_sample(nx=6, ny=4, a=1.0):
    """A periodic triangular lattice: bonds at 0, 60 and 120 degrees only."""
    pos, idx = [], {}
    for r in range(ny):
        for q in range(nx):
            idx[q, r] = len(pos)
            pos.append((a * (q + 0.5 * (r % 2)), a * np.sqrt(3) / 2 * r))
    bonds = []
    for r in range(ny):
        for q in range(nx):
            bonds.append((idx[q, r], idx[(q + 1) % nx, r]))
            if r + 1 < ny:
                s = r % 2
                bonds.append((idx[q, r], idx[(q - 1 + s) % nx, r + 1]))
                bonds.append((idx[q, r], idx[(q + s) % nx, r + 1]))
    return np.array(pos).T.copy(), np.array(bonds).T.copy(), nx * a


def test_bond_angles_use_the_periodic_image():
    pos, bonds, width = _lattice_sample()
    th = np.rad2deg(fabric.bond_angles(pos, bonds, width))
    assert set(np.round(th, 9)) == {0.0, 60.0, -60.0}


def test_orientation_weights_of_a_lattice():
    pos, bonds, width = _lattice_sample()
    w = fabric.orientation_weights(fabric.bond_angles(pos, bonds, width), 9)   # 20-degree bins
    c = np.rad2deg(bin_centres(9))                                          # centred on 0, +-60
    n = bonds.shape[1]
    for ang, count in ((0.0, 24), (60.0, 18), (-60.0, 18)):
        assert w[np.argmin(np.abs(c - ang))] == pytest.approx(count / n)
    assert np.count_nonzero(w) == 3 and w.sum() == pytest.approx(1.0)


def test_continuum_case_takes_fabric_from_a_dem_sample(tmp_path):
    pos, bonds, width = _lattice_sample()
    d = tmp_path / "c"
    d.mkdir()
    np.savez(d / "sample.npz", pos=pos, bonds=bonds, width=width)
    text = (ROOT / "cases" / "plane_wave_p" / "case.toml").read_text()
    (d / "case.toml").write_text(text.replace("n_theta = 36", "n_theta = 9\nfabric_sample = \"sample.npz\""))
    c = case.load(d)
    expect = np.zeros(9)     # 20-degree bins centred on -60, 0, 60: 18, 24, 18 of the 60 bonds
    expect[[1, 4, 7]] = [18 / 60, 24 / 60, 18 / 60]
    np.testing.assert_allclose(c["material"]["fabric_weights"], expect, rtol=0, atol=1e-15)
    (d / "case.toml").write_text(text.replace("n_theta = 36", "n_theta = 36\nfabric_sample = \"missing.npz\""))
    with pytest.raises(CaseError, match=r"case.toml: \[material\] key 'fabric_sample': .*missing.npz"):
        case.load(d)
    np.savez(d / "other.npz", x=np.zeros(3))
    (d / "case.toml").write_text(text.replace("n_theta = 36", "n_theta = 36\nfabric_sample = \"other.npz\""))
    with pytest.raises(CaseError, match="key 'pos' missing"):
        case.load(d)
