# Issue 15: image formats by extension (EXR, PNG, TIFF, JPEG, HDR), '-' for images, EXR
# conventions (vpgmm: typed attributes, software, crops as data windows, merged tiles), a tone
# curve that keeps hue, and inputs refused when they come from another scene or frame.
source "$(dirname "$0")/common.bash"
cat > scene.json <<'JSON'
{
  "camera": {"position": [0, 1, 5], "look_at": [0, 1, 0], "fov": 45, "resolution": [40, 30]},
  "media": {"fog": {"sigma_s": 0.4, "sigma_a": [0.3, 0.2, 0.05]}},
  "default_medium": {"medium": "fog", "region": {"min": [-1.5, 0, -1.5], "max": [1.5, 2, 1.5]}},
  "materials": {"floor": {"type": "diffuse", "albedo": 0.5}},
  "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [3, 0, 0], "edge_v": [0, 0, -3], "material": "floor"}],
  "lights": [{"type": "rectangle", "center": [0, 2, 0], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2], "power": 20}]
}
JSON
sed 's/"power": 20/"power": 30/' scene.json > other.json
photon-shoot -q scene.json -n 40000 -o p.photons
photon-shoot -q scene.json -n 40000 --frame 1 -o p1.photons
photon-shoot -q other.json -n 40000 -o o.photons
gmm-init -q p.photons -k 16 -o init.gmm
gmm-init -q o.photons -k 16 -o oinit.gmm
gmm-fit -q p.photons --init init.gmm -o fit.gmm
gmm-tree -q fit.gmm -o fit.gtree

# 1. The extension chooses the format, for renders, previews and montages.
gmm-render -q scene.json fit.gtree -o r.exr --png r.jpg
for f in r.png r.tif r.jpg r.hdr; do gmm-render -q scene.json fit.gtree -o "$f"; done
magic() { head -c 4 "$1" | od -An -tx1 | tr -d ' \n'; }
[ "$(magic r.exr)" = 762f3101 ] || fail "r.exr is not an EXR"
[ "$(magic r.png)" = 89504e47 ] || fail "r.png is not a PNG"
[ "$(magic r.tif)" = 49492a00 ] || [ "$(magic r.tif)" = 4d4d002a ] || fail "r.tif is not a TIFF"
[ "$(magic r.jpg)" = ffd8ffe0 ] || [ "$(magic r.jpg | cut -c1-6)" = ffd8ff ] || fail "r.jpg is not a JPEG"
head -c 10 r.hdr | grep -q '^#?RADIANCE' || fail "r.hdr is not Radiance HDR"
exr-tool montage m.jpg r.exr r.exr
[ "$(magic m.jpg | cut -c1-6)" = ffd8ff ] || fail "montage m.jpg is not a JPEG"
expect_exit 2 gmm-render -q scene.json fit.gtree -o x.exr --png x.tif
expect_exit 1 gmm-render -q scene.json fit.gtree -o x.nosuchformat
[ ! -e x.nosuchformat ] || fail "an unknown format left a file"
# Float formats keep the linear values; exr-tool reads every format.
[ "$(exr-tool relmse r.tif r.exr)" = 0 ] || fail "TIFF differs from the EXR: $(exr-tool relmse r.tif r.exr)"
awk -v e="$(exr-tool relmse r.hdr r.exr)" 'BEGIN { exit !(e < 1e-3) }' || fail "HDR is not the EXR's values"
exr-tool sum r.png >/dev/null
exr-tool sum r.jpg >/dev/null
photon-image -q r.tif -n 1000 -o img.photons

