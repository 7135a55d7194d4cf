"""The paper's Tables 1 and 2 regenerated on one DEM sample, the form-factor summary, and the
comparison of the measured speeds with the theory (Eq. 8 variants and affine bond sums).

Rows come from constitutive/paper_tables.csv (table 1: case 1, Eq. 9, an empty phi meaning
isotropic damage; table 2: case 2, Eq. 10).  Every row: beta_b = pattern(theta_b) on the
identical sample, alpha = 0.5, one wave run (waves.wave_run), K = speed / sqrt(angular
integral) with the paper's isotropic (a1)/(a2) (constitutive.theory.angular_integral).
"""
import csv
from concurrent.futures import as_completed
from importlib import resources

import numpy as np

from constitutive import damage, theory
from continuum.picking import measure_wave_speed

from .errors import DEMInputError, UnstableRunError
from .waves import WaveSettings, wave_run

# The paper's own DEM results: Table 2's "Form Factor Summary" (1042 disks, 2906 bonds; the
# caption of Fig. 7: mean 3374.4, 7.2 %) and the caption of Fig. 8 (270 disks, 610 bonds: "the
# mean is 3477.9 with a standard deviation of 8.8 %"; the paper gives no rows for that sample).
PAPER_FORM_FACTOR = {
    1042: {"p": {"mean": 3345.49, "std": 195.22, "percent": 5.83},
           "s": {"mean": 3403.38, "std": 282.42, "percent": 8.30},
           "all": {"mean": 3374.43, "std": 244.49, "percent": 7.24}},
    270: {"all": {"mean": 3477.9, "std": 3477.9 * 0.088, "percent": 8.8}},
}

COLUMNS = ["table", "wave", "beta0", "beta1", "phi_deg", "mean_beta_over_alpha", "speed_m_s",
           "angular_integral", "form_factor", "paper_speed_m_s", "paper_form_factor"]


def paper_rows():
    """The 42 rows of Tables 1-2 as dicts (numbers as floats; phi None for isotropic)."""
    text = resources.files("constitutive").joinpath("paper_tables.csv").read_text()
    rows = []
    for k, r in enumerate(csv.DictReader(text.splitlines())):
        try:
            rows.append({"table": int(r["table"]), "wave": r["wave"], "beta0": float(r["beta0"]),
                         "beta1": float(r["beta1"]),
                         "phi_deg": None if r["phi_deg"].strip() == "" else float(r["phi_deg"]),
                         "paper_mean_beta_over_alpha": float(r["mean_beta_over_alpha"]),
                         "paper_speed_m_s": float(r["speed_m_s"]),
                         "paper_angular_integral": float(r["angular_integral"]),
                         "paper_form_factor": float(r["form_factor"])})
        except (KeyError, ValueError) as exc:
            raise DEMInputError(f"constitutive/paper_tables.csv: row {k + 2}: {exc}") from None
    return rows


def row_pattern(row):
    """Damage pattern of a table row: isotropic, case 1 (Eq. 9) or case 2 (Eq. 10)."""
    if row["table"] == 1:
        if row["phi_deg"] is None:
            return damage.isotropic(row["beta0"])
        return damage.case1(row["beta0"], row["beta1"], row["phi_deg"])
    return damage.case2(row["beta0"], row["beta1"], row["phi_deg"])


# --- parallel runs: the sample travels to each worker once (inherited by fork on the local
# executor, pickled once per worker by the initializer on MPI) -------------------------------------
_JOB = {}
ROW_KEYS = ("speed", "residual", "dt", "steps", "t0", "affine_c_p", "affine_c_s", "rho_bulk",
            "beta_changed", "n_driven")


def _init_job(job):
    _JOB.update(job)


