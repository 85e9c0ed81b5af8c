#!/usr/bin/env bash
# Start a one-node SLURM cluster (munged, slurmctld, slurmd) on this machine, as root, without systemd, for the
# sweep test. Prints the folder holding its state on the last line of stdout; stop-local-slurm.sh DIR stops it.
# The same approach as ../shared/tools/start-local-slurm.sh, kept in the repository so a clean clone needs nothing
# outside it: the daemons write their state, logs and pid files under DIR only; /etc/slurm/slurm.conf is written
# for this one node (every CPU, the memory less 1 GiB).
set -euo pipefail
[ "$(id -u)" = 0 ] || { echo "start-local-slurm: needs root" >&2; exit 1; }
for b in slurmctld slurmd munged sbatch sinfo; do
  command -v "$b" >/dev/null || { echo "start-local-slurm: $b missing (apt-get install slurmctld slurmd slurm-client munge, or make deps)" >&2; exit 1; }
done
D="${1:-$(mktemp -d -t kdfem-slurm.XXXXXX)}"
mkdir -p "$D"/{state,spool,log,run} /etc/munge /var/log/munge /run/munge /var/lib/munge
chmod 700 /etc/munge; chmod 711 /var/lib/munge; chmod 755 /run/munge
# munged refuses a missing or group-readable key.
[ -s /etc/munge/munge.key ] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; chmod 400 /etc/munge/munge.key; }
chown -R munge:munge /etc/munge /var/log/munge /run/munge /var/lib/munge 2>/dev/null || true
# A munged that was already running is left to whoever started it; the stop script stops only ours.
if ! pgrep -x munged >/dev/null; then munged --force; touch "$D/run/munged.ours"; fi
HOST=$(hostname -s); CPUS=$(nproc)
MEM=$(( $(awk '/MemTotal/{print $2}' /proc/meminfo) / 1024 - 1024 )); [ "$MEM" -ge 512 ] || MEM=512
mkdir -p /etc/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
# -i: start from no saved state (a crashed earlier run leaves none behind that matters).
slurmctld -i
slurmd
for i in $(seq 1 30); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mix|alloc" && break; sleep 1; done
sinfo -h -o "%P %T %D" >&2
echo "$D"
