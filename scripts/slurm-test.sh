#!/usr/bin/env bash
# End-to-end test of the Slurm scripts (scripts/slurm/, docs/cluster.md) on a
# one-node cluster started here. Run as root, after `cargo test --release`:
#
#   scripts/slurm-test.sh
#
# Installs Slurm and munge from Debian's packages (and skips, exit 0, when
# they cannot be installed), starts munged, slurmctld and slurmd, submits a
# 4-task SPPM render of 8 passes of scenes/cornell-caustics.toml and its
# merge job through scripts/slurm/submit.sh, renders the same 8 passes here
# in one run, and checks that the two images agree to 1e-6 relative. The
# daemons it started are stopped by their pids, whatever happens.
#
# Writes /etc/slurm/slurm.conf for the time of the test (a slurm.conf that
# was there before is put back). SLURM_TEST_TIMEOUT: seconds to wait for
# the jobs [300].
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

bin=$root/target/release/photon-render
scene=$root/scenes/cornell-caustics.toml
flags=(--integrator sppm --width 64 --height 64)
passes=8
tasks=4
tolerance=1e-6
timeout=${SLURM_TEST_TIMEOUT:-300}
conf=/etc/slurm/slurm.conf
marker="# Written by photon-render's scripts/slurm-test.sh for a one-node test cluster."

say() { echo "slurm-test: $*"; }
die() {
    echo "slurm-test: FAILED: $*" >&2
    exit 1
}

work=$(mktemp -d -t photon-slurm-test.XXXXXX)
installed=0       # Slurm is installed: from here on every failure fails the test
munged_pid=""     # the daemons this script started
slurmctld_pid=""
slurmd_pid=""
array_job_id=""
merge_job_id=""
conf_written=0
failed_at=""
trap 'failed_at="line $LINENO: $BASH_COMMAND"' ERR

# Whether process $1 still runs (a zombie does not).
alive() {
    [[ -n $1 ]] && kill -0 "$1" 2>/dev/null || return 1
    local state
    state=$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null) || return 1
    [[ $state != Z ]]
}

# Stops daemon $1 (pid $2): SIGTERM, up to 30 s, then SIGKILL. Fails when
# SIGTERM was not enough.
stop_daemon() {
    local name=$1 pid=$2 i
    alive "$pid" || return 0
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < 300; i++)); do
        alive "$pid" || return 0
        sleep 0.1
    done
    echo "slurm-test: FAILED: $name (pid $pid) did not stop within 30 s of SIGTERM; sent SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null || true
    return 1
}

