#!/usr/bin/env bash
# Issue 14 item 4: `gmm-fit -k auto` against fixed K at the same photon budget. For each N in
# KA_NS, the streamed one-stream pipeline (`photon-shoot --stream | gmm-fit - -k K
# --max-photons N`, gmm-tree, LOD render) for every K in KA_KS and for -k auto; relMSE
# against the scene's converged reference (tests/bench/make_reference.sh) and the total time
# (wall and CPU, all processes; shoot + fit + tree + render). Prints, per N, the best fixed K
# (lowest relMSE), the K auto chose, and auto's time and error against that best.
# Each point is run once per photon seed S in KA_SEEDS (the stream's --seed S): with several,
# each seed's line, then the means over them (K too: auto may choose differently per seed),
# which the best K and the ratios use, with the half range of relMSE relative to its mean.
#   KA_SCENES [sphere-caustic smoke]  KA_NS [262144 1048576 4194304]
#   KA_KS [256 512 1024 2048 4096 8192 16384 32768]  KA_RES [320,240]  KA_THREADS [2]
#   KA_FIT_FLAGS extra gmm-fit options (both arms)  KA_SEEDS photon seeds [1]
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
read -r -a SEEDS <<< "${KA_SEEDS:-1}"
work=$(mktemp -d /tmp/vpgmm-bench-kauto.XXXXXX)
trap 'rm -rf "$work"' EXIT
source tests/bench/timed.bash
source tests/bench/pipeline.bash

# point LABEL K N: the pipeline once per seed in SEEDS; prints "K wall cpu relmse", the means
# over the seeds, and with several seeds the half range of relMSE relative to its mean
# ("+-12%"), each seed's own line (LABEL seed S: ...) going to the terminal before it.
point() {
    local label=$1 k=$2 n=$3 s
    : > "$work/seeds"
    for s in "${SEEDS[@]}"; do
        stream_point "$k" "$n" "$s"
        echo "$SP_K $SP_WALL $SP_CPU $SP_RELMSE" >> "$work/seeds"
        [ "${#SEEDS[@]}" = 1 ] || echo "$label seed $s: $SP_K $SP_WALL $SP_CPU $SP_RELMSE" >&3
    done
    awk '{ k += $1; w += $2; c += $3; e += $4; lo = NR == 1 || $4 < lo ? $4 : lo; hi = NR == 1 || $4 > hi ? $4 : hi }
        END { e /= NR; printf "%.0f %.3f %.3f %.6g", k / NR, w / NR, c / NR, e
              if (NR > 1) printf " +-%.0f%%", (e > 0 ? (hi - lo) / 2 / e * 100 : 0); printf "\n" }' "$work/seeds"
}
exec 3>&1

echo "bench_k_auto: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $RES, photon seeds ${SEEDS[*]}"
for name in "${SCENES[@]}"; do
    SCENE=$TOP/examples/$name/scene.json
    REF=$TOP/examples/$name/images/reference-${RES/,/x}.exr
    [ -e "$REF" ] || { echo "== $name: no reference $REF; skipped"; continue; }
    echo "== $name"
    for n in "${NS[@]}"; do
        : > "$work/fixed"
        for k in "${KS[@]}"; do
            [ $((n / k)) -ge 16 ] || continue
            point "  N=$n fixed K $k" "$k" "$n" | tee -a "$work/fixed" | sed "s/^/  N=$n fixed K /"
        done
        read -r ka wa ca ea sa < <(point "  N=$n auto" auto "$n")
        # (a failure inside the process substitution does not stop the script: its FAILED line
        # would be read as the numbers)
        [[ $ka =~ ^[0-9]+$ ]] || { echo "  N=$n auto: $ka $wa $ca $ea ${sa:-}"; exit 1; }
        echo "  N=$n auto  K $ka $wa $ca $ea${sa:+ $sa}"
        sort -g -k4 "$work/fixed" | head -1 | {
            read -r kb wb cb eb _
            awk -v n="$n" -v kb="$kb" -v wb="$wb" -v cb="$cb" -v eb="$eb" -v ka="$ka" -v wa="$wa" -v ca="$ca" -v ea="$ea" 'BEGIN {
                printf "N=%d: best fixed K=%d relMSE %.5f (%.2f s wall, %.2f s CPU); auto K=%d relMSE %.5f (%.2f s, %.2f s): error x%.3f, CPU time x%.3f\n",
                    n, kb, eb, wb, cb, ka, ea, wa, ca, ea / eb, ca / cb }'
        }
    done
done
