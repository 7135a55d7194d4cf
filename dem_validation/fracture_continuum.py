"""The continuum counterparts of the DEM fracture tests (docs/fracture.md section 6): the same
sample's constants in the granular law, the same geometry, drive, ramp and readings.

Material (nothing fitted; the style of `compare.continuum_case`): the sample's fabric (bond
orientation weights in the 18 rose bins, so the law's bins are the DEM's rose bins), bond
density, mean radius and mean half-gap delta (floored at delta_min, as the DEM's stiffness),
E_b, nu_b, the bond stiffness model, bond shear on, Griffith {T, v_max, dbeta_max} of
`materials.Material`, density the sample's bulk density, every bin starting at beta0.

Set-ups (P1 triangles of about `element_diameters` mean grain diameters; no bulk viscosity, as
the DEM has no damping):
    tension / compression  a block of the DEM's width and platen-to-platen height, periodic
                           sides, bottom nodes held, top nodes moved at v = rate x H (x held),
                           the DEM's (1 - cos) ramp over the same time; stress = -(sign) x the
                           top nodes' internal force y / width, strain = top displacement / H;
                           crack closure on in compression (`ContinuumSettings.closure`: by
                           default the contact closure, a severed compressed bin carrying the
                           DEM's frictional grain contact, `contact_closure`)
    brazilian              the disk mesh of the DEM's diameter D, caps = the nodes within
                           (brazilian_cap + 1) mean radii of each pole (the extent of the DEM's
                           cap disks), closing at rate x D / 2 each and, by `ContinuumSettings.caps`,
                           held in x as the DEM's cap disks are ("held", the default) or free in x,
                           a frictionless platen ("sliding": only the disk's centre node is held in
                           x, against the rigid drift); stress = 2 P / (pi D), P the mean of the
                           caps' forces; the closure of `ContinuumSettings.closure`, as in
                           compression (and in spall)
    spall                  the block of the DEM's spall height, free top; the bottom face
                           loaded by the traction Z v(t), Z = sqrt(rho C22) of the intact law,
                           v(t) the DEM's pulse (a plane wave of particle velocity v(t); the face
                           is free after the pulse, as the DEM's released platen); curve = syy of
                           the most damaged slab (one mean diameter) against time

Readings: the same keys as the DEM's FractureResult (curve, strength, strain at peak, the
damage rose = the law's beta per bin averaged over elements, the roses at first growth, peak,
snapshots and end).  Dissipated energy: the continuum's accumulated `fracture` energy (the
stiffness-drop release of the cracking elements, docs/continuum.md "Energy accounting"), the
work balance W - (E + K - E_0 - K_0) kept beside it; with the contact closure the work balance
(`dissipated_key`).
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from constitutive import damage

from .errors import DEMInputError, UnstableRunError
from .fracture import FractureResult, FractureSettings, _check_duration, _load, _Recorder, layered_setup
from .fracture_analysis import band_width
from .fracture_run import N_BINS, smooth_ramp
from .fracture_spall import end_rose, slab_curve
from .materials import Material
from .sample import Sample, bond_geometry, continuum_material, sample_window

RAMP_POINTS = 33          # the (1 - cos) ramp as a piecewise-linear table of this many points
BOOKS_EVERY = 16          # a continuum run keeps its energy books every this many steps (kept after an instability)


# the crack closure of the tests that compress bonds: "contact", a severed compressed bin carries the
# DEM's frictional grain contact (`contact_closure`) and a cracked one its bond, as in the DEM;
# "intact", every compressed bin carries the intact bond's normal stiffness
CLOSURES = ("contact", "intact")
# the Brazilian caps' x: "held", every cap node held in x (the DEM's cap disks are driven as rigid
# bodies); "sliding", the cap nodes free in x (a frictionless platen), the disk's centre node held
CAPS = ("held", "sliding")
# the contact closure's springs: "affine", the DEM's k_c and k_t on every touching pair, strained
# with the element (an upper bound); "relaxed", both scaled by the touching pairs' contact network's
# relaxed stiffness over its affine one, by statics on the sample (`contact_relaxation`)
CONTACTS = ("affine", "relaxed")


@dataclass(frozen=True)
class ContinuumSettings:
    element_diameters: float = 1.0      # element size in mean grain diameters
    band_diameters: float = 2.0         # crack band length L in mean grain diameters (0: none)
    nonlocal_diameters: float = 0.0     # nonlocal radius R_nl in mean grain diameters (0: none; band_diameters 0)
    relaxed_tensors: str = None         # a tensor file (`measure_relaxed_tensors`): relaxed moduli; None: affine
    imperfection: float = 0.02          # tension / compression: the mid-height element row's beta0 is this much larger
    concentration: bool = True          # Eq. 2 on the sample's measured force concentration (force_concentration.py)
    concentration_profile: bool = False  # tension / compression: c row by row from the sample's slabs, no weak row
    closure: str = "contact"            # compression, Brazilian, spall: what a compressed crack carries (CLOSURES)
    caps: str = "held"                  # the Brazilian caps' x (CAPS)
    contacts: str = "affine"            # the contact closure's springs (CONTACTS)
    b1: float = 0.0                     # bulk viscosity (the DEM has no damping)
    b2: float = 0.0
    safety: float = 0.8

    def check(self):
        if not (np.isfinite(self.element_diameters) and 0.1 <= self.element_diameters <= 20.0):
            raise DEMInputError(f"continuum settings: 'element_diameters' must be in [0.1, 20], "
                                f"got {self.element_diameters!r}")
        if not (np.isfinite(self.imperfection) and 0.0 <= self.imperfection <= 1.0):
            raise DEMInputError(f"continuum settings: 'imperfection' must be in [0, 1], got {self.imperfection!r}")
        if not (np.isfinite(self.band_diameters) and 0.0 <= self.band_diameters <= 20.0):
            raise DEMInputError(f"continuum settings: 'band_diameters' must be in [0, 20], got {self.band_diameters!r}")
        if not (np.isfinite(self.nonlocal_diameters) and 0.0 <= self.nonlocal_diameters <= 20.0):
            raise DEMInputError(f"continuum settings: 'nonlocal_diameters' must be in [0, 20], "
                                f"got {self.nonlocal_diameters!r}")
        if self.closure not in CLOSURES:
            raise DEMInputError(f"continuum settings: 'closure' must be one of {', '.join(CLOSURES)}, "
                                f"got {self.closure!r}")
        if self.caps not in CAPS:
            raise DEMInputError(f"continuum settings: 'caps' must be one of {', '.join(CAPS)}, got {self.caps!r}")
        if self.contacts not in CONTACTS:
            raise DEMInputError(f"continuum settings: 'contacts' must be one of {', '.join(CONTACTS)}, "
                                f"got {self.contacts!r}")
        if self.contacts != "affine" and self.closure != "contact":
            raise DEMInputError("continuum settings: 'contacts' are the contact closure's springs; the intact "
                                "closure has none")
        if self.concentration_profile and not self.concentration:
            raise DEMInputError("continuum settings: 'concentration_profile' is the measured concentration slab by "
                                "slab; it needs 'concentration' on")
        if self.nonlocal_diameters > 0 and self.band_diameters > 0:
            raise DEMInputError("continuum settings: 'band_diameters' and 'nonlocal_diameters' are two regularisations "
                                "of one band; set one of them to 0")

    def band_length(self, smp: Sample):
        """The crack band's L (m): band_diameters mean grain diameters, None when 0."""
        return float(self.band_diameters * 2.0 * np.mean(smp.rad)) if self.band_diameters > 0 else None

    def nonlocal_radius(self, smp: Sample):
        """The nonlocal radius R_nl (m): nonlocal_diameters mean grain diameters, None when 0."""
        return float(self.nonlocal_diameters * 2.0 * np.mean(smp.rad)) if self.nonlocal_diameters > 0 else None


