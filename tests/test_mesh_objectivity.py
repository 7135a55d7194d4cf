"""Mesh objectivity of the crack band (continuum.objectivity): a periodic tension bar with a weak
row, on refined "diagonal" meshes and on a lattice turned 30 degrees read from a gmsh file, with
and without [material.griffith] band_length.  The full study: python -m continuum.objectivity."""
import math

import numpy as np
import pytest

from continuum import mesh as mesh_mod
from continuum import objectivity as obj

L = 2e-3


def study(kind, spacings, band_length):
    bar = obj.Bar(band_length=band_length)
    return [obj.run_bar(obj.bar_mesh(kind, bar, h), bar, h) for h in spacings]


def test_crossed_pattern_has_no_preferred_diagonal():
    """4 triangles per square around a centre node: 4 nx ny elements of equal area, every square's
    two diagonals are edges, and the mesh maps onto itself under x -> -x."""
    m = mesh_mod.rectangle(0.0, 2.0, 0.0, 1.0, 2, 1, "crossed")
    assert m.n_elements == 8 and m.n_nodes == 3 * 2 + 2
    a = m.X[m.tri]
    area = 0.5 * ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1]) - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1]))
    assert np.allclose(area, 0.25)                                   # counter-clockwise, equal
    mirrored = {tuple(sorted(map(tuple, np.round(np.column_stack([2.0 - a[k, :, 0], a[k, :, 1]]), 12))))
                for k in range(8)}
    assert mirrored == {tuple(sorted(map(tuple, np.round(a[k], 12)))) for k in range(8)}
    with pytest.raises(mesh_mod.MeshError, match="pattern"):
        mesh_mod.rectangle(0.0, 1.0, 0.0, 1.0, 1, 1, "union-jack")


def test_unstructured_file_mesh_pairs_periodically():
    """The jittered Delaunay bar written with meshio (gmsh 2.2) and read by mesh.read: every
    element counter-clockwise, total area W H, and the x sides pair up for periodic runs."""
    bar = obj.Bar()
    m = obj.bar_mesh("jittered", bar, 0.5e-3)
    a = m.X[m.tri]
    area = 0.5 * ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1]) - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1]))
    assert area.min() > 0 and area.sum() == pytest.approx(bar.width * bar.height, rel=1e-12)
    assert mesh_mod.periodic_pairs(m).shape == (round(bar.height / 0.5e-3) + 1, 2)


def test_without_band_length_the_dissipation_falls_with_h():
    """Unregularised: the band is one to two elements wide, so the surface energy charged per unit
    width halves with h (measured 1.72, 0.91, 0.50 J/m^2) and the released energy falls
    (7.14, 5.39, 4.33 J/m^2); the peak stress barely moves (5.75 .. 5.96 MPa)."""
    r = study("diagonal", (1e-3, 0.5e-3, 0.25e-3), None)
    s = [x["surface"] for x in r]
    w = [x["released"] for x in r]
    assert s[1] / s[0] < 0.6 and s[2] / s[1] < 0.6
    assert w[1] < 0.85 * w[0] and w[2] < 0.85 * w[1]
    assert max(x["peak_pa"] for x in r) < 1.05 * min(x["peak_pa"] for x in r)


@pytest.mark.parametrize("kind,spacings", [("diagonal", (0.5e-3, 0.25e-3)), ("rotated", (0.5e-3, 0.25e-3))])
def test_band_length_makes_the_surface_energy_objective(kind, spacings):
    """With band_length = 2 mm (T_e = T L / h_e): the surface energy per unit width on the two finest
    meshes agrees within 5 % (measured 3.67 / 3.83 J/m^2 "diagonal", 2.59 / 2.50 on the 30-degree
    lattice), while the peak stress rises as sqrt(L / h) (Eq. 2: sigma_c^2 ~ T_e) and so does the
    energy the law releases: the release of a bond cut at held strain is its whole stored energy,
    which the regularised threshold raises with the strength (docs/model.md section 6)."""
    coarse, fine = study(kind, spacings, L)
    assert fine["surface"] == pytest.approx(coarse["surface"], rel=0.05)
    assert fine["peak_pa"] / coarse["peak_pa"] == pytest.approx(math.sqrt(2.0), rel=0.05)
    assert fine["released"] > 1.2 * coarse["released"]
