#!/usr/bin/env bash
# The Makefile relinks every tool when its build folder is gone and bin/ is not (a dry run,
# `make -n`, against an empty build folder): a bare .SECONDARY once made make rebuild the
# library and keep the old tools, because a missing secondary prerequisite counts as up to
# date. Also: every compile line carries -ffp-contract=off (docs/building.md §3.2).
set -u
cd "$(dirname "$0")/../.."
fail() { echo "FAILED: $*" >&2; exit 1; }
BIN=${BIN:-bin}
tmp=$(mktemp -d /tmp/vpgmm-makefile.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
[ -x "$BIN/gmm-fit" ] || fail "$BIN/gmm-fit not built"
make -n --no-print-directory BUILD="$tmp/build" BIN="$BIN" all > "$tmp/plan" 2>&1 || { cat "$tmp/plan"; fail "make -n failed"; }
tools=$(ls tools/*.cpp | wc -l)
links=$(grep -cE -- "-o $BIN/[a-z-]+$" "$tmp/plan")
[ "$links" = "$tools" ] || { grep -E -- "-o $BIN/" "$tmp/plan"; fail "with $tmp/build empty, make would relink $links of $tools tools"; }
compiles=$(grep -c -- " -c " "$tmp/plan")
contract=$(grep -- " -c " "$tmp/plan" | grep -c -- "-ffp-contract=off")
[ "$compiles" -gt 0 ] && [ "$contract" = "$compiles" ] || fail "$contract of $compiles compile lines have -ffp-contract=off"
echo "makefile: an empty build folder relinks all $tools tools; $compiles compiles without FMA contraction"
