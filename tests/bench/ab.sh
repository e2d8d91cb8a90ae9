#!/usr/bin/env bash
# Two command lines timed against each other in rounds of A B B A (docs/building.md §4.2): on
# this project's VM a process's system time depends on its place in a sequence (every other
# streamed fit in a row paid 0.2 s more), so rounds of "A, then B" credit that to one side.
#
# Usage: tests/bench/ab.sh [-n ROUNDS] 'COMMAND A' 'COMMAND B'
#   Each command runs through bash -c (pipelines welcome; its output is discarded), 2 ROUNDS
#   times in all (default ROUNDS 3). Prints each run, then per command the means of wall,
#   user and system seconds (every process of the command line) and CPU = user + system, and
#   B's CPU and wall over A's. Exits non-zero if a run fails.
set -euo pipefail
rounds=3
if [ "${1:-}" = -n ]; then
    rounds=$2
    shift 2
fi
[ "$#" = 2 ] && [ "$rounds" -ge 1 ] 2>/dev/null || {
    echo "usage: $0 [-n ROUNDS] 'COMMAND A' 'COMMAND B'" >&2
    exit 2
}
declare -A cmd=([A]=$1 [B]=$2)
runs=""  # "SIDE WALL USER SYS" a line: the means below are read from these
for ((r = 1; r <= rounds; r++)); do
    for side in A B B A; do
        if ! t=$( { TIMEFORMAT='%R %U %S'; time bash -c "${cmd[$side]}" >/dev/null 2>&1; } 2>&1 ); then
            echo "ab.sh: command $side failed: ${cmd[$side]}" >&2
            exit 1
        fi
        read -r w u s <<< "$t"
        echo "round $r $side: wall $w user $u sys $s"
        runs+="$side $w $u $s"$'\n'
    done
done
printf '%s' "$runs" | awk -v ca="${cmd[A]}" -v cb="${cmd[B]}" '
    { n[$1]++; w[$1] += $2; u[$1] += $3; y[$1] += $4 }
    END {
        for (i = 0; i < 2; i++) {
            s = i ? "B" : "A"
            printf "%s mean of %d: wall %.3f user %.3f sys %.3f CPU %.3f  (%s)\n", s, n[s], w[s] / n[s],
                   u[s] / n[s], y[s] / n[s], (u[s] + y[s]) / n[s], i ? cb : ca
        }
        c = (u["A"] + y["A"] > 0) ? sprintf("%.3f", (u["B"] + y["B"]) / (u["A"] + y["A"])) : "-"
        r = (w["A"] > 0) ? sprintf("%.3f", w["B"] / w["A"]) : "-"
        printf "B / A: CPU %s, wall %s\n", c, r
    }'
