#!/usr/bin/env python3
"""Whole-run benchmarks of `make bench`: the cases of bench/scenarios/ on 1 and 2 threads, REPEATS times each, side
by side with LIGGGHTS and LAMMPS on the same start files, in one run -> bench/results.csv (throughput, memory, phase
shares, time-to-solution, the ratios to the competition, the issue's targets) and bench/results.md (the table).

Usage: run_bench.py SEDEM_BINARY [--repeats 3] [--threads 1,2] [--out bench/results.csv] [--work DIR]
                    [--cases settled_bed,suspension_2k,...] [--steps-scale F | --quick] [--no-anchors]
                    [--baseline OTHER_SEDEM_BINARY] [--fixed-threads]

With --baseline the two binaries run the cases alternately (baseline, binary, baseline, ... in every pass) and the
script prints and writes (to --out) their throughput side by side with the ratio binary / baseline of the best runs
(the min-of-repeats in time) and of the medians: the check that a change costs no speed, measured in one run. The
anchors do not run then.

Each sedem run is one child process `sedem run FILE --threads T --quiet --output DIR --force`, alone on the machine.
* Throughput is the engine's own figure from summary.json: N x steps / wall seconds of the run loop.
* Threads: as a user types it, `sedem run --threads T` steps on fewer threads where they are faster (it measures
  every few seconds: README, Performance); the table gives the share of the time a run stepped on all T, the CSV
  share_on_all_threads. With --fixed-threads every run steps on exactly T.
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

The anchors (bench/anchors/; off with --no-anchors): the cases settled_bed, suspension_2k and suspension_200k also
run in LIGGGHTS (liggghts_sediment.in) and LAMMPS (lammps_sediment.in), in every pass right beside sedem's run of the
same case: sedem on T threads beside each code on T MPI processes (1 process: the plain binary; T > 1: `mpirun
--allow-run-as-root --bind-to core -np T`), OMP_NUM_THREADS=1. The order of the three codes rotates from pass to
pass, so none always runs first after a spell of the others.
* Start file: the very CSV sedem reads, converted by anchors/csv_to_data.py into WORK/bench_inputs/<case>.data (box
  0..W in x and y, W = the scenario's domain width; 0..1.05e-2 m in z). Steps: the scenario's (duration / dt).
* Throughput: N x steps / "Loop time" of the code's log. Memory: peak RSS of every rank (/usr/bin/time -v, through
  anchors/rss_wrap.sh), summed over the ranks, above the same sum for an 8-particle run of the same code on as many
  ranks (the first 8 spheres of the settled bed, 100 steps), divided by N: the same measure as sedem's.
* The ratios sedem / LIGGGHTS and sedem / LAMMPS are of the medians of one run: absolute numbers drift by 20 % from
  day to day on a shared machine, the ratios within one run far less.

--steps-scale F (--quick: F = 0.02) cuts every case to F of its steps, sedem (--set run.duration=...) and the anchors
(-var steps) alike: a check that everything runs, not a measurement (results.md says so).
"""
import argparse
import csv
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIOS = os.path.join(HERE, "scenarios")
ANCHORS_DIR = os.path.join(HERE, "anchors")

# name, scenario file, suspension start file (N) or None, thread counts ("all" = --threads, "max" = the largest),
# anchors' processor grid on more than one process (None: the anchors do not run this case; "* * *": their default)
CASES = [
    ("settled_bed", "settled_bed.toml", None, "all", "2 1 1"),  # the bed fills the lowest 18 %: split in x
    ("suspension_2k", "suspension_2k.toml", 2000, "all", "* * *"),
    ("suspension_200k", "suspension_200k.toml", 200000, "all", "* * *"),
    ("suspension_1m", "suspension_1m.toml", 1000000, "max", None),
    ("s2_start", "s2_start.toml", None, "all", None),
    ("s2_settled", "s2_settled.toml", None, "all", None),
]
BASELINE = "baseline_tiny.toml"

