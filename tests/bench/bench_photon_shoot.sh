#!/usr/bin/env bash
# Stored photons per second of photon-shoot on the example scenes, on 1 thread and on all
# cores (2 on the project machine). Target (issue 3): >= 1M stored photons/s on 2 cores for
# the glass sphere in fog (sphere-caustic). Baseline measured in the same run: bench-rays,
# raw Embree closest-hit rays per second in the same scene and thread count, so the ratio
# photons/ray says how much the tracer adds to the ray queries it cannot avoid.
# Environment: BENCH_PHOTONS (default 2000000), BENCH_SCENES (default: every example scene).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-bin}; BUILD=${BUILD:-build/release}
N=${BENCH_PHOTONS:-2000000}
scenes=${BENCH_SCENES:-$(ls examples/*/scene.json)}
tmp=$(mktemp -d /tmp/vpgmm-bench.XXXXXX); trap 'rm -rf "$tmp"' EXIT
cores=$(nproc)
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) on $cores cores (wall-clock rates are only meaningful on an idle machine; photons/cpu_s is the CPU cost)"
printf '%-16s %7s %10s %8s %8s %12s %13s %12s %9s %9s\n' scene threads photons wall_s cpu_s photons/s photons/cpu_s rays/s ph/ray vs_1M/s
target_ok=1
for s in $scenes; do
    name=$(basename "$(dirname "$s")")
    for t in 1 "$cores"; do
        # Best of 2 runs: the machine is shared, the faster run is the less disturbed one.
        best=""
        for rep in 1 2; do
            /usr/bin/time -f '%e %U %S' -o "$tmp/time" "$BIN/photon-shoot" "$s" -n "$N" -t "$t" -q -o "$tmp/p.vph"
            read -r wall user sys < "$tmp/time"
            if [ -z "$best" ] || awk "BEGIN{exit !($wall < $best)}"; then best=$wall; cpu=$(awk "BEGIN{print $user+$sys}"); fi
        done
        rays=$("$BUILD/progs/bench-rays" "$s" 2000000 "$t" | awk '/rays_per_second/{print $2}')
        rate=$(awk "BEGIN{printf \"%.4g\", $N/$best}")
        printf '%-16s %7s %10s %8.2f %8.2f %12s %13.4g %12.4g %9.3f %9.2f\n' "$name" "$t" "$N" "$best" "$cpu" "$rate" \
            "$(awk "BEGIN{print $N/$cpu}")" "$rays" "$(awk "BEGIN{print $rate/$rays}")" "$(awk "BEGIN{print $rate/1e6}")"
        if [ "$name" = sphere-caustic ] && [ "$t" = "$cores" ] && awk "BEGIN{exit !($rate < 1e6)}"; then target_ok=0; fi
    done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
[ $target_ok = 1 ] && echo "target met: sphere-caustic >= 1M stored photons/s on $cores cores" \
                   || echo "target MISSED: sphere-caustic < 1M stored photons/s on $cores cores"
