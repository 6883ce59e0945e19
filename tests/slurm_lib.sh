# shellcheck shell=bash disable=SC2034 # SLURM_WHY is read by the sourcing script
# A private one-node Slurm for tests (tests/test_slurm.sh): sourced, not run.
#
#   slurm_start DIR   installs Debian's slurm-wlm and munge when missing (apt-get, as root),
#                     writes DIR/slurm.conf (this host's short name as the one node, 2 CPUs,
#                     proctrack/linuxproc, task/none, select/cons_tres with CR_CPU, no
#                     accounting, jobcomp/filetxt into DIR/jobcomp.txt, free ports of its
#                     own), starts munged (own key and socket in DIR), slurmctld and slurmd
#                     with SLURM_CONF=DIR/slurm.conf (exported), and waits until sinfo shows
#                     the node idle.  Returns 1 with the reason in SLURM_WHY when it
#                     cannot (not root, no packages, a daemon that does not start).
#   slurm_stop        stops exactly the daemons slurm_start started (their pid files in DIR),
#                     each by its pid; safe to call twice, and when nothing was started.
#
# Nothing outside DIR is written, except the packages installed.

SLURM_DIR=
SLURM_WHY=""

# free_port: a TCP port nobody listens on now (the kernel's pick for an ephemeral bind)
_slurm_free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2> /dev/null ||
        shuf -i 20000-60000 -n 1
}

_slurm_install() {
    local missing=() p
    for p in slurm-wlm munge; do
        dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    [ ${#missing[@]} -gt 0 ] || return 0
    [ "$(id -u)" = 0 ] || { SLURM_WHY="${missing[*]} not installed and not root to install"; return 1; }
    command -v apt-get > /dev/null 2>&1 || { SLURM_WHY="${missing[*]} not installed and no apt-get"; return 1; }
    echo "# installing ${missing[*]} (apt-get)"
    mkdir -p "$SLURM_DIR"
    # a machine whose package lists are old or absent needs an update first
    if ! DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300 install -y -q \
        --no-install-recommends "${missing[@]}" > "$SLURM_DIR/apt.log" 2>&1 &&
        ! { apt-get -o DPkg::Lock::Timeout=300 update -q >> "$SLURM_DIR/apt.log" 2>&1 &&
            DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300 install -y -q \
                --no-install-recommends "${missing[@]}" >> "$SLURM_DIR/apt.log" 2>&1; }; then
        SLURM_WHY="apt-get install ${missing[*]} failed: $(tail -n 1 "$SLURM_DIR/apt.log")"
        return 1
    fi
}

# _slurm_pid FILE: the pid in FILE when that process is alive
_slurm_pid() {
    local p
    p=$(cat "$1" 2> /dev/null) || return 1
    [[ $p =~ ^[0-9]+$ ]] && kill -0 "$p" 2> /dev/null && echo "$p"
}

slurm_start() {
    SLURM_DIR=$1
    local d=$SLURM_DIR host p1 p2
    [ "$(id -u)" = 0 ] || { SLURM_WHY="not root: slurmd must run as root to start jobs"; return 1; }
    _slurm_install || return 1
    for p in munged mungekey slurmctld slurmd sbatch sinfo; do
        command -v "$p" > /dev/null 2>&1 || [ -x "/usr/sbin/$p" ] ||
            { SLURM_WHY="$p not found after installing"; return 1; }
    done
    host=$(hostname -s)
    mkdir -p "$d/munge" "$d/state" "$d/spool"
    chmod 700 "$d/munge"
    # munge: a key of our own, the socket in DIR (slurm finds it through AuthInfo)
    dd if=/dev/urandom of="$d/munge.key" bs=1024 count=1 status=none
    chmod 600 "$d/munge.key"
    if ! /usr/sbin/munged --socket="$d/munge/socket" --key-file="$d/munge.key" \
        --pid-file="$d/munged.pid" --log-file="$d/munged.log" --seed-file="$d/munge.seed" \
        --force > "$d/munged.out" 2>&1; then
        SLURM_WHY="munged did not start: $(tail -n 2 "$d/munged.out" "$d/munged.log" 2> /dev/null | tr '\n' ' ')"
        return 1
    fi
    p1=$(_slurm_free_port)
    p2=$(_slurm_free_port)
    [ "$p1" != "$p2" ] || p2=$((p1 + 1))
    cat > "$d/slurm.conf" << EOF
# a one-node Slurm of tests/slurm_lib.sh
ClusterName=rheodtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$p1
SlurmdPort=$p2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$d/munge/socket
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$d/jobcomp.txt
ReturnToService=2
KillWait=15
MinJobAge=600
SchedulerParameters=sched_interval=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF=$d/slurm.conf
    /usr/sbin/slurmctld -c > "$d/slurmctld.out" 2>&1 ||
        { SLURM_WHY="slurmctld did not start: $(tail -n 2 "$d/slurmctld.log" 2> /dev/null | tr '\n' ' ')"; return 1; }
    /usr/sbin/slurmd > "$d/slurmd.out" 2>&1 ||
        { SLURM_WHY="slurmd did not start: $(tail -n 2 "$d/slurmd.log" 2> /dev/null | tr '\n' ' ')"; return 1; }
    for _ in $(seq 120); do
        [ "$(sinfo -h -n "$host" -o %t 2> /dev/null)" = idle ] && return 0
        sleep 0.5
    done
    SLURM_WHY="the node did not become idle in 60 s: $(sinfo -h -o '%t %E' 2>&1 | head -n 1); $(tail -n 2 "$d/slurmd.log" 2> /dev/null | tr '\n' ' ')"
    return 1
}

slurm_stop() {
    [ -n "$SLURM_DIR" ] || return 0
    local f p
    for f in slurmd slurmctld munged; do
        p=$(_slurm_pid "$SLURM_DIR/$f.pid") || continue
        kill -TERM "$p" 2> /dev/null
        for _ in $(seq 100); do
            kill -0 "$p" 2> /dev/null || break
            sleep 0.1
        done
        kill -KILL "$p" 2> /dev/null
    done
    SLURM_DIR=
}
