"""Headless renders of sedem snapshots: a slab of the packing as shaded spheres, and a movie of the series.

The renderer is an orthographic ray cast in numpy: the camera looks along +y at the x-z plane; each sphere whose
centre lies in the slab |y - y_mid| < thickness / 2 writes, for the pixels it covers, its depth y - sqrt(r^2 - dx^2
- dz^2) into a z-buffer, and the nearest sphere colours the pixel, shaded by its surface normal (Lambert plus a small
highlight). No display, OpenGL or VTK is needed, and the pixels are the same on every machine.

    import sedem, sedem.render
    run = sedem.load("output/demo")
    image, hit = sedem.render.render_spheres(points, radius, colours, extent=(0, w, 0, h), width=400)
    sedem.render.render_run("output/demo", colour_by="contacts")   # figures/render_*.png and figures/movie.mp4
"""
import os
import shutil
import subprocess

import numpy as np

from .files import RunDir

COLOUR_CHOICES = ("contacts", "pressure", "stress", "species")
BACKGROUND = np.array([1.0, 1.0, 1.0])
PISTON_GREY = np.array([0.62, 0.62, 0.66])
LIGHT = np.array([-0.45, -1.0, 0.6]) / np.linalg.norm([-0.45, -1.0, 0.6])  # towards the light, from the surface
MAX_CONTACTS_SHOWN = 8  # the contact colour scale ends at "8+", as in the chronogram
RENDERED_SNAPSHOTS = 6  # render_<k>.png of up to this many snapshots, evenly spread (the first and the last among them)
MAX_MOVIE_FRAMES = 240
MM_PER_M = 1e3


def slab_mask(points, centre, thickness):
    """The particles whose centre lies in the slab |y - centre| < thickness / 2."""
    return np.abs(points[:, 1] - centre) < 0.5 * thickness


def render_spheres(points, radius, colours, extent, width, background=BACKGROUND):
    """Spheres seen along +y (orthographic): x to the right, z up.

    points (n x 3) [m], radius (n) [m], colours (n x 3, RGB in [0, 1]); extent (x0, x1, z0, z1) [m] of the image;
    width: its pixels along x (the height follows from the extent). Returns (image: rows x width x 3 floats, top row
    at z1; hit: rows x width booleans, True where a sphere is seen)."""
    x0, x1, z0, z1 = (float(v) for v in extent)
    scale = width / (x1 - x0)  # [px/m]
    rows = max(1, int(round((z1 - z0) * scale)))
    px = x0 + (np.arange(width) + 0.5) / scale  # pixel centres [m]
    pz = z1 - (np.arange(rows) + 0.5) / scale
    depth = np.full((rows, width), np.inf)
    image = np.tile(np.asarray(background, dtype=float), (rows, width, 1))
    for (x, y, z), r, colour in zip(np.asarray(points, float), np.asarray(radius, float), np.asarray(colours, float)):
        c0, c1 = np.searchsorted(px, [x - r, x + r])
        r0, r1 = np.searchsorted(-pz, [-(z + r), -(z - r)])
        if c0 >= c1 or r0 >= r1:
            continue
        dx = (px[c0:c1] - x)[None, :]
        dz = (pz[r0:r1] - z)[:, None]
        h2 = r * r - dx * dx - dz * dz
        inside = h2 > 0
        h = np.sqrt(np.where(inside, h2, 0.0))
        d = y - h
        window = depth[r0:r1, c0:c1]
        front = inside & (d < window)
        if not front.any():
            continue
        window[front] = d[front]
        normal = np.stack([np.broadcast_to(dx, h.shape), -h, np.broadcast_to(dz, h.shape)], axis=-1) / r
        lambert = np.clip(normal @ LIGHT, 0.0, 1.0)
        highlight = lambert ** 24
        shade = (0.28 + 0.72 * lambert)[..., None] * colour + 0.25 * highlight[..., None]
        image[r0:r1, c0:c1][front] = np.clip(shade[front], 0.0, 1.0)
    return image, np.isfinite(depth)


def colour_values(snapshot, colour_by, species_count=1):
    """(values, label, kind) to colour a snapshot's particles by: kind 'discrete' (contacts, species) or 'linear'.

    contacts: contacts of the particle [1]; pressure: the paper's p_i [Pa]; stress: the mean compressive stress
    trace(sigma)/3 of its Love-Weber tensor [Pa] (snapshots of runs with [output] contact_network); species: the
    species index. KeyError naming what is missing when the snapshot lacks the array."""
    if colour_by == "contacts":
        return np.asarray(snapshot["contacts"], float), "contacts [1]", "discrete"
    if colour_by == "pressure":
        return np.asarray(snapshot["pressure"], float), "particle pressure $p_i$ [Pa]", "linear"
    if colour_by == "stress":
        if "stress" not in snapshot:
            raise KeyError("the snapshots carry no stress array (run with [output] contact_network = true)")
        s = np.asarray(snapshot["stress"], float).reshape(-1, 9)
        return (s[:, 0] + s[:, 4] + s[:, 8]) / 3.0, "mean stress tr$(\\sigma)/3$ [Pa]", "linear"
    if colour_by == "species":
        return np.asarray(snapshot["species"], float), "species", "discrete"
    raise ValueError(f"--color {colour_by}: expected one of {', '.join(COLOUR_CHOICES)}")