def granular_material(smp: Sample, material: Material, rho, beta0, cs: ContinuumSettings, closure=False):
    """The case's [material] table from the sample and the DEM's material (nothing fitted:
    `sample.continuum_material`), isotropic initial damage beta0 and the DEM's crack growth, with
    the crack band of `cs` (L from the DEM's tensile band, docs/fracture.md section 5) or its
    nonlocal radius, and, with
    cs.concentration, the sample's force concentration from its statics
    (`force_concentration.force_concentration`)."""
    griffith = {"T": material.T, "v_max": material.v_max, "dbeta_max": material.dbeta_max}
    if cs.concentration:
        from .force_concentration import force_concentration
        griffith["concentration"] = max(force_concentration(smp, material, beta0).concentration, 1.0)
    if cs.band_length(smp) is not None:
        griffith["band_length"] = cs.band_length(smp)
    if cs.nonlocal_radius(smp) is not None:
        griffith["nonlocal_radius"] = cs.nonlocal_radius(smp)
    moduli = {}
    if cs.relaxed_tensors is not None:
        if closure and cs.closure != "contact":
            raise DEMInputError("continuum settings: relaxed moduli (--stiffness-model relaxed) cannot take the intact "
                                "crack closure (--closure intact); the contact closure, the default, they can")
        moduli = {"stiffness_model": "relaxed", "relaxed_tensors": Path(cs.relaxed_tensors).name}
    if closure and cs.closure == "contact":
        moduli["contact"] = contact_closure(smp, material, relaxation=contact_relaxation(smp, material)
                                            if cs.contacts == "relaxed" else 1.0)
    return {**continuum_material(smp, material, rho, N_BINS), "damage": {"kind": "isotropic", "beta0": float(beta0)},
            "griffith": griffith, "crack_closure": bool(closure), **moduli}


