#!/usr/bin/python3
"""Figures of a sedem run directory or sweep directory (the seed paper's Figs. 4-11), written to DIR/figures/.

Usage: sedem_plot.py DIR [--formats png,svg] [--no-member-figures] [--render [--color C] [--slab F]]

--render (a run directory) also draws the snapshots as shaded spheres in a slab, figures/render_final.png and
render_<k>.png, and the series as figures/movie.mp4 (python/sedem/render.py; ffmpeg), coloured by --color contacts,
pressure, stress or species.

The tables are read by the package beside this script (sedem/files.py: pandas), then handed to the figures as
{column: float array}.

Run directory figures (stem: what it shows <- what it reads):
  packing_side          final packing, side view x-z to scale            <- particles_final.csv
  energy_coordination   kinetic energy and mean coordination vs time     <- timeseries.csv
  chronogram_species    side views at up to 6 snapshot times, by species <- snapshots.pvd, snapshots/*.vtp
  chronogram_contacts   the same, coloured by contact number 0..8+       <- snapshots.pvd, snapshots/*.vtp
  height                H/L0, suspension interface/L0 vs t/t0 (Fig. 5)   <- timeseries.csv
  fractions             concentration per species vs height (Fig. 7)     <- the last profiles/profile_<t>.csv
  profiles              concentration and p_i vs height (Fig. 11)        <- profiles/profile_<t>.csv
  fluid                 fluid pressure p' and flux j_f vs height         <- profiles/profile_<t>.csv fluid columns
                        (fluid.coupling = "column")
  trajectories          z(t) and x(t) of the tracked particles (Fig. 8)  <- tracks.csv
  piston                piston, cake, P_part, contacts, dP (Fig. 10)     <- timeseries.csv piston columns
scenario.resolved.toml gives the domain size and the species names. Of an unfinished run, timeseries.csv.part and
tracks.csv.part are read.

A sweep directory is one with sweep.csv (the swept keys, seed, the member directory in a column dir or member, the
final values) and usually ensemble.csv (swept keys, n, <col>_mean, <col>_std, <col>_ci95). Its figures:
  height     H/L0 vs t/t0 per parameter point: mean over seeds on a common t/t0 grid, ±1 std band
  porosity   porosity_bulk and porosity_full vs the swept key, mean ± ci95, with the paper's fits for adhesion
and the run figures of its first member go to DIR/figures/member_<name>/ (unless --no-member-figures).

Each figure is drawn only when its inputs exist: an absent file or column (a run without piston, an older run) skips
the figure, or a part of it, with a note on stderr. Columns are selected by header name; values may be nan. A
malformed input (a value that is not a number, a ragged row, a broken .vtp) is an error naming the file: the other
figures are still drawn, and the exit status is 2, as it is when nothing at all could be drawn. The written files are
printed on stdout, one a line. Header cells carry their unit as name[unit] (time[s], z[m], contacts[1]); columns are
selected by the name without it, so files written before units (bare names) read the same.
"""
import argparse
import csv
import math
import os
import re
import sys
import tomllib
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.colors import BoundaryNorm  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
import pandas as pd  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the package sedem beside this script
from sedem import files  # noqa: E402  (the readers: pandas DataFrames, numpy arrays)
from sedem.files import split_unit  # noqa: E402

KNOWN_FORMATS = ("png", "svg", "pdf")
DEFAULT_FORMATS = "png,svg"
MM_PER_M = 1e3
# The columns of the run files that the figures may use (any others, text ones included, are ignored).
PARTICLE_COLUMNS = ("id", "species", "radius", "x", "y", "z", "contacts", "pressure")
TIMESERIES_COLUMNS = (
    "time", "dt", "steps", "kinetic_energy", "max_speed", "contacts", "wall_contacts", "mean_coordination",
    "floor_force", "max_overlap_ratio", "neighbor_builds", "sediment_height", "paper_layer_height",
    "suspension_interface", "porosity_bulk", "porosity_full", "clusters", "mean_cluster_size", "largest_cluster",
    "segregation_index", "time_over_t0", "height_over_L0", "piston_position", "piston_velocity", "piston_contacts",
    "piston_particle_pressure", "pressure_drop", "cake_height", "cake_porosity", "filtrate_volume",
    "stage", "piston_pressure", "total_resistance", "specific_cake_resistance", "particles", "fed_volume",
    "column_pressure_drop", "cake_pressure_drop", "filter_pressure_drop", "fluid_force_z")
TRACK_COLUMNS = ("time", "id", "x", "y", "z", "vx", "vy", "vz")
PROFILE_NAME = re.compile(r"^profile_(.+)\.csv$")
MEMBER_COLUMNS = ("dir", "member", "directory")  # the column of sweep.csv naming each member's run directory
CHRONOGRAM_PANELS = 6
MAX_CONTACTS_SHOWN = 8  # the contact colour scale ends at "8+"
RASTERIZE_ABOVE = 5000  # particles in one figure above which vector outputs (svg, pdf) get them as an image
# PHYSICS.md §13 E5: the seed paper's porosity fits, K in N/mm (= K_ad [N/m] / 1000).
PHI0 = 0.40
PAPER_POWER = (0.21, 0.53)       # phi - phi0 = 0.21 K^0.53
PAPER_RECIPROCAL = (0.77, 3.35)  # 1/(phi - phi0) = 0.77/K - 3.35 (and the sign-corrected + 3.35)


class InputProblem(Exception):
    """A missing or malformed input; reported on stderr with exit status 2."""


class Unavailable(Exception):
    """An optional input is absent; the figure, or a part of it, is skipped with a note on stderr."""


# ---------------------------------------------------------------------------------------------------------------
# Readers

def read_csv(path, wanted=None, required=(), growing=False):
    """Reads a CSV with a header line (sedem.files.read_csv: pandas, numbers read back exactly) into {column name:
    float array}: the columns in wanted (all if None) that the header has; other columns may hold text. Lines
    starting with '#' are skipped. growing: the file is still being written (a .part stream), so an unfinished last
    line is dropped. Unavailable if the file is absent or has no data rows; InputProblem if a required column is
    absent, a value is not a number or a row is ragged."""
    if not os.path.isfile(path):
        raise Unavailable(f"{path}: file not found")
    try:
        frame, _ = files.read_csv(path, growing=growing)
    except UnicodeDecodeError as e:
        raise InputProblem(f"{path}: not a text CSV file (byte {e.start} is not UTF-8)") from None
    except OSError as e:
        raise InputProblem(f"{path}: cannot read it: {e.strerror or e}") from None
    except pd.errors.EmptyDataError:
        raise Unavailable(f"{path}: empty file") from None
    except (pd.errors.ParserError, ValueError) as e:
        text = str(e)
        raise InputProblem(text if text.startswith(str(path)) else f"{path}: {text}") from None
    header = [str(name) for name in frame.columns]
    missing = [name for name in required if name not in header]
    if missing:
        with open(path, newline="") as f:
            line = files.header_line(f.read())
        raise InputProblem(f"{path}:{line}: missing column(s) {', '.join(missing)}: header is {','.join(header)}")
    names = [name for name in header if not name.startswith("Unnamed: ") and (wanted is None or name in wanted)]
    if frame.empty:
        raise Unavailable(f"{path}: no data rows after the header")
    table = {}
    for name in names:
        try:
            table[name] = pd.to_numeric(frame[name], errors="raise").to_numpy(dtype=float)
        except (TypeError, ValueError) as e:
            raise InputProblem(f"{path}: column {name}: {e}") from None
    return table


