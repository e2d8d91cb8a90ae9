# examples/slurm on a real single-node Slurm (Debian's slurm-wlm and munge, from make deps):
# the test starts its own munged, slurmctld and slurmd on 127.0.0.1 only (config, state, spool
# and logs in a temporary folder, free ports), submits a tiny 3-frame animation and checks
#   - the jobs and their dependencies as Slurm holds them (shards | fit after the shards and the
#     previous fit | tiles after the fit | merge after the tiles), and their order as they ran;
#   - every frame's merged tile render equals one render of a fit made here from the same
#     shards (relMSE 0), the shards are what photon-shoot gives for their seeds, and the chain
#     used --init and --temporal-prior;
#   - re-running resumes: nothing is submitted while the jobs are queued or when all is done, a
#     deleted tile redoes only that tile and its merge, a newer shard redoes its frame's fit and
#     every later fit, tile and merge but no shard;
#   - a failing job cancels its dependents and WAIT=1 reports the missing image.
# Exit 77 when Slurm is not installed or its daemons cannot start here (no root, a container
# without the privileges): it says why, and tests/run.sh reports the stage as not run (a
# failure under SLURM_REQUIRED=1), never as a pass.
source "$(dirname "$0")/../cli/common.bash"
EX="$BIN_ABS/../examples"
[ -d "$EX/slurm" ] || EX="$(cd "$(dirname "$0")/../../examples" && pwd)"
SUBMIT=$EX/slurm/submit.sh
PATH="$PATH:/usr/sbin:/sbin"
# K follows N unless set, as in the examples' Makefiles: 200K photons give 1024 Gaussians.
dry_k() { env -u K BIN="$BIN_ABS" DRY_RUN=1 WORK=$PWD/dry "$@" "$SUBMIT" 2>&1 | sed -n 's/.*fit\.sbatch [^ ]* [^ ]* [0-9]* \([0-9]*\) .*/\1/p' | head -1; }
[ "$(dry_k env N=200000)" = 1024 ] || fail "K for N=200000: '$(dry_k env N=200000)', expected 1024"
[ "$(dry_k env N=200000 K=77)" = 77 ] || fail "K set by hand is not kept"
rm -rf dry
why=""
not_tested() { why="NOT TESTED: $* (tests/slurm/slurm.sh exits 77: Slurm could not be run here)"; echo "$why" >&2; exit 77; }
for c in munged munge slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v $c > /dev/null || not_tested "$c not found; make deps installs slurm-wlm and munge"
done
[ "$(id -u)" = 0 ] || not_tested "slurmd must run as root"