def contact_closure(smp: Sample, material: Material, relaxation=1.0):
    """The case's [material.contact] from the DEM (nothing fitted): the grain contact's normal and
    tangential stiffness and friction of `Material`, and the fraction of the sample's bonded pairs
    whose disks touch or overlap (gap <= 0) in the reference state: the pairs that the DEM hands
    to a contact when their bond is severed (the others keep a gap that the tests' strains of
    about 1 % do not close).  relaxation scales both springs (`contact_relaxation`; 1: affine)."""
    return {"kn": float(relaxation * material.contact_kn),
            "kt": float(relaxation * material.contact_kn * material.contact_kt_ratio),
            "friction": float(material.friction), "touching_fraction": float(np.mean(touching_pairs(smp)))}


def touching_pairs(smp: Sample):
    """Per bond of the sample: whether its disks touch or overlap (gap <= 0) in the reference state."""
    return bond_geometry(smp)[2] <= 0.0


def contact_relaxation(smp: Sample, material: Material):
    """How much of the affine contact stiffness the DEM's grains keep when they move freely: the
    sample's touching bonded pairs (`touching_pairs`, the contact closure's phi) as a network of
    bilateral contacts, normal k_c and tangential k_t springs (no bending, no friction limit),
    relaxed by linear statics between the wave runs' held layers and read in their window
    (`statics.relaxed_moduli`, `longwave.held_layers`, as the relaxed moduli are): the trace of
    its relaxed Voigt moduli over the affine one's.  1 on a perfect triangular lattice, below
    on a disordered packing.  The contact closure's springs are strained with the element, so
    that the affine contacts are an upper bound, as Eq. 8 is of the bonds."""
    from .longwave import held_layers, sample_area
    from .statics import BondNetwork, relaxed_moduli
    net = BondNetwork.from_dem(smp.to_dem(material), sample_area(smp))
    touch = touching_pairs(smp)
    if net.i.size != touch.size or not touch.any():
        raise DEMInputError("contact relaxation: the sample needs intact bonds, some of whose disks touch")
    k = np.zeros((3, touch.size))
    k[0], k[1] = np.where(touch, material.contact_kn, 0.0), np.where(touch, material.contact_kn * material.contact_kt_ratio,
                                                                      0.0)
    held, window = held_layers(smp)
    out = relaxed_moduli(net.with_stiffness(k), held=held, window=window)
    return float(np.trace(out["window_relaxed"]) / np.trace(out["window_affine"]))


def measure_relaxed_tensors(smp: Sample, material: Material, beta0, path, refs=6, ref_seed=11):
    """The non-affine law's tensor file of the sample itself (docs/model.md section 6, "Relaxed
    moduli"; `longwave.measure_tensors`): its relaxed tangents by statics at the test's initial
    damage (isotropic beta0) and refs - 1 seeded random patterns, written to `path`."""
    from constitutive.nonaffine import save_tensors
    from .longwave import measure_tensors, random_patterns
    pats = [damage.isotropic(beta0)] + random_patterns(ref_seed, refs - 1, N_BINS, material.alpha)
    t = measure_tensors(smp, material, pats, N_BINS)
    t.info.update(command="dem_validation.fracture_continuum.measure_relaxed_tensors", ref_seed=ref_seed)
    save_tensors(path, t)
    return path