def read_text_csv(path):
    """Reads a small CSV (sweep.csv, ensemble.csv) into (header, [ {column: text} ]); Unavailable if absent."""
    if not os.path.isfile(path):
        raise Unavailable(f"{path}: file not found")
    try:
        with open(path, newline="") as f:
            lines = [(i, row) for i, row in enumerate(csv.reader(f), start=1) if row and any(c.strip() for c in row)]
    except UnicodeDecodeError as e:
        raise InputProblem(f"{path}: not a text CSV file (byte {e.start} is not UTF-8)") from None
    except csv.Error as e:
        raise InputProblem(f"{path}: not a CSV file ({e})") from None
    except OSError as e:
        raise InputProblem(f"{path}: cannot read it: {e.strerror or e}") from None
    if not lines:
        raise InputProblem(f"{path}: empty file")
    header = [split_unit(name)[0] for name in lines[0][1]]
    rows = []
    for line_number, row in lines[1:]:
        if len(row) != len(header):
            raise InputProblem(f"{path}:{line_number}: {len(row)} fields, the header has {len(header)}")
        rows.append({name: value.strip() for name, value in zip(header, row)})
    if not rows:
        raise Unavailable(f"{path}: no data rows after the header")
    return header, rows


def need(table, path, *columns):
    """Unavailable unless the table has every column with at least one finite value."""
    missing = [c for c in columns if c not in table]
    if missing:
        raise Unavailable(f"{path} has no column {', '.join(missing)}")
    empty = [c for c in columns if not np.isfinite(table[c]).any()]
    if empty:
        raise Unavailable(f"{path}: column {', '.join(empty)} holds no finite value")


def has(table, column):
    return column in table and bool(np.isfinite(table[column]).any())


def read_vtp(path):
    """Reads a VTK XML PolyData file (sedem.files.read_vtp): returns (points n x 3, {point data name: array});
    InputProblem naming the file when it is unreadable, truncated or malformed."""
    try:
        vtp = files.read_vtp(path)
    except OSError as e:
        raise InputProblem(f"{path}: {e.strerror or e}") from None
    except ET.ParseError as e:
        raise InputProblem(f"{path}: not a VTK XML file: {e}") from None
    except (TypeError, ValueError, KeyError, AttributeError) as e:
        text = str(e)
        raise InputProblem(text if text.startswith(str(path)) else f"{path}: {text}") from None
    xyz = vtp["points"]
    for name, values in vtp["point_data"].items():
        if len(values) != len(xyz):
            raise InputProblem(f"{path}: array {name} has {len(values)} values for {len(xyz)} points")
    return xyz, vtp["point_data"]


def read_pvd(path):
    """[(time, absolute .vtp path)] of a .pvd collection (sedem.files.read_pvd), by time; of several files at one
    time, the last."""
    if not os.path.isfile(path):
        raise Unavailable(f"{path}: file not found")
    try:
        entries = files.read_pvd(path)
    except (ET.ParseError, TypeError, ValueError) as e:
        raise InputProblem(f"{path}: not a valid .pvd collection: {e}") from None
    if not entries:
        raise Unavailable(f"{path}: lists no snapshot")
    return entries


class RunInputs:
    """Lazy, cached access to the files of one run directory; note(text) reports a fallback."""

    def __init__(self, path, note=lambda text: None):
        self.path = path
        self.note = note
        self._cache = {}

    def file(self, *parts):
        return os.path.join(self.path, *parts)

    def _cached(self, key, load):
        if key not in self._cache:
            try:
                self._cache[key] = (load(), None)
            except (InputProblem, Unavailable) as e:
                self._cache[key] = (None, e)
        value, error = self._cache[key]
        if error is not None:
            raise error
        return value

    def stream(self, name, columns):
        """A CSV stream of the run (timeseries.csv, tracks.csv), or of an unfinished run its name.part."""
        path = self.file(name)
        if not os.path.isfile(path) and os.path.isfile(path + ".part"):
            self.note(f"{path} not found (unfinished run?): reading {name}.part")
            return read_csv(path + ".part", columns, growing=True)
        return read_csv(path, columns)

    def timeseries(self):
        return self._cached("timeseries", lambda: self.stream("timeseries.csv", TIMESERIES_COLUMNS))

    def particles(self):
        return self._cached("particles", lambda: read_csv(self.file("particles_final.csv"), PARTICLE_COLUMNS))

    def tracks(self):
        return self._cached("tracks", lambda: self.stream("tracks.csv", TRACK_COLUMNS))

    def snapshots(self):
        return self._cached("pvd", lambda: read_pvd(self.file("snapshots.pvd")))

    def vtp(self, path):
        if not os.path.isfile(path):
            raise InputProblem(f"{path}: listed in {self.file('snapshots.pvd')} but not found")
        return self._cached(("vtp", path), lambda: read_vtp(path))

    def profiles(self):
        """[(time, path, table)] of profiles/profile_<time>.csv, by time."""
        return self._cached("profiles", self._load_profiles)

    def _load_profiles(self):
        folder = self.file("profiles")
        if not os.path.isdir(folder):
            raise Unavailable(f"{folder}: directory not found")
        found = []
        for name in sorted(os.listdir(folder)):
            match = PROFILE_NAME.match(name)
            if not match:
                continue
            path = os.path.join(folder, name)
            try:
                table = read_csv(path, None, required=("z", "concentration"))
            except Unavailable as e:  # a profile without rows is broken, not optional
                raise InputProblem(str(e)) from None
            if has(table, "time"):
                time = float(table["time"][np.isfinite(table["time"])][0])
            else:
                try:
                    time = float(match.group(1))
                except ValueError:
                    raise InputProblem(f"{path}: cannot read the time from the file name "
                                       "(expected profile_<time>.csv)") from None
            found.append((time, path, table))
        if not found:
            raise Unavailable(f"{folder}: no profile_<time>.csv file")
        return sorted(found, key=lambda entry: entry[0])

    def scenario(self):
        """scenario.resolved.toml as a dict ({} if absent)."""
        def load():
            path = self.file("scenario.resolved.toml")
            if not os.path.isfile(path):
                return {}
            try:
                with open(path, "rb") as f:
                    return tomllib.load(f)
            except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
                raise InputProblem(f"{path}: {e}") from None
        return self._cached("scenario", load)

    def domain(self, key):
        """[domain] width or height [m] of the scenario, or None."""
        value = self.scenario().get("domain", {}).get(key)
        return float(value) if isinstance(value, (int, float)) and value > 0 else None

    def initial_height(self):
        """L0 [m]: [domain] height, else sediment_height / height_over_L0 from the time series, else None."""
        if self.domain("height"):
            return self.domain("height")
        try:
            ts = self.timeseries()
        except Unavailable:
            return None
        if "sediment_height" in ts and "height_over_L0" in ts:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = ts["sediment_height"] / ts["height_over_L0"]
            ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
            if ratio.size:
                return float(np.median(ratio))
        return None

    def stokes_time(self):
        """t0 [s] from the time series (time / time_over_t0), or None."""
        try:
            ts = self.timeseries()
        except Unavailable:
            return None
        if "time_over_t0" not in ts:
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = ts["time"] / ts["time_over_t0"]
        ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
        return float(np.median(ratio)) if ratio.size else None

    def species_names(self):
        species = self.scenario().get("species", [])
        return [s.get("name", f"species {i}") if isinstance(s, dict) else f"species {i}"
                for i, s in enumerate(species if isinstance(species, list) else [])]

    def species_label(self, name):
        """The species name with its radius where the scenario gives one radius."""
        for s in self.scenario().get("species", []) or []:
            if isinstance(s, dict) and s.get("name") == name:
                radius = s.get("radius", (s.get("distribution") or {}).get("radius"))
                if isinstance(radius, (int, float)):
                    return f"{name} (r = {radius * 1e6:g} µm)"
        return name


