#!/usr/bin/env bash
# Stop the one-node cluster start-local-slurm.sh started in DIR, by its pid files only (munged only if it
# started it); waits up to 10 s for the daemons to exit.
set -uo pipefail
D="${1:?usage: stop-local-slurm.sh DIR}"
for f in "$D/run/slurmd.pid" "$D/run/slurmctld.pid"; do
  [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null
done
if [ -e "$D/run/munged.ours" ] && [ -s /run/munge/munged.pid ]; then kill "$(cat /run/munge/munged.pid)" 2>/dev/null; fi
for i in $(seq 1 20); do
  alive=0
  for f in "$D/run/slurmd.pid" "$D/run/slurmctld.pid"; do [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null && alive=1; done
  [ $alive = 0 ] && break; sleep 0.5
done
exit 0
