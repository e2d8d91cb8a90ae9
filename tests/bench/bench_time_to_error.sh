#!/usr/bin/env bash
# Issue 14: speed at equal error. For each scene, relMSE against a converged reference
# (tests/bench/make_reference.sh) versus the total time of making the image, wall and CPU
# (user + sys of every process), every tool on TTE_THREADS threads:
#   BRE   photon-shoot -n N to a file, gmm-render of the photons (k-NN radii + beam radiance
#         estimate), for N in TTE_BRE_NS;
#   GMM   the streamed pipeline of one stream: `photon-shoot --stream | gmm-fit - -k K
#         --max-photons P` (photon seed S; the initial guess is cut from the fit's own kd-tree, and the
#         fit stops the stream when refinement no longer needs photons, or at P), gmm-tree, LOD
#         render; for K in TTE_GMM_KS, P = TTE_PHOTONS_PER_GAUSSIAN * K (the examples' rule,
#         examples/params.mk: about 256 photons a Gaussian). TTE_TWO_STREAMS=1: the older
#         pipeline, gmm-init from its own stream (seed 2S-1, min(P, 2^20) photons), then the
#         fit from seed 2S: two distinct streams per S, and no stream shared between two S
#         (S = 1: seeds 1 and 2, as before TTE_SEEDS). -k auto stays one stream of seed S.
#   AUTO  the same pipeline with -k auto for each photon cap in TTE_AUTO_NS.
#   beams photon-shoot -n N --beams to a file (the light paths of the BRE's N photons, the
#         same seed), gmm-render of the beams (per-beam k-NN radii + beam x beam 1D), for N
#         in TTE_BEAM_NS (smaller counts: a beam costs more to render than a photon).
# Then the headline: at the relMSE BRE reaches with 300K, 1M, 4M and 16M photons, the time
# GMM needs for the same relMSE, interpolated log-log along its curve, and the ratio BRE / GMM;
# where GMM's cheapest point is already better the ratio is a lower bound (">="), where GMM
# never gets that low it is "not reached". relMSE against the reference includes the
# reference's own variance (its ref_relmse), the same additive term for both estimators, so
# equal measured relMSE is equal true relMSE; the curves also show relMSE minus it.
# Photons consumed by the streamed fit (its metadata photons_fitted, plus gmm-init's if any) are
# interpolated the same way.
# Each point is run once per photon seed S in TTE_SEEDS (photon-shoot --seed S; BRE, GMM and
# beams of one S share their photons). With one seed the rows are that run's; with several,
# each seed's row is printed, then their mean (times, relMSE, photons, K, every number of the
# stages), which is what the table, the interpolation and the ratios use, and the table gets
# a column: half the range of relMSE over the seeds, relative to the mean (between photon
# seeds the GMM's relMSE on the smoke varies by about +-25%, so one seed's ratio is that
# uncertain).
#
# Environment (defaults in brackets):
#   TTE_SCENES      example folders [sphere-caustic bumpy-sphere smoke]; a scene without
#                   examples/NAME/images/reference-RES.exr (make_reference.sh) is skipped
#   TTE_RES         W,H [320,240]
#   TTE_BRE_NS      BRE photon counts [100000 300000 1000000 4000000 16000000]; empty: none
#   TTE_GMM_KS      Gaussians [256 512 1024 ... 65536, each twice the last, and 16384:512
#                   32768:512]; empty: none. K:G gives that point its own photons a Gaussian G
#                   instead of TTE_PHOTONS_PER_GAUSSIAN; the curve is the front of all GMM
#                   points. Twice, not four times: the front is convex in log-log (a fixed
#                   start-up cost), so a chord over a wide bracket overstates the GMM's time at
#                   the BRE's errors (bumpy sphere, BRE's 300K error, three seeds, one run:
#                   8.2x read off the chord from K = 256 to 1024, 8.5x from 512 to 1024)
#   TTE_BEAM_NS     photon counts whose light paths give the beams [3000 10000 30000 100000];
#                   "" for none
#   TTE_AUTO_NS     photon caps N of the AUTO method, `gmm-fit - -k auto --max-photons N`
#                   (K chosen by held-out photons, docs/method.md 7.2) [300000 1000000 4000000
#                   16000000]; empty: none
#   TTE_PHOTONS_PER_GAUSSIAN   [256]; 0: no --max-photons, the fit alone decides when the
#                   stream stops (--eps-photons; it may read tens of millions)
#   TTE_MAX_N       leave out BRE and beam points above this N and GMM points whose P is above it
#                   (a quick run: TTE_MAX_N=1000000) [no limit]
#   TTE_FIT_FLAGS   extra gmm-fit options [none]
#   TTE_THREADS     [2]
#   TTE_SEEDS       photon seeds, each point the mean over them ["1"]; e.g. "1 2 3 4"
#   TTE_PLOT_DIR    where time-to-error-NAME.png go; "examples" puts each into
#                   examples/NAME/images/time-to-error.png [the work folder]. gnuplot draws
#                   them (gnuplot-nox, in make deps), else matplotlib, else none.
#   TTE_KEEP        keep the work folder (its path is printed) [0]
set -euo pipefail
cd "$(dirname "$0")/../.."
TOP=$(pwd)
BIN_ABS=${BIN_ABS:-$TOP/bin}
PATH="$BIN_ABS:$PATH"
read -r -a SCENES <<< "${TTE_SCENES:-sphere-caustic bumpy-sphere smoke}"
RES=${TTE_RES:-320,240}
read -r -a BRE_NS <<< "${TTE_BRE_NS-100000 300000 1000000 4000000 16000000}"
read -r -a GMM_KS <<< "${TTE_GMM_KS-256 512 1024 2048 4096 8192 16384 16384:512 32768 32768:512 65536}"
read -r -a AUTO_NS <<< "${TTE_AUTO_NS-300000 1000000 4000000 16000000}"
read -r -a BEAM_NS <<< "${TTE_BEAM_NS-3000 10000 30000 100000}"
PPG=${TTE_PHOTONS_PER_GAUSSIAN:-256}
MAX_N=${TTE_MAX_N:-0}
THREADS=${TTE_THREADS:-2}
read -r -a SEEDS <<< "${TTE_SEEDS:-1}"
read -r -a FIT_FLAGS <<< "${TTE_FIT_FLAGS:-}"
work=$(mktemp -d /tmp/vpgmm-bench-tte.XXXXXX)
if [ "${TTE_KEEP:-0}" = 1 ]; then echo "work folder: $work"; else trap 'rm -rf "$work"' EXIT; fi
T="--threads $THREADS"

