#!/usr/bin/env bash
# A converged reference image for the time-to-error bench (issue 14): the mean of REF_SEEDS
# independent BRE renders of REF_PHOTONS photons each (photon seeds and render seeds 2001...,
# disjoint from the seeds the benches compare), and the reference's own error estimated from
# the spread across seeds.
#
#   tests/bench/make_reference.sh SCENE OUT.exr
#
# Environment (defaults in brackets):
#   REF_RES      W,H [320,240] (must be the bench's resolution)
#   REF_PHOTONS  photons per render [20000000]
#   REF_SEEDS    renders averaged [4]
#   REF_THREADS  threads [2]
#   REF_LOOKUP   photons in each BRE kernel (gmm-render --bre-lookup) [the renderer's default]:
#                fewer blur a narrow peak less (a kernel's radius grows as (LOOKUP/PHOTONS)^(1/3))
#                and each render is noisier (more seeds)
#   REF_CACHE    folder keeping each seed's render, so that a later run with more seeds
#                renders only the new ones [/tmp/vpgmm-ref-<scene folder>-<res>-<photons>]
#
# Error estimate: with S renders of variance v each (relative to sum ref^2), the relMSE e_i
# of render i against the mean of the other S-1 has expectation v * S / (S-1); so
# v = mean(e_i) * (S-1) / S and the mean of all S has variance v / S. This is what the
# reference adds, in expectation, to every relMSE measured against it ("ref_relmse", printed
# and written with the command into OUT with .txt for .exr, which the bench reads). It does not see the bias the k-NN
# radius of BRE keeps at REF_PHOTONS (the bench's BRE curve shows how that shrinks with N).
set -euo pipefail
[ $# = 2 ] || { sed -n '2,10p' "$0"; exit 2; }
cd "$(dirname "$0")/../.."
BIN_ABS=${BIN_ABS:-$(pwd)/bin}
PATH="$BIN_ABS:$PATH"
SCENE=$(realpath "$1")
OUT=$2
RES=${REF_RES:-320,240}
NPH=${REF_PHOTONS:-20000000}
SEEDS=${REF_SEEDS:-4}
THREADS=${REF_THREADS:-2}
LOOKUP=${REF_LOOKUP:+--bre-lookup $REF_LOOKUP}
[ "$SEEDS" -ge 2 ] || { echo "make_reference: REF_SEEDS must be at least 2 (the spread is the error estimate)"; exit 2; }
CACHE=${REF_CACHE:-/tmp/vpgmm-ref-$(basename "$(dirname "$SCENE")")-${RES/,/x}-$NPH${REF_LOOKUP:+-k$REF_LOOKUP}}
mkdir -p "$CACHE"
echo "reference for $SCENE at $RES: $SEEDS x $NPH photons (BRE${REF_LOOKUP:+, $REF_LOOKUP photons a kernel}), renders in $CACHE"
refs=()
for s in $(seq 1 "$SEEDS"); do
    r=$CACHE/seed$s.exr
    if [ ! -s "$r" ]; then
        start=$(date +%s.%N)
        photon-shoot -q --threads "$THREADS" --seed $((2000 + s)) -n "$NPH" "$SCENE" -o "$CACHE/p.photons"
        gmm-render -q --threads "$THREADS" --seed $((2000 + s)) --resolution "$RES" $LOOKUP "$SCENE" "$CACHE/p.photons" \
            -o "$CACHE/.seed$s.exr"
        rm -f "$CACHE/p.photons"
        mv "$CACHE/.seed$s.exr" "$r"
        echo "seed $s: $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s wall"
    fi
    refs+=("$r")
done
exr-tool -q mean "$OUT" "${refs[@]}"
sum=0
for i in "${!refs[@]}"; do
    others=()
    for j in "${!refs[@]}"; do [ "$i" = "$j" ] || others+=("${refs[$j]}"); done
    exr-tool -q mean "$CACHE/others.exr" "${others[@]}"
    e=$(exr-tool relmse "${refs[$i]}" "$CACHE/others.exr")
    echo "seed $((i + 1)) against the mean of the others: relMSE $e"
    sum=$(awk -v a="$sum" -v b="$e" 'BEGIN { printf "%.9g", a + b }')
done
rm -f "$CACHE/others.exr"
v=$(awk -v s="$sum" -v n="$SEEDS" 'BEGIN { printf "%.4g", s / n * (n - 1) / n }')
ref=$(awk -v v="$v" -v n="$SEEDS" 'BEGIN { printf "%.4g", v / n }')
echo "one render's relMSE (variance): $v; the reference (mean of $SEEDS): ref_relmse $ref"
{
    echo "command: REF_RES=$RES REF_PHOTONS=$NPH REF_SEEDS=$SEEDS${REF_LOOKUP:+ REF_LOOKUP=$REF_LOOKUP} tests/bench/make_reference.sh $1 $2"
    echo "render_relmse=$v"
    echo "ref_relmse=$ref"
} > "${OUT%.exr}.txt"
echo "wrote $OUT ($(stat -c %s "$OUT") bytes) and ${OUT%.exr}.txt"
