#!/usr/bin/env bash
# gmm-fit benchmark (issue 4). Three parts, each printing a table:
#  (a) 1M photons of examples/sphere-caustic, K = 4096: gmm-init and gmm-fit wall time on 2 threads
#      (target: at most 20 s), and held-out mean log-likelihood per photon (independent photons of
#      the same scene) against our plain EM (one photon per cell, whole data set every iteration)
#      from the same initial guess, at equal wall time and at convergence.
#  (b) against scikit-learn's GaussianMixture (full covariance, same initial weights, means and
#      precisions) on 200K photons, K = 1024: time per iteration (target: >= 1000x less) and
#      held-out log-likelihood (target: within 0.02 nats per photon of its converged value, or
#      better). sklearn at ~45 s per iteration here takes ~15 min to converge (tol 1e-3), so
#      by default it runs FIT_BENCH_SK_ITERS (3) iterations; our plain EM after the same
#      iterations must score the same (same algorithm, same start), and our plain EM run to
#      sklearn's stopping rule (tol 1e-3 on the bound per sample) stands in for sklearn's
#      converged value. FIT_BENCH_SK_ITERS=100 runs sklearn itself to convergence (hours).
#  (c) memory: max RSS of gmm-fit reading `photon-shoot --stream` through a pipe for two stream
#      lengths (target: no growth with the photons streamed).
# Plain EM (fit-bench plain-em) culls only negligible pairs unless told otherwise.
# Environment: FIT_BENCH_QUICK=1 (small sizes, a smoke run), FIT_BENCH_PHOTONS, FIT_BENCH_K,
# FIT_BENCH_SK_PHOTONS, FIT_BENCH_SK_K, FIT_BENCH_SK_ITERS, FIT_BENCH_PLAIN_ITERS, FIT_BENCH_DIR.
set -euo pipefail
BIN=${BIN_ABS:-$PWD/bin}; PROGS=${BUILD_ABS:-$PWD/build/release}/progs
SCENE=$PWD/examples/sphere-caustic/scene.json
PY=/usr/bin/python3
SKPY=$PWD/tests/bench/sklearn_gmm.py
if [ "${FIT_BENCH_QUICK:-0}" = 1 ]; then
    N=${FIT_BENCH_PHOTONS:-100000}; K=${FIT_BENCH_K:-512}; NSK=${FIT_BENCH_SK_PHOTONS:-20000}
    KSK=${FIT_BENCH_SK_K:-128}; SKIT=${FIT_BENCH_SK_ITERS:-2}; PLAINIT=${FIT_BENCH_PLAIN_ITERS:-30}
    STREAMS="200000 800000"; KMEM=64
else
    N=${FIT_BENCH_PHOTONS:-1000000}; K=${FIT_BENCH_K:-4096}; NSK=${FIT_BENCH_SK_PHOTONS:-200000}
    KSK=${FIT_BENCH_SK_K:-1024}; SKIT=${FIT_BENCH_SK_ITERS:-3}; PLAINIT=${FIT_BENCH_PLAIN_ITERS:-100}
    STREAMS="1000000 4000000"; KMEM=256
fi
THREADS=2
D=${FIT_BENCH_DIR:-$(mktemp -d /tmp/vpgmm-bench-fit.XXXXXX)}
mkdir -p "$D"; cd "$D"
echo "bench_fit: in $D; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

timed() {  # timed NAME cmd...: wall seconds, max RSS (KB) and CPU seconds into NAME.time
    local name=$1; shift
    /usr/bin/time -f "%e %M %U %S" -o "$name.time" "$@"
}
cpu() { awk '{print $3 + $4}' "$1.time"; }
wall() { cut -d' ' -f1 "$1.time"; }
rss_mb() { awk '{printf "%.1f", $2 / 1024}' "$1.time"; }
meta() { "$BIN/gmm-info" "$1" | sed -n "s/^  $2=//p"; }
ll() { "$PROGS/fit-bench" loglik "$1" "$2" | sed -n 's/^loglik=//p'; }
kv() { sed -n "s/^$2=//p" "$1"; }
calc() { $PY -c "print($1)"; }

# ---- (a) ----------------------------------------------------------------------------------
"$BIN/photon-shoot" "$SCENE" -n "$N" --seed 1 -o a_train.vph -q
"$BIN/photon-shoot" "$SCENE" -n $((N / 10)) --seed 2 -o a_held.vph -q
"$BIN/gmm-info" a_train.vph | grep -q 'power per photon (min/mean/max of RGB mean): \([0-9.e+]*\) / \1 / \1$' ||
    echo "bench_fit: note: photon powers differ; log-likelihoods are weighted by power"
