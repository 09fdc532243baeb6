#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, everything in one folder, to
# try submit.sh without a cluster (and what tests/slurm.rs runs):
#
#   deploy/slurm/cluster.sh start DIR   # then: export SLURM_CONF=DIR/slurm.conf
#   deploy/slurm/cluster.sh stop DIR    # cancels its jobs, stops its daemons
#
# Installs slurm-wlm and munge when missing (apt-get; as root, or through
# sudo), then starts munged (its own key and socket in DIR), slurmctld and
# slurmd (on two free ports, this host the one node with every CPU and 90%
# of the memory). Leaves /etc alone and any other Slurm or munge on the
# machine running.
set -euo pipefail
usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
# As root the daemons run as on a real cluster (slurmctld and slurmd as
# root, munged as munge); as another user they all run as that user, who
# is then the only one whose jobs the node can run (as a test wants).
SUDO=""
me=$(id -un)
if [ "$(id -u)" -eq 0 ]; then
  slurm_user=root munge_user=munge
else
  slurm_user=$me munge_user=$me
fi

stop() {
  if [ -f "$dir/slurm.conf" ]; then
    SLURM_CONF="$dir/slurm.conf" scancel --full --quiet --user="$(id -un)" 2>/dev/null || true
  fi
  for pid in slurmd slurmctld munge/munged; do
    f="$dir/$pid.pid"
    if [ -f "$f" ]; then
      p=$(cat "$f")
      kill "$p" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$p" 2>/dev/null || true
      rm -f "$f"
    fi
  done
}

free_port() {
  local p
  for p in $(seq "$1" $(($1 + 200))); do
    if ! ss -Hltn "sport = :$p" 2>/dev/null | grep -q .; then echo "$p"; return; fi
  done
  echo "cluster.sh: no free port from $1" >&2; exit 1
}

case $cmd in
  stop) stop; exit 0 ;;
  start) ;;
  *) usage ;;
esac

missing=()
for p in slurm-wlm munge iproute2; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    if sudo -n true 2>/dev/null; then
      SUDO="sudo -n"
    else
      echo "cluster.sh: ${missing[*]} missing: install them (bash .ci/install does) or run this as root" >&2
      exit 1
    fi
  fi
  echo "cluster.sh: installing ${missing[*]}" >&2
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q >&2
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" >&2
fi
# The packages start their own daemons on the default ports: this cluster
# uses others, so they may run or not.

stop
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
ctld_port=$(free_port 16817)
slurmd_port=$(free_port $((ctld_port + 1)))
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
# munged insists on its key being its user's alone.
rm -f "$dir/munge/munge.key"
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 0400 "$dir/munge/munge.key"
chmod 0755 "$dir/munge"
chown -R "$munge_user:" "$dir/munge"
cat > "$dir/slurm.conf" <<EOF
# A one-node cluster made by deploy/slurm/cluster.sh.
ClusterName=vkwave
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$slurm_user
SlurmdUser=$slurm_user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
as_munge=()
[ "$munge_user" != "$me" ] && as_munge=(runuser -u "$munge_user" --)
"${as_munge[@]}" /usr/sbin/munged --key-file="$dir/munge/munge.key" \
  --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
  --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
slurmctld -f "$dir/slurm.conf"
slurmd -f "$dir/slurm.conf" -N "$host"
export SLURM_CONF="$dir/slurm.conf"
for _ in $(seq 150); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  case $state in idle*) echo "export SLURM_CONF=$dir/slurm.conf"; exit 0 ;; esac
  sleep 0.2
done
echo "cluster.sh: the node did not come up (state '${state:-none}'); logs in $dir/log and $dir/munge" >&2
tail -n 5 "$dir/log/"*.log "$dir/munge/munged.log" >&2 || true
stop
exit 1