# ---------------------------------------------------------------------------------------------------------------
# Run figures. Each takes (RunInputs, note) and returns a figure; note(text) reports a part left out.


def plot_packing_side(run, note):
    """Side view x–z of the final packing with every particle drawn to scale, coloured by height."""
    particles = run.particles()
    need(particles, run.file("particles_final.csv"), "radius", "x", "y", "z")
    order = np.argsort(-particles["y"], kind="stable")  # seen from -y: nearest particles drawn last, on top
    x, z, r = (particles[c][order] * MM_PER_M for c in ("x", "z", "radius"))
    x_span = (x + r).max() - (x - r).min()
    z_span = (z + r).max() - (z - r).min()
    aspect = min(3.0, max(0.3, z_span / x_span)) if x_span > 0 else 1.0
    fig, ax = plt.subplots(figsize=(6.2, 0.6 + 5 * aspect), layout="constrained")  # figure shaped like the packing
    circles = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, z]),
                                offset_transform=ax.transData, cmap="viridis", linewidths=0)
    circles.set_array(z)
    circles.set_rasterized(len(r) > RASTERIZE_ABOVE)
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


def plot_energy_coordination(run, note):
    """Kinetic energy (log scale) and mean coordination number against time, in two panels."""
    ts = run.timeseries()
    need(ts, run.file("timeseries.csv"), "time", "kinetic_energy", "mean_coordination")
    t = ts["time"]
    energy = ts["kinetic_energy"]
    fig, (ax_e, ax_c) = plt.subplots(2, 1, sharex=True, figsize=(6, 6), layout="constrained")
    positive = energy > 0
    ax_e.plot(t[positive], energy[positive], color="tab:red")
    if positive.any():
        ax_e.set_yscale("log")
    ax_e.set_ylabel("kinetic energy [J]")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_c.plot(t, ts["mean_coordination"], color="tab:blue")
    ax_c.set_ylabel("mean coordination")
    ax_c.set_xlabel("time [s]")
    ax_c.grid(True, alpha=0.3)
    return fig


def chronogram_frames(run):
    """Up to CHRONOGRAM_PANELS snapshots, evenly spaced in the series and with the first and the last:
    [(time, points, point data, path)]."""
    series = run.snapshots()
    chosen = np.unique(np.round(np.linspace(0, len(series) - 1, min(len(series), CHRONOGRAM_PANELS))).astype(int))
    return [(series[i][0], *run.vtp(series[i][1]), series[i][1]) for i in chosen]


def piston_height_at(run, times):
    """Piston position [m] at the given times, interpolated in the time series, or None without a piston."""
    try:
        ts = run.timeseries()
    except Unavailable:
        return None
    if not has(ts, "piston_position"):
        return None
    ok = np.isfinite(ts["time"]) & np.isfinite(ts["piston_position"])
    return np.interp(times, ts["time"][ok], ts["piston_position"][ok])


def draw_chronogram(run, note, colour_by):
    """Side views x–z of the particles at up to six snapshot times, side by side and to scale."""
    frames = chronogram_frames(run)
    if colour_by == "contacts":
        for _, _, data, path in frames:
            if "contacts" not in data:
                raise Unavailable(f"{path} has no point data array contacts")
    for _, _, data, path in frames:
        if "radius" not in data:
            raise InputProblem(f"{path}: no point data array radius")
        if colour_by == "species" and "species" not in data:
            raise Unavailable(f"{path} has no point data array species")
    width, height = run.domain("width"), run.domain("height")
    x_lo = min(((p[:, 0] - d["radius"]).min() for _, p, d, _ in frames if len(p)), default=0.0)
    x_hi = max(((p[:, 0] + d["radius"]).max() for _, p, d, _ in frames if len(p)), default=1e-3)
    z_hi = max(((p[:, 2] + d["radius"]).max() for _, p, d, _ in frames if len(p)), default=1e-3)
    if width:
        x_lo, x_hi = 0.0, width
    if height:
        z_hi = max(z_hi, height)
    times = np.array([f[0] for f in frames])
    piston = piston_height_at(run, times)
    if piston is not None:
        z_hi = max(z_hi, float(np.nanmax(piston)))
    x_lo, x_hi, z_hi = x_lo * MM_PER_M, x_hi * MM_PER_M, z_hi * MM_PER_M
    pad = 0.02 * (x_hi - x_lo)
    # Each panel has the domain's aspect ratio; tall narrow columns get a tall figure, wide ones a short one.
    aspect = (x_hi - x_lo + 2 * pad) / (z_hi + 2 * pad)
    panel_h = min(6.5, 3.0 / aspect)
    panel_w = max(0.9, panel_h * aspect)
    n = len(frames)
    fig, axes = plt.subplots(1, n, sharey=True, squeeze=False, layout="constrained",
                             figsize=(n * panel_w + (2.2 if colour_by == "contacts" else 1.2), panel_h + 1.4))
    axes = axes[0]
    t0 = run.stokes_time()
    names = run.species_names()
    colours = plt.get_cmap("tab10").colors
    present_species = set()
    cmap = plt.get_cmap("viridis", MAX_CONTACTS_SHOWN + 1)
    norm = BoundaryNorm(np.arange(-0.5, MAX_CONTACTS_SHOWN + 1), cmap.N)
    circles = None
    rasterized = sum(len(f[1]) for f in frames) > RASTERIZE_ABOVE  # keeps the svg small and quick to open
    for k, (ax, (t, points, data, _)) in enumerate(zip(axes, frames)):
        order = np.argsort(-points[:, 1], kind="stable")  # seen from -y: nearest particles drawn last
        x, z = points[order, 0] * MM_PER_M, points[order, 2] * MM_PER_M
        d = 2 * data["radius"][order] * MM_PER_M
        circles = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=np.column_stack([x, z]),
                                    offset_transform=ax.transData, linewidths=0.2, edgecolors="0.15")
        if colour_by == "contacts":
            circles.set_cmap(cmap)
            circles.set_norm(norm)
            circles.set_array(np.clip(data["contacts"][order], 0, MAX_CONTACTS_SHOWN))
        else:
            species = data["species"][order].astype(int)
            present_species.update(np.unique(species).tolist())
            circles.set_facecolor(np.array(colours)[species % len(colours)])
        circles.set_rasterized(rasterized)
        ax.add_collection(circles)
        if piston is not None and np.isfinite(piston[k]):
            ax.axhline(piston[k] * MM_PER_M, color="0.25", linewidth=3)
        ax.set_xlim(x_lo - pad, x_hi + pad)
        ax.set_ylim(-pad, z_hi + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=2, steps=[1, 2, 5, 10]))
        ax.set_xlabel("x [mm]")
        ax.set_title(f"t = {t:.3g} s" + (f"\nt/t₀ = {t / t0:.2f}" if t0 else ""), fontsize=9)
    axes[0].set_ylabel("z [mm]")
    what = "contact number" if colour_by == "contacts" else "species"
    fig.suptitle(f"Chronogram, side view x–z, coloured by {what}")
    if colour_by == "contacts":
        bar = fig.colorbar(circles, ax=list(axes), ticks=range(MAX_CONTACTS_SHOWN + 1), shrink=0.8)
        bar.ax.set_yticklabels([str(i) for i in range(MAX_CONTACTS_SHOWN)] + [f"{MAX_CONTACTS_SHOWN}+"])
        bar.set_label("contacts per particle")
    else:
        handles = [Line2D([], [], marker="o", linestyle="", markersize=8, markerfacecolor=colours[s % len(colours)],
                          markeredgewidth=0, label=run.species_label(names[s]) if s < len(names) else f"species {s}")
                   for s in sorted(present_species)]
        if piston is not None:
            handles.append(Line2D([], [], color="0.25", linewidth=3, label="piston"))
        fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=min(len(handles), 4),
                   frameon=False)
    return fig


