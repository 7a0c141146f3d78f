#!/usr/bin/env python3
"""S2 and S5 (the -fast examples) under the paper's fluid and the column coupling: the numbers of docs/reproduction.md,
section "S2 and S5 with the column coupling beside the paper's model". Reads the run directories made by
studies/column/run.sh and writes studies/column/results.csv (one row per run) to stdout or to the path given.

Deposition: t_front, the first time the suspension interface (99th percentile of z above the sediment) is within 1 % of
its final height (the last particles have landed); t_load, the first time the floor force reaches 99 % of its final
value (the deposit carries its own buoyant weight: the fluid's share of it has drained). Times also as t/t0.
Piston runs: t_meet (first row with a piston contact), C when it meets the deposit (solids volume over S z_p), the
cake concentration 1 - cake_porosity at the end, and the densification (their ratio). Profiles: the mean C of the
lowest and the highest third of the slabs with C >= 0.3 (above the first particle layer), at each profile time."""
import csv
import glob
import os
import sys


def table(path):
    rows = list(csv.reader(open(path)))
    head = [c.split("[")[0] for c in rows[0]]
    return [dict(zip(head, map(float, r))) for r in rows[1:]]


def first(rows, test):
    return next((r for r in rows if test(r)), None)


def summarize(run):
    t = table(os.path.join(run, "timeseries.csv"))
    end = t[-1]
    t0 = end["time"] / end["time_over_t0"]
    piston = "piston_position" in end
    meet = first(t, lambda r: r["piston_contacts"] > 0) if piston else None
    before = [r for r in t if meet is None or r["time"] < meet["time"]]  # a piston run: the deposit before it
    iface = before[-1]["suspension_interface"]
    front = first(before, lambda r: r["suspension_interface"] <= 1.01 * iface)
    out = {
        "run": os.path.basename(run.rstrip("/")),
        "t0_s": t0,
        "t_front_s": front["time"],
        "t_front_over_t0": front["time"] / t0,
    }
    if not piston:
        load = first(t, lambda r: r["floor_force"] >= 0.99 * end["floor_force"] and r["time"] > 0)
        out.update({"t_load_s": load["time"], "t_load_over_t0": load["time"] / t0,
                    "floor_share_at_t_front": front["floor_force"] / end["floor_force"]})
    out.update({
        "H_sed_m": end["sediment_height"],
        "H_over_L0": end["height_over_L0"],
        "porosity_bulk": end["porosity_bulk"],
        "porosity_full": end["porosity_full"],
        "mean_coordination": end["mean_coordination"],
        "max_speed_end": end["max_speed"],
    })
    if piston:
        particles = table(os.path.join(run, "particles_final.csv"))
        volume = sum(4.0 / 3.0 * 3.141592653589793 * p["radius"] ** 3 for p in particles)
        resolved = open(os.path.join(run, "scenario.resolved.toml")).read()
        width = float(resolved.split("width = ")[1].split()[0])
        c_meet = volume / (width * width * meet["piston_position"])
        c_cake = 1 - end["cake_porosity"]
        out.update({"t_meet_s": meet["time"], "t_meet_over_t0": meet["time"] / t0, "C_at_meet": c_meet,
                    "C_cake_end": c_cake, "densification": c_cake / c_meet, "piston_end_m": end["piston_position"],
                    "cake_height_m": end["cake_height"], "P_part_end_Pa": end["piston_particle_pressure"]})
        if "column_pressure_drop" in end:
            out.update({"column_pressure_drop_end_Pa": end["column_pressure_drop"],
                        "filter_pressure_drop_end_Pa": end["filter_pressure_drop"]})
    for f in sorted(glob.glob(os.path.join(run, "profiles", "profile_*.csv"))):
        # The slabs with C >= 0.3 up to the highest such, above the first particle layer (z > d = 1e-4 m).
        p = table(f)
        top = max((r["z"] for r in p if r["concentration"] >= 0.3), default=0.0)
        inside = [r["concentration"] for r in p if 1e-4 < r["z"] <= top]
        tag = os.path.basename(f)[len("profile_"):-len(".csv")]
        if len(inside) < 3:
            continue
        third = len(inside) // 3
        out[f"C_lowest_third_t{tag}"] = sum(inside[:third]) / third
        out[f"C_highest_third_t{tag}"] = sum(inside[-third:]) / third
    return out


def main():
    root = os.path.dirname(os.path.abspath(__file__))
    runs = sorted(d for d in glob.glob(os.path.join(sys.argv[1] if len(sys.argv) > 1 else ".", "*")) if
                  os.path.exists(os.path.join(d, "timeseries.csv")))
    rows = [summarize(r) for r in runs]
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    out = open(sys.argv[2], "w") if len(sys.argv) > 2 else sys.stdout
    w = csv.DictWriter(out, fieldnames=keys, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})


if __name__ == "__main__":
    main()
