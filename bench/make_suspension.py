#!/usr/bin/env python3
"""Random non-overlapping monodisperse spheres as a sedem insertion CSV (x,y,z,radius).

The same algorithm, constants and seed as the team's anchor generator make_config.py (bench/README.md), which wrote
the LAMMPS/LIGGGHTS data files of the first anchor measurements: d = 1e-4 m, base side 1e-3 * sqrt(N/2000) m, fill
height 10 mm, clearance 1e-3 d, volume fraction ~0.105, so for one seed the positions are identical to theirs
(`--check DATAFILE` compares against a make_config.py output). run_bench.py now hands this very CSV to LIGGGHTS and
LAMMPS too (anchors/csv_to_data.py). Pure Python (stdlib), ~3 s for N = 2e5.

usage: make_suspension.py N OUT.csv [--seed 12345] [--check make_config_output.data]
"""
import argparse
import math
import os
import random
import sys


def width_for(n):
    """Base side L of the anchors' box [m]."""
    return 1.0e-3 * math.sqrt(n / 2000.0)


def place(n, seed=12345):
    d = 1.0e-4
    r = 0.5 * d
    L = width_for(n)
    H = 1.0e-2
    eps = 1.0e-3 * d
    lo, hi_xy, hi_z = r + eps, L - r - eps, H - r - eps
    cell = d * 1.0001
    ncx = max(1, int(L / cell))
    ncz = max(1, int(H / cell))
    csx = L / ncx
    csz = H / ncz
    grid = {}
    pos = []
    rng = random.Random(seed)
    dmin2 = (d + eps) ** 2
    tries = 0
    while len(pos) < n:
        tries += 1
        if tries > 200 * n:
            sys.exit("could not place particles")
        x = rng.uniform(lo, hi_xy)
        y = rng.uniform(lo, hi_xy)
        z = rng.uniform(lo, hi_z)
        ix = min(int(x / csx), ncx - 1)
        iy = min(int(y / csx), ncx - 1)
        iz = min(int(z / csz), ncz - 1)
        ok = True
        for jx in (ix - 1, ix, ix + 1):
            for jy in (iy - 1, iy, iy + 1):
                for jz in (iz - 1, iz, iz + 1):
                    for k in grid.get((jx, jy, jz), ()):
                        px, py, pz = pos[k]
                        if (px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2 < dmin2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            grid.setdefault((ix, iy, iz), []).append(len(pos))
            pos.append((x, y, z))
    return pos, r


def write_csv(pos, r, out):
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("x,y,z,radius\n")
        for x, y, z in pos:
            f.write("%r,%r,%r,%r\n" % (x, y, z, r))
    os.replace(tmp, out)


def check(pos, data_file):
    """Count match and largest coordinate difference against a make_config.py data file (written with %.10e)."""
    with open(data_file, encoding="utf-8") as f:
        lines = f.read().split("Atoms")[1].strip().splitlines()
    worst = 0.0
    for (x, y, z), line in zip(pos, lines):
        cols = line.split()
        worst = max(worst, abs(float(cols[4]) - x), abs(float(cols[5]) - y), abs(float(cols[6]) - z))
    return len(lines) == len(pos), worst


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", type=int)
    parser.add_argument("out")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--check", metavar="DATAFILE")
    args = parser.parse_args()
    pos, r = place(args.n, args.seed)
    write_csv(pos, r, args.out)
    print("wrote %s: N=%d L=%.4e m" % (args.out, args.n, width_for(args.n)))
    if args.check:
        same_count, worst = check(pos, args.check)
        print("check against %s: same count %s, max |dx| %.3g m" % (args.check, same_count, worst))
        return 0 if same_count and worst < 1e-12 else 1  # the data file rounds to 11 digits
    return 0


if __name__ == "__main__":
    sys.exit(main())
