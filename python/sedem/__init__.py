"""sedem from Python: load a run or a sweep directory, drive the command line.

    import sedem
    run = sedem.load("output/demo")          # a run directory
    run.timeseries["kinetic_energy"]         # pandas DataFrames; run.units["kinetic_energy"] == "J"
    run.snapshot(-1)["points"]               # numpy arrays of the last snapshot
    sweep = sedem.load("output/sweep")       # a sweep directory: sweep.members, sweep.ensemble, sweep.member(0)
    run = sedem.run("examples/demo.toml", "output/demo", sets={"run.duration": 0.05}, threads=1)

The engine itself runs in the process through the compiled module (see sedem.engine):

    system = sedem.System({"domain": {...}, "species": [...], ...})   # or a .toml path
    system.run_until(0.01); system.arrays["z"]                        # numpy views, no copies

Column names drop the unit that the file's header gives as `name[unit]` (the unit goes to `.units`); files
written before the headers carried units load the same, with no units known.
"""
from .engine import Scenario, System, core, to_toml  # noqa: F401
from .files import RunDir, SweepDir, load, run, read_csv, read_pvd, read_vtp, split_unit  # noqa: F401

__all__ = ["load", "run", "RunDir", "SweepDir", "read_csv", "read_pvd", "read_vtp", "split_unit", "Scenario",
           "System", "core", "to_toml"]
__version__ = "0.1.0"
