#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the test that submits a real sharded sweep
# (tests/slurm.rs). Run as root on Debian 12 with slurmctld, slurmd, slurm-client and munge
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
  install -d -o munge -g munge -m 0755 /run/munge
  [[ -S /run/munge/munge.socket.2 ]] || runuser -u munge -- /usr/sbin/munged
  slurmctld -f "$CONF"
  slurmd -f "$CONF" -N localhost
  for _ in $(seq 50); do
    if [[ "$(sinfo -h -o %T 2>/dev/null)" == idle ]]; then
      echo "slurm: one node idle ($CONF)"
      return 0
    fi
    sleep 0.2
  done
  echo "slurm: the node did not come up; see $D/log/" >&2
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
