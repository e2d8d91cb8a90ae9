# tests/bench/ab.sh: two command lines timed in rounds of A B B A (docs/building.md §4.2), each
# side's means over its runs, B over A; a failing run or a bad call is an error.
source "$(dirname "$0")/common.bash"
AB=$(cd "$(dirname "$0")/../.." && pwd)/tests/bench/ab.sh

bash "$AB" -n 2 "echo A >> $PWD/order.txt" "echo B >> $PWD/order.txt; sleep 0.2" > ab.txt ||
    { cat ab.txt; fail "ab.sh exited $?"; }
[ "$(tr -d '\n' < order.txt)" = ABBAABBA ] || fail "runs in the order $(tr -d '\n' < order.txt), not ABBAABBA"
[ "$(grep -c '^round [12] [AB]: wall ' ab.txt)" = 8 ] || { cat ab.txt; fail "not eight runs printed"; }
expect_grep '^A mean of 4: wall [0-9.]+ user [0-9.]+ sys [0-9.]+ CPU [0-9.]+  \(echo A ' ab.txt
expect_grep '^B mean of 4: wall 0\.[2-9][0-9]* ' ab.txt  # B's sleep shows in its mean wall time
wall_b_over_a=$(sed -n 's/^B \/ A: CPU [0-9.-]*, wall \([0-9.]*\)$/\1/p' ab.txt)
awk -v r="$wall_b_over_a" 'BEGIN { exit !(r > 2) }' || { cat ab.txt; fail "B / A wall is $wall_b_over_a"; }

bash "$AB" 'true' 'false' > fail.txt 2>&1 && fail "a failing command B gave exit 0"
expect_grep 'command B failed: false' fail.txt
rc=0
bash "$AB" 'true' > usage.txt 2>&1 || rc=$?
[ "$rc" = 2 ] || fail "one command: exit $rc, not 2"
expect_grep '^usage: ' usage.txt
echo OK
