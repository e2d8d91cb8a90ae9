# Sourced by the benchmarks that add up the time of several commands per measured point.
# timed VAR cmd...: runs cmd (its output appended to $work/log), adds its wall seconds to VAR
# and its CPU seconds (user + sys of all its threads and processes, both ends of a pipe) to
# VAR_cpu. On a machine shared with other jobs the CPU time is the steadier measure.
timed() {
    local var=$1 t w u sy; shift
    if ! t=$( { TIMEFORMAT='%R %U %S'; time "$@" >>"$work/log" 2>&1; } 2>&1 ); then
        echo "FAILED: $*"; tail -20 "$work/log"; exit 1
    fi
    read -r w u sy <<< "$t"
    local cv=${var}_cpu
    printf -v "$var" '%s' "$(awk -v a="${!var:-0}" -v b="$w" 'BEGIN { printf "%.3f", a + b }')"
    printf -v "$cv" '%s' "$(awk -v a="${!cv:-0}" -v b="$u" -v c="$sy" 'BEGIN { printf "%.3f", a + b + c }')"
}
