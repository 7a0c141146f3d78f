"""`sedem view DIR`: DIR/view.html, one self-contained file that shows a run's snapshots in a browser (three.js).

The page holds three.js (vendored at build time: build/python/sedem/vendor/three.module.min.js, from npm) and the
snapshots as base64 Float32 arrays, so it opens from disk with no server and no network. It draws each particle as
an instanced sphere, with a time slider over the snapshots, colouring by any point array (a menu; an n-component
array by its magnitude or a component), a slab cut |y - y_mid| < thickness / 2 and a piston plane where the run has
one. The URL hash selects a state, e.g. view.html#frame=3&color=pressure&slab=0.2&camera=front&ui=0 (camera=front:
an orthographic view along +y that fits the box; ui=0 hides the controls).

    python3 -m sedem.view DIR [--max-frames N] [--three FILE]
"""
import argparse
import base64
import json
import os
import sys

import numpy as np

from .files import RunDir

THREE_VERSION = "0.170.0"  # the version CMake installs from npm (SEDEM_THREE_VERSION)
HERE = os.path.dirname(os.path.abspath(__file__))
VENDORED = os.path.join(HERE, "vendor", "three.module.min.js")
TEMPLATE = os.path.join(HERE, "view_template.html")
UNITS = {"radius": "m", "species": "1", "id": "1", "velocity": "m/s", "contacts": "1", "pressure": "Pa",
         "force": "N", "angular_velocity": "rad/s", "stress": "Pa"}


def three_js(path=None):
    """The text of three.module.min.js: `path`, else $SEDEM_THREE_JS, else the build's vendored copy.
    FileNotFoundError saying how to get it when there is none."""
    for given, what in ((path, "--three"), (os.environ.get("SEDEM_THREE_JS"), "SEDEM_THREE_JS")):
        if given and not os.path.isfile(given):
            raise FileNotFoundError(f"{what} {given}: no such file (expected three.module.min.js)")
    for candidate in (path, os.environ.get("SEDEM_THREE_JS"), VENDORED):
        if candidate and os.path.isfile(candidate):
            with open(candidate, encoding="utf-8") as f:
                return f.read()
    raise FileNotFoundError(
        f"three.js is not vendored in this build ({VENDORED} is missing): the build installs it with npm "
        f"(`npm install three@{THREE_VERSION}`, which needs the npm registry or its offline cache); reconfigure "
        f"with network (cmake -S . -B build), or pass --three PATH/three.module.min.js (or set SEDEM_THREE_JS)")


def _b64(values):
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode("ascii")


def colour_arrays(snapshot):
    """{menu name: (values, unit)} of a snapshot: each 1-component point array, and of an n-component one its
    magnitude and components (velocity: |velocity|, velocity_x, _y, _z; stress: its mean tr/3 and zz)."""
    out = {}
    for name, values in snapshot.items():
        if name in ("time", "points"):
            continue
        v = np.asarray(values, dtype=float)
        unit = UNITS.get(name, "")
        if v.ndim == 1:
            out[name] = (v, unit)
        elif v.shape[1] == 3:
            out[f"|{name}|"] = (np.linalg.norm(v, axis=1), unit)
            for k, axis in enumerate("xyz"):
                out[f"{name}_{axis}"] = (v[:, k], unit)
        elif v.shape[1] == 9:
            out[f"{name}_mean"] = ((v[:, 0] + v[:, 4] + v[:, 8]) / 3.0, unit)
            out[f"{name}_zz"] = (v[:, 8], unit)
        else:
            for k in range(v.shape[1]):
                out[f"{name}_{k}"] = (v[:, k], unit)
    return out


