"""Tests of `sedem view DIR` (python/sedem/view.py): one self-contained view.html, which headless Chromium draws with
the spheres where the snapshot has them, and whose time slider (the URL hash #frame=K) changes the frame. Run by
ctest (Python.View, label app); without Chromium the browser checks are skipped with a message that ctest reports
as a skip."""
import base64
import json
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import sedem

SOURCE = os.environ.get("SEDEM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
DEMO = os.path.join(SOURCE, "examples", "demo.toml")
WINDOW = (500, 900)  # width, height [px]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def page_data(html):
    m = re.search(r'<script id="sedem-data" type="application/json">(.*?)</script>', html, re.S)
    return json.loads(m.group(1))


def f32(b64):
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


class View(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.demo = sedem.run(DEMO, os.path.join(cls.tmp.name, "demo"),
                            sets={"run.duration": 0.02, "output.snapshot_interval": 0.01}, threads=1)
        binary = os.environ.get("SEDEM_BINARY", "sedem")
        cls.done = subprocess.run([binary, "view", cls.demo.directory], capture_output=True, text=True)
        cls.path = os.path.join(cls.demo.directory, "view.html")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def setUp(self):
        if self.done.returncode != 0 and "three.js is not vendored" in self.done.stderr:
            self.skipTest(f"SKIPPED: three.js not vendored in this build: {self.done.stderr.strip()}")
        self.assertEqual(self.done.returncode, 0, self.done.stderr)

    def test_one_self_contained_file_with_every_snapshot_and_array(self):
        with open(self.path, encoding="utf-8") as f:
            html = f.read()
        self.assertNotRegex(html, r"<script[^>]* src=", "the page loads a script from elsewhere")
        self.assertNotRegex(html, r"<link[^>]* href=")
        three = re.search(r'<script id="three-js" type="text/plain">(.*?)</script>', html, re.S).group(1)
        self.assertIn("Copyright", base64.b64decode(three).decode()[:400])  # three.js with its licence header
        data = page_data(html)
        run = sedem.load(self.demo.directory)
        self.assertEqual(len(data["frames"]), len(run.snapshots))  # t = 0, 0.01, 0.02
        names = {a["name"] for a in data["arrays"]}
        for name in ("contacts", "pressure", "radius", "species", "id", "|velocity|", "velocity_z", "|force|",
                     "stress_mean"):
            self.assertIn(name, names)
        self.assertEqual({a["name"]: a["unit"] for a in data["arrays"]}["pressure"], "Pa")
        last, snap = data["frames"][-1], run.snapshot(-1)
        np.testing.assert_array_equal(f32(last["position"]).reshape(-1, 3), snap["points"].astype("<f4"))
        np.testing.assert_array_equal(f32(last["values"]["contacts"]), snap["contacts"].astype("<f4"))
        self.assertEqual(last["time"], snap["time"])

    def screenshot(self, fragment, name):
        browser = chromium()
        if browser is None:
            self.skipTest("SKIPPED: chromium not found (Debian: apt-get install chromium): view.html not drawn")
        out = os.path.join(self.tmp.name, name)
        url = "file://" + os.path.abspath(self.path) + "#" + fragment
        args = [browser, "--headless", "--no-sandbox", "--disable-dev-shm-usage", "--hide-scrollbars",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
                "--virtual-time-budget=20000",
                f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--screenshot={out}",
                f"--user-data-dir={os.path.join(self.tmp.name, 'profile')}", url]
        done = subprocess.run(args, capture_output=True, text=True, timeout=180)
        self.assertTrue(os.path.isfile(out), f"no screenshot: {done.stderr[-2000:]}")
        import matplotlib.image
        return matplotlib.image.imread(out)[..., :3]

    def expect_frame_drawn(self, image, frame, box):
        """Every sphere's centre pixel is coloured; pixels inside the box away from every sphere are white."""
        rows, cols = image.shape[:2]
        self.assertEqual((cols, rows), WINDOW)
        W, H = box["width"], box["height"]
        scale = min(cols / W, rows / H)
        xyz = f32(frame["position"]).reshape(-1, 3).astype(float)
        radius = f32(frame["radius"]).astype(float)
        px = cols / 2 + (xyz[:, 0] - W / 2) * scale
        py = rows / 2 - (xyz[:, 2] - H / 2) * scale
        white = np.all(image > 0.97, axis=2)
        centres = white[np.clip(py.astype(int), 0, rows - 1), np.clip(px.astype(int), 0, cols - 1)]
        self.assertFalse(centres.any(), f"{centres.sum()} of {len(centres)} sphere centres are drawn white")
        grid_r, grid_c = np.mgrid[0:rows, 0:cols]
        near = np.zeros((rows, cols), bool)
        for c, r, rad in zip(px, py, radius * scale + 2.5):
            r0, r1 = max(0, int(r - rad)), min(rows, int(r + rad) + 2)
            c0, c1 = max(0, int(c - rad)), min(cols, int(c + rad) + 2)
            near[r0:r1, c0:c1] |= (grid_c[r0:r1, c0:c1] + 0.5 - c) ** 2 + (grid_r[r0:r1, c0:c1] + 0.5 - r) ** 2 < rad ** 2
        left, right = cols / 2 - W / 2 * scale + 4, cols / 2 + W / 2 * scale - 4
        top, bottom = rows / 2 - H / 2 * scale + 4, rows / 2 + H / 2 * scale - 4
        interior = (grid_c > left) & (grid_c < right) & (grid_r > top) & (grid_r < bottom)
        empty = interior & ~near
        self.assertGreater(empty.sum(), 1000)
        self.assertGreater(white[empty].mean(), 0.999, "pixels away from every sphere are not background")
        return near

    def test_chromium_draws_the_spheres_and_the_slider_changes_the_frame(self):
        with open(self.path, encoding="utf-8") as f:
            data = page_data(f.read())
        first = self.screenshot("frame=0&camera=front&ui=0", "first.png")
        last_index = len(data["frames"]) - 1
        last = self.screenshot(f"frame={last_index}&camera=front&ui=0", "last.png")
        near_first = self.expect_frame_drawn(first, data["frames"][0], data["box"])
        near_last = self.expect_frame_drawn(last, data["frames"][last_index], data["box"])
        self.assertGreater(np.abs(first - last).max(axis=2).mean(), 0.01, "the two frames look the same")
        self.assertFalse(np.array_equal(near_first, near_last))

    def test_the_slab_cut_hides_the_spheres_outside_it(self):
        with open(self.path, encoding="utf-8") as f:
            data = page_data(f.read())
        frame = data["frames"][-1]
        cut = self.screenshot("frame=2&camera=front&ui=0&slab=0.2", "slab.png")
        y = f32(frame["position"]).reshape(-1, 3)[:, 1].astype(float)
        kept = dict(frame)
        keep = np.abs(y - data["box"]["width"] / 2) < 0.1 * data["box"]["width"]
        self.assertLess(keep.sum(), 0.5 * len(keep))
        kept["position"] = base64.b64encode(f32(frame["position"]).reshape(-1, 3)[keep].tobytes()).decode()
        kept["radius"] = base64.b64encode(f32(frame["radius"])[keep].tobytes()).decode()
        self.expect_frame_drawn(cut, kept, data["box"])  # background where only particles outside the slab are


if __name__ == "__main__":
    unittest.main()
