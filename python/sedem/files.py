"""Readers of sedem's output files and the run and sweep directories built on them (numpy, pandas)."""
import base64
import csv
import io
import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd

_UNIT = re.compile(r"^(?P<name>.*?)\[(?P<unit>[^\[\]]*)\]$")


def split_unit(column):
    """'time[s]' -> ('time', 's'); a column without a unit -> (column, None)."""
    m = _UNIT.match(column.strip())
    return (m.group("name"), m.group("unit")) if m else (column.strip(), None)


def read_csv(path, growing=None):
    """A sedem CSV as (DataFrame with the units dropped from the column names, {column: unit}).

    growing: the file is a stream still being written (a .part file), so an unfinished last line is dropped; by
    default, when the name ends in .part. Lines starting with '#' are skipped. Numbers are read back exactly (round
    trip), not by pandas' faster approximate parser."""
    if growing is None:
        growing = str(path).endswith(".part")
    with open(path, newline="") as f:
        text = f.read()
    if growing:
        text = text[:text.rfind("\n") + 1]
    _check_fields(path, text)
    frame = pd.read_csv(io.StringIO(text), comment="#", skipinitialspace=True, float_precision="round_trip")
    units = {}
    renamed = {}
    for column in frame.columns:
        name, unit = split_unit(str(column))
        renamed[column] = name
        if unit is not None:
            units[name] = unit
    return frame.rename(columns=renamed), units


def header_line(text):
    """The number (from 1) of the header line of a CSV text: its first line neither blank nor a '#' comment."""
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith("#"):
            return number
    return 0


def _check_fields(path, text):
    """ValueError naming the line of a NUL byte or of a row whose field count is not the header's (pandas would read
    a short row as missing values)."""
    if "\0" in text:
        line = text.count("\n", 0, text.index("\0")) + 1
        raise ValueError(f"{path}:{line}: a NUL byte: not a text CSV file")
    width = None
    for number, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not row or (len(row) == 1 and not row[0].strip()) or row[0].lstrip().startswith("#"):
            continue
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise ValueError(f"{path}:{number}: {len(row)} fields, the header has {width}")


_VTK_TYPES = {"Int8": "i1", "UInt8": "u1", "Int16": "i2", "UInt16": "u2", "Int32": "i4", "UInt32": "u4",
              "Int64": "i8", "UInt64": "u8", "Float32": "f4", "Float64": "f8"}


