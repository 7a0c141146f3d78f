"""The engine in this process (the compiled module sedem._core, built by `make` into build/python/sedem):

    sc = sedem.Scenario({"run": {"duration": 0.01, "seed": 1}, "domain": {"width": 5e-4, "height": 1e-3},
                         "material": {"youngs_modulus": 1e6}, "species": [{"radius": 5e-5, "count": 40}]})
    system = sedem.System(sc)           # placed and built exactly as `sedem run` would (same seed, same bits)
    system.run_until(0.005)             # or system.step(100)
    z = system.arrays["z"]              # a read-only numpy view of the engine's array [m], updated by each step

A Scenario takes a dict (the scenario file's tables; `species` a list of tables), TOML text, or a file path, and is
validated as `sedem check` does it: bad input raises ValueError with sedem's messages.
"""
import glob
import importlib.machinery
import importlib.util
import os

_core = None


def core():
    """The compiled module: beside this package (a build, or an install that copied it), else in the build directory
    named by $SEDEM_CORE or beside $SEDEM_BINARY (build/python/sedem/_core*.so). ImportError if none is built."""
    global _core
    if _core is not None:
        return _core
    try:
        from . import _core as module  # noqa: F401
        _core = module
        return _core
    except ImportError:
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    places = [os.environ.get("SEDEM_CORE", "")]
    if os.environ.get("SEDEM_BINARY"):
        places.append(os.path.join(os.path.dirname(os.path.abspath(os.environ["SEDEM_BINARY"])), "python", "sedem"))
    places.append(os.path.join(here, "..", "..", "build", "python", "sedem"))
    for place in places:
        found = sorted(glob.glob(os.path.join(place, "_core*.so"))) if place and os.path.isdir(place) else (
            [place] if place and os.path.isfile(place) else [])
        if found:
            loader = importlib.machinery.ExtensionFileLoader("sedem._core", found[0])
            spec = importlib.util.spec_from_loader("sedem._core", loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
            _core = module
            return _core
    raise ImportError("sedem._core is not built: run `make` (it builds build/python/sedem/_core*.so with pybind11), "
                      "or set SEDEM_CORE to the module's path")


def to_toml(tables):
    """A scenario dict as TOML text: top-level tables, inline tables for nested dicts, an array of tables for
    lists of dicts (species)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v) if not isinstance(v, float) or v == v and abs(v) != float("inf") else (
                "nan" if v != v else ("inf" if v > 0 else "-inf"))
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise TypeError(f"cannot write {type(v).__name__} {v!r} as TOML")

    lines = []
    for name, table in tables.items():
        if isinstance(table, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {value(v)}" for k, v in table.items()]
        elif isinstance(table, (list, tuple)) and all(isinstance(t, dict) for t in table):
            for t in table:
                lines.append(f"[[{name}]]")
                lines += [f"{k} = {value(v)}" for k, v in t.items()]
        else:
            raise TypeError(f"scenario key {name!r}: expected a table (dict) or a list of tables")
        lines.append("")
    return "\n".join(lines)


def Scenario(source):
    """A validated scenario from a dict, TOML text or a path to a .toml file (ValueError with sedem's messages)."""
    if isinstance(source, dict):
        return core().Scenario.from_toml(to_toml(source), "<dict>")
    if isinstance(source, (str, os.PathLike)) and os.path.isfile(source):
        with open(source) as f:
            return core().Scenario.from_toml(f.read(), str(source))
    return core().Scenario.from_toml(str(source), "<text>")


def System(scenario):
    """The engine of a scenario (a Scenario, or anything Scenario() takes)."""
    if not isinstance(scenario, core().Scenario):
        scenario = Scenario(scenario)
    return core().System(scenario)
