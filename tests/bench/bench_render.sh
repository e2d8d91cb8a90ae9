#!/usr/bin/env bash
# Issue 5's table: at equal photon counts N, the beam radiance estimate (shoot + radii +
# render) against ours (shoot + gmm-init + gmm-fit + gmm-tree + LOD render), each image's
# relative MSE against a reference (BRE with many more photons, averaged over seeds), and
# LOD against brute force over the same tree's leaves. Every ratio is measured in this run.
#
# Environment (defaults in brackets):
#   BENCH_SCENE       [examples/sphere-caustic/scene.json]
#   BENCH_RES         render resolution W,H [320,240]
#   BENCH_NS          photon counts [300000 1000000 4000000]
#   BENCH_KS          Gaussians for each N [1024 4096 16384]
#   BENCH_REF_PHOTONS photons per reference render [20000000]
#   BENCH_REF_SEEDS   independent reference renders averaged [4]  (4 x 20M = 20 x 4M)
#   BENCH_LOD_K       the K whose tree gives the LOD-vs-brute-force row [16384]
#   BENCH_LOD_RES     resolution of that row (brute force is slow) [160,120]
#   BENCH_FIT_VARIANTS  gmm-fit settings compared, "name:options|name:options"
#                     [default:]
#   BENCH_REF         reuse this reference EXR (same scene and resolution) instead of
#                     rendering one [unset]
#   BENCH_KEEP        keep the work folder (its path is printed) [0]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN_ABS=${BIN_ABS:-$(pwd)/bin}
BUILD_ABS=${BUILD_ABS:-$(pwd)/build/release}
PATH="$BIN_ABS:$PATH"
EXR=exr-tool
SCENE=$(realpath "${BENCH_SCENE:-examples/sphere-caustic/scene.json}")
RES=${BENCH_RES:-320,240}
LOD_RES=${BENCH_LOD_RES:-160,120}
read -r -a NS <<< "${BENCH_NS:-300000 1000000 4000000}"
read -r -a KS <<< "${BENCH_KS:-1024 4096 16384}"
REF_PHOTONS=${BENCH_REF_PHOTONS:-20000000}
REF_SEEDS=${BENCH_REF_SEEDS:-4}
LOD_K=${BENCH_LOD_K:-16384}
IFS='|' read -r -a FITS <<< "${BENCH_FIT_VARIANTS:-default:}"
[ ${#NS[@]} = ${#KS[@]} ] || { echo "BENCH_NS and BENCH_KS differ in length"; exit 1; }
work=$(mktemp -d /tmp/vpgmm-bench-render.XXXXXX)
if [ "${BENCH_KEEP:-0}" = 1 ]; then echo "work folder: $work"; else trap 'rm -rf "$work"' EXIT; fi
have_fit=1
for t in gmm-init gmm-fit; do command -v $t >/dev/null || have_fit=0; done

source tests/bench/timed.bash  # (cwd: the repository root)
meta() { "$EXR" meta "$1" "$2"; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'; }
render() { gmm-render -q --resolution "$RES" "$SCENE" "$@"; }

echo "scene $SCENE at $RES, $(nproc) cores; reference: $REF_SEEDS x $REF_PHOTONS photons (BRE)"

# ---- reference --------------------------------------------------------------------------
if [ -n "${BENCH_REF:-}" ]; then
    cp "$BENCH_REF" "$work/ref.exr"
    echo "reference: reused $BENCH_REF"
else
    refs=()
    t_ref=0 t_ref_cpu=0
    for s in $(seq 1 "$REF_SEEDS"); do
        timed t_ref photon-shoot -q --seed $((1000 + s)) -n "$REF_PHOTONS" "$SCENE" -o "$work/ref.photons"
        timed t_ref render "$work/ref.photons" -o "$work/ref$s.exr"
        rm -f "$work/ref.photons"
        refs+=("$work/ref$s.exr")
    done
    "$EXR" mean "$work/ref.exr" "${refs[@]}"
    ref_noise=NA
    if [ "$REF_SEEDS" -ge 2 ]; then
        # Relative MSE of one reference render against the mean of the others: the mean of
        # all REF_SEEDS has about (REF_SEEDS-1)/REF_SEEDS^2 of it.
        others=("${refs[@]:1}")
        "$EXR" mean "$work/others.exr" "${others[@]}"
        ref_noise=$("$EXR" relmse "${refs[0]}" "$work/others.exr")
    fi
    echo "reference: ${t_ref} s wall, ${t_ref_cpu} s CPU; one render vs the mean of the others: relMSE $ref_noise"
fi

# ---- the table ----------------------------------------------------------------------------
row() { printf '%-8s %-6s %-8s | %-7s %-8s %-8s %-9s | %-6s %-8s %-6s %-7s %-9s | %-6s %-6s %-6s | %-10s %-10s\n' "$@"; }
add() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a + b }'; }
sub() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a - b }'; }
echo
row N K fit shoot bre_prep bre_rend bre_total init fit tree render ours_tot e2e_x wall_x rend_x relMSE_bre relMSE_ours
for i in "${!NS[@]}"; do
    n=${NS[$i]} k=${KS[$i]}
    t_shoot=0 t_shoot_cpu=0 t_bre=0 t_bre_cpu=0
    timed t_shoot photon-shoot -q --seed 1 -n "$n" "$SCENE" -o "$work/p.photons"
    timed t_bre render "$work/p.photons" -o "$work/bre$n.exr"
    bre_render=$(meta "$work/bre$n.exr" cpu_render_s)
    bre_prep=$(sub "$t_bre_cpu" "$bre_render")
    bre_total=$(add "$t_shoot_cpu" "$t_bre_cpu")
    bre_wall=$(add "$t_shoot" "$t_bre")
    e_bre=$("$EXR" relmse "$work/bre$n.exr" "$work/ref.exr")
    if [ $have_fit = 0 ]; then
        row "$n" "$k" - "$t_shoot_cpu" "$bre_prep" "$bre_render" "$bre_total" - - - - - - - - "$e_bre" "-"
        rm -f "$work/p.photons"
        continue
    fi
    t_init=0 t_init_cpu=0
    timed t_init gmm-init -q "$work/p.photons" -k "$k" -o "$work/init$k.gmm"
    for f in "${FITS[@]}"; do
        name=${f%%:*} opts=${f#*:}
        t_fit=0 t_fit_cpu=0 t_tree=0 t_tree_cpu=0 t_ours=0 t_ours_cpu=0
        # shellcheck disable=SC2086
        timed t_fit gmm-fit -q "$work/p.photons" --init "$work/init$k.gmm" $opts -o "$work/fit$k-$name.gmm"
        timed t_tree gmm-tree -q "$work/fit$k-$name.gmm" -o "$work/fit$k-$name.gtree"
        timed t_ours render "$work/fit$k-$name.gtree" -o "$work/ours$n-$name.exr"
        ours_render=$(meta "$work/ours$n-$name.exr" cpu_render_s)
        ours_total=$(awk -v a="$t_shoot_cpu" -v b="$t_init_cpu" -v c="$t_fit_cpu" -v d="$t_tree_cpu" -v e="$t_ours_cpu" \
            'BEGIN { printf "%.3f", a + b + c + d + e }')
        ours_wall=$(awk -v a="$t_shoot" -v b="$t_init" -v c="$t_fit" -v d="$t_tree" -v e="$t_ours" \
            'BEGIN { printf "%.3f", a + b + c + d + e }')
        e_ours=$("$EXR" relmse "$work/ours$n-$name.exr" "$work/ref.exr")
        row "$n" "$k" "$name" "$t_shoot_cpu" "$bre_prep" "$bre_render" "$bre_total" "$t_init_cpu" "$t_fit_cpu" \
            "$t_tree_cpu" "$ours_render" "$ours_total" "$(ratio "$bre_total" "$ours_total")" \
            "$(ratio "$bre_wall" "$ours_wall")" "$(ratio "$bre_render" "$ours_render")" "$e_bre" "$e_ours"
    done
    rm -f "$work/p.photons"
done
echo "times in CPU seconds (user + sys over all threads); e2e_x = bre_total / ours_tot (CPU), wall_x the"
echo "same ratio of wall times; rend_x = BRE render / our LOD render (CPU, gmm-render's render phase);"
echo "relMSE = sum((img - ref)^2) / sum(ref^2) over all pixels and channels"

# ---- LOD against brute force over the same leaves ------------------------------------
lod_fit=${FITS[0]%%:*}
if [ $have_fit = 1 ] && [ -e "$work/fit$LOD_K-$lod_fit.gtree" ]; then
    # At LOD_RES: LOD against brute force over the same leaves (and both against the
    # reference when LOD_RES is the table's resolution).
    gmm-render -q --resolution "$LOD_RES" "$SCENE" "$work/fit$LOD_K-$lod_fit.gtree" -o "$work/lod.exr"
    gmm-render -q --resolution "$LOD_RES" --lod off "$SCENE" "$work/fit$LOD_K-$lod_fit.gtree" -o "$work/brute.exr"
    t_lod=$(meta "$work/lod.exr" cpu_render_s)
    t_brute=$(meta "$work/brute.exr" cpu_render_s)
    printf '\nLOD vs brute force, %s Gaussians (%s fit): render %s s vs %s s CPU (%sx); relMSE(LOD vs brute) %s; ' \
        "$LOD_K" "$lod_fit" "$t_lod" "$t_brute" "$(ratio "$t_brute" "$t_lod")" "$("$EXR" relmse "$work/lod.exr" "$work/brute.exr")"
    if [ "$LOD_RES" = "$RES" ]; then
        printf 'vs reference: LOD %s, brute %s; ' "$("$EXR" relmse "$work/lod.exr" "$work/ref.exr")" \
            "$("$EXR" relmse "$work/brute.exr" "$work/ref.exr")"
    fi
    printf 'integrals a sample: LOD %s, brute %s (at %s)\n' \
        "$(meta "$work/lod.exr" integrals_per_sample)" "$(meta "$work/brute.exr" integrals_per_sample)" "$LOD_RES"
else
    echo "LOD vs brute force: not measured (no fitted tree with $LOD_K Gaussians)"
fi
