"""The force concentration of a bonded sample (dem_validation.force_concentration): exactly 1 on a
perfect lattice along its bonds (the relaxed field is affine there, so the most loaded bond is the
law's bin bond), above 1 once the lattice is disordered, and the statics' first-growth strain is
where the DEM's tension test first grows a crack."""
import numpy as np
import pytest

from constitutive import damage, law, theory
from dem_validation.force_concentration import bond_ratios, relaxed_bond_ratios, uniaxial_voigt
from dem_validation.statics import BondNetwork, relax
from test_dem_claims import MAT, held_rows, triangular_lattice
from test_dem_fracture import compression, smp, tension  # noqa: F401  (the seeded 200-disk sample, its 1/s runs)

NX, NY, R, DELTA, BETA = 12, 10, 1.0e-3, 0.2, 0.1


def _lattice_law_bound(strain):
    """The law's worst-bin Eq.-2 ratio for bonds of the lattice's constants under a Voigt strain."""
    fab = theory.BondFabric(alpha=MAT.alpha, delta=DELTA, R=R, E_b=MAT.E_b, nu_b=MAT.nu_b, bond_density=1.0e5,
                            stiffness=MAT.stiffness, shear=True)
    g = law.GranularLaw(fab, 1, damage.isotropic(BETA), n_theta=18, griffith=law.GriffithParams(T=MAT.T, v_max=1.0))
    return law.griffith_bound(g.voigt, 0, *map(float, strain))


def _lattice_c(jitter, seed=0):
    """c at 0 degrees (along the lattice's horizontal bonds): sqrt(max bond ratio / the law's bound)."""
    dem, _, rows = triangular_lattice(NX, NY, R, DELTA, BETA, jitter=jitter, seed=seed)
    assert DELTA > MAT.delta_min          # no stiffness floor: the DEM's stiffness distance is the law's d
    deformations, _ = relax(BondNetwork.from_dem(dem, 1.0), held=held_rows(rows, NY))
    strain = uniaxial_voigt(np.array([0.0]))
    return float(np.sqrt(bond_ratios(dem, deformations, strain).max() / _lattice_law_bound(strain[0])))


def test_perfect_lattice_concentration_is_one_along_its_bonds():
    """Every disk of the perfect lattice is a centre of symmetry, so the relaxed field is the
    affine one and a horizontal bond under a horizontal unit strain carries exactly the law's
    bin-bond force: its Eq.-2 ratio from the DEM's own coefficients (GN, k_n) equals the law's
    bound from the fabric's constants, to round-off."""
    assert _lattice_c(0.0) == pytest.approx(1.0, abs=1e-9)


def test_disorder_concentrates_the_bond_forces():
    """A jittered lattice (3 seeds): the relaxed field is non-affine and its most loaded bond
    exceeds the mean-field one."""
    assert all(_lattice_c(0.05, seed) > 1.05 for seed in (1, 2, 3))


def test_statics_predicts_the_dem_first_crack(smp, tension):  # noqa: F811
    """The strain at which linear statics puts the first crack (the largest bond ratio reaching 1
    under the tension test's uniaxial strain e22, platen layers held) against the DEM run's
    measured first growth (1/s, ramped, window-averaged: within 10 %)."""
    predicted = 1.0 / np.sqrt(relaxed_bond_ratios(smp, MAT, [0.0, 1.0, 0.0]).max())
    measured = tension.extra["first_growth"]["strain"]
    assert measured == pytest.approx(predicted, rel=0.10)


@pytest.mark.parametrize("test,sign", [("tension", 1.0), ("compression", -1.0)])
def test_statics_names_the_bond_that_cracks_first(smp, tension, compression, test, sign):  # noqa: F811
    """Which bond the DEM cracks first, predicted from the state alone: under the test's uniaxial
    strain, linear statics ranks the sample's 560 bonds by Eq. 2's ratio; the DEM run's first
    growing bond (by its reference midpoint) is among the three it ranks highest (measured: rank
    3 in tension, its ratio 0.88 of the largest; rank 1 in compression), in tension near the load
    axis and in compression on the oblique shear cone.  A bond drawn at random would be there one
    time in about 190."""
    from dem_validation.force_concentration import _relaxed_ratios
    from dem_validation.fracture import FractureSettings
    run = {"tension": tension, "compression": compression}[test]
    grown = np.array(run.extra["first_growth"]["bond_midpoints_m"])
    dem, ratios = _relaxed_ratios(smp, MAT, np.array([[0.0, sign, 0.0]]), FractureSettings().beta0, FractureSettings())
    i, j = dem.bidx[:, dem.intact]
    p, w = smp.pos, smp.width
    dx, dy, _ = dem.pair_vectors(i, j, p)
    mid = np.stack([p[0, i] + 0.5 * dx, p[1, i] + 0.5 * dy])
    top = np.argsort(-ratios[0])[:3]
    gap = [np.min(np.hypot((grown[0] - mid[0, b] + 0.5 * w) % w - 0.5 * w, grown[1] - mid[1, b])) for b in top]
    assert min(gap) < 1e-9 * w
    b = top[int(np.argmin(gap))]
    angle = abs(np.degrees(np.arctan2(dy[b], dx[b])))
    angle = min(angle, 180.0 - angle)                 # from the horizontal, 0..90
    assert angle > 60.0 if test == "tension" else 20.0 < angle < 70.0


def test_profile_partitions_the_bonds_and_its_worst_slab_holds_the_worst_bond(smp):  # noqa: F811
    """`concentration_profile` under the tension test's strain: every intact bond in exactly one
    slab, and the slabs' largest c is the whole sample's c under that strain (its most loaded
    bond, `concentrations`), in the slab that holds that bond's midpoint; the other slabs' most
    loaded bonds are weaker, so a slab of a grain diameter has a c of its own."""
    from dem_validation.force_concentration import concentration_profile, concentrations
    from dem_validation.fracture import FractureSettings, layered_setup
    r0 = float(np.mean(smp.rad))
    prof = concentration_profile(smp, MAT, [0.0, 1.0, 0.0], 2.0 * r0)
    _, dem, *_ = layered_setup(smp, MAT, FractureSettings())
    assert prof.bonds.sum() == np.count_nonzero(dem.intact)
    c, worst = concentrations(smp, MAT, [0.0, 1.0, 0.0])
    assert prof.c.max() == pytest.approx(max(float(c[0]), 1.0), rel=1e-12)
    i, j = dem.bidx[:, dem.intact][:, worst[0]]
    assert prof.at(0.5 * (smp.pos[1, i] + smp.pos[1, j])) == prof.c.max()
    assert prof.c.min() < 0.9 * prof.c.max()


def test_statics_predicts_the_brazilian_disks_first_crack(smp):  # noqa: F811
    """The Brazilian disk's first crack by linear statics (rigid caps, `brazilian_first_crack`)
    against the DEM run's first growth on the same disk (quasi-static 1/s, ramped, window-averaged):
    the nominal strain within 10 %, as for the tension test."""
    from dem_validation.force_concentration import brazilian_first_crack
    from dem_validation.fracture import FractureSettings, brazilian
    predicted = brazilian_first_crack(smp, MAT)
    measured = brazilian(smp, MAT, FractureSettings(rate=1.0)).extra["first_growth"]["strain"]
    assert 0.0 <= predicted["r_over_radius"] <= 1.0
    assert measured == pytest.approx(predicted["strain"], rel=0.10)
