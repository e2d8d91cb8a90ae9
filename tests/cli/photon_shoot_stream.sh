# photon-shoot --stream: batches until the reader closes the pipe, then exit 0 quietly.
source "$(dirname "$0")/common.bash"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SCENE=$ROOT/examples/sphere-caustic/scene.json

set +e
timeout 60 photon-shoot "$SCENE" --stream -q 2>err.txt | head -c 3000000 > head.bin
rc=("${PIPESTATUS[@]}")
set -e
[ "${rc[0]}" = 0 ] || { cat err.txt; fail "photon-shoot --stream exited ${rc[0]} when the reader left"; }
[ ! -s err.txt ] || { cat err.txt; fail "messages on stderr after the reader left"; }
[ "$(stat -c %s head.bin)" = 3000000 ] || fail "short stream"
# The complete batches at the start of the stream are valid photon batches: the first
# batch (about 330 KB at 8192 photons, --stream's batch) decodes.
gmm-info --dump csv -n 5 head.bin > five.csv 2>/dev/null || true
[ "$(wc -l < five.csv)" -ge 6 ] || fail "the stream does not start with a readable batch"

# A streamed run and a counted run agree: the stream starts with the same photons.
photon-shoot "$SCENE" -n 1000 -q -o counted.vph
# (The records, not their batches' path counts: a counted run's one batch emits fewer paths.)
gmm-info --dump csv -n 1000 counted.vph | cut -d, -f1-12 > a.csv
{ gmm-info --dump csv -n 1000 head.bin 2>/dev/null || true; } | cut -d, -f1-12 > b.csv
cmp a.csv b.csv || fail "the stream's first photons differ from a counted run's"

# A fit that has its --max-photons lets go of the pipe at once, and the shooter stops then,
# not when the fit exits: it is done (shot.stamp) before the fit's long EM has written its
# model. Without that, the shooter goes on tracing the next batch beside the fit and ends
# only on the EPIPE of the fit's exit, after the model.
set +e
{ timeout 60 photon-shoot "$SCENE" --stream -q -o -; echo "$?" > shot.rc; touch shot.stamp; } 2>err.txt |
    gmm-fit - -q -k 64 --max-photons 1000 --eps 0 --eps-refine 0 --max-iterations 400 -t 1 -o long.gmm
rc=$?
set -e
[ "$rc" = 0 ] || fail "gmm-fit on the stream exited $rc"
[ "$(cat shot.rc)" = 0 ] || { cat err.txt; fail "photon-shoot --stream exited $(cat shot.rc) when the fit let go"; }
[ shot.stamp -ot long.gmm ] || fail "photon-shoot ran on until the fit had written its model"
[ "$(gmm-info long.gmm | sed -n 's/^  iterations=//p')" -ge 100 ] || fail "the fit was too short to tell"

# --max-photons is met to within a stream batch (8192 photons, closed at a chunk's end): a
# file's 65536-photon batches made a 100000-photon fit read 131072 or more.
photon-shoot "$SCENE" --stream -q -o - | gmm-fit - -q -k 64 --max-photons 100000 -o capped.gmm
read_n=$(gmm-info capped.gmm | sed -n 's/^  photons_fitted=//p')
[ "$read_n" -ge 100000 ] && [ "$read_n" -lt 112000 ] || fail "--max-photons 100000 read $read_n photons"
echo OK
