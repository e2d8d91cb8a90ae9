#!/usr/bin/env bash
# Submit the vpgmm pipeline to Slurm: photon shards, the fit and the tiled render of one frame
# or of every frame of an animation, as job arrays chained by --dependency=afterok.
#
#   examples/slurm/submit.sh                          one frame of the sphere caustic
#   N=4000000 K=16384 SHARDS=16 TILES=16 RES=1280,960 examples/slurm/submit.sh
#   FRAMES=24 PRIOR=9 SCENE=examples/bumpy-sphere/scene.json examples/slurm/submit.sh
#   WAIT=1 examples/slurm/submit.sh                   also wait for the jobs and check the images
#
# Every job reads and writes files in WORK (a folder every node sees), one folder per frame
# (WORK/f000, WORK/f001, ...):
#
#   job (script)                   array        reads                          writes
#   f000-shoot (shoot.sbatch)      1..SHARDS    SCENE                          shard$T.photons (seed: frame index*SHARDS + T)
#   f000-fit   (fit.sbatch)        -            shard*.photons [, previous     all.photons (cat of the shards), init.gmm
#                                               frame's fit.gmm]               (first frame only), fit.gmm, fit.gtree
#   f000-render (render.sbatch)    0..TILES-1   SCENE, fit.gtree               tile$T.exr (rows T*H/TILES .. (T+1)*H/TILES)
#   f000-merge (merge.sbatch)      -            tile*.exr                      image.exr (exr-tool add)
#
# The fit waits for its frame's shards and, from the second frame on, for the previous frame's
# fit: it starts from that fit (gmm-fit --init) and, with PRIOR > 0, is pulled towards it
# (--temporal-prior PRIOR). Shooting and rendering of different frames run in parallel.
#
# Re-running resumes, like make: a step is submitted only if its output is missing or older
# than an input, or if a step it reads was submitted (then it is redone after it); a step whose
# job from an earlier run is still queued or running is not submitted again (later steps wait
# for that job). Jobs also skip outputs that are already up to date, and the tools write their
# outputs atomically, so a killed or requeued job leaves no partial file. Changing a parameter
# (N, K, RES, ...) does not make old outputs stale: use a new WORK or delete them.
#
# Parameters, from the environment (defaults in brackets):
#   SCENE [examples/sphere-caustic/scene.json]  WORK [./slurm-work]  BIN [the tree's bin/]
#   N photons a frame, over all shards [1000000]    SHARDS [4]    K Gaussians [follows N: ~N/256]
#   RES W,H [320,240]    TILES [4]
#   FRAMES [1]   FIRST_FRAME [0]   FRAME_STEP [1]: frame index i is the scene's frame
#                FIRST_FRAME + i*FRAME_STEP      PRIOR: gmm-fit --temporal-prior for frames 1.. [0]
#   PARTITION [the cluster's default]   CPUS per job [1]   TIME limit per job [empty: the partition's]
#   SBATCH_FLAGS: more sbatch options for every job (e.g. "--account=ABC --qos=high")
#   FIT_FLAGS, RENDER_FLAGS: more options for gmm-fit and gmm-render
#   WAIT=1: wait until the submitted jobs have left the queue, then check every frame's image
#   DRY_RUN=1: print the sbatch command lines instead of running them
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
TOP=$(cd "$HERE/../.." && pwd)
BIN=${BIN:-$TOP/bin}
SCENE=${SCENE:-$TOP/examples/sphere-caustic/scene.json}
WORK=${WORK:-$PWD/slurm-work}
N=${N:-1000000}; SHARDS=${SHARDS:-4}
# K follows N as in the examples' Makefiles (examples/params.mk): the power of two nearest to
# N/256, at least 16 (1M photons: 4096).
[[ $N =~ ^[1-9][0-9]*$ ]] && K=${K:-$(awk -v n="$N" 'BEGIN { k = n / 256; p = 16; while (p * 2 <= k * sqrt(2)) p *= 2; print p }')}
RES=${RES:-320,240}; TILES=${TILES:-4}
FRAMES=${FRAMES:-1}; FIRST_FRAME=${FIRST_FRAME:-0}; FRAME_STEP=${FRAME_STEP:-1}; PRIOR=${PRIOR:-0}
PARTITION=${PARTITION:-}; CPUS=${CPUS:-1}; TIME=${TIME:-}
SBATCH_FLAGS=${SBATCH_FLAGS:-}; FIT_FLAGS=${FIT_FLAGS:-}; RENDER_FLAGS=${RENDER_FLAGS:-}
WAIT=${WAIT:-0}; DRY_RUN=${DRY_RUN:-0}