def _run_row(k):
    smp, material, ws, rows = _JOB["smp"], _JOB["material"], _JOB["ws"], _JOB["rows"]
    row = rows[k]
    state = None if _JOB["state_prefix"] is None else f"{_JOB['state_prefix']}{k + 1}.npz"
    try:
        r = wave_run(smp, material, row_pattern(row), row["wave"], ws, state_path=state)
    except (UnstableRunError, ValueError) as exc:
        # a failed row is kept (NaN) and reported; the other rows still run and are written
        nan = float("nan")
        return k, {**{q: nan for q in ROW_KEYS}, "beta_changed": 0, "n_driven": 0, "steps": 0,
                   "speed_at_fraction": {fr: nan for fr in (0.2, 0.35, 0.65)}, "relaxed_ratio": nan,
                   "error": f"row {k + 1} ({row['wave']}, beta0={row['beta0']}, beta1={row['beta1']}, "
                            f"phi={row['phi_deg']}): {exc}"}
    # the same signals picked at other fractions: the picking's share of the spread
    alt = {}
    for fr in (0.2, 0.35, 0.65):
        try:
            alt[fr] = measure_wave_speed(r["t"], r["signals"], r["positions"][np.isfinite(r["positions"])],
                                         fraction=fr, interior=ws.interior)["speed"]
        except ValueError:
            alt[fr] = float("nan")
    return k, {**{q: r[q] for q in ROW_KEYS}, "speed_at_fraction": alt, "error": None,
               "relaxed_ratio": relaxed_ratio(smp, material, row_pattern(row), row["wave"], ws)}


def relaxed_ratio(smp, material, pattern, wave, ws):
    """statics.relaxed_modulus_ratio for the row's damage: bottom and top layers held, the
    energy window the picking's interior slabs."""
    from .sample import sample_window
    from .statics import relaxed_modulus_ratio
    dem = smp.to_dem(material)
    dem.set_beta(pattern(dem.bond_angles()))
    r0 = float(np.mean(smp.rad))
    y = smp.pos[1]
    _, _, surface = sample_window(smp)
    lo = ws.drive_layer * r0
    held = (y < lo) | (y > surface - 2.0 * r0)
    win = (y > lo + ws.interior[0] * (surface - lo)) & (y < lo + ws.interior[1] * (surface - lo))
    return relaxed_modulus_ratio(dem, wave, held, win)


def run_tables(smp, material, ws: WaveSettings = WaveSettings(), workers=2, progress=None, rows=None,
               state_prefix=None, executor="local"):
    """Run every row (default all 42) on `smp` with `workers` processes of `executor`
    (continuum.sweep.executor: "local" forks processes of this machine, which inherit the sample;
    "mpi" runs them on mpi4py.futures workers, each sent the sample once); returns the list of
    result dicts.  Row k (from 1) that goes unstable writes its state to
    f"{state_prefix}{k}.npz" (default: a file in the temp directory) and comes back as NaN."""
    from continuum import sweep
    if int(workers) < 1:
        raise DEMInputError(f"run_tables: workers must be >= 1, got {workers!r}")
    rows = paper_rows() if rows is None else rows
    job = dict(smp=smp, material=material, ws=ws, rows=rows, state_prefix=state_prefix)
    _JOB.update(job)
    out = [None] * len(rows)
    if workers > 1 or executor != "local":
        if executor == "local":
            # warm the compiled kernels in the parent so that the forked workers inherit them
            _run_row(0)
        with sweep.executor(executor, workers, start="fork", initializer=_init_job, initargs=(job,)) as ex:
            for f in as_completed([ex.submit(_run_row, k) for k in range(len(rows))]):
                k, res = f.result()
                out[k] = res
                if progress:
                    progress(1)
    else:
        for k in range(len(rows)):
            out[k] = _run_row(k)[1]
            if progress:
                progress(1)
    theta = _bond_angles(smp)
    results = []
    for row, res in zip(rows, out):
        pat = row_pattern(row)
        ai = theory.angular_integral(pat, row["wave"], material.alpha)
        results.append({**row, **res, "angular_integral": ai,
                        "mean_beta_over_alpha": theory.mean_beta_over_alpha(pat, theta, material.alpha),
                        "form_factor": float(theory.form_factor(res["speed"], ai))})
    return results


