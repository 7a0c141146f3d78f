#!/usr/bin/env python3
"""Whole-step benchmarks: run each case of bench/scenarios/ with 1 and 2 threads, REPEATS times, and write
bench/results.csv (case, N, threads, steps, particle-steps/s min/median/max, phase shares, commit, compiler).

Usage: run_bench.py SEDEM_BINARY [--repeats 3] [--threads 1,2] [--out bench/results.csv]
Throughput is the engine's own figure from summary.json (N x steps / wall seconds of the run).
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = [("settled_bed", os.path.join(HERE, "scenarios", "settled_bed.toml"))]


def run_case(binary, scenario, threads, out_dir):
    subprocess.run([binary, "run", scenario, "--output", out_dir, "--force", "--quiet", "--threads", str(threads)],
                   check=True)
    with open(os.path.join(out_dir, "summary.json"), encoding="utf-8") as f:
        return json.load(f)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--out", default=os.path.join(HERE, "results.csv"))
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario in CASES:
            for threads in [int(t) for t in args.threads.split(",")]:
                runs = [run_case(args.binary, scenario, threads, os.path.join(tmp, f"{name}_{threads}_{k}"))
                        for k in range(args.repeats)]
                rates = sorted(r["particle_steps_per_second"] for r in runs)
                med = runs[[r["particle_steps_per_second"] for r in runs].index(statistics.median_low(rates))]
                phases = med["phase_seconds"]
                total = sum(phases.values()) or 1.0
                rows.append({"case": name, "particles": med["particles"], "threads": threads, "steps": med["steps"],
                             "min": f"{rates[0]:.4g}", "median": f"{statistics.median(rates):.4g}",
                             "max": f"{rates[-1]:.4g}",
                             **{f"share_{k}": f"{v / total:.3f}" for k, v in phases.items()},
                             "commit": med["commit"], "compiler": med["compiler"]})
                print(f"{name:14s} N={med['particles']:<7d} threads={threads}  particle-steps/s "
                      f"min {rates[0]:.3g}  median {statistics.median(rates):.3g}  max {rates[-1]:.3g}", flush=True)
    tmp_out = args.out + ".tmp"
    with open(tmp_out, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp_out, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
