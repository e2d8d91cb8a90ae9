#!/usr/bin/env bash
# Issue 11's cost target: what the surface-photon terms (caustic and global k-NN estimates at
# the defaults) add to the GMM-tree render of fogroom. CPU seconds (user + sys) of gmm-render
# --threads 1 without and with --surface-photons, the two interleaved and repeated, since the
# machine is shared; the table prints each run's ratio, the median ratio and the ratio of the
# fastest runs (other work on the machine only ever adds time, so the minimum of several runs
# is the steadier estimate). BASE_BIN (a folder holding another build's gmm-render, e.g.
# main's, and optionally its photon-shoot, which then shoots that build's own surface photons)
# adds the same pair for that build, interleaved in the same rounds, so before/after is
# measured in one run on one load.
#
#   tests/bench/bench_surface_cost.sh [OUT_DIR]
#
# Environment [defaults]: N photons [1000000], K Gaussians [4096], SPP [1], REPEAT rounds [3],
# SEED [1], BASE_BIN [unset], SCENE [tests/bench/fogroom/scene.json].
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN_ABS:-${BIN:-$ROOT/bin}}
SCENE=${SCENE:-$ROOT/tests/bench/fogroom/scene.json}
OUT=${1:-$ROOT/out/bench-surface-cost}
N=${N:-1000000}; K=${K:-4096}; SPP=${SPP:-1}; REPEAT=${REPEAT:-3}; SEED=${SEED:-1}
BASE_BIN=${BASE_BIN:-}
[ -x /usr/bin/time ] || { echo "bench_surface_cost.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
mkdir -p "$OUT"
"$BIN/photon-shoot" "$SCENE" -n "$N" --seed "$SEED" -q -o "$OUT/photons.vph" --surface-photons "$OUT/surface-this.vph"
surface_base=$OUT/surface-this.vph
if [ -n "$BASE_BIN" ] && [ -x "$BASE_BIN/photon-shoot" ]; then
    surface_base=$OUT/surface-base.vph
    "$BASE_BIN/photon-shoot" "$SCENE" -n "$N" --seed "$SEED" -q -o "$OUT/photons-base.vph" --surface-photons "$surface_base"
fi
"$BIN/gmm-init" "$OUT/photons.vph" -k "$K" -q -o "$OUT/init.gmm"
"$BIN/gmm-fit" "$OUT/photons.vph" --init "$OUT/init.gmm" -q -o "$OUT/fit.gmm"
"$BIN/gmm-tree" "$OUT/fit.gmm" -q -o "$OUT/fit.gtree"

cpu() {  # bin-folder output [options]: CPU seconds of one single-threaded render
    local b=$1 o=$2; shift 2
    /usr/bin/time -f '%U %S' -o "$OUT/time.txt" "$b/gmm-render" "$SCENE" "$OUT/fit.gtree" --spp "$SPP" \
        --seed "$SEED" -q --threads 1 -o "$OUT/$o" "$@"
    awk '{printf "%.2f", $1 + $2}' "$OUT/time.txt"
}
bins=("$BIN"); names=(this)
[ -n "$BASE_BIN" ] && { bins+=("$BASE_BIN"); names+=(base); }
printf 'fogroom, %s photons, K = %s, %s spp, --threads 1, CPU seconds\n' "$N" "$K" "$SPP"
printf '%-6s %-5s %9s %9s %7s\n' round bin without with ratio
declare -A ratios withs withouts
surfaces=("$OUT/surface-this.vph" "$surface_base")
for r in $(seq "$REPEAT"); do
    for i in "${!bins[@]}"; do
        a=$(cpu "${bins[$i]}" "without-${names[$i]}.exr")
        b=$(cpu "${bins[$i]}" "with-${names[$i]}.exr" --surface-photons "${surfaces[$i]}")
        q=$(echo "$b / $a" | bc -l)
        ratios[${names[$i]}]+="$q "; withouts[${names[$i]}]+="$a "; withs[${names[$i]}]+="$b "
        printf '%-6s %-5s %9s %9s %7.3f\n' "$r" "${names[$i]}" "$a" "$b" "$q"
    done
done
lowest() { tr ' ' '\n' <<< "$1" | grep . | sort -g | head -1; }
for n in "${names[@]}"; do
    m=$(tr ' ' '\n' <<< "${ratios[$n]}" | grep . | sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}')
    lo=$(echo "$(lowest "${withs[$n]}") / $(lowest "${withouts[$n]}")" | bc -l)
    printf '%-5s with/without: median %.3f (surface terms +%.0f%%), fastest runs %.3f (+%.0f%%)\n' "$n" "$m" \
        "$(echo "100 * ($m - 1)" | bc -l)" "$lo" "$(echo "100 * ($lo - 1)" | bc -l)"
done
if [ -n "$BASE_BIN" ] && [ "$surface_base" = "$OUT/surface-this.vph" ] && command -v oiiotool >/dev/null; then
    printf 'largest pixel difference this/base, with surface photons: '
    oiiotool "$OUT/with-this.exr" "$OUT/with-base.exr" --absdiff --printstats 2>/dev/null | awk '/Stats Max/{print $3, $4, $5; exit}'
fi
