#!/usr/bin/env python3
"""MPI benchmarks of `make bench`: the settled bed (N = 2000) and a wide settled bed (N = 2e5) on 1 and 2 ranks,
one OpenMP thread per rank, REPEATS times each -> bench/mpi_results.csv and a table with the speed-up of 2 ranks.

Usage: mpi_bench.py SEDEM_BINARY [--repeats 3] [--ranks 1,2] [--out bench/mpi_results.csv] [--work DIR]

* 1 rank is the plain serial binary (no mpirun); N ranks is `mpirun -np N --bind-to none sedem run ...`.
* Throughput is the engine's figure from summary.json: N x steps / wall seconds of the run loop (rank 0's clock;
  the gathers for the outputs and the final checkpoint are inside it, the start-up and the decomposition are not).
* Repeats are interleaved (pass k runs every case once) so that a noisy spell hits all alike; min / median / max.
* The wide bed's start file is the 2000-particle settled bed of bench/inputs/settled_2000.csv tiled 10 x 10
  (its particles keep r from the walls, so tiles touch without overlapping), written once into WORK/bench_inputs/.
* Target (issue 7): 2 ranks >= 1.8x of 1 rank on the wide bed.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIOS = os.path.join(HERE, "scenarios")
BED = os.path.join(HERE, "inputs", "settled_2000.csv")
CASES = [("settled_bed", "settled_bed.toml", 2000), ("wide_bed", "wide_bed.toml", 200000)]


def wide_bed_file(work):
    path = os.path.join(work, "bench_inputs", "wide_bed_200k.csv")
    if os.path.exists(path):
        return path
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(BED, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    width = 1e-3
    with open(path + ".tmp", "w", encoding="utf-8") as out:
        out.write("x,y,z,radius\n")
        for tx in range(10):
            for ty in range(10):
                for r in rows:
                    out.write(f"{float(r['x']) + tx * width!r},{float(r['y']) + ty * width!r},{r['z']},{r['radius']}\n")
    os.replace(path + ".tmp", path)
    return path


def run_once(binary, ranks, scenario, out_dir, overrides):
    cmd = [] if ranks == 1 else ["mpirun", "-np", str(ranks), "--bind-to", "none", "--oversubscribe"]
    cmd += [binary, "run", scenario, "--threads", "1", "--quiet", "--output", out_dir, "--force"]
    for o in overrides:
        cmd += ["--set", o]
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    subprocess.run(cmd, env=env, check=True)
    with open(os.path.join(out_dir, "summary.json"), encoding="utf-8") as f:
        return json.load(f)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--out", default=os.path.join(HERE, "mpi_results.csv"))
    parser.add_argument("--work", help="directory for runs and generated start files (default: the binary's)")
    args = parser.parse_args()
    binary = os.path.abspath(args.binary)
    work = os.path.abspath(args.work or os.path.dirname(binary))
    ranks = [int(r) for r in args.ranks.split(",")]
    wide = wide_bed_file(work)
    results = {}
    for rep in range(args.repeats):
        for name, file, n in CASES:
            overrides = [f'insertion.file="{wide}"'] if name == "wide_bed" else []
            for r in ranks:
                out = os.path.join(work, "bench_runs", f"mpi_{name}_{r}")
                s = run_once(binary, r, os.path.join(SCENARIOS, file), out, overrides)
                pss = s["particle_steps_per_second"]
                results.setdefault((name, r), []).append(pss)
                ghosts = s["decomposition"]["ghosts_per_rank_max"] if "decomposition" in s else 0
                results.setdefault((name, r, "ghosts"), []).append(ghosts)
                print(f"  pass {rep + 1}/{args.repeats}  {name:12s} ranks={r}  {pss:.3g} particle-steps/s, "
                      f"{ghosts} ghosts per rank at most", flush=True)
    rows = []
    for name, _, n in CASES:
        base = statistics.median(results[(name, ranks[0])])
        for r in ranks:
            v = results[(name, r)]
            rows.append({"case": name, "N": n, "ranks": r, "threads_per_rank": 1, "pss_min": f"{min(v):.4g}",
                         "pss_median": f"{statistics.median(v):.4g}", "pss_max": f"{max(v):.4g}",
                         "speedup_vs_1": f"{statistics.median(v) / base:.3f}",
                         "ghosts_per_rank_max": max(results[(name, r, "ghosts")])})
    with open(args.out + ".tmp", "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(args.out + ".tmp", args.out)
    print("\n| case | N | ranks | particle-steps/s min / median / max | speed-up vs 1 rank | ghosts per rank |"
          "\n|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['N']} | {r['ranks']} | {r['pss_min']} / {r['pss_median']} / {r['pss_max']} | "
              f"{r['speedup_vs_1']} | {r['ghosts_per_rank_max']} |")
    wide2 = [r for r in rows if r["case"] == "wide_bed" and r["ranks"] == 2]
    if wide2:
        ok = float(wide2[0]["speedup_vs_1"]) >= 1.8
        print(f"\ntarget: wide bed, 2 ranks >= 1.8x of 1 rank: {wide2[0]['speedup_vs_1']}x -> {'met' if ok else 'NOT met'}")
    print(f"mpi_bench: wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