# The competition: name in the tables, binary, input script of bench/anchors/.
ANCHOR_CODES = [("LIGGGHTS", "liggghts", "liggghts_sediment.in"), ("LAMMPS", "lmp", "lammps_sediment.in")]
MPIRUN = ["mpirun", "--allow-run-as-root", "--bind-to", "core", "-np"]
GNU_TIME = "/usr/bin/time"
ANCHOR_BASELINE_N, ANCHOR_BASELINE_STEPS = 8, 100  # the anchors' memory baseline run

# The targets: (case, threads) -> list of (label, metric, comparison, value). The metrics are those of
# `metrics` in main(): ratio_liggghts = sedem / LIGGGHTS (medians of one run), speedup = 2 threads / 1 thread,
# bpp_vs_liggghts = sedem's peak bytes per particle / LIGGGHTS's, bpp (peak) and bpp_stepping in bytes per particle.
TARGETS = {
    ("settled_bed", 1): [(">= 3x LIGGGHTS", "ratio_liggghts", ">=", 3.0),
                         ("peak B/particle <= LIGGGHTS's", "bpp_vs_liggghts", "<=", 1.0),
                         ("<= 500 B/particle", "bpp", "<=", 500)],
    ("settled_bed", 2): [(">= 3x LIGGGHTS", "ratio_liggghts", ">=", 3.0),
                         ("2 threads >= 1.8x of 1", "speedup", ">=", 1.8),
                         ("peak B/particle <= LIGGGHTS's", "bpp_vs_liggghts", "<=", 1.0)],
    ("suspension_200k", 1): [(">= 1.5x LIGGGHTS", "ratio_liggghts", ">=", 1.5),
                             ("peak B/particle <= LIGGGHTS's", "bpp_vs_liggghts", "<=", 1.0),
                             ("<= 300 B/particle stepping", "bpp_stepping", "<=", 300)],
    ("suspension_200k", 2): [(">= 1.5x LIGGGHTS", "ratio_liggghts", ">=", 1.5),
                             ("2 threads >= 1.8x of 1", "speedup", ">=", 1.8),
                             ("peak B/particle <= LIGGGHTS's", "bpp_vs_liggghts", "<=", 1.0),
                             ("<= 300 B/particle stepping", "bpp_stepping", "<=", 300)],
    ("s2_start", 2): [("1 s simulated <= 30 min wall", "wall_per_sim_s", "<=", 1800)],
    ("s2_settled", 2): [("1 s simulated <= 30 min wall", "wall_per_sim_s", "<=", 1800)],
}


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


FIXED_THREADS = []  # ["--fixed-threads"] with --fixed-threads: every run on exactly its thread count


def threads_label(row):
    """The threads column: T, how sedem stepped on them (one rank per thread, or one team) and, for a team that
    chose fewer threads part of the time, the share on all T."""
    on_all = float(row["share_on_all_threads"])
    label = str(row["threads"])
    if row.get("stepped_as") == "ranks":
        return f"{label} (as {label} ranks)"
    if row.get("stepped_as") == "team":
        label += " (team" + ("" if on_all > 0.995 else f", on all {on_all:.0%} of the time") + ")"
    return label


def run_once(binary, scenario, threads, out_dir, overrides, env):
    """Runs one child; returns (summary dict, peak RSS KiB, median RSS KiB while stepping, wall s)."""
    cmd = [binary, "run", scenario, "--threads", str(threads), "--quiet", "--output", out_dir, "--force"]
    cmd += FIXED_THREADS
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