timed a_init "$BIN/gmm-init" a_train.vph -k "$K" -o a_init.gmm --threads $THREADS -q
timed a_fit "$BIN/gmm-fit" a_train.vph --init a_init.gmm -o a_fit.gmm --threads $THREADS 2> a_fit.log
tfit=$(wall a_fit)
# At equal time plain EM gets gmm-fit's culling (3 sigma boxes, 8 nats); run to convergence it
# culls only what is negligible (4.5 sigma, 18 nats), standing in for exact EM.
timed a_plain_t "$PROGS/fit-bench" plain-em a_train.vph --init a_init.gmm -o a_plain_t.gmm --time "$tfit" \
    --cull-sigma 3 --cull-nats 8 --threads $THREADS -q > a_plain_t.out
timed a_plain "$PROGS/fit-bench" plain-em a_train.vph --init a_init.gmm -o a_plain.gmm --eps 1e-4 \
    --max-iterations "$PLAINIT" --threads $THREADS -q > a_plain.out
ll_init=$(ll a_init.gmm a_held.vph); ll_fit=$(ll a_fit.gmm a_held.vph)
ll_pt=$(ll a_plain_t.gmm a_held.vph); ll_p=$(ll a_plain.gmm a_held.vph)
it_fit=$(meta a_fit.gmm iterations); cells=$(meta a_fit.gmm cut_cells)
echo
echo "(a) sphere-caustic: $N photons, K = $K, $THREADS threads; held-out: $((N / 10)) other photons"
printf '%-36s %9s %6s %16s\n' step "wall s" iters "held-out nats"
printf '%-36s %9s %6s %16s\n' "gmm-init (initial guess)" "$(wall a_init)" - "$ll_init"
printf '%-36s %9s %6s %16s\n' "gmm-fit ($cells cells at the end)" "$tfit" "$it_fit" "$ll_fit"
printf '%-36s %9s %6s %16s\n' "plain EM, gmm-fit's wall time" "$(wall a_plain_t)" "$(kv a_plain_t.out iterations)" "$ll_pt"
printf '%-36s %9s %6s %16s\n' "plain EM, converged (eps 1e-4)" "$(wall a_plain)" "$(kv a_plain.out iterations)" "$ll_p"
total=$(calc "round($(wall a_init) + $tfit, 2)")
printf 'gmm-init + gmm-fit: %s s (target <= 20 s: %s); gmm-fit RSS %s MB\n' "$total" \
    "$(calc "'PASS' if $total <= 20 else 'FAIL'")" "$(rss_mb a_fit)"
printf 'held-out, gmm-fit minus plain EM: %+.4f at equal time (%s), %+.4f against converged (%s); plain EM %.1fx slower to converge\n' \
    "$(calc "$ll_fit - $ll_pt")" "$(calc "'gmm-fit better' if $ll_fit >= $ll_pt else 'gmm-fit WORSE'")" \
    "$(calc "$ll_fit - $ll_p")" "$(calc "'gmm-fit better' if $ll_fit >= $ll_p else 'gmm-fit WORSE'")" \
    "$(calc "$(wall a_plain) / $tfit")"
[ "$(kv a_plain_t.out iterations)" != 0 ] ||
    echo "note: plain EM built its one-photon-per-cell tree but had no time left for an iteration"

# ---- (b) ----------------------------------------------------------------------------------
"$BIN/photon-shoot" "$SCENE" -n "$NSK" --seed 3 -o b_train.vph -q
"$BIN/photon-shoot" "$SCENE" -n $((NSK / 4)) --seed 4 -o b_held.vph -q
"$BIN/gmm-init" b_train.vph -k "$KSK" -o b_init.gmm --threads $THREADS -q
timed b_fit "$BIN/gmm-fit" b_train.vph --init b_init.gmm -o b_fit.gmm --threads $THREADS 2> b_fit.log
"$PROGS/fit-bench" plain-em b_train.vph --init b_init.gmm -o b_plain.gmm --eps 1e-3 --threads $THREADS -q > b_plain.out
"$PROGS/fit-bench" plain-em b_train.vph --init b_init.gmm -o b_plain_n.gmm --max-iterations "$SKIT" --eps -1 \
    --threads $THREADS -q > b_plain_n.out
for f in b_train b_held; do "$PROGS/fit-bench" npy $f.vph $f.npy; done
for f in b_init b_fit b_plain b_plain_n; do "$PROGS/fit-bench" gmm-npy $f.gmm $f; done
timed b_sk $PY "$SKPY" b_train.npy b_held.npy b_init "$SKIT" b_fit b_plain b_plain_n > b_sk.out
it_b=$(meta b_fit.gmm iterations)
per_fit=$(calc "'%.4f' % ($(wall b_fit) / $it_b)"); per_sk=$(kv b_sk.out sk_per_iter_s)
# EM alone: from the end of the kd-tree build (first progress line) to the end of the fit.
t_setup=$(sed -n 's/.* Gaussians, \([0-9.]*\) s$/\1/p' b_fit.log | head -1)
t_end=$(sed -n 's/.* photons, \([0-9.]*\) s$/\1/p' b_fit.log | tail -1)
per_em=$(calc "'%.4f' % (($t_end - $t_setup) / $it_b)")
echo
echo "(b) scikit-learn $($PY -c 'import sklearn; print(sklearn.__version__)') GaussianMixture(full): $NSK photons, K = $KSK; held-out: $((NSK / 4)) other photons (sklearn's score)"
printf '%-44s %12s %6s %16s\n' model "s/iteration" iters "held-out nats"
printf '%-44s %12s %6s %16s\n' "sklearn, same initial guess" "$per_sk" "$(kv b_sk.out sk_iters)" "$(kv b_sk.out sk_held)"
printf '%-44s %12s %6s %16s\n' "our plain EM, same iterations" \
    "$(kv b_plain_n.out per_iteration_s)" "$(kv b_plain_n.out iterations)" "$(kv b_sk.out held_b_plain_n)"
