# gmm-init and gmm-fit end to end on synthetic caustic photons: outputs, metadata and
# provenance, determinism across thread counts, pipes, Ctrl-C, time limit, errors.
source "$(dirname "$0")/common.bash"
SYNTH="$BUILD_ABS/progs/synth-photons"

"$SYNTH" p.vph -n 40000 --seed 5
gmm-init p.vph -k 64 -o init.gmm -q
gmm-info --validate init.gmm >/dev/null
gmm-info init.gmm > init.txt
expect_grep '^components: 64$' init.txt
expect_grep 'pg=synth-photons' init.txt
expect_grep 'pg=gmm-init' init.txt
expect_grep 'photons_fitted=40000' init.txt

# Progress per iteration on stderr, then the summary; the model is valid and complete.
gmm-fit p.vph --init init.gmm -o fit.gmm 2> fit.err
expect_grep 'iter +1 +cells +[0-9]+ +bound [-+][0-9.]+ +live [0-9]+/64 +photons 40000 ' fit.err
expect_grep 'converged after [0-9]+ iterations' fit.err
gmm-info --validate fit.gmm >/dev/null
gmm-info fit.gmm > fit.txt
expect_grep '^components: 64$' fit.txt
for key in photons_fitted=40000 paths_fitted=60000 'bound_per_weight=[-0-9]' 'iterations=[0-9]+' \
           'cut_cells=[0-9]+' 'bounds=[-0-9.e]+( [-0-9.e]+){5}$' em_weight=rgb-mean fit_status=converged \
           scene=synthetic-caustic-cone; do
    expect_grep "  $key" fit.txt
done
# Provenance reads oldest first: the photons, the initial guess, then the fit.
grep -n '  pg=' fit.txt | cut -c1-40 > chain.txt
[ "$(sed -n 1p chain.txt | grep -c synth-photons)" = 1 ] || fail "chain: $(cat chain.txt)"
[ "$(sed -n 2p chain.txt | grep -c gmm-init)" = 1 ] || fail "chain: $(cat chain.txt)"
[ "$(sed -n 3p chain.txt | grep -c gmm-fit)" = 1 ] || fail "chain: $(cat chain.txt)"
# Power is conserved: the GMM carries the photons' total flux (stored power / emitted paths)
# per channel. The paths are the synthetic file's (40000 photons from 60000 paths), not read
# back through the code under test.
gmm-info p.vph | sed -n 's/^stored power (sum, RGB): //p' > p_power.txt
gmm-info fit.gmm | sed -n 's/^power (sum, RGB) \[W\]: //p' > g_power.txt
/usr/bin/python3 - p_power.txt g_power.txt <<'EOF' || fail "power not conserved: photons $(cat p_power.txt), GMM $(cat g_power.txt)"
import sys
p = [float(x) for x in open(sys.argv[1]).read().split()]
g = [float(x) for x in open(sys.argv[2]).read().split()]
assert len(p) == 3 and len(g) == 3, (p, g)
paths = 60000
for a, b in zip(p, g):
    assert b > 0 and abs(a / paths - b) <= 2e-5 * b, (a / paths, b)  # two 6-digit prints
EOF

# The same bytes whatever the thread count; -q silences stderr.
gmm-fit p.vph --init init.gmm -o t1.gmm --threads 1 -q 2> q.err
gmm-fit p.vph --init init.gmm -o t2.gmm --threads 2 -q
[ ! -s q.err ] || fail "-q printed: $(cat q.err)"
gmm-info --dump csv t1.gmm > t1.csv
gmm-info --dump csv t2.gmm > t2.csv
gmm-info --dump csv fit.gmm > t0.csv
cmp t1.csv t2.csv || fail "threads 1 and 2 differ"
cmp t0.csv t1.csv || fail "default threads and 1 differ"
gmm-init p.vph -k 64 -o init2.gmm --threads 1 -q
cmp <(gmm-info --dump csv init.gmm) <(gmm-info --dump csv init2.gmm) || fail "gmm-init not deterministic"

