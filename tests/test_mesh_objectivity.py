"""Mesh objectivity of the crack band (continuum.objectivity): a periodic tension bar with a weak
row, on refined "diagonal" meshes and on a lattice turned 30 degrees read from a gmsh file, with
and without [material.griffith] band_length.  The full study: python -m continuum.objectivity."""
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
    width halves with h (measured 1.96, 1.08, 0.58 J/m^2) and the released energy falls
    (7.64, 5.93, 4.57 J/m^2); the peak stress barely moves (5.75 .. 5.96 MPa)."""
    r = study("diagonal", (1e-3, 0.5e-3, 0.25e-3), None)
    s = [x["surface"] for x in r]
    w = [x["released"] for x in r]
    assert s[1] / s[0] < 0.6 and s[2] / s[1] < 0.6
    assert w[1] < 0.85 * w[0] and w[2] < 0.85 * w[1]
    assert max(x["peak_pa"] for x in r) < 1.05 * min(x["peak_pa"] for x in r)


@pytest.mark.parametrize("kind,spacings", [("diagonal", (1e-3, 0.5e-3, 0.25e-3)),
                                            ("jittered", (0.5e-3, 0.25e-3, 0.125e-3))])
def test_crack_band_makes_the_released_energy_objective_at_the_same_strength(kind, spacings):
    """With band_length = 2 mm (griffith.crack_band_factor: Eq. 2's threshold, then a tail that
    carries L / h_e times the brittle drop's work), on three meshes: the released energy per unit
    width converges (each halving of h changes it less than the one before: measured 8.75 / 8.06 /
    8.04 J/m^2 "diagonal", 10.41 / 8.88 / 9.02 "jittered") and on the two finest agrees within 5 %
    (unregularised it falls by 23 % and 10 % there), and so does the peak (within 1.5 %), and the
    peak is the unregularised one within 1 % (the band leaves the strength to Eq. 2)."""
    coarsest, coarse, fine = study(kind, spacings, L)
    assert abs(fine["released"] - coarse["released"]) < abs(coarse["released"] - coarsest["released"])
    assert fine["released"] == pytest.approx(coarse["released"], rel=0.05)
    assert fine["peak_pa"] == pytest.approx(coarse["peak_pa"], rel=0.015)
    brittle = study(kind, spacings[2:], None)[0]
    assert fine["peak_pa"] == pytest.approx(brittle["peak_pa"], rel=0.01)
    assert brittle["released"] < 0.9 * coarse["released"]


def test_crack_band_keeps_the_peak_on_the_turned_lattice():
    """On the lattice turned 30 degrees the crack band's peak is objective (5.70 / 5.76 MPa) while
    its released energy is not (13.96 / 10.69 J/m^2: the band zig-zags across the lattice and is 4
    to 6 element rows thick, docs/model.md section 6): tested is what holds."""
    coarse, fine = study("rotated", (0.5e-3, 0.25e-3), L)
    assert fine["peak_pa"] == pytest.approx(coarse["peak_pa"], rel=0.05)
    assert fine["damaged_rows"] > 3.0
