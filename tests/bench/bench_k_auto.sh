#!/usr/bin/env bash
# Issue 14 item 4: `gmm-fit -k auto` against fixed K at the same photon budget. For each N in
# KA_NS, the streamed one-stream pipeline (`photon-shoot --stream | gmm-fit - -k K
# --max-photons N`, gmm-tree, LOD render) for every K in KA_KS and for -k auto; relMSE
# against the scene's converged reference (tests/bench/make_reference.sh) and the total time
# (wall and CPU, all processes; shoot + fit + tree + render). Prints, per N, the best fixed K
# (lowest relMSE), the K auto chose, and auto's time and error against that best.
#   KA_SCENES [sphere-caustic smoke]  KA_NS [262144 1048576 4194304]
#   KA_KS [256 512 1024 2048 4096 8192 16384 32768]  KA_RES [320,240]  KA_THREADS [2]
#   KA_FIT_FLAGS extra gmm-fit options (both arms)
set -euo pipefail
cd "$(dirname "$0")/../.."
TOP=$(pwd)
BIN_ABS=${BIN_ABS:-$TOP/bin}
PATH="$BIN_ABS:$PATH"
read -r -a SCENES <<< "${KA_SCENES:-sphere-caustic smoke}"
read -r -a NS <<< "${KA_NS:-262144 1048576 4194304}"
read -r -a KS <<< "${KA_KS:-256 512 1024 2048 4096 8192 16384 32768}"
RES=${KA_RES:-320,240}
T="--threads ${KA_THREADS:-2}"
read -r -a FIT_FLAGS <<< "${KA_FIT_FLAGS:-}"
work=$(mktemp -d /tmp/vpgmm-bench-kauto.XXXXXX)
trap 'rm -rf "$work"' EXIT
source tests/bench/timed.bash

fit_stage() {  # K N
    photon-shoot -q $T --stream --seed 1 "$SCENE" -o - |
        gmm-fit - -q $T -k "$1" --max-photons "$2" "${FIT_FLAGS[@]}" -o "$work/fit.gmm"
}
point() {  # K N: prints "K wall cpu relmse"
    local tp=0 tp_cpu=0  # (timed keeps its own local t)
    timed tp fit_stage "$1" "$2"
    timed tp gmm-tree -q $T "$work/fit.gmm" -o "$work/fit.gtree"
    timed tp gmm-render -q $T --resolution "$RES" "$SCENE" "$work/fit.gtree" -o "$work/gmm.exr"
    echo "$(gmm-info "$work/fit.gmm" | sed -n 's/^components: //p') $tp $tp_cpu $(exr-tool relmse "$work/gmm.exr" "$REF")"
}

echo "bench_k_auto: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $RES"
for name in "${SCENES[@]}"; do
    SCENE=$TOP/examples/$name/scene.json
    REF=$TOP/examples/$name/images/reference-${RES/,/x}.exr
    [ -e "$REF" ] || { echo "== $name: no reference $REF; skipped"; continue; }
    echo "== $name"
    for n in "${NS[@]}"; do
        : > "$work/fixed"
        for k in "${KS[@]}"; do
            [ $((n / k)) -ge 16 ] || continue
            point "$k" "$n" | tee -a "$work/fixed" | sed "s/^/  N=$n fixed K /"
        done
        read -r ka wa ca ea < <(point auto "$n")
        echo "  N=$n auto  K $ka $wa $ca $ea"
        sort -g -k4 "$work/fixed" | head -1 | {
            read -r kb wb cb eb
            awk -v n="$n" -v kb="$kb" -v wb="$wb" -v cb="$cb" -v eb="$eb" -v ka="$ka" -v wa="$wa" -v ca="$ca" -v ea="$ea" 'BEGIN {
                printf "N=%d: best fixed K=%d relMSE %.5f (%.2f s wall, %.2f s CPU); auto K=%d relMSE %.5f (%.2f s, %.2f s): error x%.3f, CPU time x%.3f\n",
                    n, kb, eb, wb, cb, ka, ea, wa, ca, ea / eb, ca / cb }'
        }
    done
done
