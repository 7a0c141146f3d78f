"""Tests of the Python package (python/sedem): the readers, a run and a sweep loaded from real sedem outputs, the
quickstart example. Run by ctest (label app) with SEDEM_BINARY and SEDEM_SOURCE_DIR set."""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import sedem

SOURCE = os.environ.get("SEDEM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
DEMO = os.path.join(SOURCE, "examples", "demo.toml")


class Readers(unittest.TestCase):
    def test_units_come_off_the_column_names(self):
        self.assertEqual(sedem.split_unit("time[s]"), ("time", "s"))
        self.assertEqual(sedem.split_unit("coordination[1]"), ("coordination", "1"))
        self.assertEqual(sedem.split_unit("time"), ("time", None))
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "t.csv.part")
            with open(path, "w") as f:
                f.write("time[s],z[m],label\n0,1.5,a\n0.1,1.25,b\n0.2,1.")  # a stream cut inside its last row
            frame, units = sedem.read_csv(path)
        self.assertEqual(list(frame.columns), ["time", "z", "label"])
        self.assertEqual(units, {"time": "s", "z": "m"})
        self.assertEqual(len(frame), 2)
        self.assertEqual(frame["z"].iloc[-1], 1.25)


class Runs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.demo = sedem.run(DEMO, os.path.join(cls.tmp.name, "demo"), sets={"run.duration": 0.01}, threads=1)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_a_run_loads_whole(self):
        run = sedem.load(self.demo.directory)
        self.assertIsInstance(run, sedem.RunDir)
        series = run.timeseries
        self.assertTrue(np.all(np.diff(series["time"]) > 0))
        self.assertEqual(series["time"].iloc[-1], 0.01)  # the run ends exactly at its duration
        self.assertEqual(len(run.particles), run.summary["particles"])
        self.assertEqual(run.summary["steps"], series["steps"].iloc[-1])
        snap = run.snapshot(-1)
        self.assertEqual(snap["points"].shape, (run.summary["particles"], 3))
        self.assertEqual(snap["radius"].shape, (run.summary["particles"],))
        # The last snapshot and the final particles are the same state (ids in the same order).
        np.testing.assert_allclose(snap["points"][:, 2], run.particles["z"], rtol=1e-6)
        self.assertEqual(set(run.tracks["id"]), set(run.scenario["output"]["track"]))
        self.assertIn(0.01, run.profiles)

    def test_fixed_threads_step_on_exactly_that_many(self):
        run = sedem.run(DEMO, os.path.join(self.tmp.name, "fixed"), sets={"run.duration": 0.002}, threads=2,
                        fixed_threads=True)
        self.assertEqual(run.summary["threads"], 2)
        self.assertNotIn("thread_seconds", run.summary)  # nothing chosen
        self.assertEqual(run.timeseries["time"].iloc[-1], 0.002)

    def test_bad_input_raises_with_sedems_message(self):
        with self.assertRaises(RuntimeError) as caught:
            sedem.run(DEMO, os.path.join(self.tmp.name, "bad"), sets={"material.density": -1})
        self.assertIn("density", str(caught.exception))
        self.assertFalse(os.path.exists(os.path.join(self.tmp.name, "bad")))

    def test_a_sweep_loads_its_members_and_ensemble(self):
        out = os.path.join(self.tmp.name, "sweep")
        binary = os.environ.get("SEDEM_BINARY", "sedem")
        subprocess.run([binary, "sweep", DEMO, "--set", "run.duration=0.004", "--set", "material.adhesion=0,0.001",
                        "--seeds", "2", "--jobs", "1", "--threads-per-job", "1", "--output", out],
                       check=True, capture_output=True)
        sweep = sedem.load(out)
        self.assertIsInstance(sweep, sedem.SweepDir)
        self.assertEqual(len(sweep.members), 4)
        self.assertEqual(len(sweep.ensemble), 2)
        self.assertTrue((sweep.ensemble["n"] == 2).all())
        member = sweep.member(0)
        self.assertEqual(member.summary["steps"], sweep.members["steps"].iloc[0])

    def test_the_quickstart_example_runs_headless(self):
        out = os.path.join(self.tmp.name, "quickstart")
        env = dict(os.environ, MPLBACKEND="Agg")
        subprocess.run([sys.executable, os.path.join(SOURCE, "examples", "python", "quickstart.py"), out],
                       check=True, capture_output=True, cwd=SOURCE, env=env)
        import matplotlib.image
        for name in ("quickstart_series.png", "quickstart_packing.png"):
            pixels = matplotlib.image.imread(os.path.join(out, "figures", name))
            self.assertGreater(np.std(pixels[..., :3]), 0.01, name)  # not blank


TINY = {"run": {"duration": 0.004, "seed": 3}, "domain": {"width": 5e-4, "height": 1e-3},
        "material": {"youngs_modulus": 1e6}, "species": [{"radius": 5e-5, "count": 40}],
        "output": {"track": [0, 7]}}


@unittest.skipUnless(os.environ.get("SEDEM_CORE_BUILT") == "1", "the build has no sedem._core (SEDEM_PYTHON=OFF)")
class Engine(unittest.TestCase):
    def test_a_system_steps_and_its_arrays_are_views(self):
        system = sedem.System(TINY)
        self.assertEqual(system.size, 40)
        z = system.arrays["z"]
        before = z.copy()
        system.step(200)
        self.assertEqual(system.steps, 200)
        self.assertFalse(np.array_equal(z, before))  # the same array, updated in place by the steps
        self.assertTrue(np.all(z < before))  # settling
        with self.assertRaises(ValueError):
            z[0] = 1.0  # read-only
        system.run_until(0.003)
        self.assertEqual(system.time, 0.003)

    def test_the_engine_in_python_gives_the_bits_of_sedem_run(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "tiny.toml")
            with open(path, "w") as f:
                f.write(sedem.to_toml(TINY))
            cli = sedem.run(path, os.path.join(d, "out"), threads=1)
            system = sedem.System(path)
            system.run_until(TINY["run"]["duration"])
            final = cli.particles.sort_values("id")
            arrays = system.arrays
            order = np.argsort(arrays["id"])
            for column in ("x", "y", "z"):  # written with 17 digits: bitwise
                np.testing.assert_array_equal(arrays[column][order], final[column].to_numpy(), err_msg=column)
            for column in ("vx", "vy", "vz"):  # written with 10 significant digits
                np.testing.assert_allclose(arrays[column][order], final[column].to_numpy(), rtol=1e-9, atol=1e-15,
                                           err_msg=column)
            self.assertEqual(system.steps, cli.summary["steps"])

    def test_bad_input_raises_value_error_naming_the_key(self):
        bad = dict(TINY, material={"youngs_modulus": -1})
        with self.assertRaises(ValueError) as caught:
            sedem.System(bad)
        self.assertIn("youngs_modulus", str(caught.exception))


class Install(unittest.TestCase):
    def test_pip_installs_the_package_without_an_index(self):
        with tempfile.TemporaryDirectory() as d:
            source = shutil.copytree(os.path.join(SOURCE, "python"), os.path.join(d, "python"),
                                     ignore=shutil.ignore_patterns("tests", "build", "*.egg-info", "__pycache__"))
            target = os.path.join(d, "site")
            subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-build-isolation", "--no-deps",
                            "--no-index", "--target", target, source], check=True, capture_output=True)
            done = subprocess.run([sys.executable, "-c", "import sedem; print(sedem.__file__)"], check=True,
                                  capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=target), cwd=d)
            self.assertTrue(done.stdout.strip().startswith(target), done.stdout)


if __name__ == "__main__":
    unittest.main()
