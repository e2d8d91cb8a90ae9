#!/usr/bin/env bash
# The test runner behind `make test`: unit tests (GoogleTest, lib/*_test.cpp), CLI tests
# (tests/cli/*.sh), the Python package's tests (python/tests/test_*.py), the pipeline on a
# private single-node Slurm (tests/slurm/*.sh) and a brief fuzz run of every reader. Ends with
# "N passed, N failed" (", N skipped" when a stage was skipped: on purpose, or because it
# cannot run here, with the reason); zero tests is a failure.
#
# Environment: BIN (tools), BUILD (build dir), SANITIZE, FUZZ_SECONDS (default 8),
# TEST_FILTER (regexp on test names), PYTHON (default: the first python3 on PATH with numpy),
# STAGES (default "unit cli python slurm fuzz"), SLURM_REQUIRED=1 (a Slurm that cannot start
# here is a failure, not a skip: make test-slurm).
set -u
cd "$(dirname "$0")/.."
BIN=${BIN:-bin}; BUILD=${BUILD:-build/release}; SANITIZE=${SANITIZE:-0}
FUZZ_SECONDS=${FUZZ_SECONDS:-8}
FILTER=${TEST_FILTER:-.}
export BIN BUILD SANITIZE
export BIN_ABS=$(cd "$BIN" && pwd) BUILD_ABS=$(cd "$BUILD" && pwd)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The Python tests need numpy: a python3 earlier on PATH without it (pyenv, a bare venv) would
# fail them for nothing, so take the first one that has it.
if [ -z "${PYTHON:-}" ]; then
    PYTHON=python3
    for p in $(type -ap python3); do "$p" -c 'import numpy' 2>/dev/null && { PYTHON=$p; break; }; done
fi
export PYTHON
PY=$PYTHON
# A test's time limit: sanitizer builds run several times slower (ASan, UBSan checks).
LIMIT=600; [ "$SANITIZE" = 1 ] && LIMIT=1800
STAGES=${STAGES:-unit cli python slurm fuzz}
stage() { [[ " $STAGES " == *" $1 "* ]]; }
passed=0; failed=0; failures=(); skipped=0; skips=()
skip() { skipped=$((skipped+1)); skips+=("$1"); echo "SKIP $1"; }
[ "$STAGES" = "unit cli python slurm fuzz" ] || echo "stages: $STAGES (of unit cli python slurm fuzz)"
logdir=$(mktemp -d /tmp/vpgmm-test.XXXXXX)

record() {  # name rc log
    if [ "$2" = 0 ]; then passed=$((passed+1)); printf 'PASS %s\n' "$1"
    else failed=$((failed+1)); failures+=("$1"); printf 'FAIL %s (exit %s)\n' "$1" "$2"; sed 's/^/    /' "$3" | tail -40; fi
}

# Unit tests: each GoogleTest case counts as one test.
if ! stage unit; then :
elif [ -x "$BUILD/vpgmm_test" ]; then
    log=$logdir/unit.log
    timeout $LIMIT "$BUILD/vpgmm_test" --gtest_filter="*" --gtest_brief=0 >"$log" 2>&1; rc=$?
    while read -r name; do passed=$((passed+1)); printf 'PASS unit %s\n' "$name"; done < <(grep -E '^\[       OK \]' "$log" | sed -E 's/^\[       OK \] ([^ ]+).*/\1/' | grep -E "$FILTER")
    while read -r name; do failed=$((failed+1)); failures+=("unit $name"); printf 'FAIL unit %s\n' "$name"; done < <(grep -E '^\[  FAILED  \] [A-Za-z0-9_]+\.[A-Za-z0-9_/]+( |$)' "$log" | sed -E 's/^\[  FAILED  \] ([^ ]+).*/\1/' | sort -u)
    if [ $rc != 0 ] && ! grep -q '^\[  FAILED  \]' "$log"; then
        failed=$((failed+1)); failures+=("unit (crashed)"); echo "FAIL unit binary exited $rc"; tail -40 "$log"
    fi
    grep -B30 -E '^\[  FAILED  \] [A-Za-z0-9_]+\.' "$log" | grep -vE '^\[ (RUN|      OK) ' | head -80
else
    failed=$((failed+1)); failures+=("unit binary missing"); echo "FAIL unit: $BUILD/vpgmm_test not built"
fi