source tests/bench/timed.bash  # (cwd: the repository root)
source tests/bench/pipeline.bash
render() { gmm-render -q $T --resolution "$RES" "$SCENE" "$@"; }
TWO_STREAMS=${TTE_TWO_STREAMS:-0}

# One point: `$@ SEED` for each seed, each appending its row to $work/seeds.tsv (with the seed
# first), then the mean over the seeds as a row of $data. One seed prints its row as before;
# several print each seed's row, then the mean with the seed count and relMSE's range.
point() {
    : > "$work/seeds.tsv"
    local s
    for s in "${SEEDS[@]}"; do
        "$@" "$s"
        [ "${#SEEDS[@]}" = 1 ] || printf 'seed %s: %s\n' "$s" "$(tail -1 "$work/seeds.tsv" | cut -f2-)"
    done
    python3 "$TOP/tests/bench/time_to_error.py" mean "$work/seeds.tsv" >> "$data"
    if [ "${#SEEDS[@]}" = 1 ]; then tail -1 "$data" | cut -f1-7; else echo "mean of ${#SEEDS[@]}: $(tail -1 "$data")"; fi
}
# One streamed GMM image (K a number or auto, P the photon cap) of photon seed S.
gmm_seed() {  # METHOD K P S
    local method=$1 k=$2 p=$3 s=$4
    if [ "$TWO_STREAMS" = 1 ] && [ "$k" != auto ]; then stream_point "$k" "$p" $((2 * s)) $((2 * s - 1)); else stream_point "$k" "$p" "$s"; fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\tinit %s + fit %s + tree %s + render %s; fit read %s of %s (%s a Gaussian), %s iterations, %s cells\n' \
        "$s" "$method" "$SP_K" "$((SP_FITTED + SP_INIT_PHOTONS))" "$SP_WALL" "$SP_CPU" "$SP_RELMSE" \
        "$SP_INIT_CPU" "$SP_FIT_CPU" "$SP_TREE_CPU" "$SP_RENDER_CPU" "$SP_FITTED" "$p" "$((SP_FITTED / SP_K))" \
        "$SP_ITERATIONS" "$SP_CELLS" >> "$work/seeds.tsv"
}
bre_seed() {  # N S
    local n=$1 s=$2 t_s=0 t_s_cpu=0 t_r=0 t_r_cpu=0 e
    timed t_s photon-shoot -q $T --seed "$s" -n "$n" "$SCENE" -o "$work/p.photons"
    timed t_r render "$work/p.photons" -o "$work/bre.exr"
    rm -f "$work/p.photons"
    e=$(exr-tool relmse "$work/bre.exr" "$REF")
    printf '%s\tBRE\t%s\t%s\t%s\t%s\t%s\tshoot %s + render %s\n' "$s" "$n" "$n" \
        "$(awk -v a="$t_s" -v b="$t_r" 'BEGIN { printf "%.3f", a + b }')" \
        "$(awk -v a="$t_s_cpu" -v b="$t_r_cpu" 'BEGIN { printf "%.3f", a + b }')" "$e" \
        "$t_s_cpu" "$t_r_cpu" >> "$work/seeds.tsv"
}
beams_seed() {  # N S
    local n=$1 s=$2 t_s=0 t_s_cpu=0 t_r=0 t_r_cpu=0 e beams
    timed t_s photon-shoot -q $T --seed "$s" -n "$n" "$SCENE" -o "$work/bp.photons" --beams "$work/b.beams"
    timed t_r render "$work/b.beams" -o "$work/beams.exr"
    beams=$(gmm-info "$work/b.beams" | sed -n 's/^beams: \([0-9]*\).*/\1/p')
    rm -f "$work/bp.photons" "$work/b.beams"
    e=$(exr-tool relmse "$work/beams.exr" "$REF")
    printf '%s\tbeams\t%s\t%s\t%s\t%s\t%s\tshoot %s + render %s; %s beams\n' "$s" "$n" "$n" \
        "$(awk -v a="$t_s" -v b="$t_r" 'BEGIN { printf "%.3f", a + b }')" \
        "$(awk -v a="$t_s_cpu" -v b="$t_r_cpu" 'BEGIN { printf "%.3f", a + b }')" "$e" \
        "$t_s_cpu" "$t_r_cpu" "$beams" >> "$work/seeds.tsv"
}

