# gmm-splat headless (EGL): outputs, frame sequences, tree depth cuts, errors.
source "$(dirname "$0")/common.bash"
export ASAN_OPTIONS=detect_leaks=0  # Mesa's driver leaks at eglTerminate (docs/building.md §5.10)
GEN="$BUILD_ABS/progs/make-splat-gmm"
CMP="$BUILD_ABS/progs/image-compare"

"$GEN" a.gmm -k 300 --seed 1 --tree a.gtree
"$GEN" b.gmm -k 300 --seed 2 --shift 0.2,0,0
CAM="--camera-pos 0.5,0.8,6 --look-at 0,0,0 --fov 35 --size 96x64"

# One image, both formats; the EXR carries its provenance.
gmm-splat a.gmm $CAM -o a.exr -q
gmm-splat a.gmm $CAM -o a.png -q
[ -s a.png ] || fail "no PNG written"
[ "$(head -c 4 a.png | tail -c 3)" = PNG ] || fail "a.png is not a PNG"
# The PNG has the tone curve of every other preview (hue kept where a channel saturates):
# exr-tool's preview of the EXR is the same picture.
exr-tool montage m.png a.exr
[ "$(exr-tool relmse a.png m.png)" = 0 ] || fail "gmm-splat's PNG differs from exr-tool's preview: $(exr-tool relmse a.png m.png)"
# The header read as EXR attributes (not the file's bytes grepped for words): the estimator,
# the input, the Gaussian count and the camera as given.
[ "$(exr-tool meta a.exr estimator)" = splat ] || fail "EXR estimator attribute: '$(exr-tool meta a.exr estimator 2>&1)'"
[ "$(exr-tool meta a.exr input)" = a.gmm ] || fail "EXR input attribute: '$(exr-tool meta a.exr input 2>&1)'"
[ "$(exr-tool meta a.exr gaussians)" = 300 ] || fail "EXR gaussians attribute: '$(exr-tool meta a.exr gaussians 2>&1)'"
exr-tool meta a.exr camera | grep -q '0.5' || fail "EXR camera attribute: '$(exr-tool meta a.exr camera 2>&1)'"
exr-tool meta a.exr software | grep -q '^gmm-splat ' || fail "EXR software attribute: '$(exr-tool meta a.exr software 2>&1)'"

# Deterministic pixels for the same input and options, whatever the thread count.
gmm-splat a.gmm $CAM -o a2.exr -q --threads 1
"$CMP" a2.exr a.exr --max-rel 0

# GPU and CPU footprint projection render the same image (float rounding apart).
gmm-splat a.gmm $CAM -o gpu.exr -q --projection gpu
gmm-splat a.gmm $CAM -o cpu.exr -q --projection cpu
"$CMP" gpu.exr cpu.exr --max-rel 2e-5 --rel-l1 2e-5

# A tree's leaves (the default, or any level past the deepest) are the GMM itself; a
# coarser cut is a different image.
gmm-splat a.gtree $CAM -o leaves.exr -q
"$CMP" leaves.exr a.exr --max-rel 0
gmm-splat a.gtree $CAM --level 99 -o deep.exr -q
"$CMP" deep.exr a.exr --max-rel 0
gmm-splat a.gtree $CAM --level 2 -o level2.exr -q
expect_exit 1 "$CMP" level2.exr a.exr --max-rel 0.01

# Frame sequences: a list numbered from 0, and an input pattern keeping its numbers.
gmm-splat a.gmm b.gmm $CAM -o 'seq%02d.exr' -q
[ -s seq00.exr ] && [ -s seq01.exr ] || fail "list sequence outputs missing"
"$CMP" seq00.exr a.exr --max-rel 0
cp a.gmm f7.gmm; cp b.gmm f8.gmm
gmm-splat 'f%d.gmm' --frames 7:8 $CAM -o 'out%03d.exr' -q
"$CMP" out008.exr seq01.exr --max-rel 0
# Without --frames, the consecutive run from the first of 0..4 that exists.
cp a.gmm g3.gmm; cp b.gmm g4.gmm
gmm-splat 'g%d.gmm' $CAM -o 'h%d.png' -q
[ -s h3.png ] && [ -s h4.png ] && [ ! -e h5.png ] || fail "pattern run detection"

# The framing camera by default; --bench prints one timing line per input.
gmm-splat a.gmm --size 64x64 --bench 2 -q > bench.txt
expect_grep "^gaussians=300 width=64 height=64 ms=[0-9.]+ fps=[0-9.]+ fragments=[0-9]+ cpu_ms=[0-9.]+ projection=(cpu|gpu) tail=[0-9.e-]+( ewa=[0-9]+ exact=[0-9]+)?$" bench.txt

# Errors: clear message, non-zero exit, no partial output.
expect_exit 1 gmm-splat a.gmm b.gmm $CAM -o one.exr
expect_grep "need an output pattern" err.txt
[ ! -e one.exr ] || fail "partial output left behind"
expect_exit 1 gmm-splat a.gmm $CAM
expect_grep "nothing to do" err.txt
expect_exit 1 gmm-splat missing.gmm $CAM -o x.exr
expect_grep "missing.gmm" err.txt
printf 'not a gmm' > junk.gmm
expect_exit 1 gmm-splat junk.gmm $CAM -o x.exr
expect_grep "junk.gmm: not a vpgmm file \(bad magic\)" err.txt
# A vpgmm file of the wrong kind: the one wording of io/any_file (as the readers say it).
photon-shoot "$(cd "$(dirname "$0")/../.." && pwd)/examples/sphere-caustic/scene.json" -n 2000 -q -o p.photons
expect_exit 1 gmm-splat p.photons $CAM -o x.exr
expect_grep "p.photons: is a photons file, expected gmm or gmm-tree" err.txt
# The tool runner records the command line once; the EXR carries it.
expect_grep "gmm-splat a.gmm" <(exr-tool meta a.exr command)
expect_exit 1 gmm-splat a.gmm $CAM -o x.tiff
expect_grep "unknown image type|\.exr or \.png" err.txt
expect_exit 1 gmm-splat a.gmm --size 0x10 -o x.exr
expect_grep "size" err.txt
expect_exit 1 gmm-splat a.gmm $CAM --sigma-t -1 -o x.exr
expect_grep "sigma-t" err.txt
expect_exit 2 gmm-splat a.gmm --bogus
[ ! -e x.exr ] || fail "output written despite errors"
expect_exit 0 gmm-splat --help
expect_grep "exact-within" out.txt
echo OK
