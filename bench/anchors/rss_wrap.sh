#!/bin/sh
# usage: rss_wrap.sh PREFIX COMMAND [ARGS...]
# Runs COMMAND under GNU time (/usr/bin/time -v) and writes its report to PREFIX.rank<R>.time (R = the Open MPI
# rank, 0 for a run without mpirun): run_bench.py sums the "Maximum resident set size" of the ranks.
p="$1"; shift
exec /usr/bin/time -v -o "$p.rank${OMPI_COMM_WORLD_RANK:-0}.time" "$@"
