#!/usr/bin/env python3
"""Whole-run benchmarks of `make bench`: the cases of bench/scenarios/ on 1 and 2 threads, REPEATS times each,
-> bench/results.csv (throughput, memory, phase shares, time-to-solution, the issue's targets) and a table beside
the LAMMPS/LIGGGHTS anchors (../shared/anchors/RESULTS.md).

Usage: run_bench.py SEDEM_BINARY [--repeats 3] [--threads 1,2] [--out bench/results.csv] [--work DIR]
                    [--cases settled_bed,suspension_2k,...] [--baseline OTHER_SEDEM_BINARY]

With --baseline the two binaries run the cases alternately (baseline, binary, baseline, ... in every pass) and the
script prints and writes (to --out) their throughput side by side with the ratio binary / baseline of the best runs
(the min-of-repeats in time) and of the medians: the check that a change costs no speed, measured in one run.

Each run is one child process `sedem run FILE --threads T --quiet --output DIR --force`, alone on the machine.
* Throughput is the engine's own figure from summary.json: N x steps / wall seconds of the run loop.
* Repeats are spread over passes (pass k runs every case once), so a noisy spell hits all cases alike; the CSV has the
  min, median and max over the repeats.
* Memory: peak RSS of the child (ru_maxrss from wait4, the number `/usr/bin/time -f %M` prints) above the peak RSS of
  the same binary on an 8-particle scenario (baseline_tiny.toml), divided by N. bytes_per_particle_stepping uses the
  medians of the VmRSS of both sampled at 10 Hz while their run loops step, instead of their peaks: the cost while
  it steps, without the transients of loading and of the final checkpoint (rough where the loop is short, as in
  suspension_1m).
* Phase shares are summary.json phase_seconds over the session wall time (other = the rest: loop overhead, outputs
  not timed by the engine, the final checkpoint). The neighbour phase includes the list build at setup.
* Time-to-solution (s2_* cases): wall seconds per simulated second = N / (mean dt x particle-steps/s).
* The suspension start files are written by make_suspension.py (the anchors' make_config.py layout and seed) into
  WORK/bench_inputs/ (default: the binary's directory), once; nothing large is written into the source tree.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIOS = os.path.join(HERE, "scenarios")

# name, scenario file, suspension start file (N) or None, thread counts ("all" = --threads, "max" = the largest)
CASES = [
    ("settled_bed", "settled_bed.toml", None, "all"),
    ("suspension_2k", "suspension_2k.toml", 2000, "all"),
    ("suspension_200k", "suspension_200k.toml", 200000, "all"),
    ("suspension_1m", "suspension_1m.toml", 1000000, "max"),
    ("s2_start", "s2_start.toml", None, "all"),
    ("s2_settled", "s2_settled.toml", None, "all"),
]
BASELINE = "baseline_tiny.toml"

# The targets: (case, threads) -> list of (label, metric, comparison, value).
TARGETS = {
    ("settled_bed", 1): [("pss >= 2.5e7", "pss", ">=", 2.5e7), ("<= 500 B/particle", "bpp", "<=", 500)],
    ("settled_bed", 2): [("pss >= 4.5e7", "pss", ">=", 4.5e7)],
    ("suspension_200k", 1): [("pss >= 1e8", "pss", ">=", 1e8), ("<= 300 B/particle", "bpp", "<=", 300)],
    ("suspension_200k", 2): [("2 threads >= 1.8x of 1", "speedup", ">=", 1.8)],
    ("s2_start", 2): [("1 s simulated <= 300 s wall", "wall_per_sim_s", "<=", 300)],
    ("s2_settled", 2): [("1 s simulated <= 300 s wall", "wall_per_sim_s", "<=", 300)],
}

# Medians of ../shared/anchors/RESULTS.md (particle-steps/s; procs = MPI ranks), same machine, fixed dt = 2e-8 s.
ANCHORS = {
    ("suspension_2k", 1): (2.81e7, 3.52e7), ("suspension_2k", 2): (4.26e7, 5.83e7),
    ("suspension_200k", 1): (1.77e7, 2.36e7), ("suspension_200k", 2): (3.50e7, 4.10e7),
    ("settled_bed", 1): (4.42e6, 4.89e6), ("settled_bed", 2): (8.13e6, 8.67e6),
}
# Peak RSS per particle of the anchors at N = 2e5, 1 proc, above their N = 2000 run: (MiB(2e5) - MiB(2e3)) / 198000.
ANCHOR_BPP = {"LAMMPS": (152 - 33) * 2**20 / 198000, "LIGGGHTS": (164 - 35) * 2**20 / 198000}


def rss_sampler(pid, samples, stop):
    """Appends (monotonic time, VmRSS [KiB]) of pid every 0.1 s until stop is set or the process is gone."""
    path = f"/proc/{pid}/status"
    while not stop.is_set():
        try:
            with open(path, encoding="ascii") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        samples.append((time.monotonic(), int(line.split()[1])))
                        break
        except OSError:
            return
        stop.wait(0.1)


def stepping_rss(samples, t_exit, summary):
    """Median VmRSS [KiB] while the run loop stepped: the loop ends session_wall_seconds before the exit (less the
    final checkpoint and outputs) and steps for forces + integration seconds; the middle 80 % of that window."""
    phases = summary["phase_seconds"]
    stepping = phases.get("forces", 0.0) + phases.get("integration", 0.0)
    start = t_exit - summary["session_wall_seconds"]
    window = [rss for t, rss in samples if start + 0.1 * stepping <= t <= start + 0.9 * stepping]
    return statistics.median(window or [rss for _, rss in samples] or [float("nan")])


def run_once(binary, scenario, threads, out_dir, overrides, env):
    """Runs one child; returns (summary dict, peak RSS KiB, median RSS KiB while stepping, wall s)."""
    cmd = [binary, "run", scenario, "--threads", str(threads), "--quiet", "--output", out_dir, "--force"]
    for o in overrides:
        cmd += ["--set", o]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, env=env)
    samples, stop = [], threading.Event()
    sampler = threading.Thread(target=rss_sampler, args=(proc.pid, samples, stop), daemon=True)
    sampler.start()
    _, status, usage = os.wait4(proc.pid, 0)
    t_exit = time.monotonic()
    proc.returncode = os.waitstatus_to_exitcode(status)
    stop.set()
    sampler.join()
    if proc.returncode != 0:
        raise SystemExit(f"run_bench: `{' '.join(cmd)}` failed with status {proc.returncode}")
    with open(os.path.join(out_dir, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    return summary, usage.ru_maxrss, stepping_rss(samples, t_exit, summary), t_exit - t0


def ensure_input(n, work):
    path = os.path.join(work, "bench_inputs", f"suspension_{n}.csv")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        t0 = time.monotonic()
        subprocess.run([sys.executable, os.path.join(HERE, "make_suspension.py"), str(n), path], check=True,
                       stdout=subprocess.DEVNULL)
        print(f"run_bench: wrote {path} ({time.monotonic() - t0:.1f} s)", flush=True)
    return path


def write_rows(path, rows):
    """The rows (dicts with the same keys) as a CSV file, written under a temporary name and renamed."""
    tmp_out = path + ".tmp"
    with open(tmp_out, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp_out, path)


def fmt(x, spec=".4g"):
    return "" if x is None or x != x else format(x, spec)


def check_target(metric_value, op, value):
    if metric_value is None or metric_value != metric_value:
        return "n/a"
    return "yes" if (metric_value >= value if op == ">=" else metric_value <= value) else "no"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--out", default=os.path.join(HERE, "results.csv"))
    parser.add_argument("--work", help="directory for generated start files (default: the binary's directory)")
    parser.add_argument("--cases", help="comma-separated subset of: " + ",".join(c[0] for c in CASES))
    parser.add_argument("--baseline", help="a second sedem binary to run alternately with the first (see above)")
    args = parser.parse_args()
    binary = os.path.abspath(args.binary)
    work = os.path.abspath(args.work or os.path.dirname(binary))
    thread_list = [int(t) for t in args.threads.split(",")]
    wanted = set(args.cases.split(",")) if args.cases else None
    cases = [c for c in CASES if wanted is None or c[0] in wanted]
    if wanted and wanted - {c[0] for c in CASES}:
        raise SystemExit(f"run_bench: unknown case(s) {sorted(wanted - {c[0] for c in CASES})}")
    env = dict(os.environ)
    t_start = time.monotonic()
    print(f"run_bench: {binary}, {args.repeats} repeats, threads {thread_list}, "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)

    plan = []  # (case name, scenario path, threads, overrides)
    for name, file, n, which in cases:
        overrides = [f"insertion.file={ensure_input(n, work)}"] if n else []
        for t in (thread_list if which == "all" else [max(thread_list)]):
            plan.append((name, os.path.join(SCENARIOS, file), t, overrides))
    if args.baseline:
        return compare(binary, os.path.abspath(args.baseline), plan, args, env, t_start)
    runs = {}       # (name, threads) -> list of (summary, peak KiB, stepping KiB)
    baseline = {}   # threads -> list of peak KiB / stepping KiB
    with tempfile.TemporaryDirectory(prefix="sedem_bench_") as tmp:
        for rep in range(args.repeats):
            for t in thread_list:
                _, peak, stepping, _ = run_once(binary, os.path.join(SCENARIOS, BASELINE), t,
                                                os.path.join(tmp, f"baseline_{t}"), [], env)
                baseline.setdefault(t, []).append((peak, stepping))
            for name, scenario, t, overrides in plan:
                summary, peak, stepping, wall = run_once(binary, scenario, t, os.path.join(tmp, f"{name}_{t}"),
                                                         overrides, env)
                runs.setdefault((name, t), []).append((summary, peak, stepping))
                print(f"  pass {rep + 1}/{args.repeats}  {name:16s} threads={t}  "
                      f"{summary['particle_steps_per_second']:.3g} particle-steps/s  peak {peak / 1024:.0f} MiB  "
                      f"({wall:.1f} s)", flush=True)

    rows = []
    median_pss = {}
    for name, _, _, _ in cases:
        for t in thread_list:
            if (name, t) not in runs:
                continue
            rs = runs[(name, t)]
            rates = [r[0]["particle_steps_per_second"] for r in rs]
            med_rate = statistics.median(rates)
            median_pss[(name, t)] = med_rate
            med = rs[rates.index(statistics.median_low(rates))][0]  # the run whose shares are reported
            n = med["particles"]
            base = statistics.median(b[0] for b in baseline[t])
            base_stepping = statistics.median(b[1] for b in baseline[t])
            bpp = statistics.median((r[1] - base) * 1024 / n for r in rs)
            bpp_stepping = statistics.median((r[2] - base_stepping) * 1024 / n for r in rs)
            wall = med["session_wall_seconds"] or 1.0
            phases = med["phase_seconds"]
            shares = {k: phases.get(k, 0.0) / wall for k in ("neighbors", "forces", "integration", "output")}
            shares["other"] = max(0.0, 1.0 - sum(shares.values()))
            mean_dt = med["mean_dt"]
            wall_per_sim_s = n / (mean_dt * med_rate) if name.startswith("s2_") and mean_dt > 0 else None
            speedup = med_rate / median_pss[(name, 1)] if t != 1 and (name, 1) in median_pss else None
            metrics = {"pss": med_rate, "bpp": bpp, "speedup": speedup, "wall_per_sim_s": wall_per_sim_s}
            targets = TARGETS.get((name, t), [])
            rows.append({
                "case": name, "N": n, "threads": t, "steps": med["session_steps"],
                "pss_min": fmt(min(rates)), "pss_median": fmt(med_rate), "pss_max": fmt(max(rates)),
                "speedup_vs_1_thread": fmt(speedup, ".3f"),
                "bytes_per_particle": fmt(bpp, ".0f"), "bytes_per_particle_stepping": fmt(bpp_stepping, ".0f"),
                **{f"share_{k}": f"{v:.3f}" for k, v in shares.items()},
                "mean_dt": fmt(mean_dt), "wall_s_per_simulated_s": fmt(wall_per_sim_s, ".4g"),
                "neighbor_builds": med["neighbor_builds"], "contacts": int(med["final"]["contacts"]),
                "commit": med["commit"], "compiler": med["compiler"],
                "target": "; ".join(label for label, *_ in targets),
                "met": "; ".join(check_target(metrics[m], op, v) for _, m, op, v in targets),
            })

    write_rows(args.out, rows)

    print("\n| case | N | threads | particle-steps/s min / median / max | B/particle peak (stepping) | mean dt [s] "
          "| LAMMPS | LIGGGHTS | target | met |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        a = ANCHORS.get((r["case"], r["threads"]))
        lam, lig = (f"{a[0]:.3g}", f"{a[1]:.3g}") if a else ("–", "–")
        print(f"| {r['case']} | {r['N']} | {r['threads']} | {float(r['pss_min']):.3g} / {float(r['pss_median']):.3g} /"
              f" {float(r['pss_max']):.3g} | {r['bytes_per_particle']} ({r['bytes_per_particle_stepping']}) "
              f"| {r['mean_dt']} | {lam} | {lig} | {r['target'] or '–'} | {r['met'] or '–'} |")
    print(f"\nAnchors (RESULTS.md medians, MPI ranks for threads, fixed dt = 2e-8 s); their peak RSS at N = 2e5 above "
          f"N = 2000: LAMMPS {ANCHOR_BPP['LAMMPS']:.0f}, LIGGGHTS {ANCHOR_BPP['LIGGGHTS']:.0f} B/particle.")
    for r in rows:
        if r["wall_s_per_simulated_s"]:
            print(f"Time-to-solution {r['case']} ({r['threads']} threads): mean dt {r['mean_dt']} s, "
                  f"{float(r['wall_s_per_simulated_s']):.4g} s wall per simulated second "
                  f"({float(r['wall_s_per_simulated_s']) / 3600:.3g} h)")
    # The first simulated second of S2 is part suspension, part bed: the bed holds the fraction f(t) = t / t_dep of
    # the particles, t_dep = (L0 - H_final) / v_hindered = (10 - 1.745) mm / 6.2189 mm/s = 1.33 s (PHYSICS.md §12),
    # so over [0, 1 s] the mean bed fraction is 0.5 / 1.33 = 0.376: blend the two measured rates with it.
    bed_share = 0.5 / ((10e-3 - 1.745e-3) / 6.2189e-3)
    by_case = {(r["case"], r["threads"]): r for r in rows}
    n_s2 = 2000
    for t in thread_list:
        a, b = by_case.get(("s2_start", t)), by_case.get(("s2_settled", t))
        if a and b and a["wall_s_per_simulated_s"] and b["wall_s_per_simulated_s"]:
            blend = (1 - bed_share) * float(a["wall_s_per_simulated_s"]) + bed_share * float(b["wall_s_per_simulated_s"])
            print(f"S2, first simulated second ({t} threads), suspension/bed blended by the deposited fraction "
                  f"(mean {bed_share:.3f}): {blend:.4g} s wall ({blend / 60:.3g} min; target <= 5 min on 2 threads)")
    for label, key in (("suspension", ("suspension_2k", 2)), ("settled bed", ("settled_bed", 2))):
        print(f"LIGGGHTS on 2 procs at its fixed dt = 2e-8 s, {label}: "
              f"{n_s2 / (2e-8 * ANCHORS[key][1]):.4g} s wall per simulated second")
    lig = ((1 - bed_share) * n_s2 / (2e-8 * ANCHORS[("suspension_2k", 2)][1]) +
           bed_share * n_s2 / (2e-8 * ANCHORS[("settled_bed", 2)][1]))
    print(f"LIGGGHTS on 2 procs, S2 first simulated second blended the same way: {lig:.4g} s wall")
    print(f"wrote {args.out} ({time.monotonic() - t_start:.0f} s)")
    return 0


def compare(binary, baseline, plan, args, env, t_start):
    """Both binaries on every case, alternately in each pass; the ratios binary / baseline."""
    rates = {}  # (name, threads, which) -> particle-steps/s of each repeat
    with tempfile.TemporaryDirectory(prefix="sedem_bench_") as tmp:
        for rep in range(args.repeats):
            for name, scenario, t, overrides in plan:
                for which, exe in (("baseline", baseline), ("binary", binary)):
                    summary, _, _, wall = run_once(exe, scenario, t, os.path.join(tmp, f"{name}_{t}_{which}"),
                                                   overrides, env)
                    rates.setdefault((name, t, which), []).append(summary["particle_steps_per_second"])
                    print(f"  pass {rep + 1}/{args.repeats}  {name:16s} threads={t}  {which:8s} "
                          f"{summary['particle_steps_per_second']:.4g} particle-steps/s ({wall:.1f} s)", flush=True)
    rows = []
    for name, _, t, _ in plan:
        a, b = rates[(name, t, "baseline")], rates[(name, t, "binary")]
        rows.append({"case": name, "threads": t, "baseline_best": fmt(max(a)), "baseline_median": fmt(statistics.median(a)),
                     "binary_best": fmt(max(b)), "binary_median": fmt(statistics.median(b)),
                     "ratio_of_best": fmt(max(b) / max(a), ".3f"),
                     "ratio_of_medians": fmt(statistics.median(b) / statistics.median(a), ".3f")})
    write_rows(args.out, rows)
    print(f"\nbaseline {baseline}\nbinary   {binary}\n")
    print("| case | threads | baseline best / median | binary best / median | ratio of best | ratio of medians |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['threads']} | {r['baseline_best']} / {r['baseline_median']} | {r['binary_best']} / "
              f"{r['binary_median']} | {r['ratio_of_best']} | {r['ratio_of_medians']} |")
    print(f"wrote {args.out} ({time.monotonic() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
