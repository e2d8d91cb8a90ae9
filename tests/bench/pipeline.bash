# Sourced by bench_time_to_error.sh and bench_k_auto.sh (after timed.bash): the one streamed
# GMM image both measure, so that their points stay the same pipeline.
# Needs SCENE, REF, RES, T ("--threads N"), the array FIT_FLAGS and $work.
#
# stream_point K P SEED [INIT_SEED]: `photon-shoot --stream --seed SEED | gmm-fit - -k K
# --max-photons P`, gmm-tree, LOD render at RES; K a number or auto. With INIT_SEED (and K a
# number) the older two-stream pipeline: gmm-init from its own stream of seed INIT_SEED
# (min(P, 2^20) photons), then the fit of seed SEED from that guess. Sets
#   SP_WALL SP_CPU        total seconds, wall and CPU (every process of every stage)
#   SP_INIT_CPU SP_FIT_CPU SP_TREE_CPU SP_RENDER_CPU   CPU seconds of each stage
#   SP_RELMSE             of the image against REF
#   SP_K SP_FITTED SP_INIT_PHOTONS SP_ITERATIONS SP_CELLS   the fit's metadata (components,
#                         photons_fitted, photons gmm-init read, iterations, cut_cells)
# and leaves the fit in $work/fit.gmm, the image in $work/gmm.exr.
sp_info() { gmm-info "$1" | sed -n "s/^  $2=//p"; }
sp_init_photons() { echo $(($1 > 0 && $1 < 1048576 ? $1 : 1048576)); }
sp_init() {  # K P SEED OUT
    photon-shoot -q $T --stream --seed "$3" "$SCENE" -o - |
        gmm-init - -q $T -k "$1" --max-photons "$(sp_init_photons "$2")" -o "$4"
}
sp_fit() {  # K P SEED INIT|"" OUT
    local start=(-k "$1")
    [ -z "$4" ] || start=(--init "$4")
    photon-shoot -q $T --stream --seed "$3" "$SCENE" -o - |
        gmm-fit - -q $T "${start[@]}" --max-photons "$2" "${FIT_FLAGS[@]}" -o "$5"
}
stream_point() {
    local k=$1 p=$2 seed=$3 init_seed=${4:-} init=""
    [ "$k" != auto ] || init_seed=""
    local s_i=0.000 s_i_cpu=0.000 s_f=0 s_f_cpu=0 s_t=0 s_t_cpu=0 s_r=0 s_r_cpu=0
    SP_INIT_PHOTONS=0
    if [ -n "$init_seed" ]; then
        init=$work/init.gmm
        timed s_i sp_init "$k" "$p" "$init_seed" "$init"
        SP_INIT_PHOTONS=$(sp_init_photons "$p")
    fi
    timed s_f sp_fit "$k" "$p" "$seed" "$init" "$work/fit.gmm"
    timed s_t gmm-tree -q $T "$work/fit.gmm" -o "$work/fit.gtree"
    timed s_r gmm-render -q $T --resolution "$RES" "$SCENE" "$work/fit.gtree" -o "$work/gmm.exr"
    SP_INIT_CPU=$s_i_cpu SP_FIT_CPU=$s_f_cpu SP_TREE_CPU=$s_t_cpu SP_RENDER_CPU=$s_r_cpu
    SP_WALL=$(awk -v a="$s_i" -v b="$s_f" -v c="$s_t" -v d="$s_r" 'BEGIN { printf "%.3f", a + b + c + d }')
    SP_CPU=$(awk -v a="$s_i_cpu" -v b="$s_f_cpu" -v c="$s_t_cpu" -v d="$s_r_cpu" 'BEGIN { printf "%.3f", a + b + c + d }')
    SP_RELMSE=$(exr-tool relmse "$work/gmm.exr" "$REF")
    SP_K=$(gmm-info "$work/fit.gmm" | sed -n 's/^components: //p')
    SP_FITTED=$(sp_info "$work/fit.gmm" photons_fitted)
    SP_ITERATIONS=$(sp_info "$work/fit.gmm" iterations)
    SP_CELLS=$(sp_info "$work/fit.gmm" cut_cells)
}