def plot_chronogram_species(run, note):
    return draw_chronogram(run, note, "species")


def plot_chronogram_contacts(run, note):
    return draw_chronogram(run, note, "contacts")


def plot_height(run, note):
    """Sediment height H/L0 against t/t0 (Fig. 5), with the suspension interface and the paper's layer height."""
    ts = run.timeseries()
    path = run.file("timeseries.csv")
    need(ts, path, "time_over_t0", "height_over_L0")
    tt = ts["time_over_t0"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    ax.plot(tt, ts["height_over_L0"], color="tab:blue", label="sediment height H/L₀ (C ≥ 0.3)")
    length = run.initial_height()
    for column, style, label in (("suspension_interface", dict(color="tab:orange", linestyle="--"),
                                  "suspension interface / L₀"),
                                 ("paper_layer_height", dict(color="tab:green", linestyle=":"),
                                  "paper's layer height / L₀ (particles with > 5 contacts)")):
        if not has(ts, column):
            note(f"{column} not drawn: {path} has no finite {column}")
        elif length is None:
            note(f"{column} not drawn: L0 unknown (no [domain] height in scenario.resolved.toml)")
        else:
            values = ts[column] / length
            if column == "suspension_interface":  # 0 once no particle is left in suspension: not an interface
                values = np.where(values > 0, values, np.nan)
            ax.plot(tt, values, label=label, **style)
    ax.set_xlabel("dimensionless time t/t₀")
    ax.set_ylabel("height / L₀")
    ax.set_ylim(bottom=0)
    ax.set_xlim(left=0)
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title("Sediment height")
    return fig


def height_extent(profiles):
    """Largest height [mm] with particles in any profile, plus a margin: the empty column above is not shown."""
    top = 0.0
    for _, _, p in profiles:
        filled = p["z"][np.nan_to_num(p["concentration"]) > 0]
        top = max(top, filled.max() if filled.size else np.nanmax(p["z"]))
    return 1.1 * top * MM_PER_M


def plot_fractions(run, note):
    """Concentration of each species against height in the last profile (Fig. 7)."""
    profiles = run.profiles()
    t, path, profile = profiles[-1]
    z = profile["z"] * MM_PER_M
    species = [c for c in profile if c.startswith("concentration_")]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    if len(species) >= 2:
        for column in species:
            ax.plot(z, profile[column], label=run.species_label(column[len("concentration_"):]))
        ax.plot(z, profile["concentration"], color="0.5", linewidth=1, linestyle="--", label="all particles")
        ax.set_title(f"Concentration of the fractions vs height, t = {t:g} s")
    else:
        names = run.species_names()
        label = run.species_label(species[0][len("concentration_"):] if species else names[0] if names else "")
        ax.plot(z, profile["concentration"], color="tab:blue", label=label or "all particles")
        ax.set_title(f"Concentration vs height, t = {t:g} s (one species)")
    ax.set_xlim(0, height_extent(profiles[-1:]))
    ax.set_ylim(bottom=0)
    ax.set_xlabel("height z [mm]")
    ax.set_ylabel("volume concentration [–]")
    ax.grid(True, alpha=0.3)
    ax.legend(title=os.path.basename(path), title_fontsize=8)
    return fig


def time_colours(times):
    if len(times) <= 10:
        return list(plt.get_cmap("tab10").colors[:len(times)]), None
    cmap = plt.get_cmap("viridis")
    norm = matplotlib.colors.Normalize(min(times), max(times))
    return [cmap(norm(t)) for t in times], matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)


def plot_profiles(run, note):
    """Concentration and the paper's layer pressure p_i against height at every profile time (Fig. 11)."""
    profiles = run.profiles()
    fig, (ax_c, ax_p) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    colours, mappable = time_colours([t for t, _, _ in profiles])
    any_pressure, positive_values = False, []
    for colour, (t, path, p) in zip(colours, profiles):
        z = p["z"] * MM_PER_M
        ax_c.plot(z, p["concentration"], color=colour, label=f"t = {t:g} s")
        if "pressure" in p:
            any_pressure = True
            # Slabs without particles (or without contacts) have p = 0: left out, the line joins the others.
            positive = p["pressure"] > 0
            positive_values.append(p["pressure"][positive])
            ax_p.plot(z[positive], p["pressure"][positive], color=colour, label=f"t = {t:g} s")
        else:
            note(f"{path} has no column pressure")
    top = height_extent(profiles)
    for ax in (ax_c, ax_p):
        ax.set_xlim(0, top)
        ax.set_xlabel("height z [mm]")
        ax.grid(True, which="both", alpha=0.3)
    ax_c.set_ylim(bottom=0)
    ax_c.set_ylabel("volume concentration C [–]")
    ax_c.set_title("(a) concentration")
    ax_p.set_ylabel("layer pressure p_i = Σ|f_el|/(4πr²) [Pa]")
    ax_p.set_title("(b) pressure on the particles")
    positive_values = np.concatenate(positive_values) if positive_values else np.array([])
    if positive_values.size:
        ax_p.set_yscale("log")  # from decade to decade, so that at least two labelled ticks show
        ax_p.set_ylim(10 ** math.floor(math.log10(positive_values.min())),
                      10 ** math.ceil(math.log10(positive_values.max()) + 1e-9))
    elif not any_pressure:
        ax_p.text(0.5, 0.5, "no pressure column", transform=ax_p.transAxes, ha="center", color="0.4")
    if mappable is None:
        ax_c.legend()
    else:
        fig.colorbar(mappable, ax=[ax_c, ax_p], label="time [s]")
    return fig


