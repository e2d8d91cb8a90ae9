# The photon estimators approach the path tracer: on two small scenes with area lights (a
# rectangle light in a foggy room with a red wall and a ball; a sphere light in chromatic fog
# with a mirror ball), the relative MSE of the GMM-tree and BRE renders against a path-traced
# reference falls at each of four photon counts (volume and surface photons alike). Renders are
# 10 x 8 pixels with many samples: the comparison is of the light transport, not of pixel
# noise (the reference's own relMSE is ~2e-4; at full size it was 20 times more and hid the
# photon counts). K = photons / 32 Gaussians.
source "$(dirname "$0")/common.bash"
EXR=exr-tool
cat > room.json <<'JSON'
{
  "camera": {"position": [0, 1, 1.9], "look_at": [0, 0.8, 0], "fov": 60, "resolution": [40, 30]},
  "media": {"fog": {"sigma_s": 0.4, "sigma_a": 0.05}},
  "default_medium": "fog",
  "materials": {"grey": {"type": "diffuse", "albedo": 0.6}, "red": {"type": "diffuse", "albedo": [0.6, 0.1, 0.1]}},
  "shapes": [
    {"type": "box", "min": [-1, 0, -1], "max": [1, 2, 2], "material": "grey"},
    {"type": "rectangle", "center": [-0.99, 1, 0.5], "edge_u": [0, 2, 0], "edge_v": [0, 0, 3], "material": "red"},
    {"type": "sphere", "center": [0.3, 0.4, -0.3], "radius": 0.4, "material": "grey"}
  ],
  "lights": [{"type": "rectangle", "center": [0, 1.98, -0.2], "edge_u": [0.5, 0, 0], "edge_v": [0, 0, 0.5], "power": 8}]
}
JSON
cat > orb.json <<'JSON'
{
  "camera": {"position": [0, 0.8, 3], "look_at": [0, 0.6, 0], "fov": 50, "resolution": [40, 30]},
  "media": {"haze": {"sigma_s": [0.3, 0.4, 0.5], "sigma_a": 0.05}},
  "default_medium": {"medium": "haze", "region": {"min": [-2, -0.5, -2], "max": [2, 3, 3.5]}},
  "materials": {"floor": {"type": "diffuse", "albedo": 0.5}, "mirror": {"type": "mirror"}},
  "shapes": [
    {"type": "rectangle", "center": [0, 0, 0], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
    {"type": "sphere", "center": [-0.5, 0.4, 0], "radius": 0.4, "material": "mirror"}
  ],
  "lights": [{"type": "sphere", "center": [0.6, 1.2, -0.3], "radius": 0.15, "power": 20}]
}
JSON
for s in room orb; do
    gmm-render $s.json --estimator path -s 16384 --resolution 10,8 --seed 9 -q -o $s-ref.exr
    prev_g=1e30; prev_b=1e30
    for n in 500 2000 8000 32000; do
        photon-shoot $s.json -n $n -q -o $s-$n.vph --surface-photons $s-$n-surf.vph
        gmm-init $s-$n.vph -k $((n / 32)) -q -o $s-$n.init
        gmm-fit $s-$n.vph --init $s-$n.init -q -o $s-$n.gmm
        gmm-tree $s-$n.gmm -q -o $s-$n.gtree
        R=(-s 256 --resolution 10,8 --light-samples 16 -q --surface-photons $s-$n-surf.vph)
        gmm-render $s.json $s-$n.gtree "${R[@]}" -o $s-$n-gmm.exr
        gmm-render $s.json $s-$n.vph "${R[@]}" -o $s-$n-bre.exr
        g=$("$EXR" relmse $s-$n-gmm.exr $s-ref.exr); b=$("$EXR" relmse $s-$n-bre.exr $s-ref.exr)
        echo "$s $n photons: relMSE gmm $g bre $b"
        awk -v a="$g" -v p="$prev_g" 'BEGIN{exit !(a < p)}' || fail "$s: GMM relMSE $g at $n photons did not fall (was $prev_g)"
        awk -v a="$b" -v p="$prev_b" 'BEGIN{exit !(a < p)}' || fail "$s: BRE relMSE $b at $n photons did not fall (was $prev_b)"
        prev_g=$g; prev_b=$b
    done
    # At the largest count both are close to the reference.
    awk -v a="$prev_g" -v b="$prev_b" 'BEGIN{exit !(a < 0.003 && b < 0.003)}' || fail "$s: relMSE $prev_g / $prev_b at 32k photons"
done
echo OK