class Colouring:
    """A colour map and its norm, the same for every frame of a series."""

    def __init__(self, colour_by, values_of_frames, species_names):
        import matplotlib
        from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
        self.colour_by = colour_by
        self.species_names = species_names
        if colour_by == "species":
            count = max(len(species_names), int(max((v.max() for v in values_of_frames if v.size), default=0)) + 1)
            self.cmap = ListedColormap(matplotlib.colormaps["tab10"].colors[:max(1, min(10, count))])
            self.norm = BoundaryNorm(np.arange(-0.5, self.cmap.N + 0.5), self.cmap.N)
        elif colour_by == "contacts":
            self.cmap = matplotlib.colormaps["viridis"].resampled(MAX_CONTACTS_SHOWN + 1)
            self.norm = BoundaryNorm(np.arange(-0.5, MAX_CONTACTS_SHOWN + 1.5), MAX_CONTACTS_SHOWN + 1)
        else:
            finite = np.concatenate([v[np.isfinite(v)] for v in values_of_frames] or [np.zeros(1)])
            top = float(np.percentile(finite, 99)) if finite.size else 1.0
            self.cmap = matplotlib.colormaps["magma_r" if colour_by == "pressure" else "plasma_r"]
            self.norm = Normalize(0.0, top if top > 0 else 1.0)

    def rgb(self, values):
        v = np.asarray(values, float)
        if self.colour_by == "contacts":
            v = np.minimum(v, MAX_CONTACTS_SHOWN)
        return np.asarray(self.cmap(self.norm(np.nan_to_num(v))))[:, :3]


class Scene:
    """What every frame of a run shares: the box, the slab, the image size, the colouring and the piston."""

    def __init__(self, run, colour_by, slab_fraction, frames, width_px):
        scenario = run.scenario if os.path.isfile(os.path.join(run.directory, "scenario.resolved.toml")) else {}
        domain = scenario.get("domain", {})
        snaps = [run.snapshot(i) for i in frames]
        reach = max(float(np.max(s["points"][:, 2] + s["radius"])) if len(s["radius"]) else 0.0 for s in snaps)
        self.width = float(domain.get("width") or max(float(np.max(s["points"][:, 0] + s["radius"]))
                                                      for s in snaps if len(s["radius"])))
        piston = scenario.get("piston", {})
        top = max(float(domain.get("height") or 0.0), reach)
        if piston.get("mode", "none") != "none":
            top = max(top, float(piston.get("start_height") or 0.0))
        self.height = top
        self.centre = 0.5 * self.width
        self.thickness = slab_fraction * self.width
        self.width_px = width_px
        names = [s.get("name", f"species {i}") for i, s in enumerate(scenario.get("species", []) or [])]
        self.colouring = Colouring(colour_by, [colour_values(s, colour_by)[0] for s in snaps], names)
        self.label = colour_values(snaps[0], colour_by)[1]
        self.piston = None
        try:
            ts = run.timeseries
            if "piston_position" in ts and np.isfinite(ts["piston_position"]).any():
                self.piston = (ts["time"].to_numpy(), ts["piston_position"].to_numpy())
        except FileNotFoundError:
            pass

    def image(self, snapshot):
        """(RGB image, hit mask) of one snapshot: the slab's spheres, and the piston as a grey band above its face."""
        mask = slab_mask(snapshot["points"], self.centre, self.thickness)
        values = colour_values(snapshot, self.colouring.colour_by)[0]
        image, hit = render_spheres(snapshot["points"][mask], snapshot["radius"][mask],
                                    self.colouring.rgb(values[mask]), (0.0, self.width, 0.0, self.height),
                                    self.width_px)
        if self.piston is not None:
            times, positions = self.piston
            ok = np.isfinite(positions)
            if ok.any():
                z_p = float(np.interp(snapshot["time"], times[ok], positions[ok]))
                rows = image.shape[0]
                band = int(np.clip(round((self.height - z_p) / self.height * rows), 0, rows))
                image[:band][~hit[:band]] = PISTON_GREY
        return image, hit