# ---- a private single-node cluster ----------------------------------------------------------
T=$(mktemp -d /tmp/vpgmm-slurm.XXXXXX); chmod 755 "$T"   # munged wants its socket folder o+x
mkdir -p "$T/key" "$T/munge" "$T/state" "$T/spool" "$T/log"; chmod 700 "$T/key"
export SLURM_CONF=$T/slurm.conf
stop_cluster() {
    local rc=$?
    if [ $rc != 0 ] && [ -d "$T/log" ]; then
        for f in "$T"/log/*.log; do echo "--- $f (last lines)"; tail -n 15 "$f"; done >&2
    fi
    scontrol shutdown > /dev/null 2>&1 || true
    for p in "$T/slurmctld.pid" "$T/slurmd.pid"; do
        [ -s "$p" ] || continue
        pid=$(cat "$p")
        for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
        kill "$pid" 2> /dev/null || true
    done
    munged -s --socket="$T/munge/socket" > /dev/null 2>&1 || true
    rm -rf "$T"
    [ -z "$why" ] || echo "$why" >&2   # again, below the logs
    exit $rc
}
trap stop_cluster EXIT

dd if=/dev/urandom of="$T/key/munge.key" bs=1024 count=1 2> /dev/null; chmod 400 "$T/key/munge.key"
munged --socket="$T/munge/socket" --key-file="$T/key/munge.key" --pid-file="$T/munge/pid" \
    --log-file="$T/log/munged.log" --seed-file="$T/munge/seed" 2> "$T/log/munged.err" \
    || not_tested "munged does not start: $(cat "$T/log/munged.err")"

port_free() { ! (exec 3<> "/dev/tcp/127.0.0.1/$1") 2> /dev/null; }
for _ in $(seq 100); do
    port=$((20000 + RANDOM % 30000))
    port_free $port && port_free $((port + 1)) && break
done
cat > "$SLURM_CONF" <<EOF
ClusterName=vpgmmtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=sched_interval=1,bf_interval=1
ReturnToService=2
# More CPUs than the machine has, so that every job could run at once: only the dependencies
# order them.
SlurmdParameters=config_overrides
NodeName=localhost NodeAddr=127.0.0.1 CPUs=8 RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=10 State=UP
EOF
slurmctld 2> "$T/log/slurmctld.err" || not_tested "slurmctld does not start: $(cat "$T/log/slurmctld.err")"
slurmd -N localhost 2> "$T/log/slurmd.err" || not_tested "slurmd does not start: $(cat "$T/log/slurmd.err")"
for _ in $(seq 60); do
    [ "$(sinfo -h -n localhost -o %T 2> /dev/null)" = idle ] && break; sleep 0.5
done
[ "$(sinfo -h -n localhost -o %T 2> /dev/null)" = idle ] || not_tested "the node did not come up: $(sinfo 2>&1)"
echo "slurm: cluster up on 127.0.0.1:$port"

# ---- a 3-frame animation, submitted held so the queue can be inspected -------------------------
export BIN=$BIN_ABS SCENE=$EX/bumpy-sphere/scene.json WORK=$PWD/work N=20000 SHARDS=2 K=32 RES=64,48 \
    TILES=3 FRAMES=3 FRAME_STEP=0.05 PRIOR=9 PARTITION=test
run() { timeout 150 "$SUBMIT"; }   # bounded, whatever happens in the queue
SBATCH_FLAGS=--hold run 2> submit1.txt || { cat submit1.txt; fail "submit"; }
[ "$(grep -c '^submitted ' submit1.txt)" = 12 ] || { cat submit1.txt; fail "expected 12 jobs (4 steps x 3 frames)"; }
# A second run while all is queued submits nothing.
run 2> submit2.txt || { cat submit2.txt; fail "submit while queued"; }
grep '^submitted' submit2.txt && fail "re-submitted steps that are queued"
job() { cat "work/jobs/$1"; }
squeue -h -o '%F %j %E' > queue.txt
dep() {  # dep STEP EXPECTED...: the step waits (afterok) for exactly the expected steps' jobs
    local got exp
    # Slurm shows e.g. "afterok:12_*(unfulfilled),afterok:15(unfulfilled)" (12: an array job)
    got=$(awk -v id="$(job "$1")" '$1 == id { print $3; exit }' queue.txt | tr ',' '\n' | sed -E 's/\(.*//; s/_\*$//' | sort)
    exp=$(for s in "${@:2}"; do echo "afterok:$(job "$s")"; done | sort)
    [ "$got" = "$exp" ] || { cat queue.txt; fail "$1 waits for '$got', expected '$exp'"; }
}
for f in f000 f001 f002; do
    awk -v id="$(job $f-shoot)" '$1 == id' queue.txt | grep -q 'vpgmm-'$f'-shoot (null)$' \
        || { cat queue.txt; fail "$f-shoot should depend on nothing"; }
    dep $f-render $f-fit
    dep $f-merge $f-render
