#!/usr/bin/env bash
# gmm-splat on a machine with a GPU (NVIDIA through the EGL device platform), self-contained:
# builds what it needs, then
#   1. names the EGL device and GL renderer gmm-splat picks (expect the NVIDIA device,
#      "hardware", with GPU projection);
#   2. runs the GL unit tests there (both projection paths against the CPU mirror of the
#      maths and against per-pixel quadrature);
#   3. compares the GPU image with Mesa's software device when that is also present;
#   4. prints frame rates for 4K ... 1M Gaussians at 512x512 and 1920x1080.
# Usage: tests/gpu/check_splat.sh [--quick]   (about 2-4 minutes with the build on 16 cores)
set -uo pipefail
cd "$(dirname "$0")/../.."
quick=0; [ "${1:-}" = --quick ] && quick=1
export ASAN_OPTIONS=detect_leaks=0
log=$(mktemp /tmp/check_splat.XXXXXX.log)
echo "== machine: $(nproc) cores; $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null || echo 'no nvidia-smi')"
for p in OpenEXR tbb epoxy egl glfw3; do
    pkg-config --exists $p || { echo "missing development package for pkg-config '$p' (see make deps)"; exit 2; }
done
echo "== build"
if ! make -j"$(nproc)" bin/gmm-splat build/release/vpgmm_test build/release/progs/make-splat-gmm \
        build/release/progs/image-compare >"$log" 2>&1; then
    tail -40 "$log"; echo "build FAILED"; exit 1
fi
work=$(mktemp -d /tmp/check_splat.XXXXXX)
GEN=build/release/progs/make-splat-gmm
CMP=build/release/progs/image-compare
rc=0

echo "== 1. EGL device and renderer"
$GEN "$work/g4k.gmm" -k 4096 --seed 1
bin/gmm-splat "$work/g4k.gmm" --size 64x64 --bench 1 2>&1 | sed 's/^/   /'

echo "== 2. GL unit tests on this device"
if build/release/vpgmm_test --gtest_filter='SplatGl*' >"$log" 2>&1; then
    grep -E '^\[ +(OK|PASSED) ' "$log" | sed 's/^/   /'
else
    grep -E 'Failure|Expected|actual|FAILED' "$log" | head -40 | sed 's/^/   /'; rc=1
fi

echo "== 3. GPU image against Mesa's software device (if present)"
sw=
for i in 0 1 2 3; do
    if bin/gmm-splat "$work/g4k.gmm" --size 8x8 --bench 1 --egl device --egl-device $i 2>&1 |
            grep -q "EGL device $i (software)"; then sw=$i; break; fi
done
hw=$(bin/gmm-splat "$work/g4k.gmm" --size 8x8 --bench 1 --egl device 2>&1 | grep -c '(hardware)' || true)
if [ -n "$sw" ] && [ "$hw" != 0 ]; then
    bin/gmm-splat "$work/g4k.gmm" --size 512x384 --sigma-t 0.2,0.3,0.4 -o "$work/hw.exr" -q --egl device
    bin/gmm-splat "$work/g4k.gmm" --size 512x384 --sigma-t 0.2,0.3,0.4 -o "$work/sw.exr" -q --egl device --egl-device $sw
    echo -n "   hardware vs software: "; $CMP "$work/hw.exr" "$work/sw.exr" --max-rel 1e-4 --rel-l1 1e-4 || rc=1
else
    echo "   needs both a hardware and a software EGL device; skipped"
fi

echo "== 4. frame rates (default: GPU projection on hardware)"
sizes="512x512 1920x1080"
counts="4096 16384 65536 262144 1048576"; [ $quick = 1 ] && counts="4096 65536"
printf '   %-9s %-10s %10s %9s %16s %s\n' gaussians size ms/frame fps fragments projection
for k in $counts; do
    $GEN "$work/g.gmm" -k $k --seed 1
    for size in $sizes; do
        line=$(bin/gmm-splat "$work/g.gmm" --sigma-t 0.1 --size $size --bench 20 -q) || { rc=1; continue; }
        echo "$line" | sed -E 's/gaussians=([^ ]+) width=([^ ]+) height=([^ ]+) ms=([^ ]+) fps=([^ ]+) fragments=([^ ]+) cpu_ms=[^ ]+ projection=(.*)/\1 \2x\3 \4 \5 \6 \7/' |
            awk '{printf "   %-9s %-10s %10.2f %9.1f %16.0f %s\n", $1, $2, $3, $4, $5, $6}'
    done
    if [ $k = 65536 ]; then
        line=$(bin/gmm-splat "$work/g.gmm" --sigma-t 0.1 --size 512x512 --bench 20 -q --projection cpu)
        echo "   (64K 512x512 with CPU projection: $(echo "$line" | grep -oE 'fps=[^ ]+'))"
    fi
done
rm -rf "$work"
echo "== check_splat: $([ $rc = 0 ] && echo OK || echo FAILED)"
exit $rc
