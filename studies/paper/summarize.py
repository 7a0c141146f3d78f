#!/usr/bin/env python3
"""Table of the finished members of a sweep directory of studies/paper/ (issue 14), for docs/reproduction.md.

usage: summarize.py SWEEP_DIR [--landed T]   (stdlib only)

Per member (a directory with summary.json): K_ad, seed, the end state (mean coordination, the deposit's solid
fraction C = N V_p / (W^2 top) with top = the 99th percentile of z + r of particles_final.csv, porosity 1 - C, the
largest overlap / r, the kinetic energy), the change of the paper's layer height (timeseries column
paper_layer_height) from t = T (default 0.3 s, after the last landing in the softened sweep) to the end, and the
cost (steps, mean dt, wall seconds). Members still running are listed with the time they reached.
"""
import csv
import glob
import json
import math
import os
import re
import sys


def bare_rows(reader):
    """The rows of a csv.DictReader keyed by column name without its unit (time[s] -> time; bare names unchanged)."""
    names = [re.sub(r"\[[^\[\]]*\]$", "", n.strip()) for n in reader.fieldnames or []]
    for row in reader:
        yield dict(zip(names, row.values()))


def percentile(values, q):
    v = sorted(values)
    k = (len(v) - 1) * q
    f, c = math.floor(k), math.ceil(k)
    return v[f] if f == c else v[f] + (v[c] - v[f]) * (k - f)


def snapshot_heights(member, t):
    """Mean particle height z [m] in the snapshot nearest to time t and in the last snapshot (snapshots.pvd; VTK
    PolyData with raw appended arrays, UInt64 block headers)."""
    import re
    import struct
    with open(os.path.join(member, "snapshots.pvd"), encoding="utf-8") as f:
        sets = re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', f.read())
    def mean_z(name):
        with open(os.path.join(member, name), "rb") as f:
            data = f.read()
        head = data[:data.index(b"<AppendedData")].decode("ascii", "replace")
        n = int(re.search(r'NumberOfPoints="(\d+)"', head).group(1))
        offset = int(re.search(r'Name="Points"[^>]*offset="(\d+)"', head).group(1))
        base = data.index(b"_", data.index(b"<AppendedData")) + 1 + offset + 8  # past the block's length
        xyz = struct.unpack_from("<%dd" % (3 * n), data, base)
        return sum(xyz[2::3]) / n
    near = min(sets, key=lambda s: abs(float(s[0]) - t))
    return mean_z(near[1]), mean_z(sets[-1][1])


def column_at(path, name, t):
    """Value of timeseries column `name` at the last row with time <= t, and at the last row."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(bare_rows(csv.DictReader(row for row in f if not row.startswith("#"))))
    at = [r for r in rows if float(r["time"]) <= t]
    return (float(at[-1][name]) if at else float("nan")), float(rows[-1][name]), float(rows[-1]["time"])


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    root = sys.argv[1]
    landed = float(sys.argv[sys.argv.index("--landed") + 1]) if "--landed" in sys.argv else 0.3
    print("| K_ad [N/m] | seed | t reached [s] | coordination | deposit C | porosity 1 − C | max overlap / r | "
          "kinetic energy [J] | mean height change after t = %g s | steps | mean Δt [s] | wall [s] |" % landed)
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for member in sorted(glob.glob(os.path.join(root, "*", "seed_*"))):
        if not os.path.isdir(member):
            continue
        point = os.path.basename(os.path.dirname(member)).split("=")[-1]
        seed = os.path.basename(member).split("_")[-1]
        summary = os.path.join(member, "summary.json")
        if not os.path.exists(summary):
            part = os.path.join(member, "timeseries.csv.part")
            reached = column_at(part, "time", 1e300)[2] if os.path.exists(part) else 0.0
            print(f"| {point} | {seed} | {reached:.3f} (running) | | | | | | | | | |")
            continue
        with open(summary, encoding="utf-8") as f:
            s = json.load(f)
        fin = s["final"]
        with open(os.path.join(member, "scenario.resolved.toml"), encoding="utf-8") as f:
            width = next(float(line.split("=")[1].split("#")[0]) for line in f if line.strip().startswith("width"))
        with open(os.path.join(member, "particles_final.csv"), newline="", encoding="utf-8") as f:
            parts = [(float(r["z"]), float(r["radius"])) for r in bare_rows(csv.DictReader(f))]
        top = percentile([z + r for z, r in parts], 0.99)
        solid = sum(4.0 / 3.0 * math.pi * r ** 3 for _, r in parts)
        c = solid / (width * width * top)
        before, after = snapshot_heights(member, landed)
        change = (after - before) / before if before > 0 else float("nan")
        print(f"| {point} | {seed} | {fin['time']:.3f} | {fin['mean_coordination']:.3f} | {c:.3f} | {1 - c:.3f} | "
              f"{fin['max_overlap_ratio']:.2e} | {fin['kinetic_energy']:.2e} | {100 * change:+.3f} % | "
              f"{s['steps']:.3g} | {s['mean_dt']:.3g} | {s['wall_seconds']:.0f} |")


if __name__ == "__main__":
    main()
