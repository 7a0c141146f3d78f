#!/usr/bin/env python3
"""Table of the variants of issue 14's run 3 (studies/paper/run_artefact.sh) for docs/reproduction.md.

usage: summarize_artefact.py [DIR] [--from T]   (default DIR output/paper/artefact, T = 0.6 s; stdlib only)

Per variant: the time reached, the mean particle height at T and at the end and its relative change (compaction
shows as a fall > 1 %), the final mean coordination, and the mean-square displacement of all particles from T to
the end over (0.1 d)^2, from tracks.csv (every particle is tracked). A periodic box has no lateral walls, so the
lateral displacements are unwrapped by the minimum image of each sampling step.
"""
import csv
import json
import os
import re
import sys


def bare_rows(reader):
    """The rows of a csv.DictReader keyed by column name without its unit (time[s] -> time; bare names unchanged)."""
    names = [re.sub(r"\[[^\[\]]*\]$", "", n.strip()) for n in reader.fieldnames or []]
    for row in reader:
        yield dict(zip(names, row.values()))


def read_tracks(path):
    rows = {}
    with open(path, newline="", encoding="utf-8") as f:
        for r in bare_rows(csv.DictReader(row for row in f if not row.startswith("#"))):
            rows.setdefault(float(r["time"]), {})[int(r["id"])] = (float(r["x"]), float(r["y"]), float(r["z"]))
    return rows


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    root = args[0] if args else "output/paper/artefact"
    t_from = float(sys.argv[sys.argv.index("--from") + 1]) if "--from" in sys.argv else 0.6
    d, width = 1e-4, 5e-4
    print(f"| variant | t reached [s] | mean z at {t_from:g} s [mm] | mean z at end [mm] | change | coordination | "
          "MSD / (0.1 d)^2 | mean dt [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for name in sorted(os.listdir(root)):
        member = os.path.join(root, name)
        if not os.path.isdir(member):
            continue
        done = os.path.exists(os.path.join(member, "summary.json"))
        tracks = os.path.join(member, "tracks.csv" if done else "tracks.csv.part")
        if not os.path.exists(tracks):
            continue
        rows = read_tracks(tracks)
        times = sorted(rows)
        start = min(times, key=lambda t: abs(t - t_from))
        if times[-1] <= start:
            print(f"| {name} | {times[-1]:.3f} (running) | | | | | | |")
            continue
        window = [t for t in times if t >= start]
        ids = sorted(rows[start])
        unwrapped = {i: list(rows[start][i]) for i in ids}
        previous = {i: rows[start][i] for i in ids}
        for t in window[1:]:
            for i in ids:
                x, y, z = rows[t][i]
                px, py, _ = previous[i]
                dx, dy = x - px, y - py
                dx -= width * round(dx / width)
                dy -= width * round(dy / width)
                unwrapped[i][0] += dx
                unwrapped[i][1] += dy
                unwrapped[i][2] = z
                previous[i] = (x, y, z)
        msd = sum((unwrapped[i][0] - rows[start][i][0]) ** 2 + (unwrapped[i][1] - rows[start][i][1]) ** 2 +
                  (unwrapped[i][2] - rows[start][i][2]) ** 2 for i in ids) / len(ids)
        z0 = sum(rows[start][i][2] for i in ids) / len(ids)
        z1 = sum(rows[window[-1]][i][2] for i in ids) / len(ids)
        coordination, mean_dt = "", ""
        if done:
            with open(os.path.join(member, "summary.json"), encoding="utf-8") as f:
                s = json.load(f)
            coordination, mean_dt = f"{s['final']['mean_coordination']:.3f}", f"{s['mean_dt']:.3g}"
        reached = f"{window[-1]:.3f}" + ("" if done else " (running)")
        print(f"| {name} | {reached} | {1e3 * z0:.4f} | {1e3 * z1:.4f} | {100 * (z1 - z0) / z0:+.3f} % | "
              f"{coordination} | {msd / (0.1 * d) ** 2:.3g} | {mean_dt} |")


if __name__ == "__main__":
    main()
