#!/usr/bin/env bash
# Issue 5's table: at equal photon counts N, the beam radiance estimate (shoot + radii +
# render) against ours (shoot + gmm-init + gmm-fit + gmm-tree + LOD render), each image's
# relative MSE against a reference (BRE with many more photons, averaged over seeds), and
# LOD against brute force over the same tree's leaves. Every ratio is measured in this run.
#
# Environment (defaults in brackets):
#   BENCH_SCENE       [examples/sphere-caustic/scene.json]
#   BENCH_RES         render resolution W,H [160,120]
#   BENCH_NS          photon counts [300000 1000000 4000000]
#   BENCH_KS          Gaussians for each N [1024 4096 16384]
#   BENCH_REF_PHOTONS photons per reference render [20000000]
#   BENCH_REF_SEEDS   independent reference renders averaged [4]  (4 x 20M = 20 x 4M)
#   BENCH_LOD_K       the K whose tree gives the LOD-vs-brute-force row [16384]
#   BENCH_KEEP        keep the work folder (its path is printed) [0]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN_ABS=${BIN_ABS:-$(pwd)/bin}
BUILD_ABS=${BUILD_ABS:-$(pwd)/build/release}
PATH="$BIN_ABS:$PATH"
EXR="$BUILD_ABS/progs/exr-tool"
SCENE=$(realpath "${BENCH_SCENE:-examples/sphere-caustic/scene.json}")
RES=${BENCH_RES:-160,120}
read -r -a NS <<< "${BENCH_NS:-300000 1000000 4000000}"
read -r -a KS <<< "${BENCH_KS:-1024 4096 16384}"
REF_PHOTONS=${BENCH_REF_PHOTONS:-20000000}
REF_SEEDS=${BENCH_REF_SEEDS:-4}
LOD_K=${BENCH_LOD_K:-16384}
[ ${#NS[@]} = ${#KS[@]} ] || { echo "BENCH_NS and BENCH_KS differ in length"; exit 1; }
work=$(mktemp -d /tmp/vpgmm-bench-render.XXXXXX)
if [ "${BENCH_KEEP:-0}" = 1 ]; then echo "work folder: $work"; else trap 'rm -rf "$work"' EXIT; fi
have_fit=1
for t in gmm-init gmm-fit; do command -v $t >/dev/null || have_fit=0; done

now() { date +%s.%N; }
# timed VAR cmd...: runs cmd (stdout, stderr to the log), adds its wall seconds to VAR.
timed() {
    local var=$1; shift
    local t0 t1
    t0=$(now)
    "$@" >>"$work/log" 2>&1 || { echo "FAILED: $*"; tail -20 "$work/log"; exit 1; }
    t1=$(now)
    printf -v "$var" '%s' "$(awk -v a="${!var:-0}" -v b="$t0" -v c="$t1" 'BEGIN { printf "%.3f", a + c - b }')"
}
meta() { "$EXR" meta "$1" "$2"; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'; }
render() { gmm-render -q --resolution "$RES" "$SCENE" "$@"; }

echo "scene $SCENE at $RES, $(nproc) cores; reference: $REF_SEEDS x $REF_PHOTONS photons (BRE)"

# ---- reference --------------------------------------------------------------------------
refs=()
t_ref=0
for s in $(seq 1 "$REF_SEEDS"); do
    timed t_ref photon-shoot -q --seed $((1000 + s)) -n "$REF_PHOTONS" "$SCENE" -o "$work/ref.photons"
    timed t_ref render "$work/ref.photons" -o "$work/ref$s.exr"
    rm -f "$work/ref.photons"
    refs+=("$work/ref$s.exr")
done
"$EXR" mean "$work/ref.exr" "${refs[@]}"
ref_noise=NA
if [ "$REF_SEEDS" -ge 2 ]; then
    # Relative MSE of one reference render against the mean of the others, over REF_SEEDS:
    # the reference mean's own error is about this divided by REF_SEEDS.
    others=("${refs[@]:1}")
    "$EXR" mean "$work/others.exr" "${others[@]}"
    ref_noise=$("$EXR" relmse "${refs[0]}" "$work/others.exr")
fi
echo "reference: ${t_ref} s; one render vs the mean of the others: relMSE $ref_noise"

# ---- the table ----------------------------------------------------------------------------
printf '\n%-8s %-6s | %-8s %-8s %-8s %-9s | %-8s %-8s %-8s %-8s %-9s | %-7s %-7s | %-9s %-9s\n' \
    N K shoot bre_prep bre_rend bre_total init fit tree render ours_tot e2e_x rend_x relMSE_bre relMSE_ours
for i in "${!NS[@]}"; do
    n=${NS[$i]} k=${KS[$i]}
    t_shoot=0 t_init=0 t_fit=0 t_tree=0 t_bre_wall=0 t_ours_wall=0
    timed t_shoot photon-shoot -q --seed 1 -n "$n" "$SCENE" -o "$work/p.photons"
    timed t_bre_wall render "$work/p.photons" -o "$work/bre$n.exr"
    bre_render=$(meta "$work/bre$n.exr" time_render_s)
    bre_prep=$(awk -v w="$t_bre_wall" -v r="$bre_render" 'BEGIN { printf "%.3f", w - r }')
    e_bre=$("$EXR" relmse "$work/bre$n.exr" "$work/ref.exr")
    bre_total=$(awk -v a="$t_shoot" -v b="$t_bre_wall" 'BEGIN { printf "%.3f", a + b }')
    if [ $have_fit = 1 ]; then
        timed t_init gmm-init -q "$work/p.photons" -k "$k" -o "$work/init$k.gmm"
        timed t_fit gmm-fit -q "$work/p.photons" --init "$work/init$k.gmm" -o "$work/fit$k.gmm"
        timed t_tree gmm-tree -q "$work/fit$k.gmm" -o "$work/fit$k.gtree"
        timed t_ours_wall render "$work/fit$k.gtree" -o "$work/ours$n.exr"
        ours_render=$(meta "$work/ours$n.exr" time_render_s)
        ours_total=$(awk -v a="$t_shoot" -v b="$t_init" -v c="$t_fit" -v d="$t_tree" -v e="$t_ours_wall" \
            'BEGIN { printf "%.3f", a + b + c + d + e }')
        e_ours=$("$EXR" relmse "$work/ours$n.exr" "$work/ref.exr")
        printf '%-8s %-6s | %-8s %-8s %-8s %-9s | %-8s %-8s %-8s %-8s %-9s | %-7s %-7s | %-9s %-9s\n' \
            "$n" "$k" "$t_shoot" "$bre_prep" "$bre_render" "$bre_total" "$t_init" "$t_fit" "$t_tree" \
            "$ours_render" "$ours_total" "$(ratio "$bre_total" "$ours_total")" \
            "$(ratio "$bre_render" "$ours_render")" "$e_bre" "$e_ours"
    else
        printf '%-8s %-6s | %-8s %-8s %-8s %-9s | %s | %-9s %s\n' "$n" "$k" "$t_shoot" "$bre_prep" \
            "$bre_render" "$bre_total" "ours not measured: gmm-init/gmm-fit not built" "$e_bre" "-"
    fi
    rm -f "$work/p.photons"
done
echo "times in seconds (wall); e2e_x = bre_total / ours_tot; rend_x = BRE render / our LOD render;"
echo "relMSE = sum((img - ref)^2) / sum(ref^2) over all pixels and channels"

# ---- LOD against brute force over the same leaves ------------------------------------
if [ $have_fit = 1 ] && [ -e "$work/fit$LOD_K.gtree" ]; then
    render "$work/fit$LOD_K.gtree" -o "$work/lod.exr"
    render --lod off "$work/fit$LOD_K.gtree" -o "$work/brute.exr"
    t_lod=$(meta "$work/lod.exr" time_render_s)
    t_brute=$(meta "$work/brute.exr" time_render_s)
    printf '\nLOD vs brute force, %s Gaussians: render %s s vs %s s (%sx); relMSE(LOD vs brute) %s; ' \
        "$LOD_K" "$t_lod" "$t_brute" "$(ratio "$t_brute" "$t_lod")" "$("$EXR" relmse "$work/lod.exr" "$work/brute.exr")"
    printf 'vs reference: LOD %s, brute %s; integrals a sample: LOD %s, brute %s\n' \
        "$("$EXR" relmse "$work/lod.exr" "$work/ref.exr")" "$("$EXR" relmse "$work/brute.exr" "$work/ref.exr")" \
        "$(meta "$work/lod.exr" integrals_per_sample)" "$(meta "$work/brute.exr" integrals_per_sample)"
else
    echo "LOD vs brute force: not measured (no fitted tree with $LOD_K Gaussians)"
fi
