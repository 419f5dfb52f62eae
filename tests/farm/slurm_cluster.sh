# slurm_cluster.sh: a throw-away, single-node Slurm cluster on localhost, for tests.
#
#   source tests/farm/slurm_cluster.sh
#   trap slurm_cluster_stop EXIT
#   slurm_cluster_start "$(mktemp -d)"     # munged, slurmctld, slurmd; exports SLURM_CONF
#   sbatch --array=1-4 --wait --wrap hostname
#   slurm_cluster_stop                     # safe to call again (the trap does)
#
# The daemons and a watchdog (which ends them if the calling shell dies without its trap) are
# children of the calling shell: wait for specific pids (`wait "$pid"`), a bare `wait` never returns.
#
# Everything the cluster writes lives in the given directory: the munge key, socket, pid, seed and
# log files, slurm.conf, the controller's state, the node's spool, the daemons' logs. Nothing under
# /etc, /run or /var is used, so it runs next to (and does not disturb) a system Slurm or munge.
# Made for containers without systemd or usable cgroups: processes are tracked through /proc
# (proctrack/linuxproc), tasks are not bound (task/none), nothing is accounted. The node has
# max(2, nproc) CPUs, one-CPU jobs share it (cons_tres, CR_CPU), so array tasks run side by side.
#
# Needs the Debian packages slurm-wlm (slurmctld, slurmd, the client commands) and munge; root,
# as the daemons run as root (SlurmUser=root) and jobs as the submitting user.
#
# Settings (environment, optional): SLURM_CLUSTER_PORT (first port tried for slurmctld, default
# 16817; the next free ports are used), SLURM_CLUSTER_TIMEOUT (seconds to wait for the node to be
# idle, default 60). After a start: SLURM_CONF, SLURM_CLUSTER_DIR, SLURM_CLUSTER_NODE.
#
# slurm_cluster_logs prints every daemon log (slurm_cluster_start does so itself when it fails).

SLURM_CLUSTER_DIR="${SLURM_CLUSTER_DIR:-}"
SLURM_CLUSTER_NODE="${SLURM_CLUSTER_NODE:-}"
_slurm_cluster_pids=()        # munged slurmctld slurmd (and the watchdog), in start order
_slurm_cluster_watchdog=""

_slurm_cluster_say() { echo "slurm_cluster: $*" >&2; }

# True when something listens on TCP PORT (any address) or accepts connections on 127.0.0.1:PORT.
_slurm_cluster_port_busy() {
  local port="$1"
  if command -v ss >/dev/null 2>&1 && [ -n "$(ss -Htln "( sport = :$port )" 2>/dev/null)" ]; then
    return 0
  fi
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null
}

# The first free port at or after $1 that is not in the rest of the arguments.
_slurm_cluster_free_port() {
  local port="$1" taken
  shift
  while [ "$port" -lt 65000 ]; do
    taken=0
    for used in "$@"; do [ "$used" = "$port" ] && taken=1; done
    if [ "$taken" = 0 ] && ! _slurm_cluster_port_busy "$port"; then
      echo "$port"
      return 0
    fi
    port=$((port + 1))
  done
  return 1
}

# Every log of the cluster, with a header each; to stderr.
slurm_cluster_logs() {
  local dir="${1:-$SLURM_CLUSTER_DIR}" log
  [ -n "$dir" ] && [ -d "$dir/log" ] || return 0
  for log in "$dir"/log/*; do
    [ -f "$log" ] || continue
    echo "===== ${log#"$dir"/} =====" >&2
    tail -n 200 "$log" >&2 || true
  done
  local -a pids=()
  [ -f "$dir/pids" ] && read -r -a pids <"$dir/pids"
  if [ ${#pids[@]} -ge 2 ] && _slurm_cluster_alive "${pids[1]}" && [ -f "$dir/slurm.conf" ]; then
    echo "===== sinfo / squeue =====" >&2
    SLURM_CONF="$dir/slurm.conf" timeout 5 sinfo -N -l >&2 2>&1 || true
    SLURM_CONF="$dir/slurm.conf" timeout 5 squeue -a -l -t all >&2 2>&1 || true
  fi
}

_slurm_cluster_alive() { [ -n "$1" ] && kill -0 "$1" 2>/dev/null; }

# Waits up to $2 seconds (default 10) for process $1 to be gone.
_slurm_cluster_wait_gone() {
  local pid="$1" tenths=$((${2:-10} * 10))
  while [ "$tenths" -gt 0 ] && _slurm_cluster_alive "$pid"; do
    # A zombie is gone; reap it if it is our child.
    if [ "$(sed 's/.*) //' "/proc/$pid/stat" 2>/dev/null | cut -c1)" = Z ]; then
      wait "$pid" 2>/dev/null || true
      return 0
    fi
    sleep 0.1
    tenths=$((tenths - 1))
  done
  ! _slurm_cluster_alive "$pid"
}

# Processes whose environment carries this cluster's tag: slurmstepd (slurmd's environment) and
# whatever a stepd left behind.
_slurm_cluster_tagged_pids() {
  local tag="SLURM_CLUSTER_TAG=$1" env pid
  for env in /proc/[0-9]*/environ; do
    pid="${env#/proc/}"
    pid="${pid%/environ}"
    [ "$pid" = "$$" ] || [ "$pid" = "${BASHPID:-$$}" ] && continue
    if { tr '\0' '\n' <"$env"; } 2>/dev/null | grep -qxF "$tag"; then echo "$pid"; fi
  done
}