# 2. '-' for images: stdin in every exr-tool subcommand, stdout for outputs.
[ "$(exr-tool sum - < r.exr)" = "$(exr-tool sum r.exr)" ] || fail "exr-tool sum - differs"
[ "$(exr-tool sum - < r.tif)" = "$(exr-tool sum r.tif)" ] || fail "exr-tool sum - of a TIFF differs"
[ "$(exr-tool meta - seed < r.exr)" = 1 ] || fail "exr-tool meta - failed"
[ "$(exr-tool pixel - 3 4 < r.exr)" = "$(exr-tool pixel r.exr 3 4)" ] || fail "exr-tool pixel - differs"
[ "$(exr-tool relmse - r.exr < r.exr)" = 0 ] || fail "exr-tool relmse - differs"
exr-tool add - r.exr r.exr > sum2.exr
[ "$(magic sum2.exr)" = 762f3101 ] || fail "exr-tool add - wrote no EXR"
photon-image -q - -n 1000 -o img2.photons < r.png

# 3. Conventions: vpgmm: attributes, typed; software; crops as data windows; merged tiles.
oiiotool --info -v r.exr > info.txt
expect_grep '^ *vpgmm:seed: 1$' info.txt
expect_grep '^ *vpgmm:spp: 1$' info.txt
expect_grep '^ *vpgmm:estimator: "gmm-tree-lod"' info.txt
expect_grep '^ *software: "gmm-render' info.txt
if grep -qE '^ *(seed|command|threads):' info.txt; then fail "unprefixed attributes"; fi
[ "$(exr-tool meta r.exr vpgmm:seed)" = "$(exr-tool meta r.exr seed)" ] || fail "meta with and without vpgmm:"
exr-tool meta r.exr software | grep -q '^gmm-render' || fail "no software attribute"
gmm-render -q scene.json fit.gtree --crop 0,0,40,12 -o t0.exr
gmm-render -q scene.json fit.gtree --crop 0,12,40,30 -o t1.exr
oiiotool --info -v t1.exr > t1.txt
expect_grep '40 x +18' t1.txt
expect_grep 'pixel data origin: x=0, y=12' t1.txt
expect_grep 'full/display size: 40 x 30' t1.txt
exr-tool add whole.exr t0.exr t1.exr
[ "$(exr-tool relmse whole.exr r.exr)" = 0 ] || fail "merged tiles differ from one render"
oiiotool --info -v whole.exr > whole.txt
expect_grep '40 x +30' whole.txt
if grep -q 'vpgmm:crop' whole.txt; then fail "the merged image keeps a tile's crop"; fi
if grep -q 'vpgmm:command' whole.txt; then fail "the merged image keeps a tile's command"; fi
expect_grep '^ *vpgmm:seed: 1$' whole.txt
expect_grep 'exr-tool.*add whole.exr' whole.txt
# A tile compares in its place in the whole frame.
[ "$(exr-tool pixel t1.exr 5 20)" = "$(exr-tool pixel r.exr 5 20)" ] || fail "a tile's pixel is not in its place"
oiiotool t0.exr t1.exr --add -o o.exr
[ "$(exr-tool relmse o.exr r.exr)" = 0 ] || fail "oiiotool cannot place the tiles"

# 4. Tone mapping keeps the hue: a blue two stops over white and an orange keep their hue in
# the preview (a per-channel clamp turns (0.2, 0.4, 4) into (0.2, 0.4, 1): 12 degrees off).
oiiotool --pattern constant:color=0.2,0.4,4.0 4x4 3 --pattern constant:color=1.5,0.5,0.1 4x4 3 \
    --mosaic 2x1 -d float -o hue.exr
exr-tool montage hue.png hue.exr --exposure 2
hue() { awk '{ r=$1; g=$2; b=$3; mx=r; if (g>mx) mx=g; if (b>mx) mx=b; mn=r; if (g<mn) mn=g; if (b<mn) mn=b;
    d=mx-mn; if (mx==r) h=60*(g-b)/d; else if (mx==g) h=60*(2+(b-r)/d); else h=60*(4+(r-g)/d);
    if (h<0) h+=360; print h }'; }
