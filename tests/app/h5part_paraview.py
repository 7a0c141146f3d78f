#!/usr/bin/python3
"""ctest App.H5PartInParaView: a small rotating run with [output] h5part = true, then ParaView's own H5Part reader
(pvpython, under xvfb-run when there is no display) opens snapshots.h5part: every point array of the .vtp snapshots
must be there with its components, at every snapshot time. Exit status 77 (ctest: skipped) without pvpython.

Environment: SEDEM_BINARY (the sedem executable), SEDEM_SOURCE_DIR (the source tree, for examples/demo.toml)."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.environ.get("SEDEM_SOURCE_DIR", "."), "python"))

SKIP = 77
# Run by pvpython: prints what the reader gives, as JSON on the last line of stdout.
CHECK = r"""
import json, sys
from paraview import simple, servermanager
reader = simple.OpenDataFile(sys.argv[1])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
out = {"reader": reader.GetXMLName(), "times": times, "steps": []}
for t in times:
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    if data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    pd = data.GetPointData()
    arrays = {pd.GetArrayName(k): pd.GetArray(k).GetNumberOfComponents() for k in range(pd.GetNumberOfArrays())}
    bounds = data.GetBounds()
    out["steps"].append({"points": data.GetNumberOfPoints(), "arrays": arrays, "bounds": list(bounds),
                         "z0": data.GetPoint(0)[2] if data.GetNumberOfPoints() else None})
print(json.dumps(out))
"""


def main():
    pvpython = shutil.which("pvpython")
    if pvpython is None:
        print("SKIPPED: pvpython not found (Debian: apt-get install paraview): snapshots.h5part is not opened in "
              "ParaView here (tests/app/test_h5part.cpp checks its layout)")
        return SKIP
    import numpy as np
    import sedem
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        demo = os.path.join(os.environ["SEDEM_SOURCE_DIR"], "examples", "demo.toml")
        run = sedem.run(demo, out, sets={"run.duration": 0.02, "output.snapshot_interval": 0.01,
                                         "output.h5part": True, "contact.rotation": True}, threads=1,
                        binary=os.environ["SEDEM_BINARY"])
        script = os.path.join(tmp, "check.py")
        with open(script, "w") as f:
            f.write(CHECK)
        command = [pvpython, "--force-offscreen-rendering", script, os.path.join(out, "snapshots.h5part")]
        if not os.environ.get("DISPLAY") and shutil.which("xvfb-run"):
            command = ["xvfb-run", "-a"] + command
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        if done.returncode != 0 or not done.stdout.strip():
            print(f"pvpython failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
            return 1
        got = json.loads(done.stdout.strip().splitlines()[-1])
        snapshots = run.snapshots
        failures = []
        if not np.array_equal(np.array(got["times"]), np.array([t for t, _ in snapshots])):
            failures.append(f"times {got['times']}, the .pvd has {[t for t, _ in snapshots]}")
        for k, (step, (time, _)) in enumerate(zip(got["steps"], snapshots)):
            vtp = run.snapshot(k)
            n = len(vtp["radius"])
            expected = {name: (1 if np.ndim(v) == 1 else np.shape(v)[1]) for name, v in vtp.items()
                        if name not in ("time", "points")}
            if step["points"] != n:
                failures.append(f"step {k}: {step['points']} points, the .vtp has {n}")
            missing = {a: c for a, c in expected.items() if step["arrays"].get(a) != c}
            if missing:
                failures.append(f"step {k} (t = {time}): arrays {missing} (name: components) are not in ParaView's "
                                f"reading, which has {step['arrays']}")
            points = vtp["points"]
            lo, hi = points.min(axis=0), points.max(axis=0)
            if not np.allclose(step["bounds"], [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]], rtol=0, atol=1e-12):
                failures.append(f"step {k}: bounds {step['bounds']}, the .vtp's points span {lo} .. {hi}")
        for name in ("angular_velocity", "stress", "force", "velocity"):
            if got["steps"] and got["steps"][-1]["arrays"].get(name) is None:
                failures.append(f"no array {name} in the last step")
        if failures:
            print("snapshots.h5part in ParaView's reader (" + got["reader"] + "):\n  " + "\n  ".join(failures))
            return 1
        print(f"ParaView's {got['reader']} read {len(got['steps'])} steps with arrays "
              f"{sorted(got['steps'][-1]['arrays'])}")
        return 0


if __name__ == "__main__":
    sys.exit(main())
