# Grid media from OpenVDB files (formats/scene.md, Grid media): bad grids are refused with the
# file and grid named, and a procedural plume goes through the whole pipeline (shoot, init,
# fit, tree, GMM, BRE and beam renders, the path tracer), the same bytes whatever the thread count.
source "$(dirname "$0")/common.bash"
SMOKE="$BUILD_ABS/progs/make-smoke"
EXR=exr-tool
scene() {  # scene FILE [GRID]
    cat <<JSON
{
  "camera": {"position": [0, 1, 3.2], "look_at": [0, 0.9, 0], "fov": 40, "resolution": [32, 24]},
  "media": {"smoke": {"type": "grid", "file": "$1", "grid": "${2:-density}", "sigma_s": [2.5, 2.5, 2.8],
                      "sigma_a": 0.25, "transform": {"translate": [0, 1, 0]}}},
  "default_medium": {"medium": "smoke", "region": {"min": [-1.1, 0, -1.1], "max": [1.1, 2.1, 1.1]}},
  "materials": {"floor": {"type": "diffuse", "albedo": 0.5}},
  "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"}],
  "lights": [{"type": "spot", "position": [0.8, 3.2, 0.3], "look_at": [0, 1, 0], "cone_angle": 25, "power": 60}]
}
JSON
}
check_bad() {  # check_bad PATTERN FILE [GRID]
    scene "$2" "${3:-}" > bad.json
    expect_exit 1 photon-shoot bad.json -n 100 -q -o out.vph
    expect_grep "$1" err.txt
    [ ! -e out.vph ] || fail "output written for a bad grid"
}
for k in negative nan double; do "$SMOKE" $k.vdb --kind $k --res 8; done
"$SMOKE" plume.vdb --res 24
printf 'no grid here' > junk.vdb
check_bad '^photon-shoot: bad.json: /media/smoke/file: missing.vdb: cannot open the grid file$' missing.vdb
check_bad '^photon-shoot: bad.json: /media/smoke/file: plume.vdb: has no grid "dens" \(grids: "density"\)$' plume.vdb dens
check_bad '^photon-shoot: bad.json: /media/smoke/file: double.vdb: grid "density" holds double values, not float' double.vdb
check_bad '^photon-shoot: bad.json: /media/smoke/file: negative.vdb: grid "density" has value -0.5 at voxel \(4, 1, 2\): densities must be finite and >= 0$' negative.vdb
check_bad '^photon-shoot: bad.json: /media/smoke/file: nan.vdb: grid "density" has value nan at voxel \(1, 2, 3\)' nan.vdb
check_bad '^photon-shoot: bad.json: /media/smoke/file: junk.vdb: not a readable OpenVDB file' junk.vdb
scene plume.vdb > scene.json
sed 's/"sigma_a": 0.25,/"sigma_a": 0.25, "piece_cells": 3,/' scene.json > bad.json
expect_exit 1 photon-shoot bad.json -n 100 -q -o out.vph
expect_grep '/media/smoke/piece_cells: must divide 8: 1, 2, 4 or 8 \(got 3\)' err.txt

# The pipeline, and determinism across thread counts.
photon-shoot scene.json -n 20000 --seed 3 --threads 1 -q -o p1.vph
photon-shoot scene.json -n 20000 --seed 3 --threads 2 -q -o p2.vph
cmp -s <(gmm-info p1.vph --dump csv) <(gmm-info p2.vph --dump csv) || fail "photons differ with the thread count"
[ "$(gmm-info p1.vph --dump csv | wc -l)" -gt 20000 ] || fail "too few photons"
gmm-init p1.vph -k 64 -q -o init.gmm
gmm-fit p1.vph --init init.gmm -q -o fit.gmm
gmm-tree fit.gmm -q -o fit.gtree
gmm-render scene.json fit.gtree --threads 1 -q -o gmm1.exr
gmm-render scene.json fit.gtree --threads 2 -q -o gmm2.exr
[ "$("$EXR" relmse gmm1.exr gmm2.exr)" = 0 ] || fail "the GMM render differs with the thread count"
gmm-render scene.json p1.vph -q -o bre.exr
gmm-render scene.json --estimator path -s 4 -q -o path.exr
# The volume is lit: both estimators see light in the plume, and agree roughly (20K photons).
r=$("$EXR" relmse gmm1.exr bre.exr)
awk -v r="$r" 'BEGIN { exit !(r > 0 && r < 0.2) }' || fail "GMM vs BRE relMSE $r"
r=$("$EXR" relmse bre.exr path.exr)
awk -v r="$r" 'BEGIN { exit !(r > 0 && r < 1) }' || fail "BRE vs path tracer relMSE $r"
# Photon beams in the grid (format 1.1, flagged grid beams) render it too, near the BRE of
# the same paths (measured relMSE 0.02 at 20000 paths and 32 x 24 pixels).
photon-shoot scene.json -n 20000 --seed 3 --threads 2 -q -o pb.vph --beams pb.vbm
gmm-info pb.vbm > binfo.txt
expect_grep '^version: 1.1' binfo.txt
expect_grep '^beams: [0-9]+ \(caustic 0, grid [1-9]' binfo.txt
gmm-render scene.json pb.vbm -q -o beams.exr
[ "$("$EXR" meta beams.exr estimator)" = beams ] || fail "the beams did not render with beams"
r=$("$EXR" relmse beams.exr bre.exr)
awk -v r="$r" 'BEGIN { exit !(r > 0 && r < 0.1) }' || fail "beams vs BRE relMSE $r"
# OpenVDB lives in the plugin vpgmm-vdb.so (io/vdb_plugin.h): the tools do not link it (a
# scene without a grid never pays its ~60 ms of symbol binding), and without the plugin a grid
# scene fails naming it. (SANITIZE=1 links the plugins at start, Makefile: not checked there.)
if [ "${SANITIZE:-0}" != 1 ]; then
    for t in photon-shoot gmm-render gmm-splat; do
        ! ldd "$(command -v $t)" | grep -q libopenvdb || fail "$t links libopenvdb"
    done
    "$SMOKE" lone.vdb --res 8
    scene lone.vdb > lone.json
    mkdir -p lone && cp "$(command -v photon-shoot)" lone/
    expect_exit 1 lone/photon-shoot lone.json -n 10 -q -o out.vph
    expect_grep '^photon-shoot: lone.json: /media/smoke/file: lone.vdb: needs OpenVDB, but its plugin vpgmm-vdb.so was not found:' err.txt
fi
# A grid of zero density is vacuum: nothing scatters.
"$SMOKE" zero.vdb --kind zero --res 8
scene zero.vdb > zero.json
expect_exit 1 photon-shoot zero.json -n 10 -q -o out.vph
expect_grep 'no medium scatters light' err.txt
