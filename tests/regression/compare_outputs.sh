#!/usr/bin/env bash
# Byte-for-byte comparison of two sedem binaries on the cases that exercise every part of a step: the demo, the
# adhesive bidisperse case, the Darcy piston and the anchors' settled bed. Use it for changes that must not change a
# result (restructuring, speed work that keeps the floating-point order):
#
#   git worktree add /tmp/old <commit> && make -C /tmp/old build      # the reference binary
#   tests/regression/compare_outputs.sh /tmp/old/build/sedem build/sedem [--quick] [--threads N]
#
# Every output file of each run is compared with cmp, except those that hold wall times or the output path
# (summary.json, checkpoint.h5, scenario.resolved.toml) and the lock file (sedem.lock); size_distribution.csv is
# compared when both binaries wrote it (binaries before issue 17 do not). Exits 0 when all are identical, 1 on the first difference.
# --quick shortens every case to a few seconds of wall time (for iterating); without it the cases run as the
# architecture issue states them (about 10 minutes on 2 cores for both binaries).
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
old=$(realpath "$1")
new=$(realpath "$2")
shift 2
quick=0
threads=2
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --threads) threads="$2"; shift ;;
    *) echo "compare_outputs: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
root=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# name | scenario (relative to the repository root) | overrides (full) | overrides (--quick)
cases=(
  "demo|examples/demo.toml|run.duration=0.2|run.duration=0.04"
  "bidisperse-adhesive-fast|examples/bidisperse-adhesive-fast.toml||run.duration=0.03"
  "piston-fast|examples/piston-fast.toml|run.duration=0.3|run.duration=0.03"
  "settled-bed|bench/scenarios/settled_bed.toml||run.duration=3.9999e-5"
)

status=0
for entry in "${cases[@]}"; do
  IFS='|' read -r name file full short <<<"$entry"
  overrides=$full
  [ "$quick" = 1 ] && overrides=$short
  set_args=()
  for o in $overrides; do set_args+=(--set "$o"); done
  for which in old new; do
    bin=$old
    [ "$which" = new ] && bin=$new
    # The scenario's relative paths (insertion files) resolve against its own folder, so run from the root.
    (cd "$root" && "$bin" run "$file" "${set_args[@]}" --output "$work/$which/$name" --threads "$threads" --quiet) \
      >"$work/$which-$name.log" 2>&1 || { echo "compare_outputs: $name failed with $bin:"; tail -5 "$work/$which-$name.log"; exit 1; }
  done
  for which in old new; do
    [ -f "$work/old/$name/size_distribution.csv" ] || rm -f "$work/$which/$name/size_distribution.csv"
  done
  files=$(cd "$work/old/$name" && find . -type f ! -name summary.json ! -name checkpoint.h5 \
            ! -name scenario.resolved.toml ! -name sedem.lock ! -path './figures/*' | sort)
  newfiles=$(cd "$work/new/$name" && find . -type f ! -name summary.json ! -name checkpoint.h5 \
            ! -name scenario.resolved.toml ! -name sedem.lock ! -path './figures/*' | sort)
  if [ "$files" != "$newfiles" ]; then
    echo "compare_outputs: $name: the two runs wrote different files"
    diff <(echo "$files") <(echo "$newfiles") || true
    status=1
    continue
  fi
  count=0
  for f in $files; do
    if ! cmp -s "$work/old/$name/$f" "$work/new/$name/$f"; then
      echo "compare_outputs: $name: $f differs"
      cmp "$work/old/$name/$f" "$work/new/$name/$f" | head -1 || true
      status=1
    fi
    count=$((count + 1))
  done
  [ "$status" = 0 ] && echo "compare_outputs: $name: $count files identical"
done
exit $status
