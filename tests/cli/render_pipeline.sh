# The whole pipeline on a smooth scene (a large area light over a fog box): photon-shoot,
# gmm-init, gmm-fit, gmm-tree, gmm-render, against gmm-render's beam radiance estimate of the
# same photons. The two images must agree within 1% relative MSE (10% relative RMS; measured
# 0.3%): fit error plus BRE noise and blur.
source "$(dirname "$0")/common.bash"
EXR=exr-tool
cat > scene.json <<'JSON'
{
  "camera": {"position": [0, 1, 5], "look_at": [0, 1, 0], "fov": 45, "resolution": [48, 36]},
  "media": {"fog": {"sigma_s": 0.4, "sigma_a": 0.1}},
  "default_medium": {"medium": "fog", "region": {"min": [-1.5, 0, -1.5], "max": [1.5, 2, 1.5]}},
  "materials": {"floor": {"type": "diffuse", "albedo": 0.5}},
  "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [3, 0, 0], "edge_v": [0, 0, -3], "material": "floor"}],
  "lights": [{"type": "rectangle", "center": [0, 2, 0], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2], "power": 20}]
}
JSON
photon-shoot -q scene.json -n 200000 -o p.photons
gmm-init -q p.photons -k 64 -o init.gmm
gmm-fit -q p.photons --init init.gmm -o fit.gmm
gmm-tree -q fit.gmm -o fit.gtree
gmm-render -q scene.json fit.gtree -o gmm.exr
gmm-render -q scene.json p.photons -o bre.exr
e=$("$EXR" relmse gmm.exr bre.exr)
echo "relative MSE of the GMM render against the BRE render: $e"
awk -v e="$e" 'BEGIN { exit !(e < 0.01) }' || fail "GMM and BRE renders differ by relative MSE $e"
# LOD against brute force over the same tree.
gmm-render -q scene.json fit.gtree --lod off -o brute.exr
e2=$("$EXR" relmse gmm.exr brute.exr)
awk -v e="$e2" 'BEGIN { exit !(e < 1e-4) }' || fail "LOD differs from brute force by $e2"
# The volume is in the picture: a GMM a kilometre away renders the surfaces alone (through
# the same fog), and both volume renders differ from it by far more than from each other.
"$BUILD_ABS/progs/make-splat-gmm" far.gmm -k 4 --seed 3 --shift 1000,0,0
gmm-render -q scene.json far.gmm -o surfaces.exr
for img in bre gmm; do
    e3=$("$EXR" relmse surfaces.exr $img.exr)
    echo "relative MSE of the surfaces-only render against $img: $e3"
    awk -v e="$e3" -v d="$e" 'BEGIN { exit !(e > 0.05 && e > 10 * d) }' || fail "no volume term in $img.exr (relmse $e3)"
done
echo ok
