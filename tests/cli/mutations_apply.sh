#!/usr/bin/env bash
# Every mutation in tests/mutations still applies: its file exists and each '- ' text occurs
# there exactly once. Code moves; a mutation that no longer applies tests nothing, and
# tests/mutate.sh says so only when that mutation is run.
set -u
cd "$(dirname "$0")/../.."
bad=0 n=0
for m in tests/mutations/*.mut; do
    n=$((n + 1))
    file=$(sed -n 's/^file:[[:space:]]*//p' "$m" | head -1)
    [ -n "$file" ] && [ -f "$file" ] || { echo "$m: no such file '$file'"; bad=1; continue; }
    python3 tests/mutation_apply.py --check "$file" "$m" || bad=1
done
[ "$n" -gt 0 ] || { echo "no mutations found"; bad=1; }
[ "$bad" = 0 ] && echo "ok: $n mutations apply"
exit "$bad"