echo "bench_time_to_error: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $THREADS threads, $RES, photon seeds ${SEEDS[*]}"
for name in "${SCENES[@]}"; do
    SCENE=$TOP/examples/$name/scene.json
    REF=$TOP/examples/$name/images/reference-${RES/,/x}.exr
    if [ ! -e "$REF" ]; then
        echo
        echo "== $name: no reference $REF; skipped (tests/bench/make_reference.sh examples/$name/scene.json $REF)"
        continue
    fi
    ref_relmse=$(sed -n 's/^ref_relmse=//p' "${REF%.exr}.txt" 2>/dev/null || true)
    ref_relmse=${ref_relmse:-0}
    data=$work/$name.tsv
    printf 'method\tsize\tphotons\twall_s\tcpu_s\trelmse\tstages\tseeds\trelmse_min\trelmse_max\n' > "$data"
    echo
    echo "== $name: reference $(sed -n 's/^command: //p' "${REF%.exr}.txt" 2>/dev/null), its relMSE $ref_relmse"
    for n in "${BRE_NS[@]}"; do
        [ "$MAX_N" = 0 ] || [ "$n" -le "$MAX_N" ] || continue
        point bre_seed "$n"
    done
    for spec in "${GMM_KS[@]}"; do
        k=${spec%%:*}
        ppg=$PPG
        [ "$k" = "$spec" ] || ppg=${spec#*:}
        p=$((ppg * k))
        [ "$MAX_N" = 0 ] || [ "$p" -le "$MAX_N" ] || [ "$p" = 0 ] || continue
        point gmm_seed GMM "$k" "$p"
    done
    for n in "${AUTO_NS[@]}"; do
        [ "$MAX_N" = 0 ] || [ "$n" -le "$MAX_N" ] || continue
        point gmm_seed AUTO auto "$n"
    done
    for n in "${BEAM_NS[@]}"; do
        [ "$MAX_N" = 0 ] || [ "$n" -le "$MAX_N" ] || continue
        point beams_seed "$n"
    done
    case ${TTE_PLOT_DIR:-} in
        "") plot=$work/time-to-error-$name.png ;;
        examples) plot=$TOP/examples/$name/images/time-to-error.png ;;
        *) plot=${TTE_PLOT_DIR}/time-to-error-$name.png ;;
    esac
    python3 "$TOP/tests/bench/time_to_error.py" "$data" "$name" "$ref_relmse" "$plot"
done
echo
echo "times: wall and CPU seconds (user + sys, all processes) of shoot + everything after, per image;"
echo "photons: shot for BRE and beams (whose light paths give the beams); read by gmm-init and the"
echo "streamed gmm-fit for GMM (what photon-shoot shot into the pipes' buffers beyond that is in the"
echo "CPU time, not in the count)"
