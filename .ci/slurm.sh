#!/usr/bin/env bash
# A real single-node Slurm cluster on localhost (Debian's slurmctld, slurmd,
# munge; no systemd): a small campaign as a 4-task job array with the merge
# job that depends on it, its merged rows compared with a single-machine run.
# The daemons started here are stopped by their pids on exit, also when a
# step fails.
#
# Usage: .ci/slurm.sh BIN (the release build of envelope)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "$1")
work=$(realpath -m target/ci-slurm)
rm -rf "$work"
mkdir -p "$work"

pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do
    kill "$p" 2>/dev/null || true
  done
  for p in "${pids[@]}"; do
    wait "$p" 2>/dev/null || true
  done
  # Job step helpers that slurmd forked end on their own shortly after.
  for _ in $(seq 20); do
    pgrep -x slurmstepd >/dev/null || break
    sleep 0.5
  done
  if [ "$rc" -ne 0 ]; then
    echo "slurm CI failed ($rc); logs:" >&2
    tail -n 40 "$work"/*.out /var/log/slurm/*.log "$work"/out/slurm/logs/* 2>/dev/null >&2 || true
  fi
  exit "$rc"
}
trap cleanup EXIT

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
fi

# munge: the package made the user and the key, not the run folder.
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown munge:munge /run/munge /var/lib/munge /var/log/munge /etc/munge/munge.key
chmod 0755 /run/munge
chmod 0600 /etc/munge/munge.key
setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground --force >"$work/munged.out" 2>&1 &
pids+=($!)

# slurm.conf for one node on localhost with this machine's hardware.
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
chown slurm:slurm /var/spool/slurmctld /var/log/slurm
hw=$(slurmd -C | head -n 1 | sed -e 's/^NodeName=[^ ]*/NodeName=localhost NodeAddr=127.0.0.1/')
cat > /etc/slurm/slurm.conf <<EOF
ClusterName=ci
SlurmctldHost=localhost
SlurmUser=slurm
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.txt
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
$hw State=UNKNOWN
PartitionName=ci Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
# Wait for munge's socket before the daemons need it.
for _ in $(seq 50); do
  [ -S /run/munge/munge.socket.2 ] && break
  sleep 0.1
done
slurmctld -D -i >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost >"$work/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -q idle; then
    break
  fi
  sleep 1
done
sinfo

# sbatch --wait polls slowly: poll squeue until the jobs $1 (ids, comma
# separated) have left it, for at most $2 s.
wait_jobs() {
  for _ in $(seq "$2"); do
    if [ -z "$(squeue -h -j "$1" 2>/dev/null)" ]; then
      return 0
    fi
    sleep 1
  done
  echo "jobs $1 still queued after $2 s" >&2
  squeue >&2
  return 1
}

# The campaign, small: as a 4-task array plus merge, and on one machine.
sets=(--set campaign.samples=240 --set campaign.chunk_size=20 --set simulation.max_time_s=2.5)
"$bin" slurm --config configs/mars.toml "${sets[@]}" --tasks 4 --cpus-per-task 1 \
  --time 00:10:00 --out "$work/out" --submit | tee "$work/submit.txt"
array=$(sed -n 's/^array job: //p' "$work/submit.txt")
merge=$(sed -n 's/^merge job: //p' "$work/submit.txt")
"$bin" --config configs/mars.toml "${sets[@]}" --quiet --out "$work/single" >/dev/null
wait_jobs "$array,$merge" 300
test -s "$work/out/runs.parquet"
test -s "$work/out/envelope.parquet"
# The merge job ran the [[boundary]] tables too.
test -s "$work/out/boundary.parquet"
python3 - "$work/out/runs.parquet" "$work/single/runs.parquet" <<'EOF'
import sys

import pyarrow.parquet as pq

merged = pq.read_table(sys.argv[1])
single = pq.read_table(sys.argv[2])
assert merged.num_rows == single.num_rows == 240, (merged.num_rows, single.num_rows)
assert merged.schema.equals(single.schema, check_metadata=False)
# pandas' equals treats NaN in the same place as equal (Arrow's does not).
assert merged.to_pandas().equals(single.to_pandas()), "merged Slurm rows differ from the single-machine run"
print(f"slurm ok: {merged.num_rows} rows from a 4-task array equal the single-machine run")
EOF

# A subset-simulation campaign: each level a 2-task array after the level
# before, then the estimates job; its rows and estimates equal a
# single-machine run's.
subset_sets=(--set campaign.method=subset --set campaign.subset.samples_per_level=100
  --set campaign.subset.max_levels=2 --set simulation.max_time_s=1.5
  --set 'campaign.subset.modes=["any_failure", "tip_over"]')
"$bin" slurm --config configs/mars.toml "${subset_sets[@]}" --tasks 2 --cpus-per-task 1 \
  --time 00:10:00 --out "$work/subset" --submit | tee "$work/subset.txt"
levels=$(sed -n 's/^level jobs: //p' "$work/subset.txt")
subset=$(sed -n 's/^subset job: //p' "$work/subset.txt")
"$bin" --config configs/mars.toml "${subset_sets[@]}" --quiet --out "$work/subset-single" >/dev/null
wait_jobs "$levels,$subset" 600
test -s "$work/subset/reliability.parquet"
test -s "$work/subset/levels/any_failure/level_0/shard_2_of_2.parquet"
# tip_over takes a conditional level here (any_failure closes at level 0).
test -s "$work/subset/levels/tip_over/level_1/shard_2_of_2.parquet"
python3 - "$work/subset" "$work/subset-single" <<'EOF'
import sys

import pyarrow.parquet as pq

cluster, single = (sys.argv[1], sys.argv[2])
for table in ["runs.parquet", "reliability.parquet"]:
    a = pq.read_table(f"{cluster}/{table}").to_pandas()
    b = pq.read_table(f"{single}/{table}").to_pandas()
    assert a.equals(b), f"{table}: the level arrays differ from the single-machine run"
print(f"slurm ok: a subset campaign's levels as 2-task arrays give the single-machine rows and estimates")
EOF