die() { echo "submit.sh: $*" >&2; exit 2; }
posint() { [[ $2 =~ ^[1-9][0-9]*$ ]] || die "$1 must be a positive integer, not '$2'"; }
posint N "$N"; posint SHARDS "$SHARDS"; posint K "$K"; posint TILES "$TILES"; posint FRAMES "$FRAMES"; posint CPUS "$CPUS"
[[ $RES =~ ^[1-9][0-9]*,[1-9][0-9]*$ ]] || die "RES must be W,H, not '$RES'"
H=${RES#*,}
[ "$TILES" -le "$H" ] || die "TILES ($TILES) is more than the image's rows ($H)"
[ -f "$SCENE" ] || die "no scene $SCENE"
for t in photon-shoot gmm-init gmm-fit gmm-tree gmm-render exr-tool; do
    [ -x "$BIN/$t" ] || die "no $BIN/$t (build with make, or set BIN)"
done
[ "$DRY_RUN" = 1 ] || command -v sbatch > /dev/null || die "sbatch not found: is this a Slurm login node?"
# Jobs run wherever Slurm puts them: every path they get is absolute.
abs() { (cd "$(dirname "$1")" && echo "$(pwd)/$(basename "$1")"); }
SCENE=$(abs "$SCENE"); BIN=$(cd "$BIN" && pwd)
mkdir -p "$WORK/logs" "$WORK/jobs"; WORK=$(cd "$WORK" && pwd)

SB=(sbatch --parsable --kill-on-invalid-dep=yes --cpus-per-task="$CPUS" --chdir="$WORK")
[ -n "$PARTITION" ] && SB+=(--partition="$PARTITION")
[ -n "$TIME" ] && SB+=(--time="$TIME")
# shellcheck disable=SC2206  # SBATCH_FLAGS is a list of options, split on spaces
[ -n "$SBATCH_FLAGS" ] && SB+=($SBATCH_FLAGS)

# stale OUT IN...: OUT is missing or older than one of the INs.
stale() {
    local out=$1 f; shift
    [ -e "$out" ] || return 0
    for f in "$@"; do [ "$f" -nt "$out" ] && return 0; done
    return 1
}
# queued STEP: the job id recorded for STEP, if that job (any task of it) is still queued or running.
queued() {
    local f=$WORK/jobs/$1 id
    [ -s "$f" ] || return 1
    id=$(cat "$f")
    [ "$DRY_RUN" = 1 ] && return 1
    [ -n "$(squeue -h -j "$id" -t PENDING,RUNNING,CONFIGURING,COMPLETING,SUSPENDED -o %T 2>/dev/null)" ] && echo "$id"
}
# submit STEP DEPS ARRAY SCRIPT ARGS...: submit one step (ARRAY: task list or empty; DEPS: job
# ids, colon-separated, or empty), record its job id and print it.
submit() {
    local step=$1 deps=$2 array=$3 script=$4; shift 4
    local cmd=("${SB[@]}" --job-name="vpgmm-$step")
    if [ -n "$array" ]; then cmd+=(--array="$array" --output="$WORK/logs/$step-%A_%a.out")
    else cmd+=(--output="$WORK/logs/$step-%j.out"); fi
    [ -n "$deps" ] && cmd+=(--dependency="afterok:$deps")
    cmd+=("$HERE/$script" "$@")
    if [ "$DRY_RUN" = 1 ]; then
        printf '%q ' "${cmd[@]}" >&2; echo >&2; echo "DRY$step"; return
    fi
    local id; id=$("${cmd[@]}"); id=${id%%;*}
    echo "$id" > "$WORK/jobs/$step"
    echo "submitted $step${array:+ [$array]}${deps:+ after $deps}: job $id" >&2
    echo "$id"
}
join() { local IFS=$1; shift; echo "$*"; }
# ranges 1 2 3 5 -> 1-3,5 (an --array list)
ranges() { printf '%s\n' "$@" | awk 'NR > 1 && $1 == p + 1 { p = $1; next }
    { if (NR > 1) o = o (o == "" ? "" : ",") (s == p ? s : s "-" p); s = p = $1 }
    END { print o (o == "" ? "" : ",") (s == p ? s : s "-" p) }'; }

prev_fit_job=""; prev_fit_changed=0; prev_dir=""
for ((i = 0; i < FRAMES; i++)); do
    tag=$(printf 'f%03d' "$i"); dir=$WORK/$tag; mkdir -p "$dir"
    frame=$(awk -v a="$FIRST_FRAME" -v i="$i" -v s="$FRAME_STEP" 'BEGIN { print a + i * s }')

    # (a) photon shards: task T shoots its part of N with seed i*SHARDS + T.
    shard_job=""; shards_changed=0; todo=()
    if shard_job=$(queued "$tag-shoot"); then shards_changed=1
    else
        for ((t = 1; t <= SHARDS; t++)); do stale "$dir/shard$t.photons" "$SCENE" && todo+=("$t"); done
        if [ ${#todo[@]} -gt 0 ]; then
            shard_job=$(submit "$tag-shoot" "" "$(ranges "${todo[@]}")" shoot.sbatch \
                "$BIN" "$SCENE" "$dir" "$frame" $((i * SHARDS)) "$N" "$SHARDS")
            shards_changed=1
        fi
    fi

    # (b) the fit: after the shards and the previous frame's fit.
    fit_job=""; fit_changed=0
    shard_files=(); for ((t = 1; t <= SHARDS; t++)); do shard_files+=("$dir/shard$t.photons"); done
    prev_gmm=-; fit_inputs=("${shard_files[@]}")
    if [ "$i" -gt 0 ]; then prev_gmm=$prev_dir/fit.gmm; fit_inputs+=("$prev_gmm"); fi
    if fit_job=$(queued "$tag-fit"); then fit_changed=1
    elif [ $shards_changed = 1 ] || [ $prev_fit_changed = 1 ] || stale "$dir/fit.gtree" "${fit_inputs[@]}"; then
        # shellcheck disable=SC2086  # unquoted: an empty job id drops out
        deps=$(join : $shard_job $prev_fit_job)
        fit_job=$(submit "$tag-fit" "$deps" "" fit.sbatch "$BIN" "$dir" "$SHARDS" "$K" "$prev_gmm" "$PRIOR" "$FIT_FLAGS")
        fit_changed=1
    fi

    # (c) the tiles: after the fit.
    tile_job=""; tiles_changed=0; todo=()
    if tile_job=$(queued "$tag-render"); then tiles_changed=1
    else
        for ((t = 0; t < TILES; t++)); do
            if [ $fit_changed = 1 ] || stale "$dir/tile$t.exr" "$dir/fit.gtree" "$SCENE"; then todo+=("$t"); fi
        done
        if [ ${#todo[@]} -gt 0 ]; then
            tile_job=$(submit "$tag-render" "$fit_job" "$(ranges "${todo[@]}")" render.sbatch \
                "$BIN" "$SCENE" "$dir" "$frame" "$RES" "$TILES" "$RENDER_FLAGS")
            tiles_changed=1
        fi
    fi

    # (d) the merge: after the tiles.
    tile_files=(); for ((t = 0; t < TILES; t++)); do tile_files+=("$dir/tile$t.exr"); done
    if queued "$tag-merge" > /dev/null; then :
    elif [ $tiles_changed = 1 ] || stale "$dir/image.exr" "${tile_files[@]}"; then
        submit "$tag-merge" "$tile_job" "" merge.sbatch "$BIN" "$dir" "$TILES" > /dev/null
    fi

    prev_fit_job=$fit_job; prev_fit_changed=$fit_changed; prev_dir=$dir
done

[ "$DRY_RUN" = 1 ] && exit 0
[ "$WAIT" = 1 ] || { echo "work folder: $WORK (squeue --me to follow; logs in $WORK/logs)" >&2; exit 0; }

# WAIT=1: poll until none of the jobs recorded in WORK/jobs is queued; a job whose dependency
# failed is cancelled by Slurm (--kill-on-invalid-dep), so the loop ends either way.
ids=" $(cat "$WORK"/jobs/* 2>/dev/null | tr '\n' ' ') "
pending() {
    local q
    q=$(squeue -h --me -o %F) || return 0   # controller unreachable: keep waiting
    for id in $q; do [[ $ids == *" $id "* ]] && return 0; done
    return 1
}
while pending; do sleep 2; done
bad=0
for ((i = 0; i < FRAMES; i++)); do
    img=$WORK/$(printf 'f%03d' "$i")/image.exr
    if [ -s "$img" ]; then echo "$img"; else echo "submit.sh: $img missing (see $WORK/logs)" >&2; bad=1; fi
done
exit $bad
