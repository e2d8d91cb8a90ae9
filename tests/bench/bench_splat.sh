#!/usr/bin/env bash
# gmm-splat frame rate (issue 6): 4K, 16K and 64K Gaussians at 512x512 and 1920x1080 on the
# headless GL device here (llvmpipe on the 2-core box). Target: 64K at >= 10 fps at 512x512.
#
# The mixtures (tests/progs/make-splat-gmm) look like a fitted volume caustic: 70% of the
# components tile a 2x2x2 fog box (standard deviations ~ (8/k)^(1/3) / 2, up to 3:1
# anisotropic), 30% a narrowing beam; seen whole through grey fog, 2-sigma box filling about
# half the image height. Frame rate on llvmpipe is set by the fragments shaded (printed) plus
# a cost per Gaussian (the --cutoff 0.5 floor below), so the table also gives ns per fragment.
# Default settings: multi-resolution splatting (a third of the 64K splats stay at full
# resolution, most go to 1/2) and tail trimming against the displayed white, as the window
# draws; the levers' line shows each one's share. The machine is shared: the load average is
# printed, and each configuration is repeated (SPLAT_BENCH_REPEAT, 3) and its median taken.
# SPLAT_BENCH_PIPELINE=0 skips the sphere-caustic pipeline at the end. Baselines measured in the same run: the GPU-projection path (vertex
# shader, as a GPU would run it) and gmm-render's CPU ray integration with level of detail
# of the same 4K mixture and camera. Then the real pipeline on the sphere-caustic example.
set -euo pipefail
BIN=${BIN_ABS:-bin}
PROGS=${BUILD_ABS:-build/release}/progs
FRAMES=${SPLAT_BENCH_FRAMES:-5}
export ASAN_OPTIONS=detect_leaks=0
work=$(mktemp -d /tmp/vpgmm-bench-splat.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"

cat > scene.json <<'JSON'
{"units": "m",
 "camera": {"position": [0, 0, 5.6], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 40, "resolution": [512, 512]},
 "media": {"fog": {"sigma_s": 0.08, "sigma_a": 0.02}},
 "default_medium": {"medium": "fog"},
 "lights": [{"name": "unused", "type": "point", "position": [0, 50, 0], "power": 1e-9}]}
JSON
for k in 4096 16384 65536; do "$PROGS/make-splat-gmm" g$k.gmm -k $k --seed 1; done
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

field() { sed -E "s/.* $1=([^ ]+).*/\1/"; }
# Each configuration runs REPEAT times (interleaved, so that a burst of load from other
# processes hits them all): the median frame time and the best are printed.
REPEAT=${SPLAT_BENCH_REPEAT:-3}
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
declare -A MS CPU FRAGS PROJ
for r in $(seq $REPEAT); do
    for k in 4096 16384 65536; do
        for size in 512x512 1920x1080; do
            frames=$FRAMES
            [ "$size" = 1920x1080 ] && frames=$(( (FRAMES + 1) / 2 ))
            line=$("$BIN/gmm-splat" g$k.gmm --scene scene.json --size $size --bench $frames -q)
            MS[$k.$size]+="$(echo "$line" | field ms) "
            CPU[$k.$size]+="$(echo "$line" | field cpu_ms) "
            FRAGS[$k.$size]=$(echo "$line" | field fragments)
            PROJ[$k.$size]="$(echo "$line" | field projection) tail=$(echo "$line" | field tail)"
        done
    done
done
echo "default settings (multires 1, tail 1e-4 of the displayed white), median of $REPEAT runs:"
printf '%-9s %-10s %9s %7s %9s %15s %8s %10s %7s %s\n' gaussians size ms/frame fps best-fps \
    fragments/frame ns/frag cpu-ms/fr fps/10 projection
declare -A FPS
for k in 4096 16384 65536; do
    for size in 512x512 1920x1080; do
        ms=$(echo ${MS[$k.$size]} | tr ' ' '\n' | median)
        best=$(echo ${MS[$k.$size]} | tr ' ' '\n' | sort -g | head -1)
        cpu=$(echo ${CPU[$k.$size]} | tr ' ' '\n' | median)
        fps=$(echo "1000 / $ms" | bc -l)
        FPS[$k.$size]=$fps
        printf '%-9s %-10s %9.1f %7.2f %9.2f %15.0f %8.2f %10.1f %7.2f %s\n' $k $size "$ms" "$fps" \
            "$(echo "1000 / $best" | bc -l)" "${FRAGS[$k.$size]}" \
            "$(echo "$ms * 1000000 / ${FRAGS[$k.$size]}" | bc -l)" "$cpu" "$(echo "$fps / 10" | bc -l)" \
            "${PROJ[$k.$size]}"
    done
done
echo "load average after the table: $(cut -d' ' -f1-3 /proc/loadavg)"

# What each lever gives at 64K 512x512 (same run, interleaved): tail trimming off, then
# multi-resolution splatting off too (every splat at full resolution, the state before).
declare -A LEV
for r in $(seq $REPEAT); do
    for opts in "--tail 1e-4" "--tail 0" "--tail 0 --multires 0"; do
        LEV[$opts]+="$("$BIN/gmm-splat" g65536.gmm --scene scene.json --bench $FRAMES -q $opts | field ms) "
    done
done
ref=$(echo ${LEV[--tail 1e-4]} | tr ' ' '\n' | median)
for opts in "--tail 0" "--tail 0 --multires 0"; do
    ms=$(echo ${LEV[$opts]} | tr ' ' '\n' | median)
    printf 'lever    64K 512x512 %-22s %.2f fps -> the default (%.2f fps here) is %.2fx faster\n' \
        "$opts:" "$(echo "1000 / $ms" | bc -l)" "$(echo "1000 / $ref" | bc -l)" "$(echo "$ms / $ref" | bc -l)"
done
# Their accuracy on this mixture: multires against full resolution (EXR: never trimmed; the
# trimming's error is SplatGl.TailTrimmingMirrorsCpuAndStaysBelowWhite's).
"$BIN/gmm-splat" g65536.gmm --scene scene.json -o multi.exr -q
"$BIN/gmm-splat" g65536.gmm --scene scene.json -o full.exr -q --multires 0
echo "64K 512x512 multires 1 vs full resolution: $("$PROGS/image-compare" multi.exr full.exr)"

# The cost a Gaussian pays before any fill: 64K splats cut to half a standard deviation.
line=$("$BIN/gmm-splat" g65536.gmm --scene scene.json --bench $FRAMES -q --cutoff 0.5)
printf 'floor    64K 512x512 at --cutoff 0.5 (%s fragments): %.2f fps, %.2f us a Gaussian\n' \
    "$(echo "$line" | field fragments)" "$(echo "$line" | field fps)" "$(echo "$(echo "$line" | field ms) * 1000 / 65536" | bc -l)"

# The fill lever: a smaller cutoff (each splat keeps its integral); its error against cutoff 5.
"$BIN/gmm-splat" g65536.gmm --scene scene.json -o ref.exr -q --cutoff 5
for k in 2.5 2; do
    line=$("$BIN/gmm-splat" g65536.gmm --scene scene.json --bench $FRAMES -q --cutoff $k)
    "$BIN/gmm-splat" g65536.gmm --scene scene.json -o k.exr -q --cutoff $k
    err=$("$PROGS/image-compare" k.exr ref.exr)
    printf 'variant  64K 512x512 --cutoff %s: %.2f fps, %s fragments; image vs cutoff 5: %s\n' $k \
        "$(echo "$line" | field fps)" "$(echo "$line" | field fragments)" "$err"
done
"$BIN/gmm-splat" g65536.gmm --scene scene.json -o k.exr -q
printf 'default  64K 512x512 --cutoff 3: image vs cutoff 5: %s\n' "$("$PROGS/image-compare" k.exr ref.exr)"

# Baselines, same run.
gpu=$("$BIN/gmm-splat" g65536.gmm --scene scene.json --bench $FRAMES -q --projection gpu | field fps)
half=$("$BIN/gmm-splat" g65536.gmm --scene scene.json --bench $FRAMES -q --half | field fps)
printf 'baseline 64K 512x512: GPU projection (vertex shader) %.2f fps -> CPU projection is %.2fx faster here\n' \
    "$gpu" "$(echo "${FPS[65536.512x512]} / $gpu" | bc -l)"
printf 'variant  64K 512x512: RGBA16F target %.2f fps (%.2fx of RGBA32F)\n' \
    "$half" "$(echo "$half / ${FPS[65536.512x512]}" | bc -l)"
"$BIN/gmm-tree" g4096.gmm -o g4096.gtree -q
t0=$(date +%s.%N)
"$BIN/gmm-render" scene.json g4096.gtree -o lod.exr -q
t1=$(date +%s.%N)
render_s=$(echo "$t1 - $t0" | bc -l)
printf 'baseline 4K 512x512: gmm-render LOD %.2f s a frame -> gmm-splat is %.0fx faster\n' \
    "$render_s" "$(echo "$render_s * ${FPS[4096.512x512]}" | bc -l)"
# The real pipeline: the sphere-caustic example's photons (1M), gmm-init's initial guesses
# (kd-tree cells) at 4K/16K/64K and a 4K gmm-fit, seen by the scene's camera through its fog
# box. Fitted Gaussians are large (EM spreads them): multi-resolution splatting matters there.
scene=$OLDPWD/examples/sphere-caustic/scene.json
if [ "${SPLAT_BENCH_PIPELINE:-1}" != 0 ] && [ -e "$scene" ] && [ -x "$BIN/photon-shoot" ] && [ -x "$BIN/gmm-init" ] && [ -x "$BIN/gmm-fit" ]; then
    "$BIN/photon-shoot" "$scene" -n 1000000 -o ph.photons -q
    for k in 4096 16384 65536; do "$BIN/gmm-init" ph.photons -k $k -o init$k.gmm -q; done
    t0=$(date +%s.%N)
    "$BIN/gmm-fit" ph.photons --init init4096.gmm -o fit4096.gmm -q
    echo "sphere-caustic: 1M photons; gmm-fit 4K took $(echo "$(date +%s.%N) - $t0" | bc -l | cut -c1-5) s"
    printf '%-14s %-10s %9s %7s %15s %s\n' gmm size ms/frame fps fragments "(multires off: fps, fragments)"
    for g in init4096 init16384 init65536 fit4096; do
        for size in 512x512 1920x1080; do
            on=$("$BIN/gmm-splat" $g.gmm --scene "$scene" --size $size --bench $FRAMES -q)
            off=$("$BIN/gmm-splat" $g.gmm --scene "$scene" --size $size --bench $FRAMES -q --multires 0)
            printf '%-14s %-10s %9.1f %7.2f %15.0f (%.2f, %.0f)\n' $g $size "$(echo "$on" | field ms)" \
                "$(echo "$on" | field fps)" "$(echo "$on" | field fragments)" "$(echo "$off" | field fps)" \
                "$(echo "$off" | field fragments)"
        done
    done
    "$BIN/gmm-splat" fit4096.gmm --scene "$scene" -o ref.exr -q --exact-within inf --cutoff 5
    "$BIN/gmm-splat" fit4096.gmm --scene "$scene" -o k.exr -q
    echo "fit4096, default settings vs per-pixel exact integrals: $("$PROGS/image-compare" k.exr ref.exr)"
fi

status=$(echo "${FPS[65536.512x512]} >= 10" | bc -l)
printf 'target 64K at 512x512 >= 10 fps: %s (synthetic mixture: median %.2f fps, load average %s)\n' \
    "$([ "$status" = 1 ] && echo met || echo NOT met)" "${FPS[65536.512x512]}" "$(cut -d' ' -f1-3 /proc/loadavg)"