# A pipe gives the same model as the file; stdout works as output.
cat p.vph | gmm-fit - --init init.gmm -q > piped.gmm
gmm-info --dump csv piped.gmm > piped.csv
cmp t0.csv piped.csv || fail "pipe and file differ"

# -k K instead of --init: gmm-init's guess cut from the fit's own tree, so one stream feeds
# both. Same K, a bound as good, no gmm-init in the provenance, the init recorded.
gmm-fit p.vph -k 64 -o k64.gmm -q
gmm-info k64.gmm > k64.txt
expect_grep '^components: 64$' k64.txt
expect_grep '  init=weight-cut' k64.txt
grep -q 'pg=gmm-init' k64.txt && fail "-k: gmm-init in the provenance"
awk -v a="$(sed -n 's/^  bound_per_weight=//p' k64.txt)" -v b="$(sed -n 's/^  bound_per_weight=//p' fit.txt)" \
    'BEGIN { exit !(a > b - 0.01 && a < b + 0.01) }' || fail "-k 64 bound $(grep bound_per k64.txt) vs --init's"
cat p.vph | gmm-fit - -k 64 -q --threads 1 > k64_pipe.gmm
cmp <(gmm-info --dump csv k64.gmm) <(gmm-info --dump csv k64_pipe.gmm) || fail "-k: pipe and file differ"
expect_exit 2 gmm-fit p.vph -k 64 --init init.gmm -o never.gmm
expect_exit 2 gmm-fit p.vph -k 0 -o never.gmm
expect_exit 2 gmm-fit p.vph -k 12x -o never.gmm
expect_grep 'or auto' err.txt

# -k auto: K chosen by photons set aside first (then fitted too), the ladder in the metadata, the same bytes
# whatever the thread count; all photons set aside is an error, not an empty fit.
"$SYNTH" pb.vph -n 40000 --seed 5 --batch 4000
gmm-fit pb.vph -k auto --holdout-photons 8000 --threads 1 -o kauto.gmm 2> kauto.err
gmm-fit pb.vph -k auto --holdout-photons 8000 --threads 2 -q -o kauto2.gmm
cmp <(gmm-info --dump csv kauto.gmm) <(gmm-info --dump csv kauto2.gmm) || fail "-k auto: threads 1 and 2 differ"
expect_grep '^gmm-fit: -k auto: K = [0-9]+ by 8000 held-out photons \(K:nats per unit weight 64:-?[0-9.]+ 128:' kauto.err
gmm-info kauto.gmm > kauto.txt
chosen=$(sed -n 's/^gmm-fit: -k auto: K = \([0-9]*\) .*/\1/p' kauto.err)
expect_grep "^components: $chosen\$" kauto.txt
expect_grep '  k_holdout_photons=8000$' kauto.txt
expect_grep "  k_auto=64:[-0-9.]+ 128:.* $chosen:" kauto.txt
expect_grep '  photons_fitted=40000$' kauto.txt  # given back once K is chosen
expect_grep '  paths_fitted=60000$' kauto.txt
# Held out exactly, also from inside a batch (p.vph is one batch of 40000): the rest of it is
# the fit's; by default a quarter of a small file, so that -k auto works on a test-sized input.
gmm-fit p.vph -k auto --holdout-photons 8000 -q -o kone.gmm
gmm-info kone.gmm > kone.txt
expect_grep '  k_holdout_photons=8000$' kone.txt
expect_grep '  photons_fitted=40000$' kone.txt
expect_grep "  paths_fitted=$(gmm-info p.vph | sed -n 's/^emitted paths: //p')\$" kone.txt
gmm-fit p.vph -k auto -q -o kdef.gmm
held=$(gmm-info kdef.gmm | sed -n 's/^  k_holdout_photons=//p')
[ "$held" -ge 10000 ] && [ "$held" -le 10010 ] || fail "-k auto default holdout of 40000 photons: $held, not a quarter"
expect_exit 1 gmm-fit p.vph -k auto --holdout-photons 40000 -o never.gmm
expect_grep 'set aside all of its 40000 photons' err.txt
[ ! -e never.gmm ] || fail "partial output"