def _bond_angles(smp):
    from .sample import bond_geometry
    return bond_geometry(smp)[0]


def form_factor_summary(results, key="form_factor"):
    """The paper's Form Factor Summary: mean, population std and percent for p, s and all."""
    out = {}
    for name, sel in (("p", "p"), ("s", "s"), ("all", None)):
        v = np.array([r[key] for r in results if sel is None or r["wave"] == sel], dtype=float)
        out[name] = {"mean": float(v.mean()), "std": float(v.std()), "percent": float(100 * v.std() / v.mean()),
                     "n": int(v.size)}
    return out


def write_tables_csv(results, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in results:
            w.writerow([r["table"], r["wave"], f"{r['beta0']:.2f}", f"{r['beta1']:.2f}",
                        "" if r["phi_deg"] is None else f"{r['phi_deg']:.1f}",
                        f"{r['mean_beta_over_alpha']:.4f}", f"{r['speed']:.1f}", f"{r['angular_integral']:.4f}",
                        f"{r['form_factor']:.2f}", f"{r['paper_speed_m_s']:.1f}", f"{r['paper_form_factor']:.2f}"])


# --- theory comparison -----------------------------------------------------------------------

def fabric_weights(theta, n_bins=18):
    """Fraction of bonds in each of n_bins equal bins of (-pi/2, pi/2] (theory's bin order)."""
    counts, _ = np.histogram(theta, bins=damage.bin_edges(n_bins))
    return counts / counts.sum()


def theory_variants(smp, material, n_bins=18):
    """The BondFabric variants compared with the DEM (name -> BondFabric)."""
    from .sample import bond_geometry
    theta, d, delta = bond_geometry(smp)
    info = smp.info
    common = dict(alpha=material.alpha, delta=float(np.mean(np.maximum(delta, material.delta_min))),
                  R=float(np.mean(smp.rad)), E_b=material.E_b, nu_b=material.nu_b,
                  bond_density=float(info["bond_density"]))
    w = tuple(fabric_weights(theta, n_bins))
    out = {}
    for stiff in ("linear", "exact"):
        for shear in (False, True):
            for wname, wv in (("iso", None), ("fabric", w)):
                out[f"eq8_{stiff}_{'shear' if shear else 'central'}_{wname}"] = theory.BondFabric(
                    weights=wv, stiffness=stiff, shear=shear, **common)
    return out


def theory_comparison(smp, material, results, n_bins=18):
    """Measured speed over each theory's predicted speed, row by row; the spread of that
    ratio (std %) is the form-factor spread left once the theory includes that effect."""
    variants = theory_variants(smp, material, n_bins)
    rho = results[0]["rho_bulk"]
    ratios = {name: [] for name in variants}
    ratios["affine_bonds"] = []
    ratios["relaxed_bonds"] = []
    for r in results:
        pat = row_pattern(r)
        _, beta_bins = pat.bins(n_bins)
        for name, fab in variants.items():
            cp, cs = theory.wave_speeds(theory.moduli_tensor(fab, beta_bins), rho, 90.0)
            ratios[name].append(r["speed"] / (cp if r["wave"] == "p" else cs))
        c_aff = r["affine_c_p"] if r["wave"] == "p" else r["affine_c_s"]
        ratios["affine_bonds"].append(r["speed"] / c_aff)
        ratios["relaxed_bonds"].append(r["speed"] / (c_aff * np.sqrt(r["relaxed_ratio"])))
    out = {}
    for name, v in ratios.items():
        v = np.array(v)
        wp = np.array([r["wave"] == "p" for r in results])
        out[name] = {"mean_ratio": float(v.mean()), "std_percent": float(100 * v.std() / v.mean()),
                     "p_std_percent": float(100 * v[wp].std() / v[wp].mean()),
                     "s_std_percent": float(100 * v[~wp].std() / v[~wp].mean()),
                     "ratios": [float(x) for x in v]}
    return out
