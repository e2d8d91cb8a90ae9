# The benches' averaging over photon seeds (TTE_SEEDS, KA_SEEDS): each point's mean row is the
# mean of the per-seed rows the bench prints, and one seed leaves the rows as they were.
source "$(dirname "$0")/common.bash"
TOP=$(cd "$(dirname "$0")/../.." && pwd)
TTE=$TOP/tests/bench/time_to_error.py

# The mean row of synthetic per-seed rows: means (times to 3 decimals, relMSE to 6 digits,
# every number of the stages), the seed count and relMSE's range.
printf '1\tGMM\t256\t100\t1.000\t2.000\t0.01\tfit 0.500 + render 1; 18 iterations\n' > two.tsv
printf '2\tGMM\t256\t104\t2.000\t3.002\t0.02\tfit 0.600 + render 2; 19 iterations\n' >> two.tsv
python3 "$TTE" mean two.tsv > mean.txt
printf 'GMM\t256\t102\t1.500\t2.501\t0.015\tfit 0.550 + render 1.5; 18.5 iterations\t2\t0.01\t0.02\n' > want.txt
cmp mean.txt want.txt || { cat mean.txt; fail "mean of two seeds"; }
# One seed: its row, untouched.
head -1 two.tsv > one.tsv
python3 "$TTE" mean one.tsv | cut -f1-7 > mean1.txt
head -1 two.tsv | cut -f2- | cmp - mean1.txt || { cat mean1.txt; fail "one seed's row changed"; }
python3 "$TTE" mean one.tsv | cut -f8- | grep -qx "1	0.01	0.01" || fail "one seed's count and range"

# check_means OUT: every "mean of 2:" row is the mean of the two "seed S:" rows above it.
check_means() {
    python3 - "$1" <<'EOF'
import sys
seeds, n = [], 0
for line in open(sys.argv[1]):
    if line.startswith("seed "):
        seeds.append(line.split(": ", 1)[1].rstrip("\n").split("\t"))
    elif line.startswith("mean of 2: "):
        m = line.split(": ", 1)[1].rstrip("\n").split("\t")
        assert len(seeds) == 2, seeds
        mean = lambda i: sum(float(s[i]) for s in seeds) / 2
        e = [float(s[5]) for s in seeds]
        want = [f"{mean(3):.3f}", f"{mean(4):.3f}", format(mean(5), ".6g"), "2", format(min(e), ".6g"), format(max(e), ".6g")]
        got = [m[3], m[4], m[5], m[7], m[8], m[9]]
        assert got == want, (line, got, want)
        n += 1
        seeds = []
assert n > 0, "no mean rows"
EOF
}
# The time-to-error bench, tiny: the GMM at K=16 (its fit's minimum photons), two seeds.
tiny="TTE_SCENES=sphere-caustic TTE_RES=320,240 TTE_BRE_NS= TTE_GMM_KS=16 TTE_AUTO_NS= TTE_BEAM_NS="
env $tiny TTE_SEEDS="1 2" bash "$TOP/tests/bench/bench_time_to_error.sh" > tte2.txt 2>&1 || { cat tte2.txt; fail "bench_time_to_error.sh, two seeds"; }
expect_grep 'photon seeds 1 2$' tte2.txt
check_means tte2.txt || { cat tte2.txt; fail "time-to-error: a mean row is not the mean of its seeds"; }
expect_grep '^method .* \(-ref\)  ±seeds  stages' tte2.txt
# The table prints the mean relMSE, and the seeds' range as a half range relative to it.
mean_e=$(sed -n 's/^mean of 2: GMM\t\([^\t]*\t\)\{4\}\([^\t]*\)\t.*/\2/p' tte2.txt)
expect_grep "^GMM +K=16 .* $(printf '%.5f' "$mean_e") +[0-9.-]+ +±[0-9]+%  init " tte2.txt
# One seed; K:G gives a point its own photons a Gaussian (16 x 512 photons at most, beside 16 x 256).
mkdir -p plots
env $tiny TTE_GMM_KS="16 16:512" TTE_PLOT_DIR="$PWD/plots" bash "$TOP/tests/bench/bench_time_to_error.sh" > tte1.txt 2>&1 || { cat tte1.txt; fail "bench_time_to_error.sh, one seed"; }
# The plot's data: all points labelled, 1 where the label is printed, then the front the line
# draws (here the two points are one fit: K = 16 stops its stream before either cap, so one
# label would print over the other).
dat=plots/time-to-error-sphere-caustic.dat
expect_grep '^[0-9.]+ [0-9.e-]+ 16 1$' "$dat"
expect_grep '^[0-9.]+ [0-9.e-]+ 16 0$' "$dat"
python3 - "$dat" "$TOP/tests/bench" <<'PY' || { cat "$dat"; fail "the plot's points, labels or front"; }
import sys
sys.path.insert(0, sys.argv[2])
from time_to_error import front, laid_out, point_labels, shown_labels
blocks = [b for b in open(sys.argv[1]).read().split("\n\n\n") if b.strip()]
pts, line = ([tuple(map(float, l.split()[:2])) for l in b.strip().split("\n")] for b in blocks)
best = []
for p in sorted(pts):
    if not best or p[1] < best[-1][1]:
        best.append(p)
