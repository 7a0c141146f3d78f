#!/usr/bin/env python3
"""sedem's insertion CSV (header x,y,z,radius[,species], SI) -> a LAMMPS/LIGGGHTS `read_data` file, so that the
anchors start from exactly the particles sedem reads.

The data file is the one the team's anchors used (their make_config.py): "Atoms" lines of atom_style sphere
(LAMMPS) / granular (LIGGGHTS), `id type diameter density x y z`, one atom type, density 2500 kg/m^3, the box
0..L in x and y (L = the scenario's domain width) and 0..1.05e-2 m in z. No velocities: both codes start at rest.
Stdlib only.

usage: csv_to_data.py IN.csv OUT.data --width L [--height 1.05e-2] [--density 2500] [--limit N]
"""
import argparse
import csv
import os
import sys


def convert(csv_path, data_path, width, height=1.05e-2, density=2500.0, limit=None):
    """Writes data_path (under a temporary name, then renamed); returns the number of atoms."""
    with open(csv_path, encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    if limit is not None:
        rows = rows[:limit]
    atoms = []
    for k, r in enumerate(rows, 1):
        x, y, z, radius = (float(r[c]) for c in ("x", "y", "z", "radius"))
        # A centre outside the box would be lost by read_data (boundary f f f): refuse the file instead. (Spheres may
        # touch a wall: the settled bed presses on them by ~1e-12 m.)
        if not (0.0 < x < width and 0.0 < y < width and 0.0 < z < height):
            raise SystemExit(f"csv_to_data: {csv_path} row {k}: centre ({x}, {y}, {z}) is not inside the box "
                             f"0..{width} x 0..{width} x 0..{height}")
        # repr: the shortest text of each double that reads back bitwise, so the codes get exactly what sedem reads
        # (make_config.py wrote 11 digits).
        atoms.append(f"{k} 1 {2.0 * radius!r} {density!r} {x!r} {y!r} {z!r}\n")
    tmp = data_path + ".tmp"
    with open(tmp, "w", encoding="ascii") as f:
        f.write("sedem insertion file %s, N = %d\n\n" % (os.path.basename(csv_path), len(atoms)))
        f.write("%d atoms\n1 atom types\n\n" % len(atoms))
        f.write(f"0.0 {width!r} xlo xhi\n0.0 {width!r} ylo yhi\n0.0 {height!r} zlo zhi\n\n")
        f.write("Atoms\n\n")
        f.writelines(atoms)
    os.replace(tmp, data_path)
    return len(atoms)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("out")
    parser.add_argument("--width", type=float, required=True, help="domain width L [m]: the box is 0..L in x and y")
    parser.add_argument("--height", type=float, default=1.05e-2, help="box height [m] (default 1.05e-2)")
    parser.add_argument("--density", type=float, default=2500.0, help="particle density [kg/m^3] (default 2500)")
    parser.add_argument("--limit", type=int, help="only the first LIMIT particles")
    args = parser.parse_args()
    n = convert(args.csv, args.out, args.width, args.height, args.density, args.limit)
    print("wrote %s: N=%d L=%.4e m" % (args.out, n, args.width))
    return 0


if __name__ == "__main__":
    sys.exit(main())