def ramp_table(value, t_ramp, t0=0.0):
    """The DEM's (1 - cos) ramp from 0 to value over t_ramp, starting at t0, as a `table` function."""
    t = np.linspace(0.0, t_ramp, RAMP_POINTS)
    return [float(x) for x in t0 + t], [float(value * smooth_ramp(x, t_ramp)) for x in t]


def _case(name, mesh, sets, material_table, bcs, cs: ContinuumSettings, periodic, t_end):
    return {"case": {"name": name, "description": f"dem_validation fracture: the continuum {name}"},
            "mesh": mesh, "sets": sets, "material": material_table,
            "solver": {"t_end": float(t_end), "b1": cs.b1, "b2": cs.b2, "periodic": periodic, "safety": cs.safety},
            "bc": bcs, "output": {"vtu": False}}


def build_solver(raw, cs: ContinuumSettings):
    """Validate a case dict and build its solver (continuum.runner.build); CaseError -> DEMInputError.
    The case's folder is the relaxed tensor file's, if any (a case's files stay inside its folder)."""
    from continuum import case as case_mod
    from continuum import runner
    from continuum.case import CaseError
    base = str(Path(cs.relaxed_tensors).parent) if cs.relaxed_tensors is not None else "."
    try:
        c = case_mod.from_dict(raw, base_dir=base, name=f"<{raw['case']['name']} case>")
        sim, _ = runner.build(c)
    except CaseError as exc:
        raise DEMInputError(str(exc)) from None
    return sim


class ContinuumRun:
    """A continuum solver stepped one step at a time with the LoadedRun interface the fracture
    recorder reads (`fracture._load`, `fracture._Recorder`): step() -> the force the body puts on
    each platen (the internal nodal forces of its nodes), time, the damage roses, the energies."""

    def __init__(self, sim, platens, area):
        self.sim = sim
        self.platens = [np.unique(sim._to_master[np.asarray(p, np.int64)]) for p in platens]
        self.area = float(area)
        self.law = sim.material.law
        self.beta0 = self.law.beta.copy()
        self.centroids = sim.mesh.centroids()
        self.damage0 = self.damage()
        self.e0 = sim.energies()
        self.steps = 0
        self.unstable = False            # set when the solver went unstable: the books are the last good ones
        self._books = self._energy_books()

    def damage(self):
        """The law's damage scalar per element (fabric-weighted mean beta / alpha)."""
        from constitutive.law import damage_scalar
        return np.asarray(damage_scalar(self.law), float)

    @property
    def time(self):
        return self.sim.t

    def step(self):
        try:
            self.sim.advance(1)
        except Exception as exc:
            from continuum.solver import InstabilityError
            if isinstance(exc, InstabilityError):
                self.unstable = True
                raise UnstableRunError(f"continuum: {exc}") from None
            raise
        self.steps += 1
        if self.steps % BOOKS_EVERY == 0:
            self._books = self._energy_books()
        f = self.sim.fT.sum(axis=0)
        return [f[p].sum(axis=0) for p in self.platens]

    def grown(self):
        return self.law.beta > self.beta0

    def has_grown(self):
        return bool(np.any(self.grown()))

    def stress_state(self):
        """Area-weighted mean Cauchy stress (sxx, syy, sxy) of the elements."""
        s = self.sim.cauchy_stress()
        w = self.sim.area / self.sim.area.sum()
        return tuple(float(x) for x in w @ s)

    def grown_midpoints(self):
        """(2, k) centroids of the elements with a grown bin."""
        return self.centroids[np.any(self.grown(), axis=1)].T

    def rose(self):
        """The law's beta per bin averaged over the elements (area-weighted)."""
        w = self.sim.area / self.sim.area.sum()
        return w @ self.law.beta

    def grown_fraction_rose(self):
        w = self.sim.area / self.sim.area.sum()
        return w @ self.grown().astype(float)

    def energy_books(self):
        """The continuum's energies (J/m): the accumulated fracture release (the dissipation
        compared) and the work balance beside it; after an instability those of the last good
        step kept (every BOOKS_EVERY steps), not the blown-up state's."""
        return dict(self._books) if self.unstable else self._energy_books()

    def _energy_books(self):
        from continuum.solver import CLOSURE_BOOKS
        e = self.sim.energies()
        friction, switch_on = (e.get(k, 0.0) for k in CLOSURE_BOOKS)
        balance = e["external"] - (e["internal"] + e["kinetic"] - self.e0["internal"] - self.e0["kinetic"])
        return {"work": e["external"], "stored": e["internal"], "kinetic": e["kinetic"],
                "fracture": e["fracture"], "viscous": e["viscous"], "dissipated_balance": balance,
                "friction": friction, "switch_on": switch_on,
                "balance_error": e["balance"] - self.e0["balance"]}


