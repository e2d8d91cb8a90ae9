# Helpers for the CLI tests (sourced). Each test runs in a fresh scratch folder; $BIN_ABS
# holds the tools, $BUILD_ABS the build (test programs in $BUILD_ABS/progs).
set -euo pipefail
PATH="$BIN_ABS:$PATH"
FIXTURES="$BUILD_ABS/progs/make-fixtures"

fail() { echo "FAILED: $*" >&2; exit 1; }
# expect_exit CODE cmd...: the command must exit with exactly CODE.
expect_exit() {
    local want=$1; shift
    set +e; "$@" >out.txt 2>err.txt; local got=$?; set -e
    [ "$got" = "$want" ] || { cat out.txt err.txt >&2; fail "'$*' exited $got, expected $want"; }
}
# expect_grep PATTERN FILE
expect_grep() { grep -qE -- "$1" "$2" || { cat "$2" >&2; fail "'$1' not found in $2"; }; }
