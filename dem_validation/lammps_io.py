"""LAMMPS data file export of a sample (atom_style bpm/sphere, with a Bonds section), so that
LAMMPS users (and the peer benchmark, bench/bench_dem.py) run the identical assembly.

Columns of the Atoms section for bpm/sphere: `id mol type diameter density x y z`.
The density column is a LAMMPS mass/volume; we write rho_grain (the peer script resets it).
"""
import numpy as np

from .errors import DEMInputError


def write_lammps_data(smp, path, rho=2650.0, scale=1.0):
    """Write `smp` as a LAMMPS data file; `scale` multiplies lengths (e.g. 1/(2 r_mean) for
    lj units with unit mean diameter).  x is periodic over [0, width); bonds cross it."""
    x = np.mod(smp.pos[0], smp.width) * scale
    y = smp.pos[1] * scale
    dia = 2.0 * smp.rad * scale
    W = smp.width * scale
    ylo, yhi = float((y - dia).min()), float((y + dia).max())
    zh = float(dia.max())
    with open(path, "w") as f:
        f.write(f"LAMMPS data file: bonded-disk sample, {smp.n} disks, {smp.n_bonds} bonds (dem_validation)\n\n")
        f.write(f"{smp.n} atoms\n1 atom types\n{smp.n_bonds} bonds\n1 bond types\n\n")
        f.write(f"0 {W:.12g} xlo xhi\n{ylo:.12g} {yhi:.12g} ylo yhi\n{-zh:.12g} {zh:.12g} zlo zhi\n\n")
        f.write("Atoms # bpm/sphere\n\n")
        for k in range(smp.n):
            f.write(f"{k + 1} 1 1 {dia[k]:.12g} {rho:.12g} {x[k]:.12g} {y[k]:.12g} 0\n")
        f.write("\nBonds\n\n")
        for b in range(smp.n_bonds):
            f.write(f"{b + 1} 1 {smp.bonds[0, b] + 1} {smp.bonds[1, b] + 1}\n")


def read_lammps_counts(path):
    """(atoms, bonds) counted in the Atoms and Bonds sections of a data file (header checked)."""
    header, sections, current = {}, {"Atoms": 0, "Bonds": 0}, None
    with open(path) as f:
        next(f)
        for line in f:
            s = line.split("#")[0].strip()
            if not s:
                continue
            words = s.split()
            if words[0] in sections:
                current = words[0]
            elif current is None and len(words) == 2 and words[1] in ("atoms", "bonds"):
                header[words[1]] = int(words[0])
            elif current is not None and words[0].isdigit():
                sections[current] += 1
            elif current is not None and words[0][0].isalpha():
                current = None
    if header.get("atoms") != sections["Atoms"] or header.get("bonds", 0) != sections["Bonds"]:
        raise DEMInputError(f"{path}: header says {header}, sections hold {sections}")
    return sections["Atoms"], sections["Bonds"]