def _figure(scene, snapshot, image, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    aspect = scene.height / scene.width
    fig_h = 7.0
    fig_w = max(3.2, min(12.0, fig_h / aspect + 1.8))
    fig, ax = plt.subplots(figsize=(fig_w, fig_h), dpi=100)
    ax.imshow(image, extent=(0, scene.width * MM_PER_M, 0, scene.height * MM_PER_M), interpolation="nearest")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(title, fontsize=10)
    mappable = ScalarMappable(norm=scene.colouring.norm, cmap=scene.colouring.cmap)
    bar = fig.colorbar(mappable, ax=ax, fraction=0.08, pad=0.04)
    bar.set_label(scene.label)
    if scene.colouring.colour_by == "contacts":
        bar.set_ticks(range(MAX_CONTACTS_SHOWN + 1))
        bar.set_ticklabels([str(k) for k in range(MAX_CONTACTS_SHOWN)] + [f"{MAX_CONTACTS_SHOWN}+"])
    elif scene.colouring.colour_by == "species":
        bar.set_ticks(range(scene.colouring.cmap.N))
        names = scene.colouring.species_names
        bar.set_ticklabels([names[k] if k < len(names) else str(k) for k in range(scene.colouring.cmap.N)])
    return fig


def _title(scene, snapshot):
    return (f"t = {snapshot['time']:.4g} s\nslab |y − {scene.centre * MM_PER_M:.3g} mm| < "
            f"{0.5 * scene.thickness * MM_PER_M:.3g} mm")


def _save_png(fig, path):
    import matplotlib.pyplot as plt
    tmp = os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".tmp")
    try:
        fig.savefig(tmp, format="png", dpi=100)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def _frame_rgb(fig):
    """The figure as an RGB uint8 array (rows x columns x 3), its size cut to even numbers (yuv420p needs them)."""
    import matplotlib.pyplot as plt
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    plt.close(fig)
    rows, cols = rgba.shape[0] // 2 * 2, rgba.shape[1] // 2 * 2
    return np.ascontiguousarray(rgba[:rows, :cols, :3])


def evenly(count, wanted):
    """Up to `wanted` indices of range(count), evenly spread, the first and the last included."""
    if count <= wanted:
        return list(range(count))
    return sorted({int(round(k * (count - 1) / (wanted - 1))) for k in range(wanted)})


def write_movie(frames_rgb, path, fps):
    """Encodes the frames (an iterable of equal-sized RGB uint8 arrays) as H.264 into path with ffmpeg, through a
    temporary name. Returns the number of frames. RuntimeError when ffmpeg is missing or fails."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise RuntimeError("ffmpeg not found (Debian: apt-get install ffmpeg): no movie written")
    tmp = os.path.join(os.path.dirname(path), ".movie.tmp.mp4")
    process = None
    count = 0
    try:
        for frame in frames_rgb:
            if process is None:
                rows, cols = frame.shape[:2]
                process = subprocess.Popen(
                    [ffmpeg, "-nostdin", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                     "-s", f"{cols}x{rows}", "-r", str(fps), "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt",
                     "yuv420p", "-threads", "1", "-f", "mp4", tmp],
                    stdin=subprocess.PIPE, stderr=subprocess.PIPE)
            process.stdin.write(frame.tobytes())
            count += 1
        if process is None:
            raise RuntimeError("no frame to encode")
        process.stdin.close()
        error = process.stderr.read().decode(errors="replace")
        if process.wait() != 0:
            raise RuntimeError(f"ffmpeg failed: {error.strip()}")
        os.replace(tmp, path)
    finally:
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()
        if os.path.exists(tmp):
            os.remove(tmp)
    return count


def render_run(directory, colour_by="contacts", slab_fraction=0.25, width_px=360, movie=True, note=print):
    """Renders a run directory's snapshots into directory/figures: render_final.png (the last snapshot, the final
    state), render_<k>.png of up to RENDERED_SNAPSHOTS snapshots (k: the snapshot's number) and movie.mp4 of the whole
    series (settling, and pressing under a piston) at 10 frames per second, up to MAX_MOVIE_FRAMES frames. Returns
    the written paths; note(text) reports what was left out (no ffmpeg: no movie)."""
    if colour_by not in COLOUR_CHOICES:
        raise ValueError(f"--color {colour_by}: expected one of {', '.join(COLOUR_CHOICES)}")
    if not 0 < slab_fraction <= 1:
        raise ValueError(f"slab {slab_fraction}: expected a fraction of the width in (0, 1]")
    run = RunDir(directory)
    count = len(run.snapshots)
    if count == 0:
        raise FileNotFoundError(f"{directory}: no snapshots.pvd (or it lists no snapshot): nothing to render")
    out_dir = os.path.join(run.directory, "figures")
    os.makedirs(out_dir, exist_ok=True)
    movie_frames = evenly(count, MAX_MOVIE_FRAMES)
    scene = Scene(run, colour_by, slab_fraction, evenly(count, RENDERED_SNAPSHOTS), width_px)
    written = []
    for k in evenly(count, RENDERED_SNAPSHOTS):
        snapshot = run.snapshot(k)
        image, _ = scene.image(snapshot)
        name = "render_final.png" if k == count - 1 else f"render_{k:06d}.png"
        path = os.path.join(out_dir, name)
        _save_png(_figure(scene, snapshot, image, _title(scene, snapshot)), path)
        written.append(path)
    if movie:
        def frames():
            for k in movie_frames:
                snapshot = run.snapshot(k)
                yield _frame_rgb(_figure(scene, snapshot, scene.image(snapshot)[0], _title(scene, snapshot)))
        path = os.path.join(out_dir, "movie.mp4")
        if shutil.which("ffmpeg") is None:
            note("no movie.mp4: ffmpeg not found (Debian: apt-get install ffmpeg)")
        else:
            write_movie(frames(), path, fps=10)
            written.append(path)
    return written