# The stop itself, also run by the watchdog: cancel jobs, stop slurmd, slurmctld, munged, then kill
# anything tagged with the cluster that is left.
_slurm_cluster_teardown() {
  local dir="$1" pid names i
  [ -n "$dir" ] || return 0
  local -a pids=()
  [ -f "$dir/pids" ] && read -r -a pids <"$dir/pids"
  # Jobs first, while slurmctld and slurmd can still end them cleanly (KillWait is short).
  if [ -f "$dir/slurm.conf" ] && [ ${#pids[@]} -ge 3 ] && _slurm_cluster_alive "${pids[1]}"; then
    SLURM_CONF="$dir/slurm.conf" timeout 10 scancel --full --quiet --user="$(id -un)" 2>/dev/null || true
    for i in $(seq 50); do
      [ -z "$(SLURM_CONF="$dir/slurm.conf" timeout 5 squeue -h -t R,CG,PD -o %i 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  # Then the daemons, newest first: TERM, then KILL.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid="${pids[i]}"
    _slurm_cluster_alive "$pid" || continue
    kill -TERM "$pid" 2>/dev/null || true
  done
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid="${pids[i]}"
    if ! _slurm_cluster_wait_gone "$pid" 10; then
      kill -KILL "$pid" 2>/dev/null || true
      _slurm_cluster_wait_gone "$pid" 5 || true
    fi
  done
  # Left-overs: slurmstepd processes (they outlive slurmd by design) and their children.
  for pid in $(_slurm_cluster_tagged_pids "$dir"); do
    kill -KILL "$pid" 2>/dev/null || true
  done
  rm -f "$dir/pids"
}

# slurm_cluster_stop: stops what slurm_cluster_start started and waits for it. Safe to call twice,
# or without a start; keeps the directory (its logs) in place.
slurm_cluster_stop() {
  local dir="$SLURM_CLUSTER_DIR"
  [ -n "$dir" ] || return 0
  if [ -n "$_slurm_cluster_watchdog" ]; then
    kill -TERM "$_slurm_cluster_watchdog" 2>/dev/null || true
    wait "$_slurm_cluster_watchdog" 2>/dev/null || true
    _slurm_cluster_watchdog=""
  fi
  _slurm_cluster_teardown "$dir"
  local pid
  for pid in "${_slurm_cluster_pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  _slurm_cluster_pids=()
  return 0
}

# Starts $2... in the background as $1, stdio in log/$1.log (never the caller's stdout: CTest waits
# for every writer of its pipe), tagged with SLURM_CLUSTER_TAG. The pid goes to
# _slurm_cluster_pids and $dir/pids.
_slurm_cluster_spawn() {
  local name="$1"
  shift
  SLURM_CLUSTER_TAG="$SLURM_CLUSTER_DIR" "$@" </dev/null >>"$SLURM_CLUSTER_DIR/log/$name.log" 2>&1 &
  _slurm_cluster_pids+=("$!")
  echo "${_slurm_cluster_pids[*]}" >"$SLURM_CLUSTER_DIR/pids"
}

_slurm_cluster_fail() {
  _slurm_cluster_say "$*"
  slurm_cluster_logs
  return 1
}

# slurm_cluster_start DIR: writes the configuration into DIR (created if missing, should be empty),
# starts the daemons, exports SLURM_CONF and waits until the node is idle. Returns 1 with the logs
# on stderr when the cluster does not come up; the caller's EXIT trap should call slurm_cluster_stop.
slurm_cluster_start() {
  local dir="${1:?usage: slurm_cluster_start DIR}" tool
  for tool in munged slurmctld slurmd sinfo sbatch squeue scancel scontrol; do
    command -v "$tool" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin:/sbin"
    command -v "$tool" >/dev/null 2>&1 ||
      { _slurm_cluster_say "$tool not found (Debian: apt-get install slurm-wlm munge)"; return 1; }
  done
  if [ -n "${_slurm_cluster_pids[*]}" ]; then
    _slurm_cluster_say "a cluster is already running in $SLURM_CLUSTER_DIR"
    return 1
  fi
  mkdir -p "$dir"
  dir="$(cd "$dir" && pwd -P)"
  # munged wants its socket's directories, up to /, searchable by everyone.
  local up="$dir"
  while up="$(dirname "$up")" && [ "$up" != / ]; do
    if [ "$(( 0$(stat -c %a "$up") & 01 ))" = 0 ]; then
      _slurm_cluster_say "$up is not searchable by others (chmod o+x), which munged needs for its socket in $dir"
      return 1
    fi
  done
  SLURM_CLUSTER_DIR="$dir"
  # munged insists on directories (the socket's and the key's, up to /) that only their owner can
  # write and on a socket directory everyone can search.
  chmod 0755 "$dir"
  mkdir -p "$dir/munge" "$dir/log" "$dir/state" "$dir/spool"
  chmod 0755 "$dir/munge" "$dir/spool"
  chmod 0700 "$dir/state"

  local node cpus port_ctld port_d user
  node="$(hostname -s)"
  SLURM_CLUSTER_NODE="$node"
  cpus="$(nproc)"
  [ "$cpus" -ge 2 ] || cpus=2
  port_ctld="$(_slurm_cluster_free_port "${SLURM_CLUSTER_PORT:-16817}")" ||
    { _slurm_cluster_say "no free port for slurmctld"; return 1; }
  port_d="$(_slurm_cluster_free_port $((port_ctld + 1)) "$port_ctld")" ||
    { _slurm_cluster_say "no free port for slurmd"; return 1; }
  user="$(id -un)"

  # munge: its own key, socket, pid, seed and log, so the system's /etc/munge and /run/munge are
  # neither needed nor touched.
  head -c 1024 /dev/urandom >"$dir/munge/munge.key"
  chmod 0400 "$dir/munge/munge.key"
  local socket="$dir/munge/munge.socket"

  cat >"$dir/slurm.conf" <<EOF
# Written by tests/farm/slurm_cluster.sh: a one-node test cluster in $dir.
ClusterName=hftest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port_ctld
SlurmdPort=$port_d
SlurmUser=$user
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
# No SlurmctldLogFile/SlurmdLogFile: in the foreground (-D) the daemons log to stderr, which
# slurm_cluster_start sends to log/slurmctld.log and log/slurmd.log (start-up errors included).
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$dir/plugstack.conf
# No systemd, no cgroups in a container: track processes through /proc, do not bind tasks.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
# One-CPU jobs share the node.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
# A test cluster: come back at once, end cancelled jobs fast.
# MinJobAge: sbatch --wait reports the highest exit code among the array's task records that
# slurmctld still holds when the last task ends (earlier polls stop at the first unfinished
# record, usually the pending part of the array); a task whose record was purged (MinJobAge after
# its end; 0 does not prevent that in 22.05) is reported as success. So keep records an hour.
# The price: sbatch --wait polls after 2, 10, 42 s, then every 32 s (4x while below MinJobAge/2).
MinJobAge=3600
ReturnToService=2
SlurmdParameters=config_overrides
KillWait=2
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
MessageTimeout=10
NodeName=$node NodeAddr=127.0.0.1 NodeHostname=$node CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
  : >"$dir/plugstack.conf"
  export SLURM_CONF="$dir/slurm.conf"
  export SLURM_CLUSTER_DIR SLURM_CLUSTER_NODE

  _slurm_cluster_spawn munged munged --foreground --socket="$socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
    --log-file="$dir/munge/munged.log" --num-threads=4
  local i
  for i in $(seq 100); do
    [ -S "$socket" ] && break
    _slurm_cluster_alive "${_slurm_cluster_pids[0]}" || break
    sleep 0.1
  done
  if ! munge -S "$socket" -n </dev/null 2>"$dir/log/munge-check.err" | unmunge -S "$socket" >/dev/null 2>>"$dir/log/munge-check.err"; then
    _slurm_cluster_fail "munged did not start (socket $socket)"
    return 1
  fi

  # -D: stay in the foreground (we hold the pid); -i: a fresh state directory has nothing to recover.
  _slurm_cluster_spawn slurmctld slurmctld -D -i -f "$SLURM_CONF"
  _slurm_cluster_spawn slurmd slurmd -D -f "$SLURM_CONF" -N "$node"

  # A watchdog ends the cluster if this shell dies without its EXIT trap (SIGKILL, say).
  local shell_pid="$$"
  (
    trap 'exit 0' TERM
    while kill -0 "$shell_pid" 2>/dev/null; do sleep 1; done
    _slurm_cluster_teardown "$dir"
  ) </dev/null >/dev/null 2>&1 &
  _slurm_cluster_watchdog="$!"

  local timeout="${SLURM_CLUSTER_TIMEOUT:-60}" state="" deadline names=(munged slurmctld slurmd)
  deadline=$((SECONDS + timeout))
  while [ "$SECONDS" -lt "$deadline" ]; do
    for i in 0 1 2; do
      _slurm_cluster_alive "${_slurm_cluster_pids[i]}" ||
        { _slurm_cluster_fail "${names[i]} exited during start-up"; return 1; }
    done
    state="$(timeout 10 sinfo -h -N -n "$node" -o %T 2>/dev/null || true)"
    if [ "$state" = idle ]; then
      _slurm_cluster_say "up in $dir: node $node ($cpus CPUs) idle, slurmctld :$port_ctld, slurmd :$port_d"
      return 0
    fi
    sleep 0.5
  done
  _slurm_cluster_fail "node $node not idle after ${timeout}s (last state: '${state:-no answer}')"
  return 1
}