def read_vtp(path):
    """A VTK XML PolyData file (sedem's snapshots: appended raw data; also ascii and base64 inline arrays, not
    compressed files) as a dict: 'points' (n x 3), 'point_data', 'cell_data' and 'field_data' ({name: array}), and
    'lines' (m x 2 point indices) where the file has line cells."""
    with open(path, "rb") as f:
        data = f.read()
    appended = None
    start = data.find(b"<AppendedData")
    if start >= 0:
        underscore = data.find(b"_", data.find(b">", start) + 1)
        if underscore < 0:
            raise ValueError(f"{path}: no '_' opens the appended data")
        appended = memoryview(data)[underscore + 1:]
        data = data[:start] + b"</VTKFile>"
    root = ET.fromstring(data)
    if root.tag != "VTKFile" or root.get("compressor"):
        raise ValueError(f"{path}: not an uncompressed VTK XML file")
    order = ">" if root.get("byte_order") == "BigEndian" else "<"
    size_type = np.dtype(order + _VTK_TYPES.get(root.get("header_type", "UInt32"), "u4"))

    def values(element):
        name = element.get("Name", "?")
        if element.get("type") == "String":
            raw = values_of(element, np.dtype("u1"))
            return [s.decode() for s in bytes(raw).split(b"\0") if s]
        kind = _VTK_TYPES.get(element.get("type"))
        if kind is None:
            raise ValueError(f"{path}: array {name}: unknown type {element.get('type')}")
        array = values_of(element, np.dtype(order + kind))
        components = int(element.get("NumberOfComponents", "1"))
        return array.reshape(-1, components) if components > 1 else array

    def values_of(element, dtype):
        encoding = element.get("format")
        if encoding == "appended" and appended is not None:
            offset = int(element.get("offset"))
            if offset + size_type.itemsize > len(appended):
                raise ValueError(f"{path}: array {element.get('Name')}: offset past the end (truncated file?)")
            nbytes = int(np.frombuffer(appended, size_type, 1, offset)[0])
            if offset + size_type.itemsize + nbytes > len(appended):
                raise ValueError(f"{path}: array {element.get('Name')}: runs past the end (truncated file?)")
            return np.frombuffer(appended, dtype, nbytes // dtype.itemsize, offset + size_type.itemsize).copy()
        if encoding == "ascii":  # numbers; a String array as its character codes, each string ending in 0
            return np.array([float(v) for v in (element.text or "").split()]).astype(dtype)
        if encoding == "binary":
            raw = base64.b64decode("".join((element.text or "").split()))
            nbytes = int(np.frombuffer(raw, size_type, 1)[0])
            return np.frombuffer(raw, dtype, nbytes // dtype.itemsize, size_type.itemsize).copy()
        raise ValueError(f"{path}: array {element.get('Name')}: unsupported format {encoding}")

    piece = root.find("./*/Piece")
    if piece is None:
        raise ValueError(f"{path}: no <Piece>")
    n = int(piece.get("NumberOfPoints", "0"))
    points = piece.find("./Points/DataArray")
    out = {"points": values(points).reshape(n, 3) if points is not None else np.zeros((0, 3))}
    for group, key in (("PointData", "point_data"), ("CellData", "cell_data")):
        out[key] = {e.get("Name"): values(e) for e in piece.findall(f"./{group}/DataArray")}
    out["field_data"] = {e.get("Name"): values(e) for e in root.findall("./*/FieldData/DataArray")}
    lines = {e.get("Name"): values(e) for e in piece.findall("./Lines/DataArray")}
    if "connectivity" in lines:
        out["lines"] = np.asarray(lines["connectivity"], dtype=np.int64).reshape(-1, 2)
    return out


def read_pvd(path):
    """[(time [s], absolute .vtp path)] of a .pvd collection, by time; of several files at one time, the last."""
    root = ET.parse(path).getroot()
    by_time = {}
    for e in root.iter("DataSet"):
        by_time[float(e.get("timestep"))] = os.path.join(os.path.dirname(os.path.abspath(path)), e.get("file"))
    return sorted(by_time.items())


def _stream(directory, name):
    """The finished file, else its .part stream (a run that is still going or was interrupted), else None."""
    for candidate in (name, name + ".part"):
        path = os.path.join(directory, candidate)
        if os.path.isfile(path):
            return path
    return None


class RunDir:
    """One run directory (`sedem run` / `sedem resume`). Every table is read on first use and kept."""

    def __init__(self, directory):
        if not os.path.isdir(directory):
            raise FileNotFoundError(f"{directory}: no such run directory")
        self.directory = os.path.abspath(directory)
        self._cache = {}
        self._units = {}

    def _table(self, name, required=True):
        if name not in self._cache:
            path = _stream(self.directory, name)
            if path is None:
                if required:
                    raise FileNotFoundError(f"{self.directory}: no {name} (nor {name}.part)")
                return None
            frame, units = read_csv(path)
            self._units.update(units)
            self._cache[name] = frame
        return self._cache[name]

    @property
    def timeseries(self):
        """timeseries.csv: one row per output time."""
        return self._table("timeseries.csv")

    @property
    def tracks(self):
        """tracks.csv: the tracked particles, one row per particle and output time."""
        return self._table("tracks.csv")

    @property
    def particles(self):
        """particles_final.csv: every particle at the end (absent before the run has finished)."""
        return self._table("particles_final.csv")

    @property
    def profiles(self):
        """{time [s]: DataFrame} of profiles/profile_<t>.csv."""
        if "profiles" not in self._cache:
            out = {}
            folder = os.path.join(self.directory, "profiles")
            for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
                m = re.fullmatch(r"profile_(.+)\.csv", name)
                if m:
                    frame, units = read_csv(os.path.join(folder, name))
                    self._units.update(units)
                    out[float(m.group(1))] = frame
            self._cache["profiles"] = dict(sorted(out.items()))
        return self._cache["profiles"]

    @property
    def summary(self):
        """summary.json as a dict (absent before the run has finished)."""
        if "summary" not in self._cache:
            with open(os.path.join(self.directory, "summary.json")) as f:
                self._cache["summary"] = json.load(f)
        return self._cache["summary"]

    @property
    def scenario(self):
        """The resolved scenario (scenario.resolved.toml) as a dict."""
        import tomllib  # Python 3.11
        with open(os.path.join(self.directory, "scenario.resolved.toml"), "rb") as f:
            return tomllib.load(f)

    @property
    def snapshots(self):
        """[(time [s], path)] of snapshots.pvd."""
        path = os.path.join(self.directory, "snapshots.pvd")
        return read_pvd(path) if os.path.isfile(path) else []

    def snapshot(self, index):
        """Snapshot `index` (negative from the end) as numpy arrays: 'time' [s], 'points' (n x 3) [m] and the point
        arrays of the .vtp by name (radius, velocity, species, contacts, ...)."""
        time, path = self.snapshots[index]
        vtp = read_vtp(path)
        out = {"time": time, "points": vtp["points"]}
        out.update(vtp["point_data"])
        return out

    @property
    def units(self):
        """{column: unit} of every table read so far and of summary.json's own "units" (when written); reads the
        time series, tracks and final particles first."""
        for name in ("timeseries.csv", "tracks.csv", "particles_final.csv"):
            self._table(name, required=False)
        units = dict(self._units)
        if os.path.isfile(os.path.join(self.directory, "summary.json")):
            units.update({k: v for k, v in self.summary.get("units", {}).items() if k not in units})
        return units

    def __repr__(self):
        return f"sedem.RunDir({self.directory!r})"


class SweepDir:
    """One sweep directory (`sedem sweep`): sweep.json, sweep.csv (one row per finished member), ensemble.csv."""

    def __init__(self, directory):
        self.directory = os.path.abspath(directory)
        with open(os.path.join(self.directory, "sweep.json")) as f:
            self.definition = json.load(f)
        self._units = {}

    def _table(self, name):
        frame, units = read_csv(os.path.join(self.directory, name))
        self._units.update(units)
        return frame

    @property
    def members(self):
        """sweep.csv: the swept keys, the seed, the member's directory (`member`) and its summary numbers."""
        return self._table("sweep.csv")

    @property
    def ensemble(self):
        """ensemble.csv: per parameter point n and the mean, std and 95 % half-width of every number."""
        return self._table("ensemble.csv")

    def member(self, index):
        """The RunDir of member `index` (a row of members)."""
        row = self.members.iloc[index]
        return RunDir(os.path.join(self.directory, str(row["member"])))

    @property
    def units(self):
        self.members
        return dict(self._units)

    def __repr__(self):
        return f"sedem.SweepDir({self.directory!r})"


def load(directory):
    """A SweepDir if the directory holds sweep.json, else a RunDir."""
    if os.path.isfile(os.path.join(directory, "sweep.json")):
        return SweepDir(directory)
    return RunDir(directory)


def _binary(binary):
    if binary:
        return binary
    if os.environ.get("SEDEM_BINARY"):
        return os.environ["SEDEM_BINARY"]
    here = os.path.dirname(os.path.abspath(__file__))
    for candidate in (os.path.join(here, "..", "..", "sedem"), os.path.join(here, "..", "..", "build", "sedem")):
        if os.access(candidate, os.X_OK):
            return os.path.normpath(candidate)
    return "sedem"  # on PATH


def run(scenario, output, sets=None, threads=None, force=False, quiet=True, binary=None, fixed_threads=False):
    """Runs `sedem run SCENARIO --output OUTPUT [--set key=value ...]` and returns its RunDir.

    sets: {dotted key: value} (values written as TOML: numbers, booleans, strings, lists). threads: the most threads
    (the run steps on fewer where they are faster; summary["thread_seconds"] says how long on each), exactly that
    many with fixed_threads; the results are the same bit for bit. The binary is `binary`,
    else $SEDEM_BINARY, else the build beside this package, else `sedem` on PATH. Raises RuntimeError with sedem's
    message when the run fails (exit status 1: a fault; 2: bad input, nothing written)."""
    args = [_binary(binary), "run", str(scenario), "--output", str(output)]
    for key, value in (sets or {}).items():
        args += ["--set", f"{key}={_toml(value)}"]
    if threads:
        args += ["--threads", str(threads)]
    if fixed_threads:
        args.append("--fixed-threads")
    if force:
        args.append("--force")
    if quiet:
        args.append("--quiet")
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"sedem run exited with status {done.returncode}:\n{done.stderr.strip()}")
    return RunDir(output)


def _toml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)
