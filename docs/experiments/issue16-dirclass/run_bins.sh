#!/bin/bash
# run_bins.sh PREFIX M K TOTAL
B=/work/main/bin; S=/work/main/examples/forward-fog/scene.json
P=$1; M=$2; K=$3; N=$4; files=()
for i in $(seq 0 $((M-1))); do
  n=$($B/gmm-info $P$i.vph | sed -n 's/^photons: \([0-9]*\).*/\1/p')
  k=$(( (K * n + N/2) / N )); [ $k -lt 1 ] && k=1
  [ $n -lt $((k*8)) ] && k=$((n/8)); [ $k -lt 1 ] && continue
  $B/gmm-fit -q --threads 2 $P$i.vph -k $k -o $P$i.gmm || exit 1
  files+=($P$i.gmm)
done
./merge $P.gmm "${files[@]}"
$B/gmm-tree -q $P.gmm -o $P.gtree && $B/gmm-render -q --threads 2 --resolution 320,240 $S $P.gtree -o $P.exr
$B/exr-tool relmse $P.exr /tmp/ff/ref.exr
