# A beam render of every example scene with a medium (issue 18): photon-shoot --beams and the
# BRE photons of the same 10000 paths, both rendered at 48 x 36; the beams' image is finite,
# nonzero and near the BRE's. Tolerances: every channel's image sum within 12% of the BRE's
# (measured +7% bumpy-sphere, +5..+8% cars, +2% forward-fog, -5..+4% ocean, 0% smoke, +7%
# sphere-caustic: at 10000 paths the BRE's large photon radii blur light out of the media,
# sphere-caustic's gap is 3% at 100000 paths), relMSE below 0.1 (measured 0.009-0.061).
# image-2d is no light transport (its photons come from an image, photon-image), and
# photon-image refuses --beams; scale-out and slurm render sphere-caustic's scene.
source "$(dirname "$0")/common.bash"
EX="$BIN_ABS/../examples"
[ -d "$EX" ] || EX="$(cd "$(dirname "$0")/../../examples" && pwd)"
EXR=exr-tool
"$BUILD_ABS/progs/make-smoke" smoke.vdb --res 32
n=0
for scene in "$EX"/*/scene.json; do
    name=$(basename "$(dirname "$scene")")
    [ "$name" = image-2d ] && continue
    "$PYTHON" -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1])).get("media") else 1)' "$scene" || continue
    cp "$scene" $name.json  # beside the small smoke.vdb
    photon-shoot $name.json -n 10000 --threads 2 -q -o $name.vph --beams $name.vbm
    gmm-render $name.json $name.vbm --resolution 48,36 --threads 2 -q -o $name-beams.exr
    gmm-render $name.json $name.vph --resolution 48,36 --threads 2 -q -o $name-bre.exr
    [ "$("$EXR" meta $name-beams.exr estimator)" = beams ] || fail "$name: not rendered with beams"
    read -r b0 b1 b2 < <("$EXR" sum $name-beams.exr)
    read -r p0 p1 p2 < <("$EXR" sum $name-bre.exr)
    e=$("$EXR" relmse $name-beams.exr $name-bre.exr)
    echo "$name: beams $b0 $b1 $b2, BRE $p0 $p1 $p2, relMSE $e"
    awk -v b="$b0 $b1 $b2" -v p="$p0 $p1 $p2" -v e="$e" 'BEGIN {
        split(b, x, " "); split(p, y, " ")
        for (c = 1; c <= 3; ++c) {
            if (!(x[c] + 0 > 0 && x[c] + 0 < 1e30)) exit 1    # finite and nonzero (nan fails)
            if (!(x[c] > 0.88 * y[c] && x[c] < 1.12 * y[c])) exit 1
        }
        exit !(e + 0 < 0.1)
    }' || fail "$name: beams and BRE disagree"
    n=$((n + 1))
done
[ $n -ge 6 ] || fail "only $n examples rendered"
# The 2D demo's photons come from an image, not from light paths: there are no beams to draw.
expect_exit 1 photon-image --beams b.vbm x.png
expect_grep "^photon-image: --beams: an image.s photons come from no light path" err.txt
echo ok
