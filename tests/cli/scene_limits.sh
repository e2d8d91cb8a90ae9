# Issue 13, items 2, 5, 10 and 14: values beyond the numeric limits of scenes (formats/scene.md)
# are refused up front with their JSON pointer, exit 1, no output and no temporary file, where
# they aborted inside Embree (exit 134), wrote NaN pixels, ran 20 s for a misleading message
# or changed the physics silently; oversized scene and mesh files are refused by name.
source "$(dirname "$0")/common.bash"

check_bad() {  # check_bad PATTERN scene-text
    local pattern=$1
    printf '%s\n' "$2" > bad.json
    expect_exit 1 timeout 20 photon-shoot bad.json -n 1000 -q -o out.vph
    expect_grep "$pattern" err.txt
    [ ! -e out.vph ] || fail "output written for a bad scene"
    if ls -a | grep -q '\.tmp\.'; then fail "temporary file left behind"; fi
}
fog='"media": {"f": {"sigma_s": 1, "sigma_a": 0.1}}, "default_medium": "f"'
point='{"type": "point", "position": [0, 0, 0], "power": 1}'
check_bad '^photon-shoot: bad.json: /lights/0: the light reaches x = 2e\+18, beyond the limit of scene coordinates \(\|x\| <= 1e\+09\)$' \
    "{$fog, \"lights\": [{\"type\": \"point\", \"position\": [2e18, 0, 0], \"power\": 1}]}"
check_bad '^photon-shoot: bad.json: /lights/0: the light reaches x = -1e\+300, beyond' \
    "{$fog, \"lights\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1e300, \"power\": 1}]}"
check_bad '^photon-shoot: bad.json: /lights/0: the light reaches [xz] = -1e\+20, beyond' \
    "{$fog, \"lights\": [{\"type\": \"directional\", \"center\": [0, 0, 0], \"direction\": [0, -1, 0], \"radius\": 1e20, \"power\": 1}]}"
check_bad '^photon-shoot: bad.json: /camera/position: x = 1e\+30 is beyond the limit of scene coordinates' \
    "{$fog, \"camera\": {\"position\": [1e30, 0, 0], \"look_at\": [0, 0, 0], \"fov\": 40, \"resolution\": [8, 8]}, \"lights\": [$point]}"
check_bad '^photon-shoot: bad.json: /lights/0: the light reaches x = -1e\+308, beyond' \
    "{$fog, \"lights\": [{\"type\": \"point\", \"power\": 1, \"position\": {\"keyframes\": [{\"frame\": 0, \"value\": [-1e308, 0, 0]}, {\"frame\": 10, \"value\": [1e308, 0, 0]}]}}]}"
# Item 10: the region was silently too wide for Embree (858 W became 400 W).
check_bad '^photon-shoot: bad.json: /default_medium/region: the region reaches x = -1e\+20, beyond' \
    "{\"media\": {\"f\": {\"sigma_s\": 1, \"sigma_a\": 0}}, \"default_medium\": {\"medium\": \"f\", \"region\": {\"min\": [-1e20, -1, -1], \"max\": [1e20, 1, 1]}}, \"lights\": [$point]}"
# Item 5: powers, coefficients and cone angles that overflowed.
check_bad '^photon-shoot: bad.json: /lights/0/power: every channel must lie in \[0, 1e\+20\] \(got 1e\+308\)$' \
    "{$fog, \"lights\": [{\"type\": \"point\", \"position\": [0, 0, 0], \"power\": 1e308}]}"
check_bad '^photon-shoot: bad.json: /lights/0/cone_angle: must be >= 0.01 \(got 1e-300\)$' \
    "{$fog, \"lights\": [{\"type\": \"spot\", \"position\": [0, 0, 0], \"direction\": [0, -1, 0], \"cone_angle\": 1e-300, \"power\": 1}]}"
check_bad '^photon-shoot: bad.json: /media/f/sigma_s: every channel must lie in \[0, 1e\+09\] \(got 1e\+308\)$' \
    "{\"media\": {\"f\": {\"sigma_s\": 1e308, \"sigma_a\": 1e308}}, \"default_medium\": \"f\", \"lights\": [$point]}"
# Item 14: an OBJ index beyond int is reported as written, not as vertex -294967292.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4000000000\n' > big.obj
check_bad '^photon-shoot: bad.json: /shapes/0/file: big.obj: line 4: face index 4000000000 is out of range' \
    "{$fog, \"shapes\": [{\"type\": \"mesh\", \"file\": \"big.obj\", \"material\": {\"type\": \"absorber\"}}], \"lights\": [$point]}"

# The same limits in the other tools that read scenes.
printf '%s\n' "{$fog, \"camera\": {\"position\": [0, 0, 5], \"look_at\": [0, 0, 0], \"fov\": 40, \"resolution\": [8, 8]}, \"lights\": [{\"type\": \"point\", \"position\": [0, 0, 0], \"power\": 1e308}]}" > power.json
"$BUILD_ABS/progs/make-splat-gmm" a.gmm -k 20 --seed 1 --tree a.gtree
expect_exit 1 gmm-render power.json a.gtree -o r.exr -q
expect_grep '^gmm-render: power.json: /lights/0/power: every channel must lie in \[0, 1e\+20\]' err.txt
[ ! -e r.exr ] || fail "gmm-render wrote an image for a refused scene"
# gmm-splat's own camera options: at x = 1e30 it said position and look_at coincide.
expect_exit 2 gmm-splat a.gmm --camera-pos 1e30,0,0 -o s.exr -q
expect_grep "^gmm-splat: --camera-pos: '1e30,0,0': every coordinate must lie within \+-1e\+09" err.txt
[ ! -e s.exr ] || fail "gmm-splat wrote an image for a refused camera"

# A scene that never ends (a link to /dev/zero) is refused at its size limit, by name.
ln -s /dev/zero zero.json
expect_exit 1 timeout 20 photon-shoot zero.json -n 10 -q -o out.vph
expect_grep '^photon-shoot: zero.json: larger than 64 MiB, the limit for a scene file$' err.txt
[ ! -e out.vph ] || fail "output written for an endless scene file"
echo ok
