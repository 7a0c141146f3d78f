#!/usr/bin/python3
"""Figure and time-integrated speed-ups of sedem_dt_distribution runs (docs/design/multirate.md).

usage: /usr/bin/python3 plot_dt_distribution.py OUT.png LABEL=PREFIX [LABEL=PREFIX ...]  (split at the last "=")
PREFIX is the --out of sedem_dt_distribution (PREFIX_hist.csv, PREFIX_summary.csv). Needs matplotlib (Debian's
/usr/bin/python3 has it). Prints, per run, the speed-ups integrated over the sampled window (samples are equally
spaced in simulated time, so the work per simulated second is averaged over them), and for a softened run the
ideal speed-up rescaled to E = 1e11 Pa (dt_coll ~ E^-2/5, dt_stat ~ E^-1/3, drag and motion unchanged).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    """Rows of a CSV, without an incomplete last one (the run may still be writing)."""
    with open(path, newline="", encoding="utf-8") as f:
        text = f.read()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return [r for r in csv.DictReader(text.splitlines()) if None not in r.values() and "" not in r.values()]


def integrated(summary, e_ratio=None):
    """Speed-ups over the window: sum of single-rate work / sum of multi-rate work (equal sample spacing)."""
    f = lambda k: sum(float(r[k]) for r in summary)  # noqa: E731
    out = {
        "ideal": f("work_single_min") / f("work_ideal"),
        "blocked": f("work_single_min") / f("work_blocked"),
        "realistic": f("cost_single_min") / f("cost_multi"),
        "realistic_vs_engine": f("cost_single_engine") / f("cost_multi"),
        "engine_dt_vs_min": f("work_engine") / f("work_single_min"),
    }
    if e_ratio:  # rescale the contact-bound steps from the run's E to e_ratio times it
        s_coll, s_stat = e_ratio ** 0.4, e_ratio ** (1 / 3)
        single = multi = 0.0
        for r in summary:
            n = float(r["particles"])
            dt0 = min(float(r["dt_min_collision"]) / s_coll, float(r["dt_min_stiffness"]) / s_stat,
                      float(r["dt_min_free"]))
            single += n / dt0
            multi += (float(r["work_ideal_collision"]) * s_coll + float(r["work_ideal_stiffness"]) * s_stat +
                      float(r["work_ideal_free"]))
        out["ideal_rescaled"] = single / multi
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out_png = sys.argv[1]
    runs = []
    for arg in sys.argv[2:]:
        label, prefix = arg.rsplit("=", 1)
        runs.append((label, read(prefix + "_summary.csv"), read(prefix + "_hist.csv")))

    fig, axes = plt.subplots(1, len(runs) + 1, figsize=(4.2 * (len(runs) + 1), 3.4), dpi=90)
    for ax, (label, summary, hist) in zip(axes, runs):
        times = sorted({float(r["time"]) for r in hist})
        levels = sorted({int(r["level"]) for r in hist})
        lo, hi = min(levels), max(levels)
        grid = [[0.0] * len(times) for _ in range(hi - lo + 1)]
        index = {t: k for k, t in enumerate(times)}
        n = float(summary[0]["particles"])
        for r in hist:
            grid[int(r["level"]) - lo][index[float(r["time"])]] += float(r["particles"]) / n
        scale = 1e3 if times[-1] < 0.1 else 1.0
        extent = [times[0] * scale, times[-1] * scale, lo - 0.5, hi + 0.5]
        im = ax.imshow(grid, origin="lower", aspect="auto", extent=extent, cmap="viridis",
                       norm=matplotlib.colors.LogNorm(vmin=1.0 / n, vmax=1.0), interpolation="nearest")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("t [ms]" if scale == 1e3 else "t [s]")
        ax.set_ylabel("level L: dt_i / dt_engine in [2^L, 2^(L+1))", fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.05, pad=0.02).set_label("fraction of particles", fontsize=8)
    ax = axes[-1]
    for (label, summary, _), color in zip(runs, ("C0", "C1", "C2", "C3")):
        t = [float(r["time"]) for r in summary]
        t_rel = [x / t[-1] for x in t]
        ideal = [float(r["work_single_min"]) / float(r["work_ideal"]) for r in summary]
        real = [float(r["cost_single_min"]) / float(r["cost_multi"]) for r in summary]
        ax.semilogy(t_rel, ideal, "-", color=color, label=f"{label}: ideal")
        ax.semilogy(t_rel, real, "--", color=color, label=f"{label}: realistic")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("t / end of window")
    ax.set_ylabel("speed-up over single-rate at min dt_i")
    ax.legend(fontsize=6.5)
    fig.tight_layout()
    fig.savefig(out_png)
    print(f"wrote {out_png}")

    for label, summary, _ in runs:
        e_ratio = None
        if "soft" in label.lower() or "1e7" in label:
            e_ratio = 1e4
        res = integrated(summary, e_ratio)
        t_end = float(summary[-1]["time"])
        print(f"{label}: window 0..{t_end:.4g} s, {len(summary)} samples: " +
              ", ".join(f"{k} {v:.3g}" for k, v in res.items()))
        # The window split in halves: deposition start vs late.
        half = len(summary) // 2
        for name, part in (("first half", summary[:half]), ("second half", summary[half:])):
            if part:
                r = integrated(part, e_ratio)
                print(f"  {name}: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
