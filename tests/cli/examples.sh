# The example pipelines (examples/*/Makefile) at a tiny size: every stage runs, `make -j2` is
# safe, and a second make has nothing to do.
source "$(dirname "$0")/common.bash"
EX="$BIN_ABS/../examples"
[ -d "$EX" ] || EX="$(cd "$(dirname "$0")/../../examples" && pwd)"
tiny="BIN=$BIN_ABS N=20000 K=32 RES=64,48"
for name in sphere-caustic cars forward-fog; do
    make -s -j2 -C "$EX/$name" OUT="$PWD/$name" $tiny > "$name.log" 2>&1 || { cat "$name.log"; fail "$name pipeline"; }
    for f in photons.photons init.gmm fit.gmm fit.gtree gmm.exr bre.exr side-by-side.png times.txt; do
        [ -s "$name/$f" ] || fail "$name: $f missing"
    done
    gmm-info --validate "$name/photons.photons" "$name/fit.gmm" "$name/fit.gtree" > /dev/null || fail "$name: invalid outputs"
    [ "$(make -s -C "$EX/$name" OUT="$PWD/$name" $tiny -q all; echo $?)" = 0 ] || fail "$name: a second make would rebuild"
done
# A new fit rebuilds the tree and the renders but does not re-shoot photons.
touch sphere-caustic/fit.gmm
make -s -C "$EX/sphere-caustic" OUT="$PWD/sphere-caustic" $tiny -n all > plan.txt
grep -q photon-shoot plan.txt && fail "a new fit re-shoots photons"
grep -q gmm-tree plan.txt || fail "a new fit does not rebuild the tree"
# The 2D demo and the temporal-coherence table, tiny.
make -s -C "$EX/image-2d" OUT="$PWD/img" BIN="$BIN_ABS" N=20000 K="16 32" RES=64,48 > img.log 2>&1 || { cat img.log; fail "image-2d"; }
[ -s img/side-by-side.png ] || fail "image-2d montage missing"
[ -s img/fit16.gmm ] && [ -s img/fit32.gmm ] || fail "image-2d did not fit K=16 32"
oiiotool --info img/fit16.exr | grep -q ' 64 x  *48' || fail "image-2d ignores RES"
make -s -C "$EX/bumpy-sphere" OUT="$PWD/bumpy" BIN="$BIN_ABS" ANIM_FRAMES=3 ANIM_N=20000 ANIM_K=32 ANIM_RES=64,48 animation > anim.log 2>&1 || { cat anim.log; fail "animation"; }
for m in bre scratch coherent prior9; do
    expect_grep "^$m +[0-9.e-]+ +([0-9.]+|-) +[0-9.e-]+\$" anim.log
done
expect_grep 'flicker BRE / coherent' anim.log
# The prior chain really used the prior, and its frame 0 (no previous frame) did not.
gmm-info bumpy/anim-step0.05/prior9-2.gmm | grep -qx '  temporal_prior=9' || fail "prior chain without the prior"
if gmm-info bumpy/anim-step0.05/prior9-0.gmm | grep -q temporal_prior; then fail "frame 0 has a prior"; fi
# Scale-out: photon shards merged by cat, crop tiles merged by oiiotool equal one render.
make -s -j2 -C "$EX/scale-out" OUT="$PWD/so" BIN="$BIN_ABS" SHARDS=3 N=30000 K=32 RES=64,48 TILES=3 check > so.log 2>&1 || { cat so.log; fail "scale-out"; }
expect_grep '^photons: 30000 ' so.log
paths=0; for i in 1 2 3; do paths=$((paths + $(gmm-info so/shard$i.photons | sed -n 's/^emitted paths: //p'))); done
expect_grep "^emitted paths: $paths\$" so.log
expect_grep 'relative MSE of merged tiles vs one render: 0$' so.log
# One language: K follows N unless set (the power of two nearest N/256), the *_FLAGS reach their
# tool in every example, image-2d's K is its list of fits, scale-out's N is the total.
# plan EXAMPLE VAR=... [TARGET]: the commands make would run, continuation lines joined.
plan() { make -s -n -C "$EX/$1" OUT="$PWD/plan-$1" BIN="$BIN_ABS" "${@:2}" 2>&1 | sed -e :a -e '/\\$/N; s/\\\n//; ta'; }
for name in sphere-caustic cars scale-out; do
    init=$PWD/plan-$name/init.gmm
    for nk in 1000000:4096 300000:1024 200000:1024 4000000:16384 20000:64 1000:16; do
        plan $name N=${nk%:*} "$init" | grep -q -- "gmm-init.* -k ${nk#*:} " || fail "$name: N=${nk%:*} does not give K=${nk#*:}"
    done
    plan $name N=200000 K=77 "$init" | grep -q -- "gmm-init.* -k 77 " || fail "$name: K set is not kept"
    plan $name INIT_FLAGS=--init-flag FIT_FLAGS=--fit-flag TREE_FLAGS=--tree-flag \
        SHOOT_FLAGS=--shoot-flag RENDER_FLAGS=--render-flag > plan-$name.txt
    for t in init:gmm-init fit:gmm-fit tree:gmm-tree shoot:photon-shoot render:gmm-render; do
        grep -q -- "${t#*:} .*--${t%:*}-flag" plan-$name.txt || fail "$name: ${t%:*}_FLAGS does not reach ${t#*:}"
    done
done
plan image-2d N=1000000 | grep -o -- '-k [0-9]*' | sort -u | tr '\n' ' ' > k2d.txt
[ "$(cat k2d.txt)" = "-k 1024 -k 256 -k 4096 " ] || fail "image-2d default K: $(cat k2d.txt)"
plan image-2d N=250000 | grep -o -- '-k [0-9]*' | sort -u | tr '\n' ' ' > k2d.txt
[ "$(cat k2d.txt)" = "-k 1024 -k 256 -k 64 " ] || fail "image-2d K for N=250000: $(cat k2d.txt)"
plan image-2d INIT_FLAGS=--init-flag FIT_FLAGS=--fit-flag SHOOT_FLAGS=--shoot-flag RENDER_FLAGS=--render-flag RES=8,6 > plan-2d.txt
for t in init:gmm-init fit:gmm-fit shoot:photon-image render:gmm-render; do
    grep -q -- "${t#*:} .*--${t%:*}-flag" plan-2d.txt || fail "image-2d: ${t%:*}_FLAGS does not reach ${t#*:}"
done
grep -q -- 'gmm-render .*--resolution 8,6' plan-2d.txt || fail "image-2d: RES does not reach gmm-render"
plan scale-out N=10 SHARDS=3 | grep -o -- '-n \$(([^)]*([^)]*) ))' | sed 's/^-n //' > shards.txt
[ "$(while read -r e; do eval echo "$e"; done < shards.txt | tr '\n' ' ')" = "4 3 3 " ] || fail "scale-out shards of N=10: $(cat shards.txt)"
echo ok
