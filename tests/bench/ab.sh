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
declare -A cmd=([A]=$1 [B]=$2) wall=([A]=0 [B]=0) user=([A]=0 [B]=0) sys=([A]=0 [B]=0)
add() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a + b }'; }
for ((r = 1; r <= rounds; r++)); do
    for side in A B B A; do
        if ! t=$( { TIMEFORMAT='%R %U %S'; time bash -c "${cmd[$side]}" >/dev/null 2>&1; } 2>&1 ); then
            echo "ab.sh: command $side failed: ${cmd[$side]}" >&2
            exit 1
        fi
        read -r w u s <<< "$t"
        echo "round $r $side: wall $w user $u sys $s"
        wall[$side]=$(add "${wall[$side]}" "$w")
        user[$side]=$(add "${user[$side]}" "$u")
        sys[$side]=$(add "${sys[$side]}" "$s")
    done
done
n=$((2 * rounds))
for side in A B; do
    awk -v s="$side" -v w="${wall[$side]}" -v u="${user[$side]}" -v y="${sys[$side]}" -v n="$n" -v c="${cmd[$side]}" \
        'BEGIN { printf "%s mean of %d: wall %.3f user %.3f sys %.3f CPU %.3f  (%s)\n", s, n, w / n, u / n, y / n, (u + y) / n, c }'
done
awk -v wa="${wall[A]}" -v wb="${wall[B]}" -v ca="$(add "${user[A]}" "${sys[A]}")" -v cb="$(add "${user[B]}" "${sys[B]}")" \
    'BEGIN { c = (ca > 0) ? sprintf("%.3f", cb / ca) : "-"; w = (wa > 0) ? sprintf("%.3f", wb / wa) : "-"
             printf "B / A: CPU %s, wall %s\n", c, w }'