for xy in "0 0 0.2 0.4 4.0" "6 1 1.5 0.5 0.1"; do
    set -- $xy
    want=$(echo "$3 $4 $5" | hue); got=$(exr-tool pixel hue.png "$1" "$2" | hue)
    awk -v a="$want" -v b="$got" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 2) }' ||
        fail "tone mapping shifts the hue of ($3, $4, $5) from $want to $got degrees"
    exr-tool pixel hue.png "$1" "$2" | awk '{ exit !($1 < 1.0001 && $2 < 1.0001 && $3 < 1.0001) }' || fail "display values above 1"
done
# Brightness beyond what the hue can hold goes to white: the orange keeps its luminance 0.683.
exr-tool pixel hue.png 6 1 | awk '{ l = 0.2126*$1 + 0.7152*$2 + 0.0722*$3; exit !(l > 0.64 && l < 0.72) }' ||
    fail "the orange lost its luminance: $(exr-tool pixel hue.png 6 1)"
# --exposure is still in stops: +1 doubles the linear values below the knee.
gmm-render -q scene.json fit.gtree -o e.exr --png e0.png --exposure -3
gmm-render -q scene.json fit.gtree -o e.exr --png e1.png --exposure -2
s0=$(exr-tool sum e0.png | awk '{print $1+$2+$3}'); s1=$(exr-tool sum e1.png | awk '{print $1+$2+$3}')
awk -v a="$s0" -v b="$s1" 'BEGIN { r = b / a; exit !(r > 1.9 && r < 2.1) }' || fail "one stop is not a factor 2 ($s0, $s1)"

# 5. Inputs made for another scene or frame are refused, naming both files and the key.
expect_exit 1 gmm-fit -q p.photons --init oinit.gmm -o bad.gmm
expect_grep 'p.photons and oinit.gmm: scene_crc32 differs' err.txt
[ ! -e bad.gmm ] || fail "a refused fit left its output"
expect_exit 0 gmm-fit -q p.photons --init oinit.gmm --force -o forced.gmm
expect_grep 'scene_crc32 differs' err.txt
# The animation chain: frame 1's photons from frame 0's fit.
expect_exit 0 gmm-fit -q p1.photons --init fit.gmm -o fit1.gmm
expect_exit 1 gmm-render -q other.json fit.gtree -o bad.exr
expect_grep 'other.json and fit.gtree: scene_crc32 differs' err.txt
expect_exit 1 gmm-render -q scene.json fit.gtree --frame 1 -o bad.exr
expect_grep 'scene.json and fit.gtree: frame differs' err.txt
expect_exit 1 gmm-render -q scene.json o.photons -o bad.exr
expect_exit 1 gmm-render -q scene.json fit.gtree --surface-photons p1.photons -o bad.exr
expect_grep 'p1.photons: frame differs' err.txt
expect_exit 0 gmm-render -q scene.json fit1.gmm --frame 1 -o ok1.exr
expect_exit 0 gmm-render -q other.json fit.gtree --force -o forced.exr
# The same scene under another path is the same scene.
mkdir sub && cp scene.json sub/ && expect_exit 0 gmm-render -q sub/scene.json fit.gtree -o ok.exr

# 9. Small consistency items: one size syntax for both renderers; no default shown for a
# required count; gmm-tree refuses a terminal before it builds the tree.
gmm-render -q scene.json fit.gtree --resolution 20x15 -o small.exr
oiiotool --info small.exr | grep -q ' 20 x  *15' || fail "--resolution WxH"
gmm-render -q scene.json fit.gtree --resolution 20,15 -o small2.exr
[ "$(exr-tool relmse small.exr small2.exr)" = 0 ] || fail "--resolution W,H and WxH differ"
if gmm-init --help | grep -q -- '-k,--components.*=0'; then fail "gmm-init --help shows a default for -k"; fi
script -qec "gmm-tree fit.gmm" tty.txt > /dev/null 2>&1 || true
grep -q 'refusing to write binary data to a terminal before building' tty.txt || { cat tty.txt; fail "gmm-tree does not refuse a terminal up front"; }
echo ok