def view_data(run, max_frames=100):
    """The page's data: the box, the species names, the colour arrays with their ranges over the frames, and per
    frame its time, positions, radii and arrays (base64 little-endian Float32)."""
    count = len(run.snapshots)
    if count == 0:
        raise FileNotFoundError(f"{run.directory}: no snapshots.pvd (or it lists no snapshot): nothing to view")
    indices = list(range(count)) if count <= max_frames else sorted(
        {int(round(k * (count - 1) / (max_frames - 1))) for k in range(max_frames)})
    scenario = run.scenario if os.path.isfile(os.path.join(run.directory, "scenario.resolved.toml")) else {}
    domain = scenario.get("domain", {})
    frames, ranges, units = [], {}, {}
    top = float(domain.get("height") or 0.0)
    width = float(domain.get("width") or 0.0)
    piston = None
    try:
        ts = run.timeseries
        if "piston_position" in ts and np.isfinite(ts["piston_position"]).any():
            ok = np.isfinite(ts["piston_position"].to_numpy())
            piston = (ts["time"].to_numpy()[ok], ts["piston_position"].to_numpy()[ok])
    except FileNotFoundError:
        pass
    for k in indices:
        snap = run.snapshot(k)
        points = np.asarray(snap["points"], dtype=float)
        radius = np.asarray(snap["radius"], dtype=float)
        if len(radius):
            top = max(top, float(np.max(points[:, 2] + radius)))
            width = width or float(np.max(points[:, :2] + radius[:, None]))
        arrays = colour_arrays(snap)
        frame = {"index": k, "time": float(snap["time"]), "count": int(len(radius)), "position": _b64(points),
                 "radius": _b64(radius), "values": {}}
        for name, (values, unit) in arrays.items():
            frame["values"][name] = _b64(values)
            finite = values[np.isfinite(values)]
            lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
            if name in ranges:
                lo, hi = min(lo, ranges[name][0]), max(hi, ranges[name][1])
            ranges[name] = (lo, hi)
            units[name] = unit
        if piston is not None:
            frame["piston"] = float(np.interp(frame["time"], *piston))
        frames.append(frame)
    if piston is not None:
        top = max(top, float(np.max(piston[1])))
    names = [s.get("name", f"species {i}") for i, s in enumerate(scenario.get("species", []) or [])]
    arrays = [{"name": n, "unit": units[n], "range": list(ranges[n])} for n in ranges]
    return {"title": os.path.basename(run.directory.rstrip(os.sep)), "box": {"width": width, "height": top},
            "species_names": names, "arrays": arrays, "snapshots": count, "frames": frames}


def write_view(directory, max_frames=100, three_path=None):
    """Writes directory/view.html (through a temporary name); returns its path."""
    run = RunDir(directory)
    three = three_js(three_path)
    data = view_data(run, max_frames)
    with open(TEMPLATE, encoding="utf-8") as f:
        page = f.read()
    # The data as JSON inside a script element: "</" never closes it early ("<\/" is the same JSON string).
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    page = page.replace("@SEDEM_TITLE@", data["title"].replace("&", "&amp;").replace("<", "&lt;"))
    page = page.replace("@SEDEM_THREE_BASE64@", base64.b64encode(three.encode("utf-8")).decode("ascii"))
    page = page.replace("@SEDEM_DATA_JSON@", payload)
    path = os.path.join(run.directory, "view.html")
    tmp = path + ".tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(page)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description="Write DIR/view.html: the run's snapshots in a browser (three.js)")
    parser.add_argument("run_dir", help="run directory (snapshots.pvd, snapshots/*.vtp)")
    parser.add_argument("--max-frames", type=int, default=100,
                        help="at most this many snapshots, evenly spread, the first and the last included "
                             "(default 100)")
    parser.add_argument("--three", help="three.module.min.js to embed (default: the build's vendored copy)")
    args = parser.parse_args(argv)
    if args.max_frames < 2:
        print(f"sedem view: error: --max-frames {args.max_frames}: expected at least 2", file=sys.stderr)
        return 2
    try:
        path = write_view(args.run_dir, args.max_frames, args.three)
    except (OSError, ValueError, KeyError) as e:
        print(f"sedem view: error: {e}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
