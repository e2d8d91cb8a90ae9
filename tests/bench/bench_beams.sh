#!/usr/bin/env bash
# Issue 18's line: at equal light paths (one photon-shoot run writes both the photons and the
# beams of the same paths), photon beams against the BRE and the GMM tree (LOD) on
# examples/sphere-caustic: each image's relMSE against a BRE reference of many more photons,
# and the wall time of each estimator's own stages (shoot counted once, for all three).
# Small sizes; on a shared machine the timings are noisy.
#   BENCH_RES [80,60]  BENCH_N photons [100000]  BENCH_K Gaussians [1024]  BENCH_REF_N [2000000]
set -euo pipefail
cd "$(dirname "$0")/../.."
PATH="$(pwd)/bin:$PATH"
SCENE=$(realpath examples/sphere-caustic/scene.json)
RES=${BENCH_RES:-80,60}; N=${BENCH_N:-100000}; K=${BENCH_K:-1024}; REF_N=${BENCH_REF_N:-2000000}
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT; cd "$W"
t() { local s; s=$(date +%s.%N); "$@"; awk -v a="$s" -v b="$(date +%s.%N)" 'BEGIN{printf "%.2f", b - a}'; }
photon-shoot "$SCENE" -n "$REF_N" --seed 7 -q -o ref.vph
gmm-render "$SCENE" ref.vph --resolution "$RES" -q -o ref.exr
ts=$(t photon-shoot "$SCENE" -n "$N" -q -o p.vph --beams b.vbm)
paths=$(gmm-info p.vph | sed -n 's/^emitted paths: //p')
tg=$( { t gmm-init p.vph -k "$K" -q -o i.gmm; echo -n +; t gmm-fit p.vph --init i.gmm -q -o f.gmm; echo -n +;
        t gmm-tree f.gmm -q -o f.gtree; echo -n +; t gmm-render "$SCENE" f.gtree --resolution "$RES" -q -o gmm.exr; } )
tb=$(t gmm-render "$SCENE" p.vph --resolution "$RES" -q -o bre.exr)
tm=$(t gmm-render "$SCENE" b.vbm --resolution "$RES" -q -o beams.exr)
nb=$(gmm-info b.vbm | sed -n 's/^beams: \([0-9]*\).*/\1/p')
echo "sphere-caustic $RES, $paths paths ($N photons, $nb beams), reference BRE of $REF_N photons; shoot $ts s"
echo "  BRE:   relMSE $(exr-tool relmse bre.exr ref.exr)  render $tb s"
echo "  GMM:   relMSE $(exr-tool relmse gmm.exr ref.exr)  init+fit+tree+render $tg s (K=$K)"
echo "  beams: relMSE $(exr-tool relmse beams.exr ref.exr)  render $tm s"