# The previous frame's fit as --init (temporal coherence) starts from its final cut.
"$SYNTH" p2.vph -n 40000 --seed 6
gmm-fit p2.vph --init fit.gmm -o frame2.gmm 2> frame2.err
expect_grep "cells +$(sed -n 's/^  cut_cells=//p' fit.txt) " frame2.err
gmm-info frame2.gmm | grep -c '  pg=gmm-fit' | grep -qx 2 || fail "frame 2 provenance"

# --temporal-prior: the fit moves from the previous frame's only part of the way, and a very
# strong prior keeps it there (mean distance from fit.gmm's components, summed).
gmm-fit p2.vph --init fit.gmm --temporal-prior 3 -q -o prior3.gmm
gmm-fit p2.vph --init fit.gmm --temporal-prior 1e5 -q -o prior_strong.gmm
gmm-info prior3.gmm | grep -qx '  temporal_prior=3' || fail "temporal_prior metadata missing"
moved() {
    paste -d, <(gmm-info --dump csv fit.gmm) <(gmm-info --dump csv "$1") |
        awk -F, 'NR > 1 { n = NF / 2; s += sqrt(($4-$(4+n))^2 + ($5-$(5+n))^2 + ($6-$(6+n))^2) } END { print s }'
}
free=$(moved frame2.gmm); half=$(moved prior3.gmm); held=$(moved prior_strong.gmm)
awk -v f="$free" -v h="$half" -v s="$held" 'BEGIN { exit !(f > 0 && h < 0.6 * f && s < 1e-3 * f) }' ||
    fail "temporal prior: moved $free free, $half with strength 3, $held with 1e5"

# --time: stops early, still writes a valid model, exit 0.
"$SYNTH" big.vph -n 300000 --seed 7
gmm-init big.vph -k 512 -o big_init.gmm -q
gmm-fit big.vph --init big_init.gmm -o timed.gmm --time 0.3 --eps 0 2> timed.err
expect_grep 'fit_status=time-limit' <(gmm-info timed.gmm)

# Ctrl-C: the best model so far is written and the exit status is 130.
set +e
gmm-fit big.vph --init big_init.gmm -o int.gmm --eps 0 --max-iterations 100000 2> int.err &
pid=$!
for _ in $(seq 100); do grep -Eq 'iter +3 ' int.err 2>/dev/null && break; sleep 0.1; done
kill -INT $pid
wait $pid; rc=$?
set -e
[ $rc = 130 ] || { cat int.err; fail "Ctrl-C exit status $rc, expected 130"; }
gmm-info --validate int.gmm >/dev/null
expect_grep 'fit_status=interrupted' <(gmm-info int.gmm)

# Errors: clear messages, non-zero exits, no partial output.
expect_exit 2 gmm-fit p.vph
expect_grep 'init' err.txt
expect_grep '\-k' err.txt
expect_exit 1 gmm-fit missing.vph --init init.gmm -o never.gmm
expect_grep '^gmm-fit: missing.vph' err.txt
[ ! -e never.gmm ] || fail "partial output"
"$SYNTH" empty.vph -n 0
expect_exit 1 gmm-fit empty.vph --init init.gmm -o never.gmm
expect_grep 'no photons' err.txt
expect_exit 1 gmm-init empty.vph -k 4 -o never.gmm
expect_grep 'no photons' err.txt
"$SYNTH" five.vph -n 5
expect_exit 1 gmm-init five.vph -k 8 -o never.gmm
expect_grep 'cannot seed 8 Gaussians' err.txt
[ ! -e never.gmm ] || fail "partial output"
expect_exit 1 gmm-fit five.vph -k 8 -o never.gmm
expect_grep 'cannot seed 8 Gaussians' err.txt
[ ! -e never.gmm ] || fail "partial output"
gmm-init five.vph -k 5 -o five.gmm -q
gmm-fit five.vph --init five.gmm -o five_fit.gmm -q
gmm-info --validate five_fit.gmm >/dev/null
expect_exit 1 gmm-fit p.vph --init p.vph -o never.gmm
expect_exit 2 gmm-init p.vph
expect_grep 'components' err.txt
echo ok
