# gmm-info on generated files: summaries, dumps, PLY export, and the exit code of every
# fault kind of --validate.
source "$(dirname "$0")/common.bash"
"$FIXTURES" .

# Summaries name the kind found by magic, whatever the file is called.
cp model.gmm misnamed.photons
expect_exit 0 gmm-info misnamed.photons
expect_grep '^kind: gmm$' out.txt
expect_grep '^components: 37$' out.txt
expect_exit 0 gmm-info photons-a.photons
expect_grep '^batches: 3$' out.txt
expect_grep '^emitted paths: 303$' out.txt
expect_grep '^photons: 120 ' out.txt
expect_exit 0 gmm-info tree.gtree
expect_grep '^nodes: 9$' out.txt
expect_grep '^leaves: 5$' out.txt

# stdin, and cat of two photon files: one stream with summed paths.
cat photons-a.photons photons-b.photons | gmm-info - > cat.txt
expect_grep '^batches: 6$' cat.txt
b_paths=$(gmm-info photons-b.photons | sed -n 's/^emitted paths: //p')
expect_grep "^emitted paths: $((303 + b_paths))\$" cat.txt
# Each part of a concatenation shows its own metadata (here, two photon-shoot runs of one scene).
cat > tiny.json <<'JSON'
{"media": {"fog": {"sigma_s": 0.5, "sigma_a": 0.1}},
 "default_medium": {"medium": "fog", "region": {"min": [-1, -1, -1], "max": [1, 1, 1]}},
 "lights": [{"type": "point", "position": [0, 0, 0], "power": 1}]}
JSON
photon-shoot -q tiny.json -n 200 --seed 4 -o s4.photons
photon-shoot -q tiny.json -n 300 --seed 5 -o s5.photons
cat s4.photons s5.photons | gmm-info - > parts.txt
expect_grep '^parts \(batches whose metadata differs\): 2$' parts.txt
expect_grep '^from batch 2 on:$' parts.txt
[ "$(grep -c '^  pg=photon-shoot.*--seed [45]' parts.txt)" = 2 ] || fail "each part's provenance: $(cat parts.txt)"
gmm-info s4.photons > one.txt
if grep -q '^parts' one.txt; then fail "a single run shows parts"; fi
# The CSV dump carries each batch's emitted paths: the flux of a record is its power over the
# paths summed over the batches (one value per batch).
cat s4.photons s5.photons > s45.photons
gmm-info --dump csv s45.photons > s45.csv
expect_grep ',batch_paths$' s45.csv
paths=$(gmm-info s45.photons | sed -n 's/^emitted paths: //p')
[ "$(awk -F, 'NR > 1 && !($1 in seen) { seen[$1] = 1; t += $NF } END { print t }' s45.csv)" = "$paths" ] ||
    fail "batch_paths do not sum to the emitted paths ($paths)"

# Dumps: one CSV row per record plus a header; JSON that parses.
gmm-info --dump csv model.gmm > m.csv
[ "$(wc -l < m.csv)" = 38 ] || fail "csv rows: $(wc -l < m.csv)"
gmm-info --dump csv -n 5 photons-a.photons > p.csv
[ "$(wc -l < p.csv)" = 6 ] || fail "csv --head rows"
gmm-info --dump json tree.gtree | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); assert len(d["nodes"])==9 and d["nodes"][-1]["parent"]==-1'

# PLY: a 3DGS vertex layout of 62 floats for a GMM, points for photons.
expect_exit 0 gmm-info model.gmm --ply m.ply
head -c 4000 m.ply | grep -a -q '^element vertex 37$' || fail "ply vertex count"
[ "$(head -c 4000 m.ply | grep -a -c '^property float')" = 65 ] || fail "3DGS property count (62 + power)"
head -c 4000 m.ply | grep -a -q 'frame=ydown' || fail "a GMM PLY is y-down by default (3DGS viewers)"
hdr=$(head -c 4000 m.ply | grep -a -b -o 'end_header' | cut -d: -f1)
[ $(( $(stat -c %s m.ply) - hdr - 11 )) = $((37 * 260)) ] || fail "3DGS payload size"
expect_exit 0 gmm-info photons-a.photons --ply p.ply
head -c 2000 p.ply | grep -a -q '^element vertex 120$' || fail "photon ply count"
head -c 2000 p.ply | grep -a -q 'frame=yup' || fail "a photon PLY is in the scene's frame by default"
# The PLY round-trips: positions (photons, the scene's frame) and the GMM's absolute power.
gmm-info --ply-frame ydown photons-a.photons --ply pd.ply
head -c 2000 pd.ply | grep -a -q 'frame=ydown' || fail "--ply-frame ydown"
/usr/bin/python3 - <<'PY'
import struct, csv, subprocess
def ply(path):
    d = open(path, "rb").read(); h = d[:d.index(b"end_header\n") + 11].decode()
    props = [l.split()[1:] for l in h.splitlines() if l.startswith("property")]
    fmt = "<" + "".join({"float": "f", "uchar": "B"}[t] for t, _ in props)
    n = int([l for l in h.splitlines() if l.startswith("element vertex")][0].split()[2])
    rows = [struct.unpack_from(fmt, d, len(h) + i * struct.calcsize(fmt)) for i in range(n)]
    return [dict(zip([p for _, p in props], r)) for r in rows]
