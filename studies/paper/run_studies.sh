#!/usr/bin/env bash
# Issue 14 runs 6, 5, 2 and 4, one after the other (cheapest first), each into output/paper/<name>/. Re-running
# continues: a finished run or sweep member is skipped, an interrupted one resumes from its checkpoint. Run from the
# repository root:
#   bash studies/paper/run_studies.sh [SEDEM_BINARY]      (default build/sedem)
# Costs on one core of the team's VM (small boxes step at about 5e6 particle-steps/s): run 6 ~0.5 h, run 5 ~1.5 h,
# run 2 ~0.8 h per K_ad (7), run 4 0.8-1.7 h per K_ad (4, two at a time); split across sessions by re-running.
set -u
sedem=${1:-build/sedem}
out=output/paper
mkdir -p "$out"

# One run into DIR: skipped when finished, resumed when it has a checkpoint, else started.
single() {
  local dir=$1
  shift
  if [ -f "$dir/summary.json" ]; then echo "run_studies: $dir done"; return; fi
  echo "run_studies: $dir ($(date +%T))"
  if [ -f "$dir/checkpoint.h5" ]; then
    "$sedem" resume "$dir" --threads 1 --quiet || echo "run_studies: $dir ended with status $?"
  else
    "$sedem" run "$@" --threads 1 --quiet --output "$dir" --force || echo "run_studies: $dir ended with status $?"
  fi
}

# Run 6 (claim 8): the polydisperse box to 5 s, so that landing and shrinkage separate (E = 1e6 Pa, K_ad = 0).
single "$out/poly_5s" examples/polydisperse-fast.toml --set run.duration=5
# Run 5: the piston at P / sigma_y = 20 (E = 1e11 Pa, K_ad = 100 N/m, P = 1 MPa, R_m = 4.4e11 1/m).
single "$out/piston_paper" studies/paper/piston_paper.toml
# Run 2: phi(K_ad) at the paper's E in the V21 box.
"$sedem" sweep studies/paper/v21_box.toml --set material.adhesion=0,0.01,0.03,0.1,0.3,2.4,9.6 --seeds 1 --jobs 1 \
  --threads-per-job 1 --output "$out/v21_box" || echo "run_studies: v21_box ended with status $?"
# Run 4: the net-load cap in a 10 d bed.
"$sedem" sweep studies/paper/bed_box.toml --set material.adhesion=0,1,10,100 --seeds 1 --jobs 2 \
  --threads-per-job 1 --output "$out/bed_box" || echo "run_studies: bed_box ended with status $?"
