# Photon beams: photon-shoot --beams writes a valid beams file (gmm-info summary, --validate
# with its fault codes, --dump); gmm-render picks the beam x beam estimator by the file's
# kind; its relMSE against a BRE render of many photons falls as the beams grow (the two
# estimators converge to the same image on a smooth scene); crops add up.
source "$(dirname "$0")/common.bash"
ROOT_ABS=$(cd "$(dirname "$0")/../.." && pwd)
EXR=exr-tool
cat > fog.json <<'JSON'
{
  "camera": {"position": [0, 0.5, 5], "look_at": [0, 0.3, 0], "fov": 45, "resolution": [16, 12]},
  "media": {"fog": {"sigma_s": 0.3, "sigma_a": [0.05, 0.1, 0.2]}},
  "default_medium": {"medium": "fog", "region": {"min": [-2, -1, -2], "max": [2, 2, 2]}},
  "materials": {"grey": {"type": "diffuse", "albedo": 0.5}},
  "shapes": [{"type": "rectangle", "center": [0, -1, 0], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": "grey"}],
  "lights": [{"type": "point", "position": [0.3, 1.2, 0.2], "power": 30}]
}
JSON
photon-shoot fog.json --paths 2000 -q -o p.vph --beams b.vbm
gmm-info b.vbm > info.txt
expect_grep '^kind: beams' info.txt
expect_grep '^emitted paths: 2000' info.txt
expect_grep '^record bytes: 72' info.txt
expect_exit 0 gmm-info --validate b.vbm
expect_grep 'ok \(beams\)' out.txt
gmm-info --dump csv -n 3 b.vbm > dump.csv
[ "$(wc -l < dump.csv)" = 4 ] || fail "dump of 3 beams"
expect_grep '^batch,x,y,z,dir_x' dump.csv
gmm-info --dump json -n 1 b.vbm | "$PYTHON" -c 'import json,sys; d=json.load(sys.stdin); assert d["kind"]=="beams" and len(d["batches"][0]["beams"])==1'
# The Python package reads it (written from the spec alone) and agrees with gmm-info.
n=$(sed -n 's/^beams: \([0-9]*\).*/\1/p' info.txt)
PYTHONPATH="$ROOT_ABS/python" "$PYTHON" -c "
import vpgmm, sys
b = vpgmm.read('b.vbm')
assert b.kind == 'beams' and b.paths == 2000 and len(b.beams) == $n, (b.paths, len(b.beams))
assert abs(float(b.beams['length'][0]) - float(open('dump.csv').read().split('\n')[1].split(',')[7])) < 1e-6
"
# Concatenated runs are one file; damage is classified.
cat b.vbm b.vbm > bb.vbm
gmm-info bb.vbm > info2.txt
expect_grep '^emitted paths: 4000' info2.txt
size=$(stat -c %s b.vbm)
head -c $((size - 3)) b.vbm > cut.vbm
expect_exit 6 gmm-info --validate cut.vbm
cp b.vbm flip.vbm
printf '\x55' | dd of=flip.vbm bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
expect_exit 7 gmm-info --validate flip.vbm

# The estimator follows the kind; beams converge to the BRE of many photons.
photon-shoot fog.json --paths 200000 -q -o ref.vph
gmm-render fog.json ref.vph -q -s 4 -o ref.exr
# (At 8000 paths the relMSE is about that at 1000, noise and the per-beam radii's blur trading
# places at 16 x 12 pixels; from 1000 to 64000 paths it falls about tenfold.)
prev=1e30
for n in 1000 64000; do
    photon-shoot fog.json --paths $n -q -o p$n.vph --beams b$n.vbm
    gmm-render fog.json b$n.vbm -q -s 4 -o b$n.exr
    [ "$("$EXR" meta b$n.exr estimator)" = beams ] || fail "a beams file did not render with beams"
    e=$("$EXR" relmse b$n.exr ref.exr)
    echo "$n paths: relMSE beams vs BRE(200k paths) $e"
    awk -v a="$e" -v p="$prev" 'BEGIN{exit !(a < p / 3)}' || fail "beams relMSE $e at $n paths did not fall (was $prev)"
    prev=$e
done
awk -v a="$prev" 'BEGIN{exit !(a < 0.01)}' || fail "beams and BRE disagree: relMSE $prev"
# A constant radius works too.
gmm-render fog.json b64000.vbm -q -s 4 --beam-radius 0.1 -o const.exr
expect_grep . <("$EXR" meta const.exr beams)

# Crops add up to the whole image.
gmm-render -s 4 fog.json b64000.vbm -q -o full.exr
gmm-render -s 4 fog.json b64000.vbm -q --crop 0,0,7,12 -o c1.exr
gmm-render -s 4 -t 1 fog.json b64000.vbm -q --crop 7,0,16,12 -o c2.exr
"$EXR" add sum.exr c1.exr c2.exr
[ "$("$EXR" relmse sum.exr full.exr)" = 0 ] || fail "beam crops do not add up to the whole image"
echo ok
