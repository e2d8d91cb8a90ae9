# gmm-render --estimator path: the reference path tracer needs no input, is deterministic for a
# seed whatever the threads, its crops add up, the time map is written, a seen rectangle light
# shows P / (pi A) times the transmittance, and it refuses photon inputs.
source "$(dirname "$0")/common.bash"
EXR=exr-tool
cat > scene.json <<'JSON'
{
  "camera": {"position": [0, 1, 4], "look_at": [0, 1, 0], "fov": 50, "resolution": [32, 24]},
  "media": {"fog": {"sigma_s": 0.2, "sigma_a": 0.02}},
  "default_medium": "fog",
  "materials": {"grey": {"type": "diffuse", "albedo": 0.6}, "glass": {"type": "dielectric", "ior": 1.5}},
  "shapes": [
    {"type": "box", "min": [-2, 0, -2], "max": [2, 3, 5], "material": "grey"},
    {"type": "sphere", "center": [0.5, 0.5, 0], "radius": 0.5, "material": "glass"}
  ],
  "lights": [{"type": "rectangle", "center": [0, 1, -1.9], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "power": 10}]
}
JSON
gmm-render scene.json --estimator path -s 4 --seed 3 -o a.exr --time-map t.exr 2>/dev/null
gmm-render scene.json --estimator path -s 4 --seed 3 -t 1 -o b.exr 2>/dev/null
[ "$("$EXR" relmse a.exr b.exr)" = 0 ] || fail "the path tracer depends on the thread count"
[ -s t.exr ] || fail "no time map"
[ "$("$EXR" meta a.exr estimator)" = "path tracer" ] || fail "estimator metadata"
gmm-render scene.json --estimator path -s 4 --seed 3 --crop 0,0,32,10 -o c1.exr 2>/dev/null
gmm-render scene.json --estimator path -s 4 --seed 3 --crop 0,10,32,24 -o c2.exr 2>/dev/null
"$EXR" add sum.exr c1.exr c2.exr
[ "$("$EXR" relmse sum.exr a.exr)" = 0 ] || fail "crops do not add up"
gmm-render scene.json --estimator path -s 4 --seed 4 -o d.exr 2>/dev/null
[ "$("$EXR" relmse a.exr d.exr)" != 0 ] || fail "another seed gives the same image"
# In a purely absorbing medium (sigma_a 0.1) the four pixels around the centre, fully on the
# light 5.9 away, show exactly its radiance 10 / pi times exp(-0.1 * 5.9) in expectation; the
# path reaches the light with probability exp(-0.59) = 0.55, so 4096 samples leave 1.4% noise.
sed 's/"sigma_s": 0.2, "sigma_a": 0.02/"sigma_s": 0, "sigma_a": 0.1/' scene.json > absorbing.json
gmm-render absorbing.json --estimator path -s 1024 --crop 15,11,17,13 -o light.exr 2>/dev/null
read -r r _ < <("$EXR" sum light.exr)
awk -v r="$r" 'BEGIN { l = 10 / 3.14159265 * exp(-0.59); m = r / 4; exit !(m > 0.94 * l && m < 1.06 * l) }' \
    || fail "seen light $r / 4, expected $(awk 'BEGIN{print 10 / 3.14159265 * exp(-0.59)}')"
photon-shoot scene.json -n 1000 -q -o p.vph
expect_exit 2 gmm-render scene.json p.vph --estimator path -o x.exr
expect_exit 2 gmm-render scene.json -o x.exr
echo OK
