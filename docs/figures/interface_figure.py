#!/usr/bin/python3
"""Fig. 5 companion for docs/reproduction.md: the top of the settling suspension and of the deposit, H/L0 vs t/t0,
per K_ad of a sweep directory (mean over seeds, band +-1 std).

The §10 sediment height (C >= 0.3) is 0 for the adhesive deposits, whose concentration stays near 0.2. Once every
particle has landed, the 99th percentile of z above that height is the top of the deposit. The height figure of
`sedem plot` is therefore blank for them, and this one is not.

Usage: interface_figure.py SWEEP_DIR OUT.png
"""
import csv
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sweep, out = sys.argv[1], sys.argv[2]
fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
grid = np.linspace(0, 2.0, 401)
for point in sorted(glob.glob(os.path.join(sweep, "material.adhesion=*")), key=lambda p: float(p.split("=")[-1])):
    if not os.path.isdir(point):
        continue
    curves = []
    for member in sorted(glob.glob(os.path.join(point, "seed_*", "timeseries.csv"))):
        rows = [{re.sub(r"\[[^\[\]]*\]$", "", k): v for k, v in r.items()} for r in csv.DictReader(open(member))]
        t = np.array([float(r["time_over_t0"]) for r in rows])
        height = float(open(os.path.join(os.path.dirname(member), "scenario.resolved.toml")).read()
                       .split("[domain]")[1].split("height = ")[1].split()[0])
        z = np.array([max(float(r["suspension_interface"]), float(r["sediment_height"])) for r in rows]) / height
        curves.append(np.interp(grid, t, z))
    c = np.array(curves)
    label = f"K_ad = {point.split('=')[-1]} N/m (n = {len(curves)})"
    line, = ax.plot(grid, c.mean(axis=0), label=label)
    ax.fill_between(grid, c.mean(axis=0) - c.std(axis=0, ddof=1), c.mean(axis=0) + c.std(axis=0, ddof=1),
                    color=line.get_color(), alpha=0.25, linewidth=0)
ax.set_xlabel("dimensionless time t/t0")
ax.set_ylabel("top of the suspension, then of the deposit / L0")
ax.set_title("Settling front and deposit top (99th percentile of z)")
ax.set_xlim(0, 2.0)
ax.set_ylim(0, 1.02)
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.savefig(out, dpi=130)
print(out)