def plot_fluid(run, note):
    """The column coupling's fluid against height at every profile time: the pressure p' in excess of the hydrostatic
    one (below a piston relative to the outlet, else to the open top) and the fluid's superficial velocity j_f."""
    profiles = [(t, path, p) for t, path, p in run.profiles() if has(p, "fluid_pressure")]
    if not profiles:
        raise Unavailable(f"{run.file('profiles')}: no fluid_pressure column (written by fluid.coupling = \"column\")")
    fig, (ax_p, ax_u) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    colours, mappable = time_colours([t for t, _, _ in profiles])
    for colour, (t, path, p) in zip(colours, profiles):
        z = p["z"] * MM_PER_M
        ax_p.plot(z, p["fluid_pressure"], color=colour, label=f"t = {t:g} s")
        if has(p, "fluid_flux"):
            ax_u.plot(z, p["fluid_flux"] * MM_PER_M, color=colour, label=f"t = {t:g} s")
        else:
            note(f"{path} has no fluid_flux column")
    top = height_extent(profiles)
    for ax in (ax_p, ax_u):
        ax.set_xlim(0, top)
        ax.set_xlabel("height z [mm]")
        ax.grid(True, alpha=0.3)
    ax_p.set_ylabel("fluid pressure p' (excess over hydrostatic) [Pa]")
    ax_p.set_title("(a) fluid pressure")
    ax_u.set_ylabel("fluid superficial velocity j_f [mm/s]")
    ax_u.set_title("(b) fluid flux (up > 0)")
    if mappable is None:
        ax_p.legend()
    else:
        fig.colorbar(mappable, ax=[ax_p, ax_u], label="time [s]")
    return fig


def plot_trajectories(run, note):
    """z(t) and x(t) of the tracked particles (Fig. 8)."""
    tracks = run.tracks()
    need(tracks, run.file("tracks.csv"), "time", "id", "x", "z")
    ids = np.unique(tracks["id"][np.isfinite(tracks["id"])])
    fig, (ax_z, ax_x) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 6.4), layout="constrained")
    for i in ids:
        rows = np.flatnonzero(tracks["id"] == i)
        rows = rows[np.argsort(tracks["time"][rows], kind="stable")]
        t = tracks["time"][rows]
        line, = ax_z.plot(t, tracks["z"][rows] * MM_PER_M, label=f"particle {int(i)}")
        ax_x.plot(t, tracks["x"][rows] * MM_PER_M, color=line.get_color())
    ax_z.set_ylabel("height z [mm]")
    ax_x.set_ylabel("x [mm]")
    ax_x.set_xlabel("time [s]")
    for ax in (ax_z, ax_x):
        ax.grid(True, alpha=0.3)
    if len(ids) <= 12:
        ax_z.legend(fontsize=8)
    ax_z.set_title(f"Trajectories of {len(ids)} tracked particle{'s' if len(ids) != 1 else ''}")
    return fig


def plot_piston(run, note):
    """Piston position and cake height, the particles' pressure on the piston with its contacts, and the pressure
    drop against time (Fig. 10)."""
    ts = run.timeseries()
    path = run.file("timeseries.csv")
    if "piston_position" not in ts:
        raise Unavailable(f"a run without piston: {path} has no column piston_position")
    need(ts, path, "time", "piston_position")
    t = ts["time"]
    fig, (ax_h, ax_p, ax_d) = plt.subplots(3, 1, sharex=True, figsize=(6.6, 8.4), layout="constrained")

    def missing(ax, column):
        note(f"{column} not drawn: {path} has no finite {column}")
        ax.text(0.5, 0.5, f"{column} not recorded", transform=ax.transAxes, ha="center", color="0.4")

    ax_h.plot(t, ts["piston_position"] * MM_PER_M, color="tab:red", label="piston position")
    if has(ts, "cake_height"):
        ax_h.plot(t, ts["cake_height"] * MM_PER_M, color="tab:blue", label="cake height h_L")
    else:
        note(f"cake_height not drawn: {path} has no finite cake_height")
    ax_h.set_ylabel("height [mm]")
    ax_h.set_ylim(bottom=0)
    ax_h.legend()
    ax_h.set_title("Piston")

    handles = []
    if has(ts, "piston_particle_pressure"):
        handles += ax_p.plot(t, ts["piston_particle_pressure"], color="tab:purple",
                             label="particle pressure on the piston P_part")
    else:
        missing(ax_p, "piston_particle_pressure")
    ax_p.set_ylabel("P_part [Pa]")
    if has(ts, "piston_contacts"):
        twin = ax_p.twinx()
        handles += twin.plot(t, ts["piston_contacts"], color="tab:gray", drawstyle="steps-post", linewidth=1,
                             label="piston contacts")
        twin.set_ylabel("piston contacts")
        lo, hi = ax_p.get_ylim()
        top = max(1.0, 1.05 * float(np.nanmax(ts["piston_contacts"])))
        share = -lo / (hi - lo) if lo < 0 < hi else 0.0  # puts the zero of both axes at the same height
        twin.set_ylim(-share / (1 - share) * top, top)
        twin.yaxis.set_major_locator(MaxNLocator(integer=True))
    else:
        note(f"piston_contacts not drawn: {path} has no finite piston_contacts")
    if handles:
        ax_p.legend(handles=handles, loc="upper left", fontsize=8)

    if has(ts, "pressure_drop"):
        ax_d.plot(t, ts["pressure_drop"], color="tab:green", label="ΔP = P_press − P0 − P_part")
        ax_d.legend(fontsize=8)
    else:
        missing(ax_d, "pressure_drop")
    ax_d.set_ylabel("pressure drop ΔP [Pa]")
    ax_d.set_xlabel("time [s]")
    for ax in (ax_h, ax_p, ax_d):
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
    return fig


def stage_ends(run):
    """Per stage of a staged piston run: (name, last row index) of each stage with a piston; [] without stages."""
    ts = run.timeseries()
    if "stage" not in ts or "piston_pressure" not in ts:
        return []
    stages = ts["stage"]
    names = [st.get("name", "") if isinstance(st, dict) else "" for st in run.scenario().get("stage", []) or []]
    ends = []
    for k in np.unique(stages[np.isfinite(stages)]).astype(int):
        last = np.nonzero(stages == k)[0][-1]
        if not np.isfinite(ts["piston_position"][last]) or ts["piston_pressure"][last] <= 0:
            continue
        label = names[k - 1] if 0 < k <= len(names) and names[k - 1] else ("scenario" if k == 0 else f"stage {k}")
        ends.append((label, last))
    return ends


