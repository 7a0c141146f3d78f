#!/bin/sh
# run_bench.py end to end on the settled bed at 1/50 of its steps, sedem alone on 1 and 2 threads: it writes the CSV
# (with each run's share of the time on all its threads) and the table. A check that the bench works, not a
# measurement. Usage: run_bench_smoke.sh SEDEM_BINARY SOURCE_DIR
set -e
bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! python3 "$src/bench/run_bench.py" "$bin" --quick --no-anchors --cases settled_bed --threads 1,2 --repeats 1 \
  --out "$work/results.csv" --work "$work" >"$work/log" 2>&1; then
  cat "$work/log"
  exit 1
fi
head -1 "$work/results.csv" | grep -q "share_on_all_threads" || { echo "no share_on_all_threads column"; exit 1; }
grep -q "^settled_bed,2000,2," "$work/results.csv" || { cat "$work/results.csv"; exit 1; }
grep -q "^| settled_bed (N = 2000) | 2" "$work/results.md" || { cat "$work/results.md"; exit 1; }
echo "run_bench.py: results.csv and results.md written"