def run_anchor(exe, script, data, steps, procs, grid, prefix, env, cwd):
    """Runs one anchor (one code, one case, `procs` MPI processes); returns a dict: pss (N x steps / loop time),
    peak_kib (peak RSS summed over the ranks), contacts (at the last step), version (the log's first line), wall."""
    for old in (prefix + ".log", *(f"{prefix}.rank{r}.time" for r in range(procs))):
        if os.path.exists(old):
            os.remove(old)
    cmd = [exe, "-nc", "-in", os.path.join(ANCHORS_DIR, script), "-var", "data", data, "-var", "steps", str(steps)]
    if procs > 1 and grid:
        cmd += [arg for axis, n in zip(("px", "py", "pz"), grid.split()) for arg in ("-var", axis, n)]
    cmd += ["-log", prefix + ".log", "-screen", "none"]
    cmd = ["sh", os.path.join(ANCHORS_DIR, "rss_wrap.sh"), prefix] + cmd
    if procs > 1:
        cmd = MPIRUN + [str(procs)] + cmd
    t0 = time.monotonic()
    proc = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - t0
    try:
        with open(prefix + ".log", encoding="utf-8", errors="replace") as f:
            log = f.read()
    except OSError:
        log = ""
    loop = re.search(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", log, re.M)
    if proc.returncode != 0 or not loop:
        tail = "\n".join((log or proc.stdout).strip().splitlines()[-15:])
        raise SystemExit(f"run_bench: `{' '.join(cmd)}` failed (status {proc.returncode}):\n{tail}\n"
                         f"(--no-anchors runs sedem alone)")
    loop_s, n, done = float(loop.group(1)), int(loop.group(4)), int(loop.group(3))
    # The last thermo line before "Loop time": step atoms ke zc ncsum, where ncsum = 2 x the particle contacts.
    thermo = re.findall(r"^\s*\d+\s+\d+\s+\S+\s+\S+\s+(\d+(?:\.\d*)?)\s*$", log[:loop.start()], re.M)
    contacts = int(float(thermo[-1])) // 2 if thermo else None
    peaks = []
    for r in range(procs):
        with open(f"{prefix}.rank{r}.time", encoding="utf-8") as f:
            peaks.append(int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", f.read()).group(1)))
    return {"pss": n * done / loop_s, "peak_kib": sum(peaks), "contacts": contacts, "wall": wall,
            "version": log.splitlines()[0].strip() if log else exe}


def ensure_input(n, work):
    path = os.path.join(work, "bench_inputs", f"suspension_{n}.csv")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        t0 = time.monotonic()
        subprocess.run([sys.executable, os.path.join(HERE, "make_suspension.py"), str(n), path], check=True,
                       stdout=subprocess.DEVNULL)
        print(f"run_bench: wrote {path} ({time.monotonic() - t0:.1f} s)", flush=True)
    return path


def ensure_data(csv_path, width, data_path, limit=None):
    """The anchors' read_data file of a sedem insertion CSV (anchors/csv_to_data.py), rewritten when older than
    the CSV or the converter."""
    converter = os.path.join(ANCHORS_DIR, "csv_to_data.py")
    newest = max(os.path.getmtime(csv_path), os.path.getmtime(converter))
    if not os.path.exists(data_path) or os.path.getmtime(data_path) < newest:
        os.makedirs(os.path.dirname(data_path), exist_ok=True)
        cmd = [sys.executable, converter, csv_path, data_path, "--width", repr(width)]
        subprocess.run(cmd + (["--limit", str(limit)] if limit else []), check=True, stdout=subprocess.DEVNULL)
    return data_path


def scenario_steps(scenario, scale):
    """(steps or None, --set overrides) of a scenario cut to `scale` of its run. Fixed dt: steps = duration / dt
    (the files end half a step short, so that rounding adds none), and the cut run again ends half a step short;
    adaptive dt: steps is None and the duration is scaled."""
    with open(scenario, "rb") as f:
        s = tomllib.load(f)
    duration, ts = s["run"]["duration"], s.get("time_step", {})
    if ts.get("mode") != "fixed":
        return None, ([f"run.duration={duration * scale!r}"] if scale != 1 else [])
    dt = ts["value"]
    steps = math.ceil(duration / dt)
    if scale == 1:
        return steps, []
    steps = max(1, round(steps * scale))
    return steps, [f"run.duration={(steps - 0.5) * dt!r}"]


def machine_probe(binary):
    """The address-space probe built beside the binary (bench/address_space_probe.cpp): what two threads of one
    process pay on this machine where two processes do not. None if it is not there or fails."""
    probe = os.path.join(os.path.dirname(binary), "sedem_address_space_probe")
    if not os.access(probe, os.X_OK):
        return None
    try:
        out = subprocess.run([probe], capture_output=True, text=True, timeout=120, check=True).stdout
        return json.loads(out)
    except (subprocess.SubprocessError, ValueError) as e:
        print(f"run_bench: {probe} failed ({e}); no machine probe in the results", flush=True)
        return None


def probe_text(probes):
    """One line per probe (start, end of the run): the two-worker times as multiples of one worker's."""
    lines = []
    for when, p in probes:
        one = p["one_thread_s"]
        lines.append(f"{when}: two threads writing their own pages of one 2 MB region "
                     f"{p['two_threads_one_region_s'] / one:.2f}x the time of one thread, in regions of their own "
                     f"{p['two_threads_own_regions_s'] / one:.2f}x, two processes on one shared region "
                     f"{p['two_processes_one_region_s'] / one:.2f}x; cache-line round trip between CPUs 0 and 1 "
                     f"{p['core_round_trip_ns']:.0f} ns")
    return lines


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


def check_anchor_tools(procs):
    """Exits with a hint when a program the anchors need is missing."""
    needed = [exe for _, exe, _ in ANCHOR_CODES] + (["mpirun"] if max(procs, default=1) > 1 else [])
    missing = [p for p in needed if shutil.which(p) is None] + ([] if os.access(GNU_TIME, os.X_OK) else [GNU_TIME])
    if missing:
        raise SystemExit(f"run_bench: the anchors need {', '.join(missing)} (Debian: apt-get install liggghts lammps "
                         f"openmpi-bin time; `make bench` installs them); --no-anchors runs sedem alone")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--out", default=os.path.join(HERE, "results.csv"),
                        help="the CSV; the markdown table goes beside it (.md)")
    parser.add_argument("--work", help="directory for generated start files (default: the binary's directory)")
    parser.add_argument("--cases", help="comma-separated subset of: " + ",".join(c[0] for c in CASES))
    parser.add_argument("--baseline", help="a second sedem binary to run alternately with the first (see above)")
    parser.add_argument("--no-anchors", action="store_true", help="sedem alone: no LIGGGHTS/LAMMPS, no comparison")
    parser.add_argument("--steps-scale", type=float, default=1.0, help="run F of every case's steps (a smoke test)")
    parser.add_argument("--quick", action="store_true", help="--steps-scale 0.02")
    parser.add_argument("--fixed-threads", action="store_true",
                        help="sedem on exactly T threads (default: as `sedem run --threads T`, which steps on fewer "
                             "where they are faster; the table gives the share of time on all T)")
    args = parser.parse_args()
    if args.fixed_threads:
        FIXED_THREADS.append("--fixed-threads")
    binary = os.path.abspath(args.binary)
    work = os.path.abspath(args.work or os.path.dirname(binary))
    thread_list = [int(t) for t in args.threads.split(",")]
    scale = 0.02 if args.quick and args.steps_scale == 1.0 else args.steps_scale
    if not 0 < scale <= 1:
        raise SystemExit("run_bench: --steps-scale must be in (0, 1]")
    wanted = set(args.cases.split(",")) if args.cases else None
    cases = [c for c in CASES if wanted is None or c[0] in wanted]
    if wanted and wanted - {c[0] for c in CASES}:
        raise SystemExit(f"run_bench: unknown case(s) {sorted(wanted - {c[0] for c in CASES})}")
    env = dict(os.environ)
    t_start = time.monotonic()
    load_start = os.getloadavg()[0]
    print(f"run_bench: {binary}, {args.repeats} repeats, threads {thread_list}, "
          f"load average {load_start:.2f}" + (f", steps x {scale:g}" if scale != 1 else ""), flush=True)
    probes = []  # (when, probe dict): the machine's treatment of threads, at the start and at the end
    probe = machine_probe(binary)
    if probe:
        probes.append(("start", probe))
        print("run_bench: machine probe, " + probe_text(probes)[0], flush=True)

    # plan: dicts of name, scenario path, threads, sedem overrides, steps, and for the anchors their data file and
    # grid (data None: sedem alone)
    plan = []
    for name, file, n, which, grid in cases:
        scenario = os.path.join(SCENARIOS, file)
        steps, overrides = scenario_steps(scenario, scale)
        csv_path = ensure_input(n, work) if n else None
        if csv_path:
            overrides = [f"insertion.file={csv_path}"] + overrides
        data = None
        if grid is not None and not args.no_anchors and not args.baseline:
            with open(scenario, "rb") as f:
                s = tomllib.load(f)
            if csv_path is None:  # the scenario's own file, relative to the scenario
                csv_path = os.path.join(os.path.dirname(scenario), s["insertion"]["file"])
            data = ensure_data(csv_path, s["domain"]["width"], os.path.join(work, "bench_inputs", f"{name}.data"))
        for t in (thread_list if which == "all" else [max(thread_list)]):
            anchored = data is not None and t <= (os.cpu_count() or 1)
            if data is not None and not anchored:
                print(f"run_bench: {name} on {t} threads: no anchors ({t} MPI processes > {os.cpu_count()} cores)")
            plan.append({"name": name, "scenario": scenario, "threads": t, "overrides": overrides, "steps": steps,
                         "data": data if anchored else None, "grid": grid})
    if args.baseline:
        return compare(binary, os.path.abspath(args.baseline), plan, args, env, t_start)
    anchor_procs = sorted({p["threads"] for p in plan if p["data"]})
    if args.no_anchors:
        print("run_bench: --no-anchors: sedem alone, no comparison with LIGGGHTS and LAMMPS is made", flush=True)
    anchor_env = dict(env, OMP_NUM_THREADS="1")
    if anchor_procs:
        check_anchor_tools(anchor_procs)
        tiny_data = ensure_data(os.path.join(HERE, "inputs", "settled_2000.csv"), 1e-3,
                                os.path.join(work, "bench_inputs", "anchor_baseline.data"), ANCHOR_BASELINE_N)

    runs = {}         # (name, threads) -> list of (summary, peak KiB, stepping KiB)
    baseline = {}     # threads -> list of peak KiB / stepping KiB
    anchor_runs = {}  # (code, name, procs) -> list of run_anchor dicts
    anchor_base = {}  # (code, procs) -> list of peak KiB of the 8-particle run
    versions = {}     # code -> the first line of its log
    with tempfile.TemporaryDirectory(prefix="sedem_bench_") as tmp:
        for rep in range(args.repeats):
            for t in thread_list:
                _, peak, stepping, _ = run_once(binary, os.path.join(SCENARIOS, BASELINE), t,
                                                os.path.join(tmp, f"baseline_{t}"), [], env)
                baseline.setdefault(t, []).append((peak, stepping))
            for t in anchor_procs:
                for code, exe, script in ANCHOR_CODES:
                    r = run_anchor(exe, script, tiny_data, ANCHOR_BASELINE_STEPS, t, None,
                                   os.path.join(tmp, f"{exe}_baseline_{t}"), anchor_env, tmp)
                    anchor_base.setdefault((code, t), []).append(r["peak_kib"])
            for p in plan:
                name, t = p["name"], p["threads"]
                who = ["sedem"] + ([c for c, _, _ in ANCHOR_CODES] if p["data"] else [])
                k = rep % len(who)
                for code in who[k:] + who[:k]:  # rotated from pass to pass
                    if code == "sedem":
                        summary, peak, stepping, wall = run_once(binary, p["scenario"], t,
                                                                 os.path.join(tmp, f"{name}_{t}"), p["overrides"], env)
                        runs.setdefault((name, t), []).append((summary, peak, stepping))
                        rate, tag = summary["particle_steps_per_second"], f"threads={t}"
                        if p["steps"] is not None and summary["session_steps"] != p["steps"]:
                            print(f"run_bench: warning: {name} ran {summary['session_steps']} steps, the anchors "
                                  f"{p['steps']}", flush=True)
                    else:
                        exe, script = next((e, s) for c, e, s in ANCHOR_CODES if c == code)
                        r = run_anchor(exe, script, p["data"], p["steps"], t, p["grid"],
                                       os.path.join(tmp, f"{exe}_{name}_{t}"), anchor_env, tmp)
                        anchor_runs.setdefault((code, name, t), []).append(r)
                        versions[code] = r["version"]
                        rate, peak, wall, tag = r["pss"], r["peak_kib"], r["wall"], f"procs={t}"
                    print(f"  pass {rep + 1}/{args.repeats}  {name:16s} {code:8s} {tag:9s}  {rate:.3g} "
                          f"particle-steps/s  peak {peak / 1024:.0f} MiB  ({wall:.1f} s)", flush=True)

    rows = []
    median_pss = {}
    for name, *_ in cases:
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
            # The share of the stepping time on all t threads (the rest on fewer, chosen by the run: README,
            # Performance); 1 for a fixed or one-thread run.
            at = med.get("thread_seconds") or {}
            on_all = at.get(str(t), 0.0) / sum(at.values()) if at and sum(at.values()) > 0 else 1.0
            # Small systems step as one rank per thread (README, Performance: "Ranks on threads").
            as_ranks = (med.get("decomposition") or {}).get("over") == "threads"
            wall_per_sim_s = n / (mean_dt * med_rate) if name.startswith("s2_") and mean_dt > 0 else None
            speedup = med_rate / median_pss[(name, 1)] if t != 1 and (name, 1) in median_pss else None
            # The anchors of this case and thread count: medians over the repeats, and bytes per particle above
            # their own 8-particle run.
            anchor = {}
            for code, _, _ in ANCHOR_CODES:
                ar = anchor_runs.get((code, name, t))
                if ar:
                    a_base = statistics.median(anchor_base[(code, t)])
                    a_rates = [a["pss"] for a in ar]
                    anchor[code] = {"min": min(a_rates), "median": statistics.median(a_rates), "max": max(a_rates),
                                    "bpp": statistics.median((a["peak_kib"] - a_base) * 1024 / n for a in ar),
                                    "contacts": ar[-1]["contacts"]}
            lig, lam = anchor.get("LIGGGHTS"), anchor.get("LAMMPS")
            ratio_lig = med_rate / lig["median"] if lig else None
            ratio_lam = med_rate / lam["median"] if lam else None
            bpp_vs_lig = bpp / lig["bpp"] if lig and lig["bpp"] > 0 else None
            metrics = {"pss": med_rate, "bpp": bpp, "bpp_stepping": bpp_stepping, "speedup": speedup,
                       "wall_per_sim_s": wall_per_sim_s, "ratio_liggghts": ratio_lig, "bpp_vs_liggghts": bpp_vs_lig}
            targets = TARGETS.get((name, t), [])
            row = {
                "case": name, "N": n, "threads": t, "steps": med["session_steps"],
                "pss_min": fmt(min(rates)), "pss_median": fmt(med_rate), "pss_max": fmt(max(rates)),
                "speedup_vs_1_thread": fmt(speedup, ".3f"), "share_on_all_threads": f"{on_all:.3f}",
                "stepped_as": "ranks" if as_ranks else ("team" if t > 1 else ""),
                "bytes_per_particle": fmt(bpp, ".0f"), "bytes_per_particle_stepping": fmt(bpp_stepping, ".0f"),
                **{f"share_{k}": f"{v:.3f}" for k, v in shares.items()},
                "mean_dt": fmt(mean_dt), "wall_s_per_simulated_s": fmt(wall_per_sim_s, ".4g"),
                "neighbor_builds": med["neighbor_builds"], "contacts": int(med["final"]["contacts"]),
            }
            for code, _, _ in ANCHOR_CODES:
                a, key = anchor.get(code, {}), code.lower()
                row.update({f"{key}_pss_min": fmt(a.get("min")), f"{key}_pss_median": fmt(a.get("median")),
                            f"{key}_pss_max": fmt(a.get("max")), f"{key}_bytes_per_particle": fmt(a.get("bpp"), ".0f"),
                            f"{key}_contacts": "" if a.get("contacts") is None else a["contacts"]})
            row.update({
                "ratio_vs_liggghts": fmt(ratio_lig, ".3f"), "ratio_vs_lammps": fmt(ratio_lam, ".3f"),
                "bytes_per_particle_vs_liggghts": fmt(bpp_vs_lig, ".3f"),
                "steps_scale": f"{scale:g}", "commit": med["commit"], "compiler": med["compiler"],
                "target": "; ".join(label for label, *_ in targets),
                "met": "; ".join(check_target(metrics[m], op, v) for _, m, op, v in targets),
            })
            rows.append(row)

    write_rows(args.out, rows)

    print("\n| case | N | threads | particle-steps/s min / median / max | B/particle peak (stepping) | mean dt [s] "
          "| LIGGGHTS | LAMMPS | target | met |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        lig, lam = r["liggghts_pss_median"] or "–", r["lammps_pss_median"] or "–"
        threads = threads_label(r)
        print(f"| {r['case']} | {r['N']} | {threads} | {float(r['pss_min']):.3g} / {float(r['pss_median']):.3g} /"
              f" {float(r['pss_max']):.3g} | {r['bytes_per_particle']} ({r['bytes_per_particle_stepping']}) "
              f"| {r['mean_dt']} | {lig} | {lam} | {r['target'] or '–'} | {r['met'] or '–'} |")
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
                  f"(mean {bed_share:.3f}): {blend:.4g} s wall ({blend / 60:.3g} min; target (issue 13) <= 30 min on 2 threads)")
    # LIGGGHTS's time-to-solution at its fixed dt = 2e-8 s, from its medians of this run (2 procs).
    t_lig = max(thread_list)
    lig_rate = {c: float(by_case[(c, t_lig)]["liggghts_pss_median"]) for c in ("suspension_2k", "settled_bed")
                if (c, t_lig) in by_case and by_case[(c, t_lig)]["liggghts_pss_median"]}
    for label, case in (("suspension", "suspension_2k"), ("settled bed", "settled_bed")):
        if case in lig_rate:
            print(f"LIGGGHTS on {t_lig} procs at its fixed dt = 2e-8 s, {label}: "
                  f"{n_s2 / (2e-8 * lig_rate[case]):.4g} s wall per simulated second")
    if len(lig_rate) == 2:
        lig = ((1 - bed_share) * n_s2 / (2e-8 * lig_rate["suspension_2k"]) +
               bed_share * n_s2 / (2e-8 * lig_rate["settled_bed"]))
        print(f"LIGGGHTS on {t_lig} procs, S2 first simulated second blended the same way: {lig:.4g} s wall")

    probe = machine_probe(binary)
    if probe:
        probes.append(("end", probe))
    md_path = os.path.splitext(args.out)[0] + ".md"
    markdown = results_markdown(rows, versions, args, scale, anchor_procs, load_start, time.monotonic() - t_start,
                                probes)
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write(markdown)
    os.replace(md_path + ".tmp", md_path)
    print("\n" + markdown)
    print(f"wrote {args.out} and {md_path} ({time.monotonic() - t_start:.0f} s)")
    return 0


def results_markdown(rows, versions, args, scale, anchor_procs, load_start, seconds, probes=()):
    """bench/results.md: sedem beside LIGGGHTS and LAMMPS (medians of this run) and the issue's targets."""
    first = rows[0]
    lines = [f"# make bench: sedem {first['commit']} ({first['compiler']})"
             + (" beside LIGGGHTS and LAMMPS" if anchor_procs else ""), ""]
    if anchor_procs:
        lines += [f"One run of {seconds / 60:.1f} min, {args.repeats} repeat(s) per case, interleaved (sedem and "
                  f"both codes on the same case, right after each other, in every pass); load average "
                  f"{load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end. Medians of particle-steps/s "
                  f"(N x steps / loop time); sedem on T threads, the others on T MPI processes.",
                  "Versions: " + "; ".join(f"{c}: {v}" for c, v in sorted(versions.items())) + ".", ""]
    else:
        lines += ["**No comparison was made** (`--no-anchors`, or no case with anchors): the LIGGGHTS, LAMMPS and "
                  "ratio columns are empty and the targets against LIGGGHTS read n/a.", ""]
    if scale != 1:
        lines += [f"**Steps scaled by {scale:g}** (`--steps-scale`/`--quick`): a smoke test, not a measurement.", ""]
    lines += ["| case | threads | sedem | LIGGGHTS | LAMMPS | ratio vs LIGGGHTS | ratio vs LAMMPS "
              "| B/particle sedem vs LIGGGHTS | targets: met |",
              "|---|---|---|---|---|---|---|---|---|"]

    def ratio(x):
        return f"{float(x):.2f}×" if x else "–"

    def rate(x):
        return f"{float(x):.3g}" if x else "–"

    for r in rows:
        bpp = (f"{r['bytes_per_particle']} vs {r['liggghts_bytes_per_particle']}" if r["liggghts_bytes_per_particle"]
               else r["bytes_per_particle"])
        targets = "; ".join(f"{label}: {met}" for label, met in zip(r["target"].split("; "), r["met"].split("; "))
                            ) if r["target"] else "–"
        threads = threads_label(r)
        lines.append(f"| {r['case']} (N = {r['N']}) | {threads} | {rate(r['pss_median'])} "
                     f"| {rate(r['liggghts_pss_median'])} | {rate(r['lammps_pss_median'])} "
                     f"| {ratio(r['ratio_vs_liggghts'])} | {ratio(r['ratio_vs_lammps'])} | {bpp} | {targets} |")
    lines += ["", "Targets: settled bed >= 3x LIGGGHTS and suspension 2e5 >= 1.5x LIGGGHTS on 1 and on 2; 2 threads "
              ">= 1.8x 1 thread on both; sedem's peak bytes/particle <= LIGGGHTS's on the 2e5 suspension; <= 300 "
              "B/particle while stepping. B/particle: peak RSS (all ranks) above an 8-particle run of the same "
              "code, / N. Threads: `sedem run --threads T` as a user types it, which steps on fewer where they "
              "are faster (\"on all x % of the time\": the rest on fewer; `--fixed-threads`: exactly T). Min/max, "
              "phase shares, contacts and more: results.csv.", ""]
    if probes:
        lines += ["Machine probe (`sedem_address_space_probe`: one memory-bound loop per worker, no data shared; on "
                  "a machine that treats an address space evenly every multiple is about 1). Where two threads in "
                  "one region take well above 1x and two processes do not, the threads of one process (sedem's "
                  "`--threads`) pay what MPI processes (LIGGGHTS, LAMMPS, `mpirun -np 2 sedem`) do not:", ""]
        lines += [f"- {line}" for line in probe_text(probes)] + [""]
    return "\n".join(lines)


def compare(binary, baseline, plan, args, env, t_start):
    """Both binaries on every case, alternately in each pass; the ratios binary / baseline."""
    rates = {}  # (name, threads, which) -> particle-steps/s of each repeat
    with tempfile.TemporaryDirectory(prefix="sedem_bench_") as tmp:
        for rep in range(args.repeats):
            for p in plan:
                name, t = p["name"], p["threads"]
                for which, exe in (("baseline", baseline), ("binary", binary)):
                    summary, _, _, wall = run_once(exe, p["scenario"], t, os.path.join(tmp, f"{name}_{t}_{which}"),
                                                   p["overrides"], env)
                    rates.setdefault((name, t, which), []).append(summary["particle_steps_per_second"])
                    print(f"  pass {rep + 1}/{args.repeats}  {name:16s} threads={t}  {which:8s} "
                          f"{summary['particle_steps_per_second']:.4g} particle-steps/s ({wall:.1f} s)", flush=True)
    rows = []
    for p in plan:
        name, t = p["name"], p["threads"]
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
