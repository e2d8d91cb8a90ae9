#!/usr/bin/env bash
# `make bench`: every tests/bench/bench_*.sh in turn. Each prints its own table with ratios
# against a baseline measured in the same run. BENCH_FILTER selects by name.
set -u
cd "$(dirname "$0")/../.."
export BIN=${BIN:-bin} BUILD=${BUILD:-build/release}
export BIN_ABS=$(cd "$BIN" && pwd) BUILD_ABS=$(cd "$BUILD" && pwd)
rc=0
for b in tests/bench/bench_*.sh; do
    [ -e "$b" ] || continue
    [[ $(basename "$b") =~ ${BENCH_FILTER:-.} ]] || continue
    echo "== $(basename "$b" .sh)"
    bash "$b" || { echo "bench $(basename "$b") FAILED"; rc=1; }
done
exit $rc