printf '%-44s %12s %6s %16s\n' "our plain EM, sklearn's rule (tol 1e-3)" \
    "$(kv b_plain.out per_iteration_s)" "$(kv b_plain.out iterations)" "$(kv b_sk.out held_b_plain)"
printf '%-44s %12s %6s %16s\n' "gmm-fit (wall incl. reading / iterations)" "$per_fit" "$it_b" "$(kv b_sk.out held_b_fit)"
printf '%-44s %12s\n' "gmm-fit, EM alone (after the kd-tree build)" "$per_em"
if [ "$(kv b_sk.out sk_converged)" = 1 ]; then ref=$(kv b_sk.out sk_held); refname="sklearn converged"
else ref=$(kv b_sk.out held_b_plain); refname="plain EM to sklearn's rule (sklearn not run to convergence)"; fi
# sklearn's time is of its steady iterations (its set-up excluded), so the target is judged on
# the wall time of gmm-fit's EM iterations (2 threads). Wall time on a shared machine favours the
# single-threaded sklearn whenever other jobs take our second core, so CPU time per iteration is
# shown too: load-independent, no credit for our second thread, and gmm-fit's includes reading
# the photons and building the kd-tree.
ratio=$(calc "round($per_sk / $per_em)")
cpu_fit=$(calc "'%.4f' % ($(cpu b_fit) / $it_b)"); cpu_sk=$(kv b_sk.out sk_cpu_per_iter_s)
dll=$(calc "$(kv b_sk.out held_b_fit) - $ref")
printf 'wall time per iteration: sklearn / gmm-fit EM = %sx (target >= 1000x: %s); with reading and kd build %sx; load %s\n' \
    "$ratio" "$(calc "'PASS' if $ratio >= 1000 else 'FAIL'")" "$(calc "round($per_sk / $per_fit)")" \
    "$(cut -d' ' -f1 /proc/loadavg)"
printf 'CPU time per iteration: sklearn %s s, gmm-fit %s s (everything / iterations): %sx\n' \
    "$cpu_sk" "$cpu_fit" "$(calc "round($cpu_sk / $cpu_fit)")"
printf 'RSS: sklearn %s MB, gmm-fit %s MB\n' "$(rss_mb b_sk)" "$(rss_mb b_fit)"
printf 'held-out, gmm-fit minus %s: %+.4f (target >= -0.02: %s)\n' "$refname" "$dll" \
    "$(calc "'PASS' if $dll >= -0.02 else 'FAIL'")"
printf 'same algorithm check: sklearn minus our plain EM after %s iterations: %+.5f\n' "$SKIT" \
    "$(calc "$(kv b_sk.out sk_held) - $(kv b_sk.out held_b_plain_n)")"

# ---- (c) ----------------------------------------------------------------------------------
"$BIN/gmm-init" a_train.vph -k "$KMEM" -o c_init.gmm -q
echo
echo "(c) memory: photon-shoot --stream | gmm-fit - (K = $KMEM, tree from the first 262144 photons, every photon read)"
printf '%-20s %12s %10s %8s\n' "photons streamed" "max RSS MB" "wall s" iters
first=""
for n in $STREAMS; do
    "$BIN/photon-shoot" "$SCENE" --stream --seed 5 -q |
        timed c_$n "$BIN/gmm-fit" - --init c_init.gmm -o c_$n.gmm --initial-photons 262144 --max-photons "$n" \
            --eps-photons 0 --threads $THREADS -q
    printf '%-20s %12s %10s %8s\n' "$(meta c_$n.gmm photons_fitted)" "$(rss_mb c_$n)" "$(wall c_$n)" "$(meta c_$n.gmm iterations)"
    [ -n "$first" ] || first=$(rss_mb c_$n)
    last=$(rss_mb c_$n)
done
printf 'RSS growth from the shortest to the longest stream: %+.1f MB (%s)\n' "$(calc "$last - $first")" \
    "$(calc "'PASS' if $last - $first < 0.1 * $first + 8 else 'FAIL'")"
[ -n "${FIT_BENCH_DIR:-}" ] || rm -rf "$D"