done
dep f000-fit f000-shoot
dep f001-fit f001-shoot f000-fit
dep f002-fit f002-shoot f001-fit
scontrol release "$(squeue -h -o %F | sort -u | paste -sd,)"
WAIT=1 run > wait.txt 2> submit3.txt || { cat submit3.txt wait.txt; for l in work/logs/*; do echo "--- $l"; cat "$l"; done; fail "the jobs failed"; }
grep '^submitted' submit3.txt && fail "re-submitted steps that were running"
[ "$(wc -l < wait.txt)" = 3 ] || { cat wait.txt; fail "expected 3 images"; }

# ---- the order the jobs ran in ----------------------------------------------------------------
# times STEP start|end: the start or end times logged by the step's job (array: every task).
times() { cat work/logs/"$1"-*.out | awk -v w="$2" '$1 == "vpgmm-slurm:" { for (i = 2; i < NF; i++) if ($i == w) print $(i + 1) }'; }
after() {  # after A B: every task of A started after every task of B ended
    local a b
    a=$(times "$1" start | sort -g | head -n1); b=$(times "$2" end | sort -g | tail -n1)
    if [ -z "$a" ] || [ -z "$b" ]; then fail "no times logged for $1 or $2"; fi
    awk -v a="$a" -v b="$b" 'BEGIN { exit !(a >= b) }' || fail "$1 started at $a, before $2 ended at $b"
}
for f in f000 f001 f002; do
    [ "$(times $f-shoot start | wc -l)" = 2 ] || fail "$f: expected 2 shard tasks"
    [ "$(times $f-render end | wc -l)" = 3 ] || fail "$f: expected 3 tile tasks"
    after $f-fit $f-shoot; after $f-render $f-fit; after $f-merge $f-render
done
after f001-fit f000-fit; after f002-fit f001-fit

# ---- the results against one machine --------------------------------------------------------
# Shard 2 of frame 1: seed 1*SHARDS + 2, half of N, at the scene's frame 0.05.
photon-shoot "$SCENE" -q -n 10000 --seed 4 --frame 0.05 -o here.photons
cmp <(gmm-info --dump csv here.photons) <(gmm-info --dump csv work/f001/shard2.photons) > /dev/null \
    || fail "shard 2 of frame 1 is not photon-shoot --seed 4 --frame 0.05 -n 10000"
prev=""
for i in 0 1 2; do
    d=work/f00$i
    cat $d/shard1.photons $d/shard2.photons > p$i.photons
    cmp p$i.photons $d/all.photons || fail "$d/all.photons is not the cat of its shards"
    if [ $i = 0 ]; then gmm-init -q p0.photons -k 32 -o init.gmm; gmm-fit -q p0.photons --init init.gmm -o f0.gmm
    else gmm-fit -q p$i.photons --init "$prev" --temporal-prior 9 -o f$i.gmm; fi
    gmm-tree -q f$i.gmm -o f$i.gtree
    gmm-render -q "$SCENE" f$i.gtree --frame "$(awk -v i=$i 'BEGIN { print i * 0.05 }')" --resolution 64,48 -o single$i.exr
    e=$(exr-tool relmse $d/image.exr single$i.exr)
    echo "frame $i: relative MSE of the merged Slurm tiles vs one render here: $e"
    [ "$e" = 0 ] || fail "frame $i: merged tiles differ from one render (relMSE $e)"
    [ "$(exr-tool relmse single$i.exr $d/tile1.exr)" != 0 ] || fail "frame $i: a tile is the whole image"
    prev=f$i.gmm
done
gmm-info work/f002/fit.gmm > info2.txt
expect_grep '^  temporal_prior=9$' info2.txt
expect_grep "^  pg=gmm-fit .*--init $WORK/f001/fit.gmm --temporal-prior 9" info2.txt
if gmm-info work/f000/fit.gmm | grep -q temporal_prior; then fail "frame 0 has a prior"; fi

# ---- resuming -------------------------------------------------------------------------------
stamp() { find work/f000 work/f001 work/f002 -type f -printf '%p %T@\n' | sort; }
stamp > before.txt
WAIT=1 run > /dev/null 2> again.txt || { cat again.txt; fail "re-run"; }
grep '^submitted' again.txt && fail "re-run with all done submitted jobs"
stamp > after.txt; cmp before.txt after.txt || fail "re-run with all done changed files"

rm work/f001/tile1.exr
WAIT=1 run > /dev/null 2> tile.txt || { cat tile.txt; fail "re-run after deleting a tile"; }
grep -q '^submitted f001-render \[1\]:' tile.txt || { cat tile.txt; fail "the deleted tile was not re-rendered alone"; }
grep -q '^submitted f001-merge after ' tile.txt || { cat tile.txt; fail "frame 1 was not re-merged"; }
[ "$(grep -c '^submitted' tile.txt)" = 2 ] || { cat tile.txt; fail "a deleted tile submitted more than its tile and merge"; }
[ "$(exr-tool relmse work/f001/image.exr single1.exr)" = 0 ] || fail "re-merged frame 1 differs"
stamp > after.txt
changed=$(comm -23 before.txt after.txt | cut -d' ' -f1 | paste -sd' ')
[ "$changed" = "work/f001/image.exr work/f001/tile1.exr" ] || fail "a deleted tile changed: $changed"

sleep 1; touch work/f001/shard2.photons
WAIT=1 run > /dev/null 2> shard.txt || { cat shard.txt; fail "re-run after a newer shard"; }
redo=$(grep '^submitted' shard.txt | awk '{ sub(":$", "", $2); print $2 }' | sort | paste -sd' ')
[ "$redo" = "f001-fit f001-merge f001-render f002-fit f002-merge f002-render" ] \
    || { cat shard.txt; fail "a newer shard of frame 1 should redo the fits, tiles and merges of frames 1 and 2 only, not: $redo"; }
grep -q '^submitted f001-render \[0-2\]' shard.txt || { cat shard.txt; fail "frame 1: not every tile redone"; }
for i in 1 2; do [ "$(exr-tool relmse work/f00$i/image.exr single$i.exr)" = 0 ] || fail "redone frame $i differs"; done
[ work/f002/fit.gmm -nt work/f001/shard2.photons ] || fail "frame 2 was not refitted"

# ---- a failing step ---------------------------------------------------------------------------
set +e
WORK=$PWD/bad FRAMES=1 FIT_FLAGS=--no-such-flag WAIT=1 run > bad.txt 2> bad.err; rc=$?
set -e
[ $rc = 1 ] || { cat bad.err; fail "a failed fit: WAIT=1 exited $rc, expected 1"; }
expect_grep 'image.exr missing' bad.err
[ -s bad/f000/shard1.photons ] || fail "the shards of the failed run are missing"
ls bad/f000/tile*.exr 2> /dev/null && fail "tiles rendered after a failed fit"
[ -z "$(squeue -h -o %i)" ] || { squeue; fail "jobs left in the queue after a failed fit"; }
echo ok
