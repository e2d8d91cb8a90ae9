#!/usr/bin/env bash
# lib/ is layered by pipeline stage: a wing includes only itself and the wings below it,
# in the order below (docs/building.md §3.1, "Source layout"). Every quoted include in lib/
# must name its wing ("io/gmm_file.h"), and no wing may reach up.
set -u
cd "$(dirname "$0")/../.."
order=(util io scene photons fit tree render splat cli)
rank() { local i; for i in "${!order[@]}"; do [ "${order[$i]}" = "$1" ] && { echo "$i"; return; }; done; echo -1; }
bad=0
for d in lib/*/; do
    w=$(basename "$d")
    [ "$(rank "$w")" -ge 0 ] || { echo "lib/$w: a folder that is not a known wing"; bad=1; }
done
[ -z "$(find lib -maxdepth 1 -type f)" ] || { echo "files directly in lib/:"; find lib -maxdepth 1 -type f; bad=1; }
while IFS=: read -r file _ inc; do
    w=$(echo "$file" | cut -d/ -f2)
    target=$(echo "$inc" | sed -E 's/.*#include "([^"]+)".*/\1/')
    case $target in */*) ;; *) echo "$file: include \"$target\" does not name its wing"; bad=1; continue ;; esac
    tw=${target%%/*}
    [ -e "lib/$target" ] || { echo "$file: include \"$target\" not found under lib/"; bad=1; continue; }
    if [ "$(rank "$tw")" -gt "$(rank "$w")" ]; then
        echo "$file: wing $w includes $target from wing $tw above it"; bad=1
    fi
done < <(grep -rn '#include "' lib --include=*.h --include=*.cpp)
[ $bad = 0 ] && echo "wings: ${#order[@]} wings, every include points down"
exit $bad
