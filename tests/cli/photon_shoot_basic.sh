# photon-shoot: exact photon counts, the paths recorded, metadata, thread independence,
# --paths, --frame, --surface-photons.
source "$(dirname "$0")/common.bash"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SCENE=$ROOT/examples/sphere-caustic/scene.json

photon-shoot "$SCENE" -n 20000 -q -o a.vph
gmm-info --validate a.vph >/dev/null
gmm-info a.vph > info.txt
expect_grep '^photons: 20000 ' info.txt
expect_grep "scene=$SCENE" info.txt
expect_grep '^  seed=1$' info.txt
expect_grep '^  frame=0$' info.txt
expect_grep '^  units=m$' info.txt
expect_grep '^  pg=photon-shoot' info.txt

# Same photons whatever the thread count (the headers differ only in the provenance line).
photon-shoot "$SCENE" -n 20000 -q -t 1 -o t1.vph
photon-shoot "$SCENE" -n 20000 -q -t 2 -o t2.vph
gmm-info --dump csv t1.vph > t1.csv
gmm-info --dump csv t2.vph > t2.csv
cmp t1.csv t2.csv || fail "photons differ between 1 and 2 threads"
gmm-info t1.vph | grep '^emitted paths' > p1.txt
gmm-info t2.vph | grep '^emitted paths' > p2.txt
cmp p1.txt p2.txt || fail "emitted paths differ between 1 and 2 threads"
# Deterministic bytes for the same command line.
# Deterministic bytes for the same command line (which the provenance records).
cp t2.vph t2-first.vph
photon-shoot "$SCENE" -n 20000 -q -t 2 -o t2.vph
cmp t2.vph t2-first.vph || fail "two identical runs wrote different bytes"
# Another seed, other photons.
photon-shoot "$SCENE" -n 20000 -q --seed 2 -o s2.vph
gmm-info --dump csv s2.vph > s2.csv
if cmp -s t1.csv s2.csv; then fail "seed 2 gave the photons of seed 1"; fi

# --paths: exactly that many paths recorded.
photon-shoot "$SCENE" --paths 5000 -q -o paths.vph
gmm-info paths.vph > pinfo.txt
expect_grep '^emitted paths: 5000$' pinfo.txt

# stdout is the default output.
photon-shoot "$SCENE" -n 1000 -q > stdout.vph
gmm-info stdout.vph | grep -q '^photons: 1000 ' || fail "stdout output"

# --frame reaches the scene: a keyframed light moves the photons.
cat > anim.json <<'JSON'
{"media": {"fog": {"sigma_s": 1, "sigma_a": 0.5}}, "default_medium": "fog",
 "lights": [{"type": "point", "power": 1,
             "position": {"keyframes": [{"frame": 0, "value": [0, 0, 0]}, {"frame": 10, "value": [10, 0, 0]}]}}]}
JSON
photon-shoot anim.json -n 2000 -q --frame 5 -o f5.vph
gmm-info f5.vph > f5.txt
expect_grep '^  frame=5$' f5.txt
# Mean x of the photons is near the light at x = 5.
mean=$(gmm-info --dump csv f5.vph | awk -F, 'NR>1{s+=$2;n++} END{printf "%.3f", s/n}')
awk "BEGIN{exit !($mean > 4.8 && $mean < 5.2)}" || fail "frame 5: mean x $mean, expected about 5"

# Surface photons (caustic and global) in a second file, with the same emitted paths.
photon-shoot "$SCENE" -n 20000 -q -o vol.vph --surface-photons surf.vph
gmm-info --validate surf.vph >/dev/null
gmm-info surf.vph > sinfo.txt
expect_grep '^  photons=surface$' sinfo.txt
expect_grep '^  global_fraction=0.25$' sinfo.txt
gmm-info vol.vph | grep '^emitted paths' > pv.txt
grep '^emitted paths' sinfo.txt > ps.txt
cmp pv.txt ps.txt || fail "the two files record different emitted paths"
# Every surface photon lies on the floor (y = 0) with flags surface|caustic|pure (7: straight
# through the ball), surface|caustic (3: the ball, then the fog) or surface (1, a global photon
# after the fog), never as the direct light (depth 0).
gmm-info --dump csv surf.vph | awk -F, 'NR>1 && ($3 > 1e-4 || $3 < -1e-4 || ($12 != 7 && $12 != 3 && $12 != 1) || $11 == 0) {bad++}
    NR>1 && $12 == 7 {c++} NR>1{n++} END{exit !(n > 0 && bad == 0 && c > 0 && c < n)}' \
    || fail "surface photons off the floor, without flags or direct"
# The medium photons are those of the run without surface photons.
gmm-info --dump csv vol.vph > vol.csv
cmp vol.csv t1.csv || fail "--surface-photons changed the medium photons"
echo OK
