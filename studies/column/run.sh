#!/usr/bin/env bash
# The runs behind docs/reproduction.md, "S2 and S5 with the column coupling beside the paper's model": the -fast
# examples under the paper's fluid and under fluid.coupling = "column" (Beetstra; S2 also Di Felice), and the
# cake-dominated examples/column-filtration.toml under both couplings. One thread each, niced; then
# summarize.py writes results.csv. Usage: studies/column/run.sh SEDEM_BINARY OUT_DIR
set -euo pipefail
sedem=$(realpath "$1")
out=$(realpath -m "$2")
root=$(cd "$(dirname "$0")/../.." && pwd)
ex="$root/examples"
mkdir -p "$out"
run() { local name=$1; shift; nice -n 19 "$sedem" run "$@" -o "$out/$name" --threads 1 --force -q; }
col='fluid.coupling="column"'
run s2_paper "$ex/sedimentation-fast.toml"                                   # 0.8 s = 1.6 t0
run s2_col "$ex/sedimentation-fast.toml" --set "$col" --set run.duration=2.0 \
  --set 'output.profile_times=[0.4,0.8,1.2,1.6,2.0]'
run s2_colDF "$ex/sedimentation-fast.toml" --set "$col" --set 'fluid.drag_correlation="di-felice"' \
  --set run.duration=1.6 --set 'output.profile_times=[0.4,0.8,1.2,1.6]'
run s5_paper "$ex/piston-fast.toml"                                          # 1.2 s = 4.9 t0
run s5_col "$ex/piston-fast.toml" --set "$col"
run cf_col "$ex/column-filtration.toml" --set 'output.profile_times=[0.05,0.1,0.2,0.4]'
run cf_paper "$ex/column-filtration.toml" --set 'fluid.coupling="paper"' --set 'output.profile_times=[0.05,0.1,0.2,0.4]'
python3 "$root/studies/column/summarize.py" "$out" "$root/studies/column/results.csv"
