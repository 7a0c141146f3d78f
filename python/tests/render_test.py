"""Tests of the sphere renders and the movie (python/sedem/render.py, `sedem plot --render`). Run by ctest
(Python.Render, label app) with SEDEM_BINARY and SEDEM_SOURCE_DIR set; the movie's checks are skipped, saying so,
where ffmpeg is not installed."""
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import sedem
import sedem.render as render

SOURCE = os.environ.get("SEDEM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
DEMO = os.path.join(SOURCE, "examples", "demo.toml")
WHITE = np.array([1.0, 1.0, 1.0])


class Renderer(unittest.TestCase):
    def test_spheres_cover_their_discs_and_nothing_else(self):
        points = np.array([[0.3, 0.5, 0.3], [0.7, 0.5, 0.6]])
        image, hit = render.render_spheres(points, np.array([0.1, 0.2]), np.array([[1, 0, 0], [0, 0, 1]]),
                                           extent=(0, 1, 0, 1), width=100)
        self.assertEqual(image.shape, (100, 100, 3))
        rows, cols = np.mgrid[0:100, 0:100]
        x, z = (cols + 0.5) / 100, 1 - (rows + 0.5) / 100
        inside = ((x - 0.3) ** 2 + (z - 0.3) ** 2 < 0.1 ** 2) | ((x - 0.7) ** 2 + (z - 0.6) ** 2 < 0.2 ** 2)
        np.testing.assert_array_equal(hit, inside)
        self.assertTrue(np.all(image[~hit] == WHITE))
        self.assertTrue(np.all(np.abs(image[hit] - WHITE).max(axis=1) > 0.05))
        # Red sphere at its centre pixel (row 70, column 30), blue at the other's; shading falls off to the rim.
        self.assertGreater(image[70, 30, 0], 3 * image[70, 30, 2])
        self.assertGreater(image[40, 70, 2], 3 * image[40, 70, 0])
        self.assertGreater(image[40, 70].sum(), image[40, 89].sum())

    def test_the_nearer_sphere_hides_the_farther(self):
        # Same x, z: the one at smaller y (nearer the camera, which looks along +y) is seen.
        points = np.array([[0.5, 0.8, 0.5], [0.5, 0.2, 0.5]])
        image, _ = render.render_spheres(points, np.array([0.3, 0.2]), np.array([[1, 0, 0], [0, 0, 1]]),
                                         extent=(0, 1, 0, 1), width=50)
        self.assertGreater(image[25, 25, 2], 3 * image[25, 25, 0])  # blue, the nearer, in the middle
        self.assertGreater(image[25, 12, 0], 3 * image[25, 12, 2])  # red beyond the blue one's rim

    def test_the_slab_keeps_the_centres_inside_it(self):
        points = np.array([[0, 0.49, 0], [0, 0.56, 0], [0, 0.44, 0], [0, 0.9, 0]])
        np.testing.assert_array_equal(render.slab_mask(points, 0.5, 0.2), [True, True, True, False])

    def test_evenly_spread_frames_keep_the_first_and_the_last(self):
        self.assertEqual(render.evenly(3, 6), [0, 1, 2])
        picked = render.evenly(100, 6)
        self.assertEqual((len(picked), picked[0], picked[-1]), (6, 0, 99))


class RenderedRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.demo = sedem.run(DEMO, os.path.join(cls.tmp.name, "demo"),
                            sets={"run.duration": 0.02, "output.snapshot_interval": 0.01}, threads=1)
        cls.binary = os.environ.get("SEDEM_BINARY", "sedem")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_a_snapshot_render_shows_the_slabs_spheres_where_they_are(self):
        run = sedem.load(self.demo.directory)
        scene = render.Scene(run, "contacts", 0.25, [0, 1, 2], 200)
        snap = run.snapshot(-1)
        image, hit = scene.image(snap)
        scale = 200 / scene.width  # [px/m]
        keep = render.slab_mask(snap["points"], scene.centre, scene.thickness)
        self.assertGreater(keep.sum(), 50)
        self.assertLess(keep.sum(), len(keep))  # the slab leaves particles out
        cols = np.floor(snap["points"][keep, 0] * scale).astype(int)
        rows = np.floor((scene.height - snap["points"][keep, 2]) * scale).astype(int)
        self.assertTrue(hit[rows, cols].all(), "a sphere of the slab is not drawn at its centre")
        self.assertTrue(np.all(np.abs(image[rows, cols] - WHITE).max(axis=1) > 0.05))
        # Background wherever no sphere of the slab reaches (farther than its radius plus a pixel from each).
        r_px = snap["radius"][keep] * scale + 1.5
        grid_r, grid_c = np.mgrid[0:image.shape[0], 0:image.shape[1]]
        near = np.zeros(hit.shape, bool)
        for c, r, rad in zip(cols + 0.5, rows + 0.5, r_px):
            near |= (grid_c + 0.5 - c) ** 2 + (grid_r + 0.5 - r) ** 2 < rad ** 2
        self.assertGreater((~near).sum(), 0.3 * near.size)
        self.assertTrue(np.all(image[~near] == WHITE), "pixels away from every sphere are not background")
        # Coloured by contacts: the spheres of two different contact numbers get different colours.
        values = snap["contacts"][keep]
        a, b = np.argmin(values), np.argmax(values)
        if values[a] != values[b]:
            self.assertFalse(np.allclose(scene.colouring.rgb(values[[a]]), scene.colouring.rgb(values[[b]])))

    def test_sedem_plot_render_writes_the_renders_and_the_movie(self):
        directory = self.demo.directory
        done = subprocess.run([self.binary, "plot", directory, "--render", "--color", "pressure"],
                              capture_output=True, text=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        figures = os.path.join(directory, "figures")
        for name in ("render_final.png", "render_000000.png", "render_000001.png"):
            self.assertIn(os.path.join(figures, name), done.stdout)
            self.assertGreater(os.path.getsize(os.path.join(figures, name)), 10000)
        import matplotlib.image
        png = matplotlib.image.imread(os.path.join(figures, "render_final.png"))
        self.assertGreater((np.abs(png[..., :3] - 1).max(axis=2) > 0.1).mean(), 0.05)  # not a blank page
        if shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None:
            self.skipTest("SKIPPED: ffmpeg/ffprobe not found (Debian: apt-get install ffmpeg): movie.mp4 not checked")
        movie = os.path.join(figures, "movie.mp4")
        self.assertIn(movie, done.stdout)
        frames = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                                 "stream=nb_read_frames,codec_name", "-of", "default=noprint_wrappers=1", movie],
                                capture_output=True, text=True, check=True).stdout
        self.assertIn("nb_read_frames=3", frames)  # one frame per snapshot: t = 0, 0.01, 0.02
        self.assertIn("codec_name=h264", frames)

    def test_a_bad_colour_or_slab_is_refused(self):
        done = subprocess.run([self.binary, "plot", self.demo.directory, "--render", "--color", "speed"],
                              capture_output=True, text=True)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("speed", done.stderr)
        done = subprocess.run([self.binary, "plot", self.demo.directory, "--render", "--slab", "0"],
                              capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("slab 0", done.stderr)


if __name__ == "__main__":
    unittest.main()