def dissipated_key(gl):
    """The continuum's dissipation compared with the DEM's: its accumulated fracture release, or,
    with the contact closure, its work balance W - (E + K - E_0 - K_0), the DEM's own measure:
    the release is then the bond springs' drop alone (as in the DEM's books), and the contacts
    that form on severed compressed bins store energy of their own and do friction work
    (docs/fracture.md section 6)."""
    from constitutive.law import P_CLOSURE
    return "dissipated_balance" if gl.params[P_CLOSURE] > 1.5 else "fracture"


def _element_damage_profile(run, axis, lo, hi, slab):
    """Area-weighted mean damage grown (law.damage_scalar now minus at the start) of the elements
    per slab along `axis`, the slab centres, and the band width (slabs with at least half the
    largest)."""
    n = max(int(np.floor((hi - lo) / slab)), 1)
    k = np.clip(((run.centroids[:, axis] - lo) / slab).astype(np.int64), 0, n - 1)
    a = run.sim.area
    grown = run.damage() - run.damage0
    prof = np.bincount(k, weights=a * grown, minlength=n) / np.maximum(np.bincount(k, weights=a, minlength=n), 1e-300)
    w, kk = band_width(prof, slab)
    return prof, lo + slab * (np.arange(n) + 0.5), w, kk


def _record(run, settings, dt, strain_of, stress_of, test, extra, axis, lo, hi, r0):
    """The DEM's recorder and stepping loop on a continuum run; the result with its damage profile."""
    _check_duration(settings, dt)
    rec = _Recorder(run, settings.window_strain / (settings.rate * dt),
                    np.linspace(0, settings.max_strain, settings.n_snapshots + 1)[1:])
    stop = None
    try:
        _load(run, rec, strain_of, stress_of, settings)
    except UnstableRunError as exc:         # past the peak a severed row may collapse: keep what was measured
        if not rec.t:
            raise
        stop = str(exc)
    from constitutive.law import V_CONC
    res = rec.finish(test, settings.rate, dict(extra, dt=dt, elements=int(run.sim.n_el), stop=stop,
                                               concentration=float(run.law.voigt[:, V_CONC].max())))
    res.dissipated_key = dissipated_key(run.law)
    prof, centres, w, k = _element_damage_profile(run, axis, lo, hi, 2.0 * r0)
    res.extra.update(damage_profile=prof.tolist(), profile_centres_m=centres.tolist(),
                     band_width_diameters=w / (2.0 * r0), band_position_m=None if k is None else float(centres[k]))
    return res