g = ply("m.ply")
want = list(csv.DictReader(subprocess.run(["gmm-info", "--dump", "csv", "model.gmm"], capture_output=True, text=True).stdout.splitlines()))
for a, b in zip(g, want):
    for c in "rgb":
        assert abs(a["power_" + c] - float(b["power_" + c])) <= 1e-6 * abs(float(b["power_" + c])), (a, b)
    assert abs(a["x"] + float(b["mean_x"])) < 1e-5 and abs(a["y"] + float(b["mean_y"])) < 1e-5, "ydown"
p = ply("p.ply"); q = ply("pd.ply")
ph = list(csv.DictReader(subprocess.run(["gmm-info", "--dump", "csv", "photons-a.photons"], capture_output=True, text=True).stdout.splitlines()))
for a, b, r in zip(p, q, ph):
    assert abs(a["y"] - float(r["y"])) < 1e-5 and abs(b["y"] + float(r["y"])) < 1e-5, (a, b, r)
PY

# --validate: 0 for good files, a distinct code per fault kind.
expect_exit 0 gmm-info --validate photons-a.photons model.gmm tree.gtree
expect_exit 1 gmm-info --validate no-such-file
expect_exit 2 gmm-info --no-such-option model.gmm
echo "just text" > text.gmm
expect_exit 3 gmm-info --validate text.gmm
expect_grep 'magic' out.txt
# Text-mode damage: CR LF turned into LF.
python3 - <<'PY'
d = open("model.gmm", "rb").read()
open("crlf.gmm", "wb").write(d.replace(b"\r\n", b"\n", 1))
d = bytearray(d); d[8] = 9
open("v9.gmm", "wb").write(d)
d = bytearray(open("model.gmm", "rb").read()); d[20] ^= 0xFF
open("hdr.gmm", "wb").write(d)
d = bytearray(open("model.gmm", "rb").read()); d[-20] ^= 0x01
open("sum.gmm", "wb").write(d)
PY
expect_exit 3 gmm-info --validate crlf.gmm
expect_grep 'text-mode' out.txt
expect_exit 4 gmm-info --validate v9.gmm
expect_exit 5 gmm-info --validate hdr.gmm
head -c 1000 model.gmm > short.gmm
expect_exit 6 gmm-info --validate short.gmm
: > empty.gmm
expect_exit 6 gmm-info --validate empty.gmm
expect_exit 7 gmm-info --validate sum.gmm
# An invalid value with a valid checksum: write a GMM whose covariance is indefinite, by
# patching a record and recomputing the CRC the way the spec says.
python3 - <<'PY'
import struct, zlib
d = bytearray(open("model.gmm", "rb").read())
hb = struct.unpack_from("<I", d, 12)[0]; n = struct.unpack_from("<Q", d, 32)[0]
rb = struct.unpack_from("<I", d, 24)[0]            # record bytes
struct.pack_into("<f", d, hb + 24, -1.0)          # cov xx of component 0
struct.pack_into("<I", d, hb + rb * n, zlib.crc32(bytes(d[hb:hb + rb * n])))
open("rec.gmm", "wb").write(d)
PY
expect_exit 8 gmm-info --validate rec.gmm
expect_grep 'component 0: covariance is not positive definite' out.txt
# With several files the first fault decides.
expect_exit 6 gmm-info --validate model.gmm short.gmm sum.gmm
# Truncation of a photon stream read from a pipe.
head -c 3000 photons-a.photons | { set +e; gmm-info --validate - > pipe.txt; echo $? > rc; }
[ "$(cat rc)" = 6 ] || fail "truncated pipe gave $(cat rc)"
expect_grep '^\(stdin\): truncated: [^(]' pipe.txt
# The file is named once, then the fault, then the problem.
expect_exit 6 gmm-info --validate short.gmm
expect_grep '^short.gmm: truncated: [^:]' out.txt
if grep -q 'short.gmm: .*short.gmm' out.txt; then fail "the file is named twice: $(cat out.txt)"; fi
echo ok
