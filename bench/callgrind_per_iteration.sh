#!/bin/bash
# Instructions per call of FUNCTION (inclusive), independent of the machine's
# load: runs BENCH under callgrind with a benchmark filter and divides
# FUNCTION's inclusive instruction count by its number of calls (Google
# Benchmark runs several rounds of iterations; counting calls takes them all).
#   bench/callgrind_per_iteration.sh build/bench/abical_bench 'BM_LinearFit/8$' 'abical::FitLinear(' [min_time]
set -euo pipefail
bench=$1 filter=$2 function=$3 min_time=${4:-0.5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bench" \
  --benchmark_filter="$filter" --benchmark_min_time="$min_time" >/dev/null 2>"$tmp/err"
callgrind_annotate --inclusive=yes --tree=caller "$tmp/cg.out" 2>/dev/null >"$tmp/tree"
# The callers' lines ("< ... (N x)") precede the function's own ("* ...").
awk -v f="$function" -v flt="$filter" '
  /^ *[0-9,]+ .*< / { line = $0; sub(/.*\(/, "", line); sub(/x\).*/, "", line);
                      gsub(/,/, "", line); calls += line; next }
  /^ *[0-9,]+ .* \* / { if (index($0, f) > 0) { ir = $1; gsub(/,/, "", ir); found = 1; exit }
                        calls = 0; next }
  /^$/ { calls = 0 }
  END { if (!found) { print "not found: " f > "/dev/stderr"; exit 1 }
        printf "%s %s: %.0f instructions per call (%d calls)\n", flt, f, ir / calls, calls }
' "$tmp/tree"