# in_scratch LOG COMMAND...: runs COMMAND in a fresh scratch folder under the time limit,
# output to LOG; returns its exit status.
in_scratch() {
    local log=$1 rc; shift
    local scratch; scratch=$(mktemp -d /tmp/vpgmm-test-run.XXXXXX)
    (cd "$scratch" && timeout $LIMIT "$@") >"$log" 2>&1; rc=$?
    rm -rf "$scratch"
    return $rc
}

# CLI tests: one script, one test, in a fresh scratch folder.
for t in tests/cli/*.sh; do
    stage cli || break
    [ -e "$t" ] || continue
    name=cli/$(basename "$t" .sh)
    [[ $name =~ $FILTER ]] || continue
    log=$logdir/$(basename "$t").log
    in_scratch "$log" bash "$PWD/$t"
    record "$name" $? "$log"
done

# The Python package (python/, numpy, written from formats/ alone), from the source tree.
for t in python/tests/test_*.py; do
    stage python || break
    [ -e "$t" ] || continue
    name=python/$(basename "$t" .py)
    [[ $name =~ $FILTER ]] || continue
    log=$logdir/$(basename "$t").log
    in_scratch "$log" $PY "$PWD/$t"
    record "$name" $? "$log"
done

# The Slurm examples on a private cluster the test starts and stops. Exit 77 says the daemons
# cannot start here (not root, no slurm-wlm): a skip that names the reason, or a failure where
# SLURM_REQUIRED=1 asks for the cluster.
for t in tests/slurm/*.sh; do
    stage slurm || break
    [ -e "$t" ] || continue
    name=slurm/$(basename "$t" .sh)
    [[ $name =~ $FILTER ]] || continue
    log=$logdir/slurm-$(basename "$t").log
    in_scratch "$log" bash "$PWD/$t"; rc=$?
    if [ $rc = 77 ] && [ "${SLURM_REQUIRED:-0}" != 1 ]; then
        skip "$name (not run: $(grep -m1 -o 'NOT TESTED: [^(]*' "$log" | sed 's/^NOT TESTED: //; s/ *$//'))"
    else
        record "$name" $rc "$log"
    fi
done

# Brief fuzzing of every reader (longer: make fuzz). Without clang++ the stage cannot run:
# that is a failure, not a silent pass; FUZZ_SECONDS=0 skips it on purpose, counted as such.
if ! stage fuzz; then :
elif [ "$FUZZ_SECONDS" = 0 ]; then
    [[ fuzz =~ $FILTER ]] && skip "fuzz (FUZZ_SECONDS=0)"
elif ! command -v clang++ >/dev/null; then
    if [[ fuzz =~ $FILTER ]]; then
        echo "clang++ not found: the fuzz stage needs clang and libFuzzer (make deps)" >"$logdir/fuzz-missing.log"
        record "fuzz (clang++ missing)" 1 "$logdir/fuzz-missing.log"
    fi
else
    if make --no-print-directory -s fuzz-build >"$logdir/fuzz-build.log" 2>&1; then
        for f in build/fuzz/fuzz_*; do
            [ -x "$f" ] || continue
            name=fuzz/$(basename "$f")
            [[ $name =~ $FILTER ]] || continue
            seeds=tests/fuzz/seeds/$(basename "$f" | sed 's/^fuzz_//')
            corpus=$(mktemp -d /tmp/vpgmm-fuzz.XXXXXX)
            log=$logdir/$(basename "$f").log
            ASAN_OPTIONS=detect_leaks=1 timeout $((FUZZ_SECONDS + 60)) "$f" -max_total_time="$FUZZ_SECONDS" \
                -rss_limit_mb=2048 -timeout=10 "$corpus" $( [ -d "$seeds" ] && echo "$seeds" ) >"$log" 2>&1
            record "$name" $? "$log"; rm -rf "$corpus"
        done
    else
        record "fuzz/build" 1 "$logdir/fuzz-build.log"
    fi
fi

rm -rf "$logdir"
total=$((passed + failed))
if [ $failed -gt 0 ]; then printf 'failed: %s\n' "${failures[@]}"; fi
if [ $skipped -gt 0 ]; then printf 'skipped: %s\n' "${skips[@]}"; fi
if [ $total = 0 ]; then echo "no tests were run"; echo "0 passed, 1 failed"; exit 1; fi
echo "$passed passed, $failed failed$( [ $skipped -gt 0 ] && echo ", $skipped skipped")"
[ $failed = 0 ]
