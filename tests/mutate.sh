#!/usr/bin/env bash
# Mutation testing (make mutate): each tests/mutations/*.mut plants one plausible bug in a
# COPY of the sources (build/mutate/tree; lib/ itself is never written), rebuilds that copy
# incrementally, runs the tests the file names and reports whether they caught it. A
# mutant that survives is a bug the suite would let through: add a test, then keep the
# mutation here.
#
# A mutation file:
#   # one line saying what the bug is
#   file: lib/tree/integrals.cpp
#   unit: Integrals.*:Lod.*        (gtest filter; "*" for every unit test; "-" for none)
#   cli: render_pipeline gmm_fit   (optional: tests/cli scripts to run as well)
#   - exact text of the original (must occur exactly once; \n joins consecutive lines)
#   + its replacement
# Several -/+ pairs make one mutation (a bug spanning two lines of one file).
#
# Usage: tests/mutate.sh [NAME-REGEX]   Environment: MUTATE_JOBS (default 2).
# Ends with "N killed, N survived" (", N invalid" when a mutation did not apply or build).
set -u
cd "$(dirname "$0")/.."
ROOT=$(pwd)
PICK=${1:-.}
JOBS=${MUTATE_JOBS:-2}
WORK=$ROOT/build/mutate
TREE=$WORK/tree
scratch=""
cleanup() { [ -n "$scratch" ] && rm -rf "$scratch"; }
trap cleanup EXIT
trap 'echo "mutate: interrupted"; exit 130' INT TERM

# The copy: sources from this checkout, objects seeded from its release build (same
# sources, so every object but the mutated file's is up to date).
[ -x build/release/vpgmm_test ] || { echo "mutate: build first (make all build/release/vpgmm_test)"; exit 2; }
# Everything at the top level but the build outputs, so whatever the Makefile's `all` needs
# (sources, scripts, data) is there.
mkdir -p "$TREE"
for d in *; do
    case $d in build|bin|out) continue ;; esac
    rm -rf "${TREE:?}/$d"
    cp -a "$d" "$TREE/$d"
done
rm -rf "$TREE/build/release" "$TREE/bin"
mkdir -p "$TREE/build"
cp -a build/release "$TREE/build/release"
cp -a bin "$TREE/bin"
rm -rf "$TREE/build/mutate"

field() { sed -n "s/^$1:[[:space:]]*//p" "$2" | head -1; }

killed=0; survived=0; invalid=0; survivors=()
for m in tests/mutations/*.mut; do
    name=$(basename "$m" .mut)
    [[ $name =~ $PICK ]] || continue
    desc=$(grep -m1 '^#' "$m" | sed 's/^#[[:space:]]*//')
    file=$(field file "$m"); unit=$(field unit "$m"); cli=$(field cli "$m")
    [ -n "$unit" ] || unit='*'
    if ! /usr/bin/python3 "$ROOT/tests/mutation_apply.py" "$TREE/$file" "$m"; then
        echo "INVALID  $name: does not apply ($desc)"; invalid=$((invalid+1)); continue
    fi
    log=$WORK/$name.log
    verdict=""
    targets="all build/release/vpgmm_test"
    [ -n "$cli" ] && targets="$targets $(ls tests/progs/*.cpp | sed 's|tests/progs/\(.*\)\.cpp|build/release/progs/\1|' | paste -sd' ')"
    # shellcheck disable=SC2086
    if ! make -C "$TREE" --no-print-directory -s -j"$JOBS" $targets >"$log" 2>&1; then
        verdict=invalid
    else
        by=()
        if [ "$unit" != - ]; then
            (cd "$TREE" && timeout 900 build/release/vpgmm_test --gtest_filter="$unit" --gtest_brief=1) >>"$log" 2>&1 ||
                by+=("unit $(grep -E '^\[  FAILED  \] [A-Za-z0-9_]+\.' "$log" | sed -E 's/^\[  FAILED  \] ([^ ]+).*/\1/' | sort -u | head -3 | paste -sd, -)")
        fi
        for c in $cli; do
            scratch=$(mktemp -d /tmp/vpgmm-mut.XXXXXX)
            (cd "$scratch" && BIN_ABS=$TREE/bin BUILD_ABS=$TREE/build/release timeout 900 bash "$TREE/tests/cli/$c.sh") >>"$log" 2>&1 ||
                by+=("cli/$c")
            rm -rf "$scratch"; scratch=""
        done
        [ ${#by[@]} -gt 0 ] && verdict="killed" || verdict="survived"
    fi
    # Back to the original text; touched, so the next build recompiles it.
    cp "$ROOT/$file" "$TREE/$file"; touch "$TREE/$file"
    case $verdict in
        killed) killed=$((killed+1)); echo "KILLED   $name: $desc [by ${by[*]}]" ;;
        survived) survived=$((survived+1)); survivors+=("$name"); echo "SURVIVED $name: $desc" ;;
        invalid) invalid=$((invalid+1)); echo "INVALID  $name: does not build ($desc; $log)" ;;
    esac
done
# Leave the copy's objects matching the sources again.
make -C "$TREE" --no-print-directory -s -j"$JOBS" all build/release/vpgmm_test >/dev/null 2>&1
[ $survived -gt 0 ] && printf 'survived: %s\n' "${survivors[@]}"
echo "$killed killed, $survived survived$( [ $invalid -gt 0 ] && echo ", $invalid invalid")"
[ $survived = 0 ] && [ $invalid = 0 ]
