#!/usr/bin/env bash
# One tile of the render (job array task T = SLURM_ARRAY_TASK_ID, 0..TILES-1): gmm-render of
# DIR/fit.gtree at RES (W,H) with --crop 0,T*H/TILES,W,(T+1)*H/TILES, a full-size image that is
# zero outside its rows, to DIR/tileT.exr. Submitted by submit.sh:
#   sbatch --array=0-$((TILES-1)) --dependency=afterok:FITJOB render.sbatch BIN SCENE DIR FRAME RES TILES [RENDER_FLAGS]
#SBATCH --job-name=vpgmm-render
set -euo pipefail
[ $# -ge 6 ] || { echo "usage: render.sbatch BIN SCENE DIR FRAME RES TILES [RENDER_FLAGS]" >&2; exit 2; }
bin=$1 scene=$2 dir=$3 frame=$4 res=$5 tiles=$6 render_flags=${7:-}
t=${SLURM_ARRAY_TASK_ID:?render.sbatch runs as a job array task}
w=${res%,*} h=${res#*,}
out=$dir/tile$t.exr
echo "vpgmm-slurm: render $t start $(date +%s.%N) on $(hostname)"
if [ -e "$out" ] && ! [ "$dir/fit.gtree" -nt "$out" ] && ! [ "$scene" -nt "$out" ]; then
    echo "vpgmm-slurm: $out is up to date"
else
    # shellcheck disable=SC2086  # RENDER_FLAGS is a list of options
    "$bin/gmm-render" "$scene" "$dir/fit.gtree" -t "${SLURM_CPUS_PER_TASK:-0}" --frame "$frame" \
        --resolution "$res" --crop "0,$((t * h / tiles)),$w,$(((t + 1) * h / tiles))" $render_flags -o "$out"
fi
echo "vpgmm-slurm: render $t end $(date +%s.%N)"
