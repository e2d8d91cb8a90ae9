# Henyey-Greenstein media (formats/scene.md, Media): g = 0 is the isotropic code path bit for bit
# (photons, BRE and path-traced images), and a collimated beam through an HG slab (g = 0.7)
# seen from the front (against the beam), the side and the back renders the same light by the
# BRE (the phase function per photon against the eye), by photon beams and by the path tracer
# (phase sampling and next-event estimation), while the three views differ by the factors the
# phase sets.
source "$(dirname "$0")/common.bash"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
EXR=exr-tool
slab() {  # slab PHASE CAMERA_POSITION
    cat <<JSON
{
  "camera": {"position": $2, "look_at": [1, 0, 0], "fov": 40, "resolution": [24, 24]},
  "media": {"slab": {"sigma_s": 1, "sigma_a": 0.25 $1}},
  "shapes": [{"type": "box", "min": [0, -1, -1], "max": [2, 1, 1], "interior": "slab",
              "exterior": "vacuum", "material": {"type": "interface"}}],
  "lights": [{"type": "directional", "center": [-1, 0, 0], "direction": [1, 0, 0],
              "radius": 0.25, "power": 1}]
}
JSON
}
# g = 0 is the isotropic path: the same photons and the same images, bit for bit.
slab "" "[1, 0.5, 5]" > scene.json
photon-shoot scene.json -n 20000 --seed 2 -q > iso.vph
gmm-render scene.json iso.vph -q -o iso.exr
gmm-render scene.json --estimator path -s 2 -q -o iso-path.exr
slab ', "phase": {"type": "hg", "g": 0}' "[1, 0.5, 5]" > scene.json
photon-shoot scene.json -n 20000 --seed 2 -q > g0.vph
gmm-render scene.json g0.vph -q -o g0.exr
gmm-render scene.json --estimator path -s 2 -q -o g0-path.exr
cmp -s <(gmm-info iso.vph --dump csv) <(gmm-info g0.vph --dump csv) || fail "g = 0 shoots other photons"
[ "$("$EXR" relmse iso.exr g0.exr)" = 0 ] || fail "g = 0 changes the BRE image"
[ "$("$EXR" relmse iso-path.exr g0-path.exr)" = 0 ] || fail "g = 0 changes the path-traced image"

# Front (camera beyond the slab, facing the oncoming beam, just off it), side, back (beside
# the light, looking along the beam).
declare -A bre path
for view in "front [5, 0.6, 0]" "side [1, 0, 6]" "back [-3, 0.6, 0]"; do
    set -- $view
    name=$1; shift
    slab ', "phase": {"type": "hg", "g": 0.7}' "$*" > $name.json
    photon-shoot $name.json -n 400000 --seed 3 -q -o $name.vph
    gmm-render $name.json $name.vph -q -o $name-bre.exr
    gmm-render $name.json --estimator path -s 256 -q -o $name-path.exr
    read -r b _ < <("$EXR" sum $name-bre.exr)
    read -r p _ < <("$EXR" sum $name-path.exr)
    bre[$name]=$b
    path[$name]=$p
    echo "$name: bre $b path $p"
done
# BRE and path tracer agree per view within 8% (the BRE's kernel blur at the slab's edges and
# the path tracer's noise, a few % at 256 samples per pixel).
for v in front side back; do
    awk -v b="${bre[$v]}" -v p="${path[$v]}" 'BEGIN { exit !(b > 0.92 * p && b < 1.08 * p) }' \
        || fail "$v: BRE ${bre[$v]} and path tracer ${path[$v]} disagree"
done
# Photon beams render the phase function too (the angle from each beam to the way back to the
# eye): 20000 paths of beams against the BRE of 400000 paths per view within 10% (measured
# 1.005 front, 1.054 side, 0.970 back); isotropic beams would be 5x off front and back.
for v in front side back; do
    photon-shoot $v.json -n 20000 --seed 3 -q -o $v-b.vph --beams $v.vbm
    gmm-render $v.json $v.vbm -q -o $v-beams.exr
    read -r b _ < <("$EXR" sum $v-beams.exr)
    echo "$v: beams $b bre ${bre[$v]}"
    awk -v b="$b" -v r="${bre[$v]}" 'BEGIN { exit !(b > 0.9 * r && b < 1.1 * r) }' \
        || fail "$v: beams $b and BRE ${bre[$v]} disagree"
done
# Forward scattering: the front view is several times brighter than the back view in both;
# an estimator that ignored the phase (isotropic) would see the two alike.
for est in bre path; do
    declare -n m=$est
    awk -v f="${m[front]}" -v b="${m[back]}" 'BEGIN { exit !(f > 3 * b) }' \
        || fail "$est: front ${m[front]} is not brighter than back ${m[back]} by the HG factor"
done
# Gaussians with direction lobes (docs/method.md §2.3) render the phase function too: a tree fitted
# to each view's photons agrees with the BRE per view within 15% (measured 0.97 front, 0.89
# side, 0.88 back at k = 256, the lobes read as HG lobes; 0.95, 0.90, 0.88 read as vMFs), while the same Gaussians without their lobes (--no-lobes, isotropic) are off by 5x
# front and back.
declare -A gmm iso
for v in front side back; do
    gmm-init $v.vph -k 256 -q -o $v-init.gmm
    gmm-fit $v.vph --init $v-init.gmm -q -o $v.gmm
    gmm-tree $v.gmm -q -o $v.gtree
    gmm-render $v.json $v.gtree -q -o $v-gmm.exr
    gmm-render $v.json $v.gtree -q --no-lobes -o $v-iso.exr
    read -r gmm[$v] _ < <("$EXR" sum $v-gmm.exr)
    read -r iso[$v] _ < <("$EXR" sum $v-iso.exr)
    echo "$v: gmm ${gmm[$v]} without lobes ${iso[$v]} bre ${bre[$v]}"
    awk -v g="${gmm[$v]}" -v b="${bre[$v]}" 'BEGIN { exit !(g > 0.85 * b && g < 1.15 * b) }' \
        || fail "$v: GMM with lobes ${gmm[$v]} and BRE ${bre[$v]} disagree"
