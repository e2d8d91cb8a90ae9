# Issue 13: what an output may replace, outputs committed together, aliasing refused, write
# errors on stdout, impossible photon path counts, number options out of range.
source "$(dirname "$0")/common.bash"
"$FIXTURES" .
SCENE="$(cd "$(dirname "$0")/../.." && pwd)/examples/sphere-caustic/scene.json"
no_temps() { ! ls -a | grep -q '\.tmp\.' || { ls -la; fail "temporary file left: $*"; }; }

# 1. Only regular files and new paths are replaced (temporary file, rename); a FIFO, a device
# node and /dev/full are written through; a symlink's target is replaced, the link kept.
mkfifo fifo
(cat fifo > from-fifo) & reader=$!
expect_exit 0 photon-shoot "$SCENE" -n 500 -q -o fifo
[ -p fifo ] || { kill $reader; fail "the FIFO was replaced"; }  # its reader would wait forever
wait $reader || true
[ "$(stat -c %s from-fifo)" -gt 1000 ] || fail "the FIFO's reader got $(stat -c %s from-fifo) bytes"
gmm-info --validate from-fifo >/dev/null || fail "what came through the FIFO is not a photon file"
# Device nodes of our own (root only), so that a regression can replace nothing in /dev.
if mknod null-node c 1 3 2>/dev/null && mknod full-node c 1 7 2>/dev/null; then
    expect_exit 0 photon-shoot "$SCENE" -n 500 -q -o null-node
    [ -c null-node ] || fail "the character device was replaced by a regular file"
    expect_exit 1 photon-shoot "$SCENE" -n 500 -q -o full-node
    expect_grep 'No space left on device' err.txt
    [ -c full-node ] || fail "the full device was replaced by a regular file"
fi
echo old > target; ln -s target link
expect_exit 0 photon-shoot "$SCENE" -n 500 -q -o link
[ -L link ] || fail "the symlink was replaced"
gmm-info --validate target >/dev/null || fail "the symlink's target was not written"
no_temps "after devices and links"

# 6. Aliasing between inputs and outputs, or between two outputs, is refused by identity.
cp photons-a.photons keep.photons
expect_exit 1 photon-shoot "$SCENE" -n 500 -q -o x.photons --surface-photons ./x.photons
expect_grep 'same file' err.txt
[ ! -e x.photons ] || fail "aliased outputs: x.photons written"
expect_exit 1 gmm-fit photons-a.photons --init model.gmm -q -o photons-a.photons
expect_grep 'also the input' err.txt
cmp -s photons-a.photons keep.photons || fail "gmm-fit overwrote its photon input"
ln -s photons-a.photons alias.photons
expect_exit 1 gmm-init photons-a.photons -k 2 -q -o alias.photons
cmp -s photons-a.photons keep.photons || fail "gmm-init overwrote its input through a symlink"
expect_exit 1 gmm-tree model.gmm -q -o ./model.gmm
expect_exit 1 exr-tool add a.exr a.exr a.exr

# 7. The outputs of one run appear together or not at all.
expect_exit 1 gmm-render "$SCENE" tree.gtree --resolution 16,12 -q -o r.exr --png nodir/r.png
[ ! -e r.exr ] || fail "r.exr left by a run that failed on its second output"
no_temps "after a failed render"
expect_exit 0 gmm-render "$SCENE" tree.gtree --resolution 16,12 -q -o r.exr --png r.png --time-map t.exr
[ -s r.exr ] && [ -s r.png ] && [ -s t.exr ] || fail "a good render did not write all of its outputs"

# 8. Write errors on standard output are exit 1 with a message, as GNU's close_stdout.
for cmd in "gmm-info model.gmm" "gmm-info --dump csv model.gmm" "gmm-info --dump json model.gmm" \
           "exr-tool sum r.exr" "gmm-info --help"; do
    set +e; $cmd > /dev/full 2>err.txt; rc=$?; set -e
    [ "$rc" = 1 ] || fail "'$cmd > /dev/full' exited $rc"
    expect_grep 'write error on standard output' err.txt
done
# A reader that stops early is not an error of a text tool.
set +o pipefail
gmm-info --dump csv photons-a.photons 2>err.txt | head -c 10 >/dev/null
[ "${PIPESTATUS[0]}" = 0 ] || { cat err.txt; fail "gmm-info | head failed"; }
set -o pipefail

