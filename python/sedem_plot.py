#!/usr/bin/python3
"""Figures of one sedem run: reads RUN_DIR/particles_final.csv and RUN_DIR/timeseries.csv, writes RUN_DIR/figures/.

Usage: sedem_plot.py RUN_DIR [--formats png,svg]. Columns are selected by header name. Exit status 2 on bad input.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

PARTICLE_COLUMNS = ("radius", "x", "y", "z")
TIMESERIES_COLUMNS = ("time", "kinetic_energy", "mean_coordination")
KNOWN_FORMATS = ("png", "svg", "pdf")
MM_PER_M = 1e3


class InputProblem(Exception):
    """A missing or malformed input; reported on stderr with exit status 2."""


def read_table(path, required):
    """Reads the required columns of a CSV with a header line into {column name: float array}; others may be text."""
    if not os.path.isfile(path):
        raise InputProblem(f"{path}: file not found")
    with open(path, newline="") as f:
        header = [name.strip() for name in f.readline().strip().split(",")]
        missing = [name for name in required if name not in header]
        if missing:
            raise InputProblem(f"{path}:1: missing column(s) {', '.join(missing)}: header is {','.join(header)}")
        columns = [header.index(name) for name in required]
        try:
            rows = np.loadtxt(f, delimiter=",", ndmin=2, usecols=columns)
        except (ValueError, IndexError) as e:
            raise InputProblem(f"{path}: {e}") from None
    if rows.shape[0] == 0:
        raise InputProblem(f"{path}: no data rows after the header")
    return {name: rows[:, i] for i, name in enumerate(required)}


def save_figure(fig, out_dir, stem, formats):
    """Saves fig as out_dir/stem.<format> for each format, via a temporary name and os.replace; returns the paths."""
    written = []
    for fmt in formats:
        final = os.path.join(out_dir, f"{stem}.{fmt}")
        tmp = os.path.join(out_dir, f".{stem}.{fmt}.tmp")
        try:
            fig.savefig(tmp, format=fmt, dpi=150, bbox_inches="tight")
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        written.append(final)
    plt.close(fig)
    return written


def plot_packing_side(particles):
    """Side view x–z with every particle drawn to scale, coloured by height."""
    order = np.argsort(-particles["y"], kind="stable")  # seen from -y: nearest particles drawn last, on top
    x, z, r = (particles[c][order] * MM_PER_M for c in ("x", "z", "radius"))
    x_span = (particles["x"] + particles["radius"]).max() - (particles["x"] - particles["radius"]).min()
    z_span = (particles["z"] + particles["radius"]).max() - (particles["z"] - particles["radius"]).min()
    aspect = min(3.0, max(0.3, z_span / x_span)) if x_span > 0 else 1.0
    fig, ax = plt.subplots(figsize=(6.2, 0.6 + 5 * aspect), layout="constrained")  # figure shaped like the packing
    circles = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, z]),
                                offset_transform=ax.transData, cmap="viridis", linewidths=0)
    circles.set_array(z)
    ax.add_collection(circles)
    x_lo, x_hi, z_lo, z_hi = (x - r).min(), (x + r).max(), (z - r).min(), (z + r).max()
    pad = 0.03 * max(x_hi - x_lo, z_hi - z_lo)
    ax.set_xlim(x_lo - pad, x_hi + pad)
    ax.set_ylim(z_lo - pad, z_hi + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"Packing, side view ({len(r)} particles)")
    fig.colorbar(circles, ax=ax, label="height z [mm]", shrink=0.9)
    return fig


def plot_energy_coordination(timeseries):
    """Kinetic energy (log scale) and mean coordination number against time, in two panels."""
    t = timeseries["time"]
    energy = timeseries["kinetic_energy"]
    fig, (ax_e, ax_c) = plt.subplots(2, 1, sharex=True, figsize=(6, 6))
    positive = energy > 0
    ax_e.plot(t[positive], energy[positive], color="tab:red")
    ax_e.set_yscale("log")
    ax_e.set_ylabel("kinetic energy [J]")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_c.plot(t, timeseries["mean_coordination"], color="tab:blue")
    ax_c.set_ylabel("mean coordination")
    ax_c.set_xlabel("time [s]")
    ax_c.grid(True, alpha=0.3)
    return fig


# (output stem, input file, required columns, figure function); add new figures here.
FIGURES = (
    ("packing_side", "particles_final.csv", PARTICLE_COLUMNS, plot_packing_side),
    ("energy_coordination", "timeseries.csv", TIMESERIES_COLUMNS, plot_energy_coordination),
)


def parse_formats(text):
    formats = [f.strip().lower() for f in text.split(",") if f.strip()]
    unknown = [f for f in formats if f not in KNOWN_FORMATS]
    if not formats or unknown:
        raise InputProblem(f"--formats {text}: expected a comma-separated list of {', '.join(KNOWN_FORMATS)}")
    return formats


def make_figures(run_dir, formats):
    """Reads each input once, draws every figure and returns the paths written."""
    if not os.path.isdir(run_dir):
        raise InputProblem(f"{run_dir}: run directory not found")
    required = {}
    for _, source, columns, _ in FIGURES:
        required.setdefault(source, set()).update(columns)
    tables = {source: read_table(os.path.join(run_dir, source), sorted(columns))
              for source, columns in required.items()}
    out_dir = os.path.join(run_dir, "figures")
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for stem, source, _, draw in FIGURES:
        written += save_figure(draw(tables[source]), out_dir, stem, formats)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description="Plot the figures of one sedem run.")
    parser.add_argument("run_dir", help="run directory holding particles_final.csv and timeseries.csv")
    parser.add_argument("--formats", default="png", help="comma-separated output formats (png, svg, pdf)")
    args = parser.parse_args(argv)
    try:
        for path in make_figures(args.run_dir, parse_formats(args.formats)):
            print(path)
    except InputProblem as e:
        print(f"sedem_plot: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