def uniaxial(smp: Sample, material: Material, test="tension", settings: FractureSettings = FractureSettings(),
             cs: ContinuumSettings = ContinuumSettings(), run_class=None):
    """The continuum's uniaxial tension / compression (module docstring).  run_class(sim, platens,
    area) builds the ContinuumRun (a subclass that logs more: fracture_cascade), as in the DEM's."""
    from .longwave import bulk_density
    sign = {"tension": 1.0, "compression": -1.0}[test]
    cs.check()
    _, _, r0, surface, y, bottom, c_p = layered_setup(smp, material, settings)
    top = y > surface - r0 - settings.layer * r0
    height = float(y[top].mean() - y[bottom].mean())
    width = float(smp.width)
    h = cs.element_diameters * 2.0 * r0
    nx, ny = max(int(round(width / h)), 1), max(int(round(height / h)), 2)
    t_ramp = settings.ramp_transits * height / c_p
    v = settings.rate * height
    t, vals = ramp_table(sign * v, t_ramp)
    mat = granular_material(smp, material, bulk_density(smp, material), settings.beta0, cs,
                             closure=test == "compression")
    sets = {"bottom": {"y_max": 0.0}, "top": {"y_min": height}}
    if cs.imperfection > 0 and not cs.concentration_profile:
        # an element row at mid-height a little weaker: where the band forms
        # (as many rows as the nonlocal radius spans: the average dilutes a thinner seed as h falls)
        rows = max(1, int(round((cs.nonlocal_radius(smp) or 0.0) * ny / height)))
        row = (ny // 2 - rows // 2) * height / ny
        sets["weak_row"] = {"y_min": row, "y_max": row + rows * height / ny}
        mat["damage_region"] = [{"set": "weak_row", "damage": {"kind": "isotropic",
                                                               "beta0": float(settings.beta0 * (1 + cs.imperfection))}}]
    extra = {"height_m": height, "width_m": width, "c_p_dem": c_p, "mesh": [nx, ny], "t_ramp_s": t_ramp}
    if cs.concentration_profile:
        extra["concentration_profile"] = _concentration_regions(smp, material, settings, sign, float(y[bottom].mean()),
                                                                r0, height, ny, sets, mat)
    raw = _case(test, {"kind": "rectangle", "x_max": width, "y_max": height, "nx": nx, "ny": ny}, sets, mat,
                [{"set": "bottom", "type": "fixed", "component": "both"},
                 {"set": "top", "type": "fixed", "component": "x"},
                 {"set": "top", "type": "velocity", "component": "y",
                  "function": {"kind": "table", "t": t, "values": vals}}],
                cs, True, settings.max_strain / settings.rate)
    sim = build_solver(raw, cs)
    top_nodes = sim.mesh.node_sets["top"]
    run = (run_class or ContinuumRun)(sim, [top_nodes], width * height)
    masters = run.platens[0]
    res = _record(run, settings, sim.dt, lambda _t: float(sim.u[masters, 1].mean()) / height,
                  lambda r: -sign * float(r[0][1]) / width, test, extra, axis=1, lo=0.0, hi=height, r0=r0)
    band = res.extra["band_position_m"]       # the block's y = 0 is the bottom layer's mean height
    res.extra["band_height_m"] = None if band is None else band + float(y[bottom].mean() - y.min())
    return res


def _concentration_regions(smp, material, settings, sign, y0, r0, height, ny, sets, mat):
    """Give each of the block's ny element rows the force concentration of the sample's slab (one
    mean diameter) at the row's mid-height (`force_concentration.concentration_profile` under the
    test's uniaxial strain; the block's y = 0 is the bottom platen layer's mean height y0): an
    element set per row and its [[material.concentration_region]], added to `sets` and `mat`;
    returns the profile for the result."""
    from .force_concentration import concentration_profile
    prof = concentration_profile(smp, material, [0.0, sign, 0.0], 2.0 * r0, settings.beta0, settings)
    hy = height / ny
    c = prof.at(y0 + hy * (np.arange(ny) + 0.5))
    mat["concentration_region"] = []
    for j in range(ny):
        sets[f"row_{j}"] = {"y_min": j * hy, "y_max": (j + 1) * hy}
        mat["concentration_region"].append({"set": f"row_{j}", "concentration": float(c[j])})
    return {"slab_bottoms_m": (prof.edges_m[:-1] - y0).tolist(), "c": prof.c.tolist(), "bonds": prof.bonds.tolist()}


def brazilian(smp: Sample, material: Material, settings: FractureSettings = FractureSettings(),
              cs: ContinuumSettings = ContinuumSettings()):
    """The continuum's Brazilian disk (module docstring)."""
    from .fracture import _p_speed
    from .longwave import bulk_density
    settings.check(material.alpha)
    cs.check()
    r0 = float(np.mean(smp.rad))
    _, _, surface = sample_window(smp)
    D = settings.brazilian_diameter * min(smp.width, surface)
    R = 0.5 * D
    c_p = _p_speed(smp.to_dem(material), smp, material, float(smp.info["area"]))
    t_ramp = settings.ramp_transits * D / c_p
    v = 0.5 * settings.rate * D
    cap = (settings.brazilian_cap + 1.0) * r0
    n_rings = max(int(round(R / (cs.element_diameters * 2.0 * r0))), 3)
    mat = granular_material(smp, material, bulk_density(smp, material), settings.beta0, cs, closure=True)
    sets = {"top_cap": {"y_min": R - cap}, "bottom_cap": {"y_max": -(R - cap)}}
    bcs = []
    for name, direction in (("top_cap", -1.0), ("bottom_cap", 1.0)):
        t, vals = ramp_table(direction * v, t_ramp)
        if cs.caps == "held":
            bcs.append({"set": name, "type": "fixed", "component": "x"})
        bcs.append({"set": name, "type": "velocity", "component": "y", "function": {"kind": "table", "t": t, "values": vals}})
    if cs.caps == "sliding":          # the disk mesh's node 0 is its centre; a box of a quarter ring spacing holds it alone
        q = 0.25 * R / n_rings
        sets["centre"] = {"x_min": -q, "x_max": q, "y_min": -q, "y_max": q}
        bcs.append({"set": "centre", "type": "fixed", "component": "x"})
    raw = _case("brazilian", {"kind": "disk", "radius": R, "n_rings": n_rings}, sets, mat, bcs, cs, False,
                settings.max_strain / settings.rate)
    sim = build_solver(raw, cs)
    run = ContinuumRun(sim, [sim.mesh.node_sets["top_cap"], sim.mesh.node_sets["bottom_cap"]], np.pi * R * R)
    top, bot = run.platens

    def closure(_t):
        return float(sim.u[bot, 1].mean() - sim.u[top, 1].mean()) / D
    res = _record(run, settings, sim.dt, closure,
                  lambda r: 2.0 * (0.5 * (float(r[0][1]) - float(r[1][1]))) / (np.pi * D), "brazilian",
                  {"diameter_m": D, "c_p_dem": c_p, "n_rings": n_rings, "n_top": int(top.size), "n_bottom": int(bot.size),
                   "t_ramp_s": t_ramp, "caps": cs.caps}, axis=0, lo=-R, hi=R, r0=r0)
    caps_nodes = np.concatenate([top, bot])
    # how far the cap nodes moved away from the load axis at the end (0 for caps held in x)
    res.extra["cap_spread_m"] = float(np.mean(np.sign(sim.mesh.X[caps_nodes, 0]) * sim.u[caps_nodes, 0]))
    if not run.unstable:
        res.extra["section_at_end"] = section_load(run, r0)
    return res


def section_load(run, half_band):
    """The vertical load through the disk's horizontal mid-section now, as the law points within
    half_band of it carry it: their area-weighted mean -S22 times the disk's diameter (N per m,
    compression > 0; the section's true load is the chord integral, this its band average), and
    the part of it the cemented bins' bonds carry, through the cached moduli (the law's
    `voigt_stress`; severed bins have none there), the rest being the severed bins' contacts
    under the contact closure.  The DEM's `fracture_analysis.section_load` in the same split.  Also:
    the severed share of the bonds across the section (each bin by its bonds crossing a horizontal
    line, point area x bin weight x |sin theta|), and of it the share compressed now (eps_n < 0:
    the bins whose contact carries load, on the touching fraction phi of their pairs)."""
    from constitutive.law import bin_strain, voigt_stress
    from continuum import kernels
    sim, gl = run.sim, run.law
    strains = np.empty((sim.n_points * sim.n_el, 3))
    kernels.own_strains(sim.tri, sim.G, sim.u, strains)
    y = np.repeat(run.centroids[:, 1], sim.n_points)
    sel = np.abs(y) < half_band
    w = sim.point_weights()[sel]
    E = strains[sel]
    s22_bonds = np.array([voigt_stress(gl.voigt, p, *strains[p])[1] for p in np.flatnonzero(sel)])
    diameter = float(np.ptp(sim.mesh.X[:, 0]))
    total = -float(w @ sim.S[sel, 1]) / float(w.sum()) * diameter
    bonds = -float(w @ s22_bonds) / float(w.sum()) * diameter
    # the severed bins' share of the bonds across the section (point area x bin weight x |sin theta|, the
    # chance that a bond of the bin crosses a horizontal line), and of it the share compressed now
    severed = gl.beta[sel] >= gl.fabric.alpha
    c, sn = np.cos(gl.theta), np.sin(gl.theta)
    en = bin_strain.py_func(c, sn, E[:, :1], E[:, 1:2], E[:, 2:3])[4]     # the law's own, on arrays, uncompiled
    share = w[:, None] * (gl.weights * np.abs(sn))[None, :]
    cut = float(np.sum(share * severed))
    return {"section_load_n_per_m": total, "section_share_bonds": bonds / total if total > 0 else None,
            "severed_fraction": cut / float(np.sum(share)),
            "severed_compressed_fraction": float(np.sum(share * severed * (en < 0.0))) / cut if cut > 0 else None}


def spall(smp: Sample, material: Material, settings: FractureSettings = FractureSettings(),
          cs: ContinuumSettings = ContinuumSettings()):
    """The continuum's plate-impact spall (module docstring)."""
    from continuum.solver import InstabilityError
    from .longwave import bulk_density
    cs.check()
    _, _, r0, surface, y, bottom, c_p = layered_setup(smp, material, settings)
    height = surface - float(y[bottom].mean())
    width = float(smp.width)
    t_rise = settings.ramp_transits * 2.0 * r0 / c_p
    t_pulse = settings.spall_pulse * height / c_p
    v0 = settings.rate * height
    slab = 2.0 * r0
    h = cs.element_diameters * slab
    nx, ny = max(int(round(width / h)), 1), max(int(round(height / h)), 3)
    rho = bulk_density(smp, material)
    raw = _case("spall", {"kind": "rectangle", "x_max": width, "y_max": height, "nx": nx, "ny": ny},
                {"bottom": {"y_max": 0.0}}, granular_material(smp, material, rho, settings.beta0, cs, closure=True), [], cs, True,
                t_pulse + 2.0 * t_rise + 2.5 * height / c_p)
    sim = build_solver(raw, cs)
    Z = float(np.sqrt(rho * sim.material.law.voigt[0, 1]))
    t_up, v_up = ramp_table(1.0, t_rise)
    t_dn, v_dn = ramp_table(1.0, t_rise, t_pulse)
    sim.traction(sim.mesh.edge_sets["bottom"], [0.0, Z * v0], (t_up + t_dn, v_up + [1.0 - x for x in v_dn]))
    run = ContinuumRun(sim, [], width * height)
    n_slabs = max(int(np.floor(height / slab)), 3)
    el_slab = np.clip((run.centroids[:, 1] / slab).astype(np.int64), 0, n_slabs - 1)
    X = sim.mesh.X
    nd_slab = np.clip((X[:, 1] / slab).astype(np.int64), 0, n_slabs - 1)
    a = sim.area
    a_slab = np.bincount(el_slab, weights=a, minlength=n_slabs)
    cnt = np.maximum(np.bincount(nd_slab, minlength=n_slabs), 1)
    every = max(int(round(slab / c_p / sim.dt)), 1)
    t_end = raw["solver"]["t_end"]
    times, stresses, heights = [], [], []
    while sim.t < t_end:
        try:
            sim.advance(every)
        except InstabilityError as exc:
            raise UnstableRunError(f"continuum: {exc}") from None
        times.append(sim.t)
        syy = sim.cauchy_stress()[:, 1]
        stresses.append(np.bincount(el_slab, weights=a * syy, minlength=n_slabs) / a_slab)
        heights.append(np.bincount(nd_slab, weights=X[:, 1] + sim.u[:, 1], minlength=n_slabs) / cnt)
    S, Hs = np.array(stresses), np.array(heights)
    prof, centres, w, k = _element_damage_profile(run, 1, 0.0, n_slabs * slab, slab)
    k, strain, curve, p = slab_curve(S, Hs, k)
    rose = end_rose(run, sim.t, strain, curve)
    extra = {"height_m": height, "c_p_dem": c_p, "dt": sim.dt, "v0_m_per_s": v0, "pulse_s": t_pulse,
             "impedance_pa_s_per_m": Z, "expected_depth_m": 0.5 * c_p * t_pulse, "spall_position_m": float(centres[k]),
             "spall_depth_m": float(height - centres[k]), "damage_profile": prof.tolist(),
             "profile_centres_m": centres.tolist(), "band_width_diameters": w / slab, "elements": int(sim.n_el),
             "peak_slab_stress_pa": S.max(axis=0).tolist()}
    res = FractureResult("spall", settings.rate, np.array(times), strain, curve, float(curve[p]), float(strain[p]),
                         run.energy_books(), [rose], extra)
    res.dissipated_key = dissipated_key(run.law)
    return res


def run_test(test, smp: Sample, material: Material = Material(), settings: FractureSettings = FractureSettings(),
             cs: ContinuumSettings = ContinuumSettings()):
    """The continuum counterpart of `fracture.run_test`."""
    if test in ("tension", "compression"):
        return uniaxial(smp, material, test, settings, cs)
    if test == "brazilian":
        return brazilian(smp, material, settings, cs)
    if test == "spall":
        return spall(smp, material, settings, cs)
    raise DEMInputError(f"fracture: --test must be one of tension|compression|brazilian|spall, got {test!r}")
