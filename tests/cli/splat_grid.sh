# gmm-splat in grid media (docs/method.md §13.10): each splat takes the grid's transmittance
# along the ray to its mean and the density there, linear across the Gaussian.
#  * A constant grid is the homogeneous medium: the same image up to the round-off of the
#    grid's optical depth, on every path (EWA, cut by the region's faces, exact).
#  * examples/smoke (a plume, 24³ voxels here) against gmm-render of the same GMM tree, which
#    integrates each Gaussian over the grid's pieces along every pixel's ray: within 4% of the
#    peak and 7% in L1 (measured 2.4% and 4.4% exact, 2.5% and 5.0% with the default EWA mix;
#    the splats run ~2% dark: a splat's pixels all take its mean ray's transmittance, and the
#    mean of exp(-tau) over the footprint exceeds exp(-tau) at its centre). Without the grid
#    (vacuum: 46% in L1) or at its max density (what gmm-splat drew before: 96%) they are far
#    off.
source "$(dirname "$0")/common.bash"
export ASAN_OPTIONS=detect_leaks=0  # Mesa's driver leaks at eglTerminate (docs/building.md §5.10)
SMOKE="$BUILD_ABS/progs/make-smoke"
CMP="$BUILD_ABS/progs/image-compare"
GEN="$BUILD_ABS/progs/make-splat-gmm"
EXAMPLES="$(cd "$(dirname "$0")/../../examples" && pwd)"

# Constant density 0.75 on lattice points out to +-0.875; the region stays inside them, where
# the trilinear density is exactly constant.
"$SMOKE" c.vdb --kind constant --value 0.75 --res 8 -q
"$GEN" a.gmm -k 200 --seed 3
medium_scene() {  # medium_scene MEDIUM-JSON
    cat <<JSON
{
  "camera": {"position": [0.3, 0.2, 1.6], "look_at": [0, 0, 0], "fov": 60, "resolution": [64, 48]},
  "media": {"m": $1},
  "default_medium": {"medium": "m", "region": {"min": [-0.8, -0.8, -0.8], "max": [0.8, 0.8, 0.5]}},
  "lights": [{"name": "unused", "type": "point", "position": [0, 50, 0], "power": 1e-9}]
}
JSON
}
medium_scene '{"type": "grid", "file": "c.vdb", "sigma_s": [0.4, 0.8, 1.2], "sigma_a": 0.4}' > grid.json
medium_scene '{"sigma_s": [0.3, 0.6, 0.9], "sigma_a": 0.3}' > homo.json
for p in cpu gpu; do
    gmm-splat a.gmm --scene grid.json --projection $p -q -o grid_$p.exr
    gmm-splat a.gmm --scene homo.json --projection $p -q -o homo_$p.exr
    "$CMP" grid_$p.exr homo_$p.exr --max-rel 1e-5 --rel-l1 1e-5
done
# The same medium at density 1 is not.
medium_scene '{"sigma_s": [0.4, 0.8, 1.2], "sigma_a": 0.4}' > dense.json
gmm-splat a.gmm --scene dense.json -q -o dense.exr
expect_exit 1 "$CMP" grid_cpu.exr dense.exr --rel-l1 0.02

# The smoke example, small.
"$SMOKE" smoke.vdb --res 24 -q
sed 's/"resolution": \[480, 360\]/"resolution": [64, 48]/' "$EXAMPLES/smoke/scene.json" > scene.json
grep -q '"resolution": \[64, 48\]' scene.json || fail "no smoke scene"
# The splats draw the medium, not the scene's surfaces: gmm-render without them (its floor
# and glass ball would show).
sed '/"shapes": \[/,/^  \],/d' scene.json > view.json
! grep -q shapes view.json || fail "shapes left in view.json"
photon-shoot scene.json -n 30000 --seed 3 -q -o p.vph
gmm-init p.vph -k 128 -q -o init.gmm
gmm-fit p.vph --init init.gmm -q -o fit.gmm
gmm-tree fit.gmm -q -o fit.gtree
gmm-render view.json fit.gtree --lod off -q -f -o ref.exr
gmm-splat fit.gtree --scene view.json -q -f -o exact.exr --exact-within inf --cutoff 5
"$CMP" exact.exr ref.exr --max-rel 0.04 --rel-l1 0.07 --sum 0.04
gmm-splat fit.gtree --scene view.json -f -o mix.exr 2> err.txt
"$CMP" mix.exr ref.exr --max-rel 0.04 --rel-l1 0.07 --sum 0.04
expect_grep 'the grid medium "smoke" attenuates each splat by the grid.s transmittance' err.txt
! grep -q 'max density' err.txt || fail "the max-density caveat is still given"
gmm-splat fit.gtree --scene view.json -q -f -o vacuum.exr --sigma-t 0
expect_exit 1 "$CMP" vacuum.exr ref.exr --rel-l1 0.07
echo OK