show_logs() {
    local f id
    echo "slurm-test: ---- logs ----" >&2
    for f in "$work"/run/*.log; do
        [[ -e $f ]] || continue
        echo "slurm-test: ---- job log $(basename "$f") ----" >&2
        cat "$f" >&2
    done
    if [[ -n $slurmctld_pid ]] && command -v squeue >/dev/null; then
        echo "slurm-test: ---- squeue ----" >&2
        squeue -a -o '%.10i %.16j %.10T %.30R' >&2 || true
        for id in $array_job_id $merge_job_id; do
            scontrol show job -o "$id" 2>/dev/null | awk '{
                line = ""
                for (i = 1; i <= NF; i++)
                    if ($i ~ /^(JobId|ArrayTaskId|JobName|JobState|Reason|Dependency|ExitCode|NodeList)=/)
                        line = line " " $i
                print "slurm-test:" line
            }' >&2
        done
    fi
    for f in "$work"/slurmctld.log "$work"/slurmd.log /var/log/munge/munged.log; do
        [[ -s $f ]] || continue
        echo "slurm-test: ---- last lines of $f ----" >&2
        tail -n 40 "$f" >&2
    done
}

cleanup() {
    local rc=$? ok=1 i
    trap - ERR
    set +e
    if ((rc != 0 && installed)); then
        [[ -z $failed_at ]] || echo "slurm-test: failed at $failed_at (exit status $rc)" >&2
        show_logs
    fi
    if alive "$slurmctld_pid"; then
        # Jobs still queued or running (after a failure) are cancelled first.
        if [[ -n $array_job_id ]]; then
            scancel "$array_job_id" ${merge_job_id:+"$merge_job_id"} 2>/dev/null
            for ((i = 0; i < 150; i++)); do
                [[ -z $(squeue -h -o %i 2>/dev/null) ]] && break
                sleep 0.1
            done
        fi
    fi
    stop_daemon slurmd "$slurmd_pid" || ok=0
    stop_daemon slurmctld "$slurmctld_pid" || ok=0
    stop_daemon munged "$munged_pid" || ok=0
    if ((conf_written)); then
        if [[ -e $work/slurm.conf.before ]]; then
            mv -f "$work/slurm.conf.before" "$conf"
        else
            rm -f "$conf"
        fi
    fi
    rm -rf "$work"
    if ((rc == 0 && !ok)); then rc=1; fi
    exit "$rc"
}
trap cleanup EXIT
trap 'echo "slurm-test: interrupted" >&2; exit 130' INT
trap 'echo "slurm-test: terminated" >&2; exit 143' TERM

# ---- Slurm and munge from Debian's packages ----
say "installing slurmctld, slurmd, slurm-client and munge (apt-get)"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >"$work/apt.log" 2>&1 || echo "apt-get update failed" >>"$work/apt.log"
if ! apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge \
    >>"$work/apt.log" 2>&1; then
    say "skipped: could not install Slurm from Debian packages"
    exit 0
fi
installed=1
for cmd in munge unmunge munged slurmctld slurmd sbatch sinfo squeue scontrol scancel; do
    command -v "$cmd" >/dev/null || die "'$cmd' is missing after installing the packages"
done
say "$(slurmctld -V), $(munged --version 2>&1 | head -n 1)"

[[ -x $bin ]] || cargo build --release --quiet
[[ -x $bin ]] || die "$bin is missing (run cargo build --release)"

# ---- munged ----
if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged is already running: using it"
else
    key=/etc/munge/munge.key
    if [[ ! -s $key ]]; then
        say "creating $key"
        install -d -o munge -g munge -m 0700 /etc/munge
        (umask 077 && dd if=/dev/urandom of="$key" bs=1 count=1024 status=none)
        chown munge:munge "$key"
        chmod 0400 "$key"
    fi
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
    rm -f /run/munge/munged.pid
    runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/munged.pid \
        || die "munged did not start"
    for ((i = 0; i < 100; i++)); do
        [[ -s /run/munge/munged.pid ]] && break
        sleep 0.1
    done
    munged_pid=$(cat /run/munge/munged.pid 2>/dev/null) || die "munged wrote no pid file"
    munge -n </dev/null | unmunge >/dev/null || die "munged runs (pid $munged_pid) but does not answer"
    say "started munged (pid $munged_pid)"
fi

# ---- slurmctld and slurmd ----
for daemon in slurmctld slurmd; do
    if pids=$(pgrep -x "$daemon"); then
        die "$daemon is already running (pid ${pids//$'\n'/, }); stop it first"
    fi
done
host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$work/state" "$work/spool" "$work/run" "$work/local" /etc/slurm
if [[ -e $conf ]] && ! grep -qxF "$marker" "$conf"; then
    cp -p "$conf" "$work/slurm.conf.before"
fi
conf_written=1
cat >"$conf" <<EOF
$marker
# It is removed (or the one before put back) when the test ends.
ClusterName=photon-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

# Starts daemon $1 (it forks), waits for its pid file $2 and puts the pid
# in variable $3.
start_daemon() {
    local name=$1 pidfile=$2 i pid
    "$name" || die "$name did not start"
    for ((i = 0; i < 100; i++)); do
        [[ -s $pidfile ]] && break
        sleep 0.1
    done
    pid=$(cat "$pidfile" 2>/dev/null) || die "$name wrote no pid file"
    printf -v "$3" %s "$pid"
    alive "$pid" || die "$name (pid $pid) exited just after starting"
    say "started $name (pid $pid)"
}
start_daemon slurmctld "$work/slurmctld.pid" slurmctld_pid
start_daemon slurmd "$work/slurmd.pid" slurmd_pid

state=""
for ((i = 0; i < 600; i++)); do
    state=$(sinfo -h -o %T 2>/dev/null) || state=""
    [[ $state == idle ]] && break
    sleep 0.1
done
[[ $state == idle ]] || die "node $host is not idle after 60 s (sinfo says '${state:-nothing}')"
say "node $host is idle ($cpus CPUs)"

# ---- the split render ----
# Terminal state of job $1 (all its records: one per array task), or "".
job_states() {
    scontrol show job -o "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2
}
cd "$work/run"
start=$SECONDS
submitted=$(PHOTON_RENDER=$bin SCENE=$scene PASSES=$passes TASKS=$tasks OUT_DIR=parts \
    OUTPUT=merged.exr RENDER_FLAGS="${flags[*]}" "$root/scripts/slurm/submit.sh") \
    || die "scripts/slurm/submit.sh failed"
array_job_id=$(sed -n 's/^array_job_id=\([0-9]*\)$/\1/p' <<<"$submitted")
merge_job_id=$(sed -n 's/^merge_job_id=\([0-9]*\)$/\1/p' <<<"$submitted")
[[ -n $array_job_id && -n $merge_job_id ]] || die "submit.sh printed no job ids: $submitted"
say "submitted array job $array_job_id ($tasks tasks of $passes passes) and merge job $merge_job_id"

merge_state=""
while :; do
    merge_state=$(job_states "$merge_job_id")
    case $merge_state in
        COMPLETED) break ;;
        FAILED | CANCELLED | TIMEOUT | NODE_FAIL | PREEMPTED | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
            die "merge job $merge_job_id ended $merge_state (array tasks: $(job_states "$array_job_id" | tr '\n' ' '))" ;;
        "") die "scontrol knows no job $merge_job_id" ;;
    esac
    if scontrol show job "$merge_job_id" | grep -q 'Reason=DependencyNeverSatisfied'; then
        die "merge job $merge_job_id will never run: an array task failed"
    fi
    ((SECONDS - start < timeout)) || die "merge job $merge_job_id is still $merge_state after $timeout s"
    sleep 0.5
done
cluster_time=$((SECONDS - start))
array_states=$(job_states "$array_job_id" | sort | uniq -c | tr -s ' \n' '  ')
[[ $(job_states "$array_job_id" | grep -cx COMPLETED) == "$tasks" ]] \
    || die "the array tasks did not all complete: $array_states"
for ((t = 0; t < tasks; t++)); do
    [[ -s parts/part-$t.exr ]] || die "array task $t left no parts/part-$t.exr"
done
[[ -s merged.exr ]] || die "the merge job wrote no merged.exr"
say "the cluster rendered $tasks parts and merged them in $cluster_time s"

# ---- the same passes in one local run ----
cd "$work/local"
"$bin" "$scene" "${flags[@]}" --pass-range "0..$passes" -o local-part.exr --quiet \
    || die "the local render failed"
"$bin" merge local-part.exr -o local.exr || die "merging the local part failed"
json=$("$bin" compare "$work/run/merged.exr" local.exr --json) || die "photon-render compare failed"
diff=$(tr -d '\n' <<<"$json" \
    | sed -n 's/.*"max_relative_difference"[[:space:]]*:[[:space:]]*\([-+0-9.eE]*\).*/\1/p')
[[ -n $diff ]] || die "no numeric max_relative_difference in compare's output: $json"
if ! awk -v d="$diff" -v t="$tolerance" 'BEGIN { exit !(d + 0 <= t + 0) }'; then
    die "the merged image differs from the local one: max_relative_difference $diff > $tolerance"
fi
say "passed: merged image equals the local render (max_relative_difference $diff <= $tolerance); $SECONDS s in all"
