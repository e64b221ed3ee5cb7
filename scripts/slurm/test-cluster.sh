#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the test that submits a real sharded sweep
# (tests/command_line/slurm.rs). Run as root on Debian 12 with slurmctld, slurmd, slurm-client and munge
# installed (.ci/run installs them). No systemd: the daemons are started directly, and the
# configuration goes to /etc/slurm/slurm.conf, where sbatch finds it without SLURM_CONF.
#
#   scripts/slurm/test-cluster.sh start   # starts munge, slurmctld and slurmd; waits for idle
#   scripts/slurm/test-cluster.sh stop    # stops them by their PIDs
#
# The recipe's facts (../shared/cluster/slurm-single-node.md): without -N localhost slurmd
# looks for a node named after the host; a RealMemory above the machine's drains the node;
# cgroup plugins fail in containers, so proctrack/linuxproc with task/none.
set -euo pipefail
D=/var/tmp/fre-slurm
CONF=/etc/slurm/slurm.conf

start() {
  mkdir -p "$D/run" "$D/spool" "$D/state" "$D/log" /etc/slurm
  if [[ ! -f /etc/munge/munge.key ]]; then
    mungekey -c -f
    chown munge:munge /etc/munge/munge.key
  fi
  cat > "$CONF" <<CONF
ClusterName=fretest
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MaxArraySize=100001
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmdSpoolDir=$D/spool
StateSaveLocation=$D/state
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  start_munge
  slurmctld -f "$CONF"
  slurmd -f "$CONF" -N localhost
  # Every client call is bounded: a slurmctld that cannot authenticate makes sinfo wait ~50 s
  # per call, which is how an unbounded poll once turned into 40 minutes of CI.
  local deadline=$((SECONDS + 60)) state=
  while ((SECONDS < deadline)); do
    state=$(timeout 5 sinfo -h -o %T 2>/dev/null || true)
    if [[ "$state" == idle ]]; then
      echo "slurm: one node idle ($CONF)"
      return 0
    fi
    # ReturnToService=2 resumes a node that registers; one left down by an earlier run's state
    # is resumed by hand.
    if [[ "$state" == down* || "$state" == drain* ]]; then
      timeout 5 scontrol update NodeName=localhost State=RESUME 2>/dev/null || true
    fi
    sleep 0.5
  done
  {
    echo "slurm: the node did not come up in 60 s (state: '${state:-no answer}')"
    echo "--- munge self-test"
    timeout 5 munge -n 2>&1 | timeout 5 unmunge 2>&1 | head -3 || true
    for log in "$D"/log/slurmctld.log "$D"/log/slurmd.log; do
      echo "--- tail of $log"
      tail -n 15 "$log" 2>/dev/null || true
    done
  } >&2
  return 1
}

# munged, started unless one answers. A socket left by a munged that is gone (a machine
# restored from a snapshot, a killed session) makes every Slurm call fail with "Connection
# refused", so a socket alone is not taken as a running munged.
start_munge() {
  install -d -o munge -g munge -m 0755 /run/munge
  if timeout 5 munge -n 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1; then
    return 0
  fi
  local pidfile=/run/munge/munged.pid
  if [[ -f "$pidfile" ]] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
    kill "$(cat "$pidfile")" 2>/dev/null || true
    sleep 0.5
  fi
  rm -f /run/munge/munge.socket.2 /run/munge/munge.socket.2.lock "$pidfile"
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 20); do
    timeout 5 munge -n 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1 && return 0
    sleep 0.25
  done
  echo "slurm: munged does not answer (see /var/log/munge/munged.log)" >&2
  return 1
}

stop() {
  for pid in "$D/run/slurmd.pid" "$D/run/slurmctld.pid" /run/munge/munged.pid; do
    [[ -f "$pid" ]] && kill "$(cat "$pid")" 2>/dev/null || true
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: $0 start|stop" >&2; exit 2 ;;
esac