assert line == best and len(pts) == 2, (pts, line)
# A point with twice the usual photons a Gaussian is labelled K:G; AUTO and BRE are not.
rows = [dict(size=k, photons=k * g, cpu=c, e=e) for k, g, c, e in
        [(256, 256, 1, 0.01), (1024, 257, 2, 0.005), (1024, 512, 3, 0.004), (4096, 256, 4, 0.003)]]
assert point_labels("GMM", rows) == ["256", "1024", "1024:512", "4096"], point_labels("GMM", rows)
assert point_labels("AUTO", rows) == ["256", "1024", "1024", "4096"]
assert point_labels("BRE", [dict(size=300000)]) == ["300K"]
assert [r["cpu"] for r in front(rows + [dict(size=1, photons=1, cpu=2.5, e=0.02)], "cpu")] == [1, 2, 3, 4]
# Labels that would print over one already printed are left out: BRE's first, then each front.
bre = [dict(size=300000, photons=300000, cpu=10, e=0.01)]
near = dict(size=512, photons=512 * 256, cpu=12.2, e=0.00733)  # its label on BRE's: hidden
off = dict(size=256, photons=256 * 256, cpu=1, e=0.0001)  # far from both: printed
shown = shown_labels(laid_out([("BRE", bre), ("GMM", [near, off])]), 0.0001)
assert shown == {id(bre[0]), id(off)}, shown
assert len(shown_labels(laid_out([("GMM", [dict(near), dict(near)])]))) == 1
PY
expect_grep 'photon seeds 1$' tte1.txt
expect_grep '^GMM	16	.*fit read [0-9]+ of 4096 \(' tte1.txt
expect_grep '^GMM	16	.*fit read [0-9]+ of 8192 \(' tte1.txt
expect_grep '^GMM	16	[0-9]+	[0-9.]+	[0-9.]+	[0-9.e-]+	init [^	]*$' tte1.txt
grep -q '±seeds\|^seed \|^mean of' tte1.txt && { cat tte1.txt; fail "one seed prints seeds or a spread"; }

# bench_k_auto.sh: the mean line of each point is the mean of its seed lines.
KA_SCENES=sphere-caustic KA_NS=131072 KA_KS=256 KA_SEEDS="1 2" bash "$TOP/tests/bench/bench_k_auto.sh" > ka.txt 2>&1 || { cat ka.txt; fail "bench_k_auto.sh"; }
expect_grep 'photon seeds 1 2$' ka.txt
for arm in "fixed K 256:fixed K" "auto:auto  K"; do  # the seed lines' label: the mean line's
    grep "^  N=131072 ${arm%%:*} seed [12]: " ka.txt | sed 's/.*: //' > seeds.txt
    [ "$(wc -l < seeds.txt)" = 2 ] || { cat ka.txt; fail "$arm: not two seed lines"; }
    want=$(awk '{ k += $1; w += $2; c += $3; e += $4 } END { printf "%.0f %.3f %.3f %.6g", k / 2, w / 2, c / 2, e / 2 }' seeds.txt)
    expect_grep "^  N=131072 ${arm#*:} $want \+-[0-9]+%$" ka.txt
done
expect_grep '^N=131072: best fixed K=256 .* auto K=[0-9]+ ' ka.txt