done
for v in front back; do
    awk -v g="${iso[$v]}" -v b="${bre[$v]}" 'BEGIN { exit !(g < 0.5 * b || g > 2 * b) }' \
        || fail "$v: Gaussians without lobes ${iso[$v]} are not measurably off the BRE ${bre[$v]}"
done
# g = 0: the lobes are skipped, the image is the isotropic one bit for bit.
gmm-init g0.vph -k 16 -q -o g0.gmm
gmm-render scene.json g0.gmm -q -o g0-gmm.exr
gmm-render scene.json g0.gmm -q --no-lobes -o g0-nolobes.exr
cmp -s <("$EXR" pixel g0-gmm.exr 12 12) <("$EXR" pixel g0-nolobes.exr 12 12) || fail "g = 0 reads the lobes"
[ "$("$EXR" relmse g0-gmm.exr g0-nolobes.exr)" = 0 ] || fail "g = 0 changes the GMM image"
# Photons say whether their scene has an HG medium; gmm-fit fits lobes only then (--lobes auto),
# and a fit without them is the same fit as one with lobes over position only, the lobes
# isotropic (by default the fit with lobes also weighs directions: --no-joint-directions).
expect_grep '^  phase=isotropic$' <(gmm-info iso.vph)
expect_grep '^  phase=hg$' <(gmm-info front.vph)
gmm-fit iso.vph -k 16 -q -o iso-auto.gmm
gmm-fit iso.vph -k 16 -q --lobes on --no-joint-directions -o iso-on.gmm
gmm-fit iso.vph -k 16 -q --lobes on -o iso-joint.gmm
expect_grep '^  joint_directions=off$' <(gmm-info iso-on.gmm)
expect_grep '^  joint_directions=on$' <(gmm-info iso-joint.gmm)
expect_grep '^  direction_split_photons=512$' <(gmm-info iso-joint.gmm)
gmm-info iso-on.gmm | grep -q direction_split_photons && fail "a position-only fit records direction splits"
# gmm-init's guess is the one gmm-fit -k cuts from its own tree, direction splits included (at
# 200 photons a Gaussian the cut's cells are below the 512 of a split), so both routes reach one
# bound (measured 2.31326875 both; 2.31422098 from a guess without the splits).
photon-shoot front.json -n 100000 --seed 3 -q -o f100.vph
gmm-init f100.vph -k 512 -q -o f100-init.gmm
expect_grep '^  direction_split_photons=512$' <(gmm-info f100-init.gmm)
gmm-fit f100.vph --init f100-init.gmm -q -o f100-route.gmm
gmm-fit f100.vph -k 512 -q -o f100-k.gmm
bound() { gmm-info "$1" | sed -n 's/^  bound_per_weight=//p'; }
awk -v a="$(bound f100-route.gmm)" -v b="$(bound f100-k.gmm)" 'BEGIN { d = a - b; exit !(d < 2e-5 && d > -2e-5) }' ||
    fail "gmm-init + --init bound $(bound f100-route.gmm) is not -k's $(bound f100-k.gmm)"
gmm-info iso-auto.gmm | grep -q joint_directions && fail "a fit without lobes records joint_directions"
expect_grep '^  lobes=off$' <(gmm-info iso-auto.gmm)
expect_grep '^  lobes=fitted$' <(gmm-info iso-on.gmm)
cmp -s <(gmm-info iso-auto.gmm --dump csv | cut -d, -f1-13) <(gmm-info iso-on.gmm --dump csv | cut -d, -f1-13) ||
    fail "fitting without lobes moved the Gaussians"
# lobe_direct, direct_kappa, lobe_kappa: all 0, the isotropic lobe.
[ "$(gmm-info iso-auto.gmm --dump csv | tail -n +2 | cut -d, -f14,15,20 | sort -u)" = 0,0,0 ] ||
    fail "lobes left in a fit without them: $(gmm-info iso-auto.gmm --dump csv | sed -n 2p)"
gmm-fit front.vph -k 16 -q -o front-auto.gmm
expect_grep '^  lobes=fitted$' <(gmm-info front-auto.gmm)
gmm-fit front.vph -k 16 -q --lobes off -o front-off.gmm
gmm-render front.json front-off.gmm -q -o front-off.exr 2>err.txt
expect_grep "fitted with --lobes off" err.txt
expect_exit 2 gmm-fit front.vph -k 16 --lobes maybe -o never.gmm
[ ! -e never.gmm ] || fail "partial output"
# A version 1.0 GMM (no lobes) in an HG medium renders as isotropic and says so.
sed -n '/^```$/,/^```$/p' "$ROOT/formats/gmm.md" | grep -E '^[0-9a-f]{8}:' | tail -n 8 | xxd -r > v10.gmm
gmm-info v10.gmm | grep -q "version: 1.0" || fail "no 1.0 GMM"
gmm-render front.json v10.gmm --force -o v10.exr 2>err.txt
expect_grep "no direction lobes" err.txt
echo OK
