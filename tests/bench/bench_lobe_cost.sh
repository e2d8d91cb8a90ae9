#!/usr/bin/env bash
# Issue 16's speed target: does the GMM keep its speed-up over the BRE in a Henyey-Greenstein
# medium (direction lobes in the cells, the fit and the render; the BRE pays for the phase
# function per photon) within 20% of the isotropic case? examples/forward-fog as it is (g =
# 0.8) and the same scene with g = 0, each: photon-shoot -n N to a file (counted in both
# pipelines), the BRE render, and gmm-fit -k K + gmm-tree + LOD render; CPU seconds (user + sys,
# every process), the two scenes interleaved REPEAT times, the fastest of each kept (other
# work on the machine only ever adds time).
#   LC_N [1000000]  LC_K [4096]  LC_RES [320,240]  LC_THREADS [2]  REPEAT [2]
set -euo pipefail
cd "$(dirname "$0")/../.."
TOP=$(pwd)
BIN_ABS=${BIN_ABS:-$TOP/bin}
PATH="$BIN_ABS:$PATH"
N=${LC_N:-1000000}; K=${LC_K:-4096}; RES=${LC_RES:-320,240}; T="--threads ${LC_THREADS:-2}"
work=$(mktemp -d /tmp/vpgmm-bench-lobes.XXXXXX)
trap 'rm -rf "$work"' EXIT
source tests/bench/timed.bash
cp examples/forward-fog/scene.json "$work/hg.json"
sed 's/"type": "hg", "g": 0.8/"type": "hg", "g": 0/' examples/forward-fog/scene.json > "$work/iso.json"
grep -q '"g": 0}' "$work/iso.json" || { echo "bench_lobe_cost: could not make the g = 0 scene"; exit 1; }

min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a == "" || b < a) ? b : a }'; }
declare -A BRE GMM
echo "bench_lobe_cost: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), forward-fog at $RES, N=$N, K=$K"
for r in $(seq "${REPEAT:-2}"); do
    for s in hg iso; do
        S=$work/$s.json
        ts=0 ts_cpu=0 tb=0 tb_cpu=0 tg=0 tg_cpu=0
        timed ts photon-shoot -q $T -n "$N" "$S" -o "$work/p.photons"
        timed tb gmm-render -q $T --resolution "$RES" "$S" "$work/p.photons" -o "$work/bre-$s.exr"
        timed tg gmm-fit -q $T "$work/p.photons" -k "$K" -o "$work/fit.gmm"
        timed tg gmm-tree -q $T "$work/fit.gmm" -o "$work/fit.gtree"
        timed tg gmm-render -q $T --resolution "$RES" "$S" "$work/fit.gtree" -o "$work/gmm-$s.exr"
        b=$(awk -v a="$ts_cpu" -v b="$tb_cpu" 'BEGIN { print a + b }')
        g=$(awk -v a="$ts_cpu" -v b="$tg_cpu" 'BEGIN { print a + b }')
        echo "  round $r $s: shoot $ts_cpu, BRE render $tb_cpu, GMM fit + tree + render $tg_cpu CPU s; BRE/GMM $(awk -v a="$b" -v b="$g" 'BEGIN { printf "%.2f", a / b }')"
        BRE[$s]=$(min "${BRE[$s]:-}" "$b")
        GMM[$s]=$(min "${GMM[$s]:-}" "$g")
    done
done
awk -v bh="${BRE[hg]}" -v gh="${GMM[hg]}" -v bi="${BRE[iso]}" -v gi="${GMM[iso]}" 'BEGIN {
    printf "fastest: isotropic BRE %.2f s, GMM %.2f s, speed-up %.2f; HG g = 0.8 BRE %.2f s, GMM %.2f s, speed-up %.2f\n", bi, gi, bi / gi, bh, gh, bh / gh
    printf "HG speed-up / isotropic speed-up: %.3f (target >= 0.8); GMM time HG / isotropic: %.3f, BRE: %.3f\n", (bh / gh) / (bi / gi), gh / gi, bh / bi }'
