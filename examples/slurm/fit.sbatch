#!/usr/bin/env bash
# The fit of one frame, after its shards: DIR/all.photons (the shards' cat), the initial guess
# DIR/init.gmm (gmm-init -k K; first frame only), DIR/fit.gmm and its tree DIR/fit.gtree.
# From the second frame on PREV is the previous frame's fit.gmm: the fit starts from it
# (--init) and, with PRIOR > 0, is pulled towards it (--temporal-prior PRIOR). Submitted by
# submit.sh:
#   sbatch --dependency=afterok:SHARDJOB[:PREVFITJOB] fit.sbatch BIN DIR SHARDS K PREV|- PRIOR [FIT_FLAGS]
#SBATCH --job-name=vpgmm-fit
set -euo pipefail
[ $# -ge 6 ] || { echo "usage: fit.sbatch BIN DIR SHARDS K PREV|- PRIOR [FIT_FLAGS]" >&2; exit 2; }
bin=$1 dir=$2 shards=$3 k=$4 prev=$5 prior=$6 fit_flags=${7:-}
threads=${SLURM_CPUS_PER_TASK:-0}
# fresh OUT IN...: OUT exists and is not older than any IN.
fresh() { local out=$1 f; shift; [ -e "$out" ] || return 1; for f; do [ "$f" -nt "$out" ] && return 1; done; return 0; }
echo "vpgmm-slurm: fit start $(date +%s.%N) on $(hostname)"
parts=(); for ((t = 1; t <= shards; t++)); do parts+=("$dir/shard$t.photons"); done
all=$dir/all.photons
if ! fresh "$all" "${parts[@]}"; then
    cat "${parts[@]}" > "$all.tmp.${SLURM_JOB_ID:-$$}" && mv "$all.tmp.${SLURM_JOB_ID:-$$}" "$all"
fi
if [ "$prev" = - ]; then
    init=$dir/init.gmm prior_flags=()
    fresh "$init" "$all" || "$bin/gmm-init" "$all" -t "$threads" -k "$k" -o "$init"
else
    init=$prev prior_flags=(--temporal-prior "$prior")
fi
# shellcheck disable=SC2086  # FIT_FLAGS is a list of options
fresh "$dir/fit.gmm" "$all" "$init" || \
    "$bin/gmm-fit" "$all" -t "$threads" --init "$init" "${prior_flags[@]}" $fit_flags -o "$dir/fit.gmm"
fresh "$dir/fit.gtree" "$dir/fit.gmm" || "$bin/gmm-tree" "$dir/fit.gmm" -t "$threads" -o "$dir/fit.gtree"
echo "vpgmm-slurm: fit end $(date +%s.%N)"
