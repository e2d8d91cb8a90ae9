# gmm-render: the estimator follows the input's kind; brute force and LOD agree; crops add
# up to the whole image; metadata, PNG preview and time map; errors exit 1 or 2.
source "$(dirname "$0")/common.bash"
"$FIXTURES" .
EXR=exr-tool
cat > scene.json <<'JSON'
{
  "camera": {"position": [0, 0.5, 6], "look_at": [0, 0, 0], "fov": 40, "resolution": [48, 36]},
  "media": {"fog": {"sigma_s": 0.3, "sigma_a": [0.05, 0.1, 0.2]}},
  "default_medium": {"medium": "fog", "region": {"min": [-3, -1.5, -3], "max": [3, 3, 3]}},
  "materials": {"floor": {"type": "diffuse", "albedo": 0.5}, "glass": {"type": "dielectric", "ior": 1.5}},
  "shapes": [
    {"type": "rectangle", "center": [0, -1.5, 0], "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": "floor"},
    {"type": "sphere", "center": [1.2, -0.8, 1], "radius": 0.5, "material": "glass"}
  ],
  "lights": [{"type": "spot", "position": [0, 2.8, 0], "look_at": [0, 0, 0], "cone_angle": 35, "power": 40}]
}
JSON
gmm-tree model.gmm -o model.gtree 2>/dev/null

gmm-render scene.json model.gmm -o brute.exr 2>err.txt
expect_grep 'estimator gmm-brute-force' err.txt
gmm-render scene.json model.gtree -o lod.exr --png lod.png --time-map time.exr 2>err.txt
expect_grep 'estimator gmm-tree-lod' err.txt
gmm-render scene.json model.gtree --lod off -o off.exr 2>/dev/null
cat model.gtree | gmm-render scene.json - -o stdin.exr 2>/dev/null

# --lod off over the tree's leaves is the brute force over the GMM, bit for bit.
[ "$("$EXR" relmse off.exr brute.exr)" = 0 ] || fail "--lod off differs from brute force"
[ "$("$EXR" relmse stdin.exr lod.exr)" = 0 ] || fail "stdin input renders differently"
# Every LOD threshold off: brute force again, up to the order of summation.
gmm-render scene.json model.gtree --kappa 0 --tau 0 --no-boxes -o zero.exr 2>/dev/null
awk -v e="$("$EXR" relmse zero.exr brute.exr)" 'BEGIN { exit !(e < 1e-12) }' || fail "LOD with thresholds 0 differs from brute force"
# Level of detail stays within 1e-3 relative MSE of brute force on this scene.
awk -v e="$("$EXR" relmse lod.exr brute.exr)" 'BEGIN { exit !(e < 1e-3) }' || fail "LOD too far from brute force"
[ "$("$EXR" meta lod.exr estimator)" = gmm-tree-lod ] || fail "estimator metadata"
[ "$("$EXR" meta lod.exr input)" = model.gtree ] || fail "input metadata"
"$EXR" meta lod.exr time_render_s >/dev/null
"$EXR" meta lod.exr input_provenance | grep -q make-fixtures || fail "provenance of the input missing"
head -c 8 lod.png | od -An -c | grep -q 'P   N   G' || fail "no PNG preview"
[ "$("$EXR" meta time.exr content)" = "render time per pixel [s]" ] || fail "time map"

# BRE from the photon fixture.
cat photons-a.photons photons-b.photons > all.photons
gmm-render scene.json all.photons -o bre.exr 2>err.txt
expect_grep 'estimator bre' err.txt
[ "$("$EXR" meta bre.exr bre)" = "lookup=120 radius=mitsuba" ] || fail "BRE metadata"

# Crops of one image add up to the whole (4 samples a pixel: jitter streams are per pixel).
gmm-render -s 4 scene.json model.gtree -o full.exr 2>/dev/null
gmm-render -s 4 scene.json model.gtree --crop 0,0,20,36 -o c1.exr 2>/dev/null
gmm-render -s 4 -t 1 scene.json model.gtree --crop 20,0,48,36 -o c2.exr 2>/dev/null
"$EXR" add sum.exr c1.exr c2.exr
[ "$("$EXR" relmse sum.exr full.exr)" = 0 ] || fail "crops do not add up to the whole image"
[ "$("$EXR" meta c1.exr crop)" = 0,0,20,36 ] || fail "crop metadata"

# --resolution keeps the view.
gmm-render scene.json model.gmm --resolution 24,18 -o small.exr 2>/dev/null
"$EXR" pixel small.exr 23 17 >/dev/null

# Errors.
echo 'not a vpgmm file' > junk.bin
expect_exit 1 gmm-render scene.json junk.bin -o x.exr
expect_grep 'gmm-render: .*junk.bin: not a vpgmm file \(bad magic\)' err.txt
[ ! -e x.exr ] || fail "an output was left behind after an error"
expect_exit 1 gmm-render no-such.json model.gmm -o x.exr
expect_grep 'no-such.json' err.txt
expect_exit 1 gmm-render scene.json model.gmm --crop 0,0,100,10 -o x.exr
expect_grep 'crop 0,0,100,10 does not lie inside the 48x36 image' err.txt
expect_exit 2 gmm-render scene.json model.gmm --crop 1,2 -o x.exr
expect_grep "crop: expected 4 comma-separated numbers" err.txt
expect_exit 2 gmm-render scene.json model.gmm --lod maybe
expect_exit 2 gmm-render scene.json
expect_exit 0 gmm-render --help
expect_grep 'kappa FLOAT:NONNEGATIVE=0 ' out.txt
expect_grep 'bre-lookup.*120' out.txt
echo ok