# 4. Path counts: a sum over batches that wraps around, or a batch of photons from 0 paths.
python3 - <<'PY'
import struct, zlib
d = open("photons-a.photons", "rb").read()
hb = struct.unpack_from("<I", d, 12)[0]; n = struct.unpack_from("<Q", d, 32)[0]
unit = bytearray(d[:hb + 40 * n + 8])
def with_paths(paths):
    u = bytearray(unit)
    struct.pack_into("<Q", u, 40, paths)
    struct.pack_into("<I", u, hb - 4, zlib.crc32(bytes(u[:hb - 4])))
    return bytes(u)
open("wrap.photons", "wb").write(with_paths(2**64 - 1) + with_paths(2))
open("zero.photons", "wb").write(with_paths(5) + with_paths(0))
open("fine.photons", "wb").write(with_paths(2**64 - 3) + with_paths(2))
PY
expect_exit 0 gmm-info --validate fine.photons
for f in wrap zero; do
    set +e; gmm-info --validate $f.photons >/dev/null 2>&1; rc=$?; set -e
    [ "$rc" -ge 2 ] || fail "gmm-info --validate $f.photons exited $rc"
    expect_exit 1 gmm-init $f.photons -k 2 -q -o $f.gmm
    [ ! -e $f.gmm ] || fail "gmm-init wrote a model from $f.photons"
    expect_exit 1 gmm-fit $f.photons --init model.gmm -q -o $f-fit.gmm
    [ ! -e $f-fit.gmm ] || fail "gmm-fit wrote a model from $f.photons"
done
expect_grep 'overflow|0 emitted paths' err.txt

# 12. Number options: NaN, infinity, negative and out-of-range values are usage errors.
expect_exit 2 photon-shoot "$SCENE" --seed -1 -n 10 -o sink.out
expect_exit 2 photon-shoot "$SCENE" --seed 18446744073709551616 -n 10 -o sink.out
expect_exit 2 gmm-fit photons-a.photons --init model.gmm --eps nan -o sink.out
expect_exit 2 gmm-fit photons-a.photons --init model.gmm --eps -1 -o sink.out
expect_exit 2 gmm-fit photons-a.photons --init model.gmm --time inf -o sink.out
expect_exit 2 gmm-tree model.gmm --eps-radiance nan -o sink.out
expect_grep 'not a number' err.txt
expect_exit 2 gmm-render "$SCENE" tree.gtree --exposure 1e999 -o sink.out
expect_grep 'out of range' err.txt
expect_exit 0 photon-shoot "$SCENE" --seed 18446744073709551615 -n 10 -q -o sink.out
# 9. The image writers refuse binary output to a terminal too, unless --force (script(1) gives
# the tool a pseudo-terminal).
for cmd in "gmm-render $SCENE tree.gtree --resolution 16,12 -q -o r2.exr --png -" \
           "gmm-render $SCENE tree.gtree --resolution 16,12 -q -o r2.exr --time-map -" \
           "exr-tool add - r.exr t.exr" "exr-tool montage - r.exr t.exr"; do
    script -qec "$cmd" /dev/null > tty.txt 2>&1 && fail "'$cmd' wrote binary to a terminal"
    grep -q 'refusing to write binary data to a terminal' tty.txt || { cat tty.txt; fail "'$cmd': no clear refusal"; }
done
[ ! -e r2.exr ] || fail "r2.exr written by a run that failed on another output"
script -qec "exr-tool --force add - r.exr t.exr" /dev/null > tty.txt 2>&1 || { cat tty.txt; fail "--force refused"; }
# 14. A closed pipe cuts a photon file short: exit 1, except for --stream, where it is the end.
set +o pipefail
photon-shoot "$SCENE" -n 200000 -q -o - 2>err.txt | head -c 100 >/dev/null
rc=${PIPESTATUS[0]}
[ "$rc" = 1 ] || fail "photon-shoot into a closed pipe exited $rc"
expect_grep 'pipe closed' err.txt
photon-shoot "$SCENE" --stream -q -o - 2>err.txt | head -c 100 >/dev/null
rc=${PIPESTATUS[0]}
[ "$rc" = 0 ] || { cat err.txt; fail "photon-shoot --stream into a closed pipe exited $rc"; }
set -o pipefail
no_temps "at the end"
echo ok
