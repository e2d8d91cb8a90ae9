#!/usr/bin/env bash
# One photon shard (job array task T = SLURM_ARRAY_TASK_ID, 1..SHARDS): photon-shoot with seed
# SEED_BASE + T and photons N*T/SHARDS - N*(T-1)/SHARDS, so the shards add up to N; written to
# DIR/shardT.photons. Submitted by submit.sh:
#   sbatch --array=1-SHARDS shoot.sbatch BIN SCENE DIR FRAME SEED_BASE N SHARDS
#SBATCH --job-name=vpgmm-shoot
set -euo pipefail
[ $# = 7 ] || { echo "usage: shoot.sbatch BIN SCENE DIR FRAME SEED_BASE N SHARDS" >&2; exit 2; }
bin=$1 scene=$2 dir=$3 frame=$4 seed_base=$5 n=$6 shards=$7
t=${SLURM_ARRAY_TASK_ID:?shoot.sbatch runs as a job array task}
out=$dir/shard$t.photons
echo "vpgmm-slurm: shoot $t start $(date +%s.%N) on $(hostname)"
if [ -e "$out" ] && ! [ "$scene" -nt "$out" ]; then
    echo "vpgmm-slurm: $out is up to date"
else
    count=$(( n * t / shards - n * (t - 1) / shards ))
    "$bin/photon-shoot" "$scene" -t "${SLURM_CPUS_PER_TASK:-0}" -n "$count" --frame "$frame" \
        --seed $((seed_base + t)) -o "$out"
fi
echo "vpgmm-slurm: shoot $t end $(date +%s.%N)"
