"""A first session with sedem from Python: run the demo for 0.05 s through the command line, load the run, look
at it; then step the same case in this process through the compiled engine (sedem._core) and compare. Runs
without a display (figures to PNG). From the repository root, after `make`:

    PYTHONPATH=python python3 examples/python/quickstart.py [OUTPUT_DIR]
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import sedem  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else "output/python-quickstart"

# 1. Run a small case (the demo's 764 particles for 0.05 s, one thread) and load its directory.
run = sedem.run("examples/demo.toml", out, sets={"run.duration": 0.05, "output.snapshot_interval": 0.025},
                threads=1, force=True)
series = run.timeseries
print(f"{len(series)} time-series rows to t = {series['time'].iloc[-1]:.4g} s; "
      f"{run.summary['particles']} particles, {run.summary['steps']} steps")

# 2. The kinetic energy and the mean coordination against time.
fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
a.semilogy(series["time"], series["kinetic_energy"])
a.set(xlabel="t [s]", ylabel=f"kinetic energy [{run.units.get('kinetic_energy', 'J')}]")
b.plot(series["time"], series["mean_coordination"])
b.set(xlabel="t [s]", ylabel="mean coordination")
fig.tight_layout()
os.makedirs(f"{out}/figures", exist_ok=True)
fig.savefig(f"{out}/figures/quickstart_series.png", dpi=100)

# 3. The last snapshot as numpy arrays: a side view of a slab through the middle of the box.
snap = run.snapshot(-1)
x, y, z = snap["points"].T
width = run.scenario["domain"]["width"]
slab = abs(y - width / 2) < 2 * snap["radius"].max()
fig, ax = plt.subplots(figsize=(4, 6))
ax.scatter(1e3 * x[slab], 1e3 * z[slab], s=4, c=snap["contacts"][slab], cmap="viridis")
ax.set(xlabel="x [mm]", ylabel="z [mm]", title=f"t = {snap['time']:.3g} s, slab |y - W/2| < 2 r_max", aspect="equal")
fig.tight_layout()
fig.savefig(f"{out}/figures/quickstart_packing.png", dpi=100)

# 4. The final particles as a DataFrame.
print(run.particles[["id", "radius", "z", "contacts"]].describe().loc[["count", "mean", "max"]])

# 5. The same case stepped in this process (the compiled engine, built by `make`): the same bits as `sedem run`.
try:
    system = sedem.System("examples/demo.toml")
except ImportError as e:  # a build without the module (PYTHON_MODULE=OFF)
    print(f"skipping the in-process engine: {e}")
else:
    system.run_until(0.05)
    arrays = system.arrays
    same = (arrays["z"] == run.particles.sort_values("id")["z"].to_numpy()[arrays["id"]]).all()
    print(f"in process: t = {system.time:.4g} s after {system.steps} steps, kinetic energy "
          f"{system.kinetic_energy:.4g} J; final heights bitwise those of the CLI run: {bool(same)}")
    if not same:
        sys.exit("the in-process engine disagrees with `sedem run`")
