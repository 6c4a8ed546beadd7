#!/usr/bin/env bash
# A single-node SLURM cluster on this machine (Debian's slurm-wlm and munge),
# for the ensemble's SLURM executor test: installs the packages when
# missing, writes a slurm.conf for this host under $SLURM_DIR, and starts
# munged, slurmctld and slurmd unless they already answer. Prints the
# SLURM_CONF to export. Needs root (or sudo).
set -euo pipefail
SLURM_DIR="${SLURM_DIR:-/tmp/springwing-slurm}"
need_root() {
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then sudo "$@"; else
      echo "slurm-up: '$*' needs root (or sudo)" >&2; exit 1; fi
  else "$@"; fi
}
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "slurm-up: installing slurm-wlm and munge" >&2
  need_root apt-get update -qq
  need_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
mkdir -p "$SLURM_DIR"/{state,spool,log}
host="$(hostname -s)"
cpus="$(nproc)"
mem="$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)"
conf="$SLURM_DIR/slurm.conf"
cat > "$conf" <<CONF
ClusterName=local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$SLURM_DIR/state
SlurmdSpoolDir=$SLURM_DIR/spool
SlurmctldPidFile=$SLURM_DIR/slurmctld.pid
SlurmdPidFile=$SLURM_DIR/slurmd.pid
SlurmctldLogFile=$SLURM_DIR/log/slurmctld.log
SlurmdLogFile=$SLURM_DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  if [ ! -s /etc/munge/munge.key ]; then
    need_root dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  for d in /etc/munge /run/munge /var/lib/munge /var/log/munge; do
    need_root mkdir -p "$d"; need_root chown munge:munge "$d"
  done
  need_root chown munge:munge /etc/munge/munge.key
  need_root chmod 400 /etc/munge/munge.key
  need_root su -s /bin/sh munge -c munged
  munge -n | unmunge >/dev/null
fi
if ! sinfo >/dev/null 2>&1; then
  need_root env SLURM_CONF="$conf" slurmctld
  sleep 1
fi
if ! pgrep -x slurmd >/dev/null; then
  need_root env SLURM_CONF="$conf" slurmd
fi
for _ in $(seq 1 30); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    echo "$conf"
    exit 0
  fi
  sleep 1
done
echo "slurm-up: the node did not become idle; see $SLURM_DIR/log/" >&2
exit 1
