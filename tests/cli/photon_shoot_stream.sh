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
# batch (about 2.6 MB at 65536 photons) decodes.
gmm-info --dump csv -n 5 head.bin > five.csv 2>/dev/null || true
[ "$(wc -l < five.csv)" -ge 6 ] || fail "the stream does not start with a readable batch"

# A streamed run and a counted run agree: the stream starts with the same photons.
photon-shoot "$SCENE" -n 1000 -q -o counted.vph
# (The records, not their batches' path counts: a counted run's one batch emits fewer paths.)
gmm-info --dump csv -n 1000 counted.vph | cut -d, -f1-12 > a.csv
{ gmm-info --dump csv -n 1000 head.bin 2>/dev/null || true; } | cut -d, -f1-12 > b.csv
cmp a.csv b.csv || fail "the stream's first photons differ from a counted run's"
echo OK