def plot_compression(run, note):
    """The compression curve of a staged piston protocol: at the end of each pressing stage, the cake's top (the
    piston) and the porosity below the piston, 1 - V_s / (S z_p), against the stage's pressure; and the specific cake
    resistance per stage (a compression-permeability test)."""
    ends = stage_ends(run)
    if not ends:
        raise Unavailable("not a staged piston run: timeseries.csv has no stage with a piston pressure above 0")
    ts = run.timeseries()
    p = np.array([ts["piston_pressure"][i] for _, i in ends])
    z = np.array([ts["piston_position"][i] for _, i in ends])
    alpha = np.array([ts["specific_cake_resistance"][i] for _, i in ends])
    width = (run.scenario().get("domain") or {}).get("width")
    radius = run.particles()["radius"]
    solids = float(np.sum(4.0 / 3.0 * np.pi * radius ** 3))
    fig, (ax_h, ax_a) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    ax_h.plot(p, z * MM_PER_M, "o-", color="tab:blue")
    ax_h.set_xlabel("piston pressure [Pa]")
    ax_h.set_ylabel("cake top (piston) at the end of the stage [mm]", color="tab:blue")
    for (label, _), x, y in zip(ends, p, z * MM_PER_M):
        ax_h.annotate(label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if isinstance(width, (int, float)) and width > 0:
        ax_phi = ax_h.twinx()
        ax_phi.plot(p, 1 - solids / (width * width * z), "s--", color="tab:orange")
        ax_phi.set_ylabel("porosity below the piston 1 − V_s/(S z_p) [1]", color="tab:orange")
    else:
        note("porosity not drawn: scenario.resolved.toml has no [domain] width")
    if np.all(p > 0) and p.max() / p.min() > 5:
        ax_h.set_xscale("log")
    ax_h.set_title("Compression curve")
    ax_h.grid(True, alpha=0.3)
    finite = np.isfinite(alpha)
    if finite.any():
        ax_a.plot(p[finite], alpha[finite], "o-", color="tab:green")
        for (label, _), x, y, ok in zip(ends, p, alpha, finite):
            if ok:
                ax_a.annotate(label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
        ax_a.set_yscale("log")
        if np.all(p > 0) and p.max() / p.min() > 5:
            ax_a.set_xscale("log")
        if not finite.all():
            note("specific_cake_resistance missing for stages whose cake is looser than C = 0.3 (no cake height)")
    else:
        note("specific_cake_resistance not drawn: no stage ends with a cake (C >= 0.3)")
        ax_a.text(0.5, 0.5, "no cake (C ≥ 0.3) at the stage ends", transform=ax_a.transAxes, ha="center",
                  color="0.4")
    ax_a.set_xlabel("piston pressure [Pa]")
    ax_a.set_ylabel("specific cake resistance α [m/kg]")
    ax_a.set_title("Specific resistance per stage (Kozeny–Carman)")
    ax_a.grid(True, alpha=0.3, which="both")
    return fig


def plot_size_distribution(run, note):
    """Realised against target: the cumulative volume (Q3) and number (Q0) distributions of each species from
    size_distribution.csv."""
    path = run.file("size_distribution.csv")
    if not os.path.isfile(path):
        raise Unavailable(f"{path}: file not found (written for random and dense insertions)")
    header, rows = read_text_csv(path)
    species = []
    for row in rows:
        if row.get("species") not in species:
            species.append(row.get("species"))
    fig, axes = plt.subplots(1, len(species), figsize=(5.2 * len(species), 4.2), layout="constrained", squeeze=False)
    for ax, name in zip(axes[0], species):
        mine = [r for r in rows if r.get("species") == name]
        d_hi = np.array([float(r["d_hi"]) for r in mine]) * 1e6
        for column, target, label, colour in (("volume_fraction", "target_volume_fraction", "Q3 (volume)", "tab:blue"),
                                              ("number_fraction", "target_number_fraction", "Q0 (number)",
                                               "tab:orange")):
            realised = np.cumsum([float(r[column]) for r in mine])
            wanted = np.cumsum([float(r[target]) for r in mine])
            ax.step(d_hi, realised, where="post", color=colour, label=f"{label} realised")
            ax.plot(d_hi, wanted, "o--", color=colour, alpha=0.6, markersize=3, label=f"{label} target")
        kind = mine[0].get("kind", "") if mine else ""
        ax.set_title(f"{name} ({kind})")
        ax.set_xlabel("diameter (upper bound of the class) [µm]")
        ax.set_ylabel("cumulative fraction [1]")
        ax.set_ylim(0, 1.05)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return fig


# (output stem, figure function); add new run figures here.
RUN_FIGURES = (
    ("packing_side", plot_packing_side),
    ("energy_coordination", plot_energy_coordination),
    ("chronogram_species", plot_chronogram_species),
    ("chronogram_contacts", plot_chronogram_contacts),
    ("height", plot_height),
    ("fractions", plot_fractions),
    ("profiles", plot_profiles),
    ("fluid", plot_fluid),
    ("trajectories", plot_trajectories),
    ("piston", plot_piston),
    ("compression", plot_compression),
    ("size_distribution", plot_size_distribution),
)


# ---------------------------------------------------------------------------------------------------------------
# Sweep figures


def as_number(text):
    try:
        return float(text)
    except ValueError:
        return None


def format_value(text):
    number = as_number(text)
    return f"{number:g}" if number is not None else text


def sort_key(values):
    return tuple((0, as_number(v), "") if as_number(v) is not None else (1, 0.0, v) for v in values)


class SweepInputs:
    """sweep.csv (and ensemble.csv) of a sweep directory, with its members as RunInputs."""

    def __init__(self, path, note=lambda text: None):
        self.path = path
        self.note = note
        self.sweep_csv = os.path.join(path, "sweep.csv")
        self.header, self.rows = read_text_csv(self.sweep_csv)
        self.dir_column = next((c for c in MEMBER_COLUMNS if c in self.header), None)
        first = "seed" if "seed" in self.header else self.dir_column
        if first is None:
            raise InputProblem(f"{self.sweep_csv}:1: expected the swept keys, then a column seed or "
                               f"{' or '.join(MEMBER_COLUMNS)}: header is {','.join(self.header)}")
        self.keys = self.header[:self.header.index(first)]  # none in a sweep over seeds only
        self._members = {}
        self._ensemble = None

    def points(self):
        """[(values of the swept keys, [rows])], by value."""
        groups = {}
        for row in self.rows:
            groups.setdefault(tuple(row[k] for k in self.keys), []).append(row)
        return sorted(groups.items(), key=lambda item: sort_key(item[0]))

    def label(self, values):
        return ", ".join(f"{k}={format_value(v)}" for k, v in zip(self.keys, values)) or "all members"

    def member_dir(self, row):
        """The member's directory as sweep.csv names it (relative to the sweep directory), or None."""
        return row.get(self.dir_column) or None if self.dir_column else None

    def member(self, row):
        if self.member_dir(row) is None:
            raise Unavailable(f"{self.sweep_csv} names no member directory (no column {' or '.join(MEMBER_COLUMNS)})")
        path = os.path.join(self.path, self.member_dir(row))
        if path not in self._members:
            self._members[path] = RunInputs(path, self.note)
        return self._members[path]

    def ensemble(self):
        if self._ensemble is None:
            self._ensemble = read_text_csv(os.path.join(self.path, "ensemble.csv"))
        return self._ensemble


def plot_sweep_height(sweep, note):
    """H/L0 against t/t0, one curve per parameter point: the mean over seeds on a common t/t0 grid, ±1 std."""
    fig, ax = plt.subplots(figsize=(6.8, 4.6), layout="constrained")
    drawn = 0
    for values, rows in sweep.points():
        curves = []
        for row in rows:
            member = sweep.member(row)
            try:
                ts = member.timeseries()
                need(ts, member.file("timeseries.csv"), "time_over_t0", "height_over_L0")
            except Unavailable as e:
                note(f"member {sweep.member_dir(row)} left out: {e}")
                continue
            ok = np.isfinite(ts["time_over_t0"]) & np.isfinite(ts["height_over_L0"])
            order = np.argsort(ts["time_over_t0"][ok], kind="stable")
            curves.append((ts["time_over_t0"][ok][order], ts["height_over_L0"][ok][order]))
        if not curves:
            continue
        lo, hi = max(c[0][0] for c in curves), min(c[0][-1] for c in curves)
        if hi <= lo:
            note(f"{sweep.label(values)}: the members' t/t0 ranges do not overlap; the first member alone is drawn")
            curves = curves[:1]
            lo, hi = curves[0][0][0], curves[0][0][-1]
        grid = np.linspace(lo, hi, 400) if hi > lo else curves[0][0]
        heights = np.array([np.interp(grid, t, h) for t, h in curves])
        mean = heights.mean(axis=0)
        line, = ax.plot(grid, mean, label=f"{sweep.label(values)} (n = {len(curves)})")
        if len(curves) > 1:
            std = heights.std(axis=0, ddof=1)
            ax.fill_between(grid, mean - std, mean + std, color=line.get_color(), alpha=0.25, linewidth=0)
        drawn += 1
    if drawn == 0:
        plt.close(fig)
        raise Unavailable("no member has time_over_t0 and height_over_L0 in its timeseries.csv")
    ax.set_xlabel("dimensionless time t/t₀")
    ax.set_ylabel("sediment height H/L₀")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Sediment height: mean over seeds, band ±1 std")
    return fig


def t95(dof):
    """Two-sided 95 % quantile of Student's t (scipy), for ci95 when ensemble.csv is absent."""
    if dof <= 0:
        return math.nan
    from scipy.stats import t as student_t
    return float(student_t.ppf(0.975, dof))


def porosity_series(sweep, column, note):
    """{(other swept values): [(x text, mean, error, n)]} and the name of the error, for one porosity column."""
    try:
        header, rows = sweep.ensemble()
        keys = [k for k in sweep.keys if k in header]
        if f"{column}_mean" not in header:
            raise Unavailable(f"{os.path.join(sweep.path, 'ensemble.csv')} has no column {column}_mean")
        err_name = "95 % CI" if f"{column}_ci95" in header else "1 std" if f"{column}_std" in header else None
        err_column = {"95 % CI": f"{column}_ci95", "1 std": f"{column}_std"}.get(err_name)
        table = [(tuple(r[k] for k in keys), as_number(r[f"{column}_mean"]),
                  as_number(r[err_column]) if err_column else None, as_number(r.get("n", "")))
                 for r in rows]
        return keys, table, err_name
    except Unavailable as e:
        if column not in sweep.header:
            raise Unavailable(f"{e}; and {sweep.sweep_csv} has no column {column}") from None
        note(f"{column}: {e}; mean and 95 % CI computed from {sweep.sweep_csv}")
    table = []
    for values, rows in sweep.points():
        samples = np.array([as_number(r[column]) for r in rows if as_number(r[column]) is not None], dtype=float)
        samples = samples[np.isfinite(samples)]
        if samples.size == 0:
            continue
        ci = t95(samples.size - 1) * samples.std(ddof=1) / math.sqrt(samples.size) if samples.size > 1 else None
        table.append((values, float(samples.mean()), ci, samples.size))
    return sweep.keys, table, "95 % CI"


def plot_paper_fits(ax, x_max):
    """The seed paper's two porosity fits (PHYSICS.md §13 E5), K = K_ad / 1000 in N/mm, and the +3.35 variant."""
    k_ad = np.linspace(x_max / 1000, x_max * 1.05, 500)
    k = k_ad / 1000
    a, b = PAPER_POWER
    power = PHI0 + a * k ** b
    ax.plot(k_ad, power, color="black", linewidth=1, label=f"paper's fit φ−φ₀ = {a} K^{b}")
    c, d = PAPER_RECIPROCAL
    denominator = c / k - d
    ok = denominator > 0
    reciprocal = np.full_like(k, np.nan)
    reciprocal[ok] = PHI0 + 1 / denominator[ok]
    reciprocal[reciprocal > 1] = np.nan
    if np.isfinite(reciprocal).any():
        ax.plot(k_ad, reciprocal, color="black", linewidth=1, linestyle="-.",
                label=f"paper's fit 1/(φ−φ₀) = {c}/K − {d}")
    ax.plot(k_ad, PHI0 + 1 / (c / k + d), color="black", linewidth=1, linestyle="--",
            label=f"paper's fit with + {d} (sign-corrected, E5)")
    ax.axhline(PHI0, color="0.5", linewidth=0.8, linestyle=":", label=f"φ₀ = {PHI0}")
    return float(np.nanmax(power))


def plot_sweep_porosity(sweep, note):
    """Final porosity against the swept key: ensemble mean with error bars, single runs as dots; the paper's fits
    when the key is the adhesion coefficient (Sec. 3, PHYSICS.md §13 E5)."""
    if not sweep.keys:
        raise Unavailable(f"{sweep.sweep_csv} sweeps over seeds only: no key to plot the porosity against")
    varying = [k for k in sweep.keys if len({row[k] for row in sweep.rows}) > 1] or sweep.keys[:1]
    x_key = varying[0]
    numeric = all(as_number(row[x_key]) is not None for row in sweep.rows)
    categories = sorted({row[x_key] for row in sweep.rows}, key=lambda v: sort_key((v,)))

    def position(text):
        return as_number(text) if numeric else float(categories.index(text))

    fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    y_max, x_max, drawn = 0.0, 0.0, 0
    markers = {"porosity_bulk": ("o", "-", "bulk porosity"), "porosity_full": ("s", "--", "full-domain porosity")}
    for column, (marker, style, name) in markers.items():
        try:
            keys, table, err_name = porosity_series(sweep, column, note)
        except Unavailable as e:
            note(f"{column} not drawn: {e}")
            continue
        if x_key not in keys:
            note(f"{column} not drawn: ensemble.csv has no column {x_key}")
            continue
        xi = keys.index(x_key)
        series = {}
        for values, mean, err, n in table:
            if mean is not None and math.isfinite(mean):
                others = tuple(f"{k}={format_value(v)}" for k, v in zip(keys, values) if k != x_key and k in varying)
                series.setdefault(others, []).append((position(values[xi]), mean, err))
        for others, points in series.items():
            points.sort()
            x = np.array([p[0] for p in points])
            y = np.array([p[1] for p in points])
            err = np.array([p[2] if p[2] is not None and math.isfinite(p[2]) else 0.0 for p in points])
            label = f"{name}, mean ± {err_name}" + (f" ({', '.join(others)})" if others else "")
            ax.errorbar(x, y, yerr=err if err_name else None, marker=marker, linestyle=style, capsize=3,
                        label=label)
            y_max, x_max = max(y_max, float(np.max(y + err))), max(x_max, float(np.max(x)))
            drawn += 1
        if column in sweep.header:
            single = [(position(r[x_key]), as_number(r[column])) for r in sweep.rows
                      if as_number(r[column]) is not None]
            if single:
                ax.plot(*zip(*single), linestyle="", marker=marker, markersize=3, color="0.55", alpha=0.6,
                        label=f"{name}, single runs")
    if drawn == 0:
        plt.close(fig)
        raise Unavailable("no porosity_bulk or porosity_full in ensemble.csv or sweep.csv")
    if numeric and x_key.split(".")[-1] == "adhesion" and x_max > 0:
        y_max = max(y_max, plot_paper_fits(ax, x_max))
        ax.set_xlabel(f"adhesion coefficient K_ad ({x_key}) [N/m]")
        top = ax.secondary_xaxis("top", functions=(lambda v: v / 1000, lambda v: v * 1000))
        top.set_xlabel("K [N/mm] (the paper's unit)")
        ax.set_xlim(left=-0.03 * x_max)
    elif numeric:
        ax.set_xlabel(x_key)
    else:
        ax.set_xticks(range(len(categories)), categories)
        ax.set_xlabel(x_key)
    ax.set_ylim(min(PHI0 - 0.05, ax.get_ylim()[0]), min(1.0, 1.1 * y_max))
    ax.set_ylabel("porosity φ [–]")
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    rank = [0 if "mean" in label else 1 if "single" in label else 2 for label in labels]  # data, runs, fits
    order = sorted(range(len(labels)), key=lambda i: (rank[i], i))
    ax.legend([handles[i] for i in order], [labels[i] for i in order], fontsize=7)
    ax.set_title("Final porosity")
    return fig


# (output stem, figure function); add new sweep figures here.
SWEEP_FIGURES = (
    ("height", plot_sweep_height),
    ("porosity", plot_sweep_porosity),
)


# ---------------------------------------------------------------------------------------------------------------
# Driver


def save_figure(fig, out_dir, stem, formats):
    """Saves fig as out_dir/stem.<format> for each format, via a temporary name and os.replace; returns the paths."""
    written = []
    try:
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
    finally:
        plt.close(fig)
    return written


def printable(text):
    """The text with control characters (as from a binary file) escaped, so that none reaches the terminal raw."""
    return "".join(c if c.isprintable() or c == "\n" else repr(c)[1:-1] for c in str(text))


class Report:
    """Prints written files on stdout and notes and errors on stderr; remembers whether anything failed."""

    def __init__(self):
        self.written = []
        self.errors = []

    def file(self, path):
        self.written.append(path)
        print(path, flush=True)

    def note(self, text):
        print(f"sedem_plot: note: {printable(text)}", file=sys.stderr, flush=True)

    def error(self, text):
        if text not in self.errors:
            self.errors.append(text)
            print(f"sedem_plot: {printable(text)}", file=sys.stderr, flush=True)


def draw_all(figures, inputs, out_dir, formats, report, prefix=""):
    """Draws each figure of the table: an Unavailable input skips it with a note, an InputProblem is an error."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputProblem(f"{out_dir}: exists and is not a directory: expected the figures directory (move the file "
                           f"away)")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise InputProblem(f"{out_dir}: cannot create the figures directory: {e.strerror or e}") from None
    for stem, draw in figures:
        name = prefix + stem
        try:
            fig = draw(inputs, lambda text, name=name: report.note(f"{name}: {text}"))
        except Unavailable as e:
            report.note(f"skipped {name}: {e}")
            plt.close("all")
            continue
        except InputProblem as e:
            report.error(str(e))
            plt.close("all")
            continue
        try:
            written = save_figure(fig, out_dir, stem, formats)
        except OSError as e:
            report.error(f"{os.path.join(out_dir, stem)}: cannot write the figure: {e.strerror or e}")
            continue
        for path in written:
            report.file(path)


def make_figures(directory, formats, report, member_figures=True):
    """Draws the figures of a run directory, or of a sweep directory (one with sweep.csv), into directory/figures."""
    if not os.path.isdir(directory):
        raise InputProblem(f"{directory}: run directory not found")
    out_dir = os.path.join(directory, "figures")
    if not os.path.isfile(os.path.join(directory, "sweep.csv")):
        draw_all(RUN_FIGURES, RunInputs(directory, report.note), out_dir, formats, report)
        return
    try:
        sweep = SweepInputs(directory, report.note)
    except Unavailable as e:
        raise InputProblem(str(e)) from None
    draw_all(SWEEP_FIGURES, sweep, out_dir, formats, report)
    if member_figures:
        first = next((row for row in sweep.rows if sweep.member_dir(row)), None)
        if first is None:
            report.note(f"no member figures: {sweep.sweep_csv} names no member directory")
        elif not os.path.isdir(sweep.member(first).path):
            report.note(f"no member figures: {sweep.member(first).path}: directory not found")
        else:
            name = re.sub(r"[^A-Za-z0-9._=+-]+", "_", os.path.normpath(sweep.member_dir(first))).strip("_")
            draw_all(RUN_FIGURES, sweep.member(first), os.path.join(out_dir, f"member_{name}"), formats, report,
                     prefix=f"member_{name}/")


def parse_formats(text):
    formats = [f.strip().lower() for f in text.split(",") if f.strip()]
    unknown = [f for f in formats if f not in KNOWN_FORMATS]
    if not formats or unknown:
        raise InputProblem(f"--formats {text}: expected a comma-separated list of {', '.join(KNOWN_FORMATS)}")
    return formats


def render(args, report):
    """--render: the sphere renders and the movie of a run directory (sedem.render)."""
    if os.path.isfile(os.path.join(args.run_dir, "sweep.csv")):
        report.error(f"{args.run_dir}: --render draws a run directory, not a sweep (render a member's directory)")
        return
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the package beside this script
    import sedem.render
    try:
        for path in sedem.render.render_run(args.run_dir, args.color, args.slab, note=report.note):
            report.file(path)
    except (OSError, KeyError, ValueError, RuntimeError) as e:
        report.error(f"--render: {e.args[0] if isinstance(e, KeyError) and e.args else e}")


def main(argv=None):
    parser = argparse.ArgumentParser(description="Plot the figures of a sedem run or sweep directory.")
    parser.add_argument("run_dir", help="run directory (timeseries.csv, snapshots.pvd, ...) or sweep directory "
                                        "(sweep.csv)")
    parser.add_argument("--formats", default=DEFAULT_FORMATS,
                        help=f"comma-separated output formats (png, svg, pdf; default {DEFAULT_FORMATS})")
    parser.add_argument("--no-member-figures", action="store_true",
                        help="for a sweep directory, skip the run figures of its first member")
    parser.add_argument("--render", action="store_true",
                        help="also render the snapshots as shaded spheres in a slab (figures/render_*.png) and the "
                             "series as figures/movie.mp4 (ffmpeg)")
    parser.add_argument("--color", default="contacts", choices=("contacts", "pressure", "stress", "species"),
                        help="what colours the rendered spheres (default contacts)")
    parser.add_argument("--slab", type=float, default=0.25,
                        help="thickness of the rendered slab around y = W/2, as a fraction of the width W "
                             "(default 0.25)")
    args = parser.parse_args(argv)
    report = Report()
    try:
        make_figures(args.run_dir, parse_formats(args.formats), report, not args.no_member_figures)
    except InputProblem as e:
        report.error(str(e))
    if args.render:
        render(args, report)
    if report.errors:
        return 2
    if not report.written:
        report.error(f"{args.run_dir}: nothing to plot: no figure found its inputs (see the notes above)")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
