#!/usr/bin/env bash
# The merge of one frame, after its tiles: DIR/image.exr = the sum of DIR/tile0.exr ..
# tile(TILES-1).exr (exr-tool add; the tiles are zero outside their rows). Submitted by submit.sh:
#   sbatch --dependency=afterok:RENDERJOB merge.sbatch BIN DIR TILES
#SBATCH --job-name=vpgmm-merge
set -euo pipefail
[ $# = 3 ] || { echo "usage: merge.sbatch BIN DIR TILES" >&2; exit 2; }
bin=$1 dir=$2 tiles=$3
echo "vpgmm-slurm: merge start $(date +%s.%N) on $(hostname)"
parts=(); for ((t = 0; t < tiles; t++)); do parts+=("$dir/tile$t.exr"); done
"$bin/exr-tool" add "$dir/image.exr" "${parts[@]}"
echo "vpgmm-slurm: merge end $(date +%s.%N)"
