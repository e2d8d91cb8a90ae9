#!/usr/bin/env bash
# Renders fogroom (tests/bench/fogroom/scene.json, copied from shared/reference/fogroom) with the
# GMM tree and with BRE from the same photons (and the same surface photons), and with the
# reference path tracer (gmm-render --estimator path, PT_SPP samples; 0: skipped), and prints the
# mean radiance (first channel) of the reference regions against the means of Mitsuba 0.6's
# photon mapper and path tracer and pbrt-v4's path tracer (shared/reference/README.md).
#
#   tests/bench/bench_fogroom.sh [OUT_DIR]      N, K, SPP, PT_SPP, SEED, THREADS from the environment
#
# FINAL_GATHER=G (default 0: none) adds a GMM render with --final-gather G; BRE=0 leaves the
# BRE render out (it takes most of the time). PT_ERROR=1 renders the path tracer a second time
# with the next seed and prints its time to 1% relMSE: two independent unbiased renders differ
# by twice the variance of one, so one render's relMSE is half theirs (exr-tool relmse, whole
# image), and relMSE falls as 1/spp.
#
# Needs oiiotool (openimageio-tools) for the region means, as shared/reference/regions.sh.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN_ABS:-${BIN:-$ROOT/bin}}
SCENE=$ROOT/tests/bench/fogroom/scene.json
OUT=${1:-$ROOT/out/bench-fogroom}
N=${N:-1000000}; K=${K:-4096}; SPP=${SPP:-4}; PT_SPP=${PT_SPP:-256}; SEED=${SEED:-1}; THREADS=${THREADS:-0}
FINAL_GATHER=${FINAL_GATHER:-0}; BRE=${BRE:-1}; PT_ERROR=${PT_ERROR:-0}
command -v oiiotool >/dev/null || { echo "bench_fogroom.sh: needs oiiotool (apt-get install openimageio-tools)" >&2; exit 2; }
mkdir -p "$OUT"
T=(); [ "$THREADS" != 0 ] && T=(-t "$THREADS")
timed() {  # label command...: runs it, appends "label seconds" to times.txt
    local label=$1; shift
    local t0=$(date +%s.%N); "$@"; local t1=$(date +%s.%N)
    printf '%-12s %8.1f s\n' "$label" "$(echo "$t1 - $t0" | bc)" | tee -a "$OUT/times.txt" >&2
}
: > "$OUT/times.txt"
timed shoot "$BIN/photon-shoot" "$SCENE" -n "$N" --seed "$SEED" -q "${T[@]}" -o "$OUT/photons.vph" --surface-photons "$OUT/surface.vph"
timed init  "$BIN/gmm-init" "$OUT/photons.vph" -k "$K" -q -o "$OUT/init.gmm"
timed fit   "$BIN/gmm-fit" "$OUT/photons.vph" --init "$OUT/init.gmm" -q "${T[@]}" -o "$OUT/fit.gmm"
timed tree  "$BIN/gmm-tree" "$OUT/fit.gmm" -q -o "$OUT/fit.gtree"
R=("$BIN/gmm-render" "$SCENE" --spp "$SPP" --seed "$SEED" -q "${T[@]}" --surface-photons "$OUT/surface.vph")
timed gmm   "${R[@]}" "$OUT/fit.gtree" -o "$OUT/gmm.exr" --time-map "$OUT/gmm-time.exr"
images=(gmm)
if [ "$FINAL_GATHER" != 0 ]; then
    timed gmm+fg "${R[@]}" "$OUT/fit.gtree" --final-gather "$FINAL_GATHER" -o "$OUT/gmm+fg.exr"
    images+=(gmm+fg)
fi
[ "$BRE" != 0 ] && { timed bre "${R[@]}" "$OUT/photons.vph" -o "$OUT/bre.exr"; images+=(bre); }
if [ "$PT_SPP" != 0 ]; then
    images+=(path)
    timed path "$BIN/gmm-render" "$SCENE" --estimator path --spp "$PT_SPP" --seed "$SEED" -q "${T[@]}" -o "$OUT/path.exr"
    if [ "$PT_ERROR" = 1 ]; then
        timed path2 "$BIN/gmm-render" "$SCENE" --estimator path --spp "$PT_SPP" --seed "$((SEED + 1))" -q "${T[@]}" -o "$OUT/path2.exr"
        half=$(echo "$("$BIN/exr-tool" relmse "$OUT/path.exr" "$OUT/path2.exr") / 2" | bc -l)
        t=$(awk '$1 == "path" {print $2}' "$OUT/times.txt")
        printf 'path tracer: relMSE %.4g at %s spp in %s s (wall); 1%% relMSE at %.0f spp, about %.0f s\n' \
            "$half" "$PT_SPP" "$t" "$(echo "$PT_SPP * $half / 0.01" | bc -l)" "$(echo "$t * $half / 0.01" | bc -l)" | tee -a "$OUT/times.txt" >&2
    fi
fi

# Region W x H + X + Y in pixels of the 320 x 240 image, then the means of Mitsuba's photon
# mapper, Mitsuba volpath 256 and 1024 spp, pbrt-v4 volpath 512 spp.
REGIONS="medium_green_wall 16x40+300+30 0.1259 0.1269 0.1273 0.1277
floor_open 20x10+150+212 0.2602 0.2614 0.2621 0.2629
red_wall 20x30+10+80 0.2606 0.2615 0.2604 0.2618
caustic_peak 4x2+115+187 1.322 1.285 1.363 1.429
caustic_wide 8x3+112+186 0.979 1.000 1.047 1.062
light_and_glow 40x10+140+0 0.6586 0.6588 0.6722 0.6635
whole 320x240+0+0 0.2385 0.2405 0.2407 0.2406"
mean_of() { oiiotool "$1" --resize 320x240 --cut "$2" --printstats 2>/dev/null | awk '/Stats Avg/{print $3; exit}'; }
printf '\nfogroom, %s photons, K = %s, %s spp, seed %s\n' "$N" "$K" "$SPP" "$SEED"
printf 'ours/ref: against the mean of the four reference renders\n'
printf '%-18s %8s %8s %8s %8s |' region pm vp256 vp1024 pbrt
for img in "${images[@]}"; do printf ' %8s %7s' "$img" "/ref"; done
echo
while read -r name box pm v256 v1024 pbrt; do
    ref=$(echo "($pm + $v256 + $v1024 + $pbrt) / 4" | bc -l)
    printf '%-18s %8s %8s %8s %8s |' "$name" "$pm" "$v256" "$v1024" "$pbrt"
    for img in "${images[@]}"; do
        v=$(mean_of "$OUT/$img.exr" "$box")
        printf ' %8.4f %+6.1f%%' "$v" "$(echo "100 * ($v / $ref - 1)" | bc -l)"
    done
    echo
done <<< "$REGIONS"
printf '\nstage times (wall):\n'; cat "$OUT/times.txt"
