#!/usr/bin/env bash
# A sweep through a real Slurm: starts munged, slurmctld and slurmd for this host alone, all
# in a fresh temporary directory (nothing in /etc, /run or /var), submits the job array that
# `fours sweep --slurm 4` writes (four shards, then the merge job that task 0 submits), and
# checks the merged table equals the local sweep's byte for byte.
#
#   tests/slurm/run.sh FOURS_BINARY SWEEP_FILE    (as root; installs slurm-wlm and munge if
#                                                  missing; exit 77: skipped, with the reason)
#
# FOURS_SLURM_TIMEOUT: seconds to wait for the jobs (default 900).
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 FOURS_BINARY SWEEP_FILE" >&2
  exit 2
fi
started=$SECONDS
timeout=${FOURS_SLURM_TIMEOUT:-900}
shards=4

skip() {
  echo "slurm test skipped: $*"
  exit 77
}

[ -x "$1" ] || { echo "slurm test: $1 is not an executable" >&2; exit 2; }
[ -f "$2" ] || { echo "slurm test: $2 is not a file" >&2; exit 2; }
sweep=$2
name=$(basename "$sweep" .toml)

# The daemons live in sbin, which a non-login PATH may lack.
PATH=$PATH:/usr/local/sbin:/usr/sbin:/sbin
tools=(sbatch squeue sinfo scontrol scancel slurmctld slurmd munged munge unmunge)
missing() {
  local t
  for t in "${tools[@]}"; do command -v "$t" > /dev/null || printf '%s ' "$t"; done
}

# slurmd must run as root to start jobs.
[ "$(id -u)" = 0 ] || skip "needs root to run slurmd (running as $(id -un))"
if [ -n "$(missing)" ]; then
  command -v apt-get > /dev/null || skip "$(missing)not installed and no apt-get to install slurm-wlm and munge"
  echo "slurm: installing slurm-wlm and munge (missing: $(missing))"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge; } \
    > /tmp/fours-slurm-apt.log 2>&1; then
    tail -n 20 /tmp/fours-slurm-apt.log
    skip "apt-get install slurm-wlm munge failed (log: /tmp/fours-slurm-apt.log)"
  fi
  [ -z "$(missing)" ] || skip "still missing after installing slurm-wlm and munge: $(missing)"
fi

# Settings from the caller's environment would change what sbatch, squeue and the job script
# do (the job script honours FOURS): the test runs with none.
while read -r var; do unset "$var"; done < <(compgen -e | grep -E '^(SLURM_|SBATCH_|SQUEUE_|SINFO_|SCONTROL_|SCANCEL_|SALLOC_|SRUN_)|^FOURS$' || true)

tmp=$(mktemp -d -t fours-slurm.XXXXXX)
# munged wants every directory above its socket searchable by all.
chmod 0711 "$tmp"
mkdir -m 0755 "$tmp/munge"
mkdir "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/bin"
conf=$tmp/slurm.conf
pids=()
names=()
daemons_up=false

# Everything a failure needs to be understood.
diagnose() {
  set +e
  echo "---- squeue -t all"
  squeue -t all -o '%.12i %.20j %.12T %.8M %R' 2>&1
  echo "---- scontrol show job"
  scontrol show job 2>&1
  local f
  for f in "$tmp"/out/*.out "$tmp"/log/*; do
    [ -f "$f" ] || continue
    # slurmctld -D and slurmd -D copy their log file to stderr.
    [[ $f == *.out && -s ${f%.out}.log ]] && continue
    echo "---- $f (last 60 lines)"
    tail -n 60 "$f"
  done
}

fail() {
  echo "slurm test FAILED: $*" >&2
  diagnose >&2
  echo "slurm test FAILED: $*" >&2
  exit 1
}

alive() { kill -0 "$1" 2> /dev/null; }

cleanup() {
  local rc=$? i pid p stray=false
  set +e
  trap - EXIT INT TERM
  # Jobs still queued or running would leave slurmstepd and their processes behind.
  if $daemons_up && [ -n "$(squeue -h -o %i 2> /dev/null)" ]; then
    echo "slurm: cancelling the jobs left"
    scancel --user="$(id -un)" 2> /dev/null
    for _ in $(seq 30); do [ -z "$(squeue -h -o %i 2> /dev/null)" ] && break; sleep 1; done
  fi
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid=${pids[$i]}
    alive "$pid" || continue
    kill -TERM "$pid" 2> /dev/null
    for _ in $(seq 100); do alive "$pid" || break; sleep 0.1; done
    if alive "$pid"; then
      echo "slurm: ${names[$i]} ($pid) ignored TERM, killing it"
      kill -KILL "$pid" 2> /dev/null
    fi
    wait "$pid" 2> /dev/null
  done
  # Any process still carrying this test's SLURM_CONF was started by this cluster
  # (slurmstepd, a job's fours): nothing else knows that path.
  unset SLURM_CONF
  for p in /proc/[0-9]*; do
    pid=${p#/proc/}
    if grep -qzxF "SLURM_CONF=$conf" "$p/environ" 2> /dev/null; then
      echo "slurm: killing stray process $pid: $(tr '\0' ' ' < "$p/cmdline" 2> /dev/null)"
      kill -KILL "$pid" 2> /dev/null
      stray=true
    fi
  done
  if $stray; then
    echo "slurm test FAILED: processes of the cluster outlived it (killed above)" >&2
    [ "$rc" != 0 ] || rc=1
  fi
  if [ "$rc" = 0 ]; then
    rm -rf "$tmp"
  else
    echo "slurm: kept $tmp (configuration, logs, job outputs)" >&2
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# A copy, so that a rebuild of the binary during the test changes nothing.
cp "$1" "$tmp/bin/fours"
fours=$tmp/bin/fours

host=$(uname -n)
host=${host%%.*}
cpus=$(nproc)
[ "$cpus" -le 2 ] || cpus=2

# Two free ports away from Slurm's defaults (6817, 6818), so a Slurm already on this host is
# left alone.
port_used() { timeout 2 bash -c "exec 3<> /dev/tcp/127.0.0.1/$1" 2> /dev/null; }
ctld_port=
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 20000))
  if ! port_used "$p" && ! port_used $((p + 1)); then
    ctld_port=$p
    break
  fi
done
[ -n "$ctld_port" ] || fail "no two free TCP ports found"
slurmd_port=$((ctld_port + 1))

cat > "$conf" << EOF
# A single-node cluster for tests/slurm/run.sh, all of its state in $tmp.
ClusterName=fours-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: a container or CI runner may not delegate them.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# Trust the node's line below rather than drain it over the machine's real size.
SlurmdParameters=config_overrides
ReturnToService=2
# Finished jobs stay listed (squeue -t all) for the test to read their states.
MinJobAge=3600
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 NodeHostname=$host CPUs=$cpus RealMemory=256 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$conf

# munge: a key of its own, the socket named in AuthInfo.
if command -v mungekey > /dev/null; then
  mungekey --create --keyfile="$tmp/munge/munge.key"
else
  head -c 1024 /dev/urandom > "$tmp/munge/munge.key"
fi
chmod 0400 "$tmp/munge/munge.key"

echo "slurm: starting munged, slurmctld, slurmd for $host ($cpus CPUs, ports $ctld_port/$slurmd_port) in $tmp"
munged --foreground --socket="$tmp/munge/munge.socket" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed" > "$tmp/log/munged.out" 2>&1 &
pids+=($!)
names+=(munged)
for _ in $(seq 100); do
  [ -S "$tmp/munge/munge.socket" ] && break
  alive "${pids[0]}" || break
  sleep 0.1
done
munge -n -S "$tmp/munge/munge.socket" 2> /dev/null | unmunge -S "$tmp/munge/munge.socket" > /dev/null 2>&1 \
  || fail "munged did not come up"

slurmctld -D -f "$conf" > "$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
names+=(slurmctld)
slurmd -D -f "$conf" -N "$host" > "$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
names+=(slurmd)
daemons_up=true

state=
for _ in $(seq 120); do
  for i in "${!pids[@]}"; do
    alive "${pids[$i]}" || fail "${names[$i]} exited while starting"
  done
  state=$(sinfo -h -n "$host" -o %t 2> /dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || fail "node $host not idle after 60 s (sinfo says '${state:-nothing}')"
echo "slurm: node $host idle after $((SECONDS - started)) s"

# The job script, as a user would make it.
echo "slurm: fours sweep $sweep --slurm $shards --out $tmp/out"
"$fours" sweep "$sweep" --slurm "$shards" --out "$tmp/out" > "$tmp/log/fours-slurm.out" 2>&1 \
  || { cat "$tmp/log/fours-slurm.out"; fail "fours sweep --slurm $shards failed"; }
sed 's/^/  | /' "$tmp/log/fours-slurm.out"
script=$tmp/out/$name.slurm.sh
[ -f "$script" ] || fail "fours sweep --slurm wrote no $script"
grep -qF "sbatch $script" "$tmp/log/fours-slurm.out" \
  || fail "fours sweep --slurm did not print the command to submit its script (sbatch $script)"

job=$(sbatch --parsable "$script") || fail "sbatch $script failed"
job=${job%%;*}
echo "slurm: submitted job array $job"

# Every job in this private cluster is ours: the array's tasks and the merge task 0 submits.
active='^(PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|REQUEUE_HOLD|REQUEUE_FED|RESIZING|SIGNALING|STAGE_OUT|STOPPED|RESV_DEL_HOLD)$'
deadline=$((SECONDS + timeout))
last=
last_print=$SECONDS
while :; do
  listing=$(squeue -h -t all -o '%i %j %T %r') || fail "squeue failed"
  summary=$(awk '{print $3}' <<< "$listing" | sort | uniq -c | awk '{printf "%s %s, ", $1, $2}')
  summary=${summary%, }
  if [ "$summary" != "$last" ] || [ $((SECONDS - last_print)) -ge 60 ]; then
    echo "slurm: $((SECONDS - started)) s: ${summary:-no jobs}"
    last=$summary
    last_print=$SECONDS
  fi
  # A job that can never run, or is held after a failed launch, would only wait out the clock.
  stuck=$(awk '$3 == "PENDING" && $4 ~ /DependencyNeverSatisfied|[Hh]eld|Invalid/' <<< "$listing")
  [ -z "$stuck" ] || fail "a job cannot run: $stuck"
  if ! awk '{print $3}' <<< "$listing" | grep -qE "$active"; then
    # Task 0 submits the merge before its own shard, so by now it is listed, or failed to be.
    awk -v merge="$name-merge" '$2 == merge' <<< "$listing" | grep -q . \
      || fail "the array finished but no merge job was submitted (task 0 submits it)"
    break
  fi
  [ "$SECONDS" -lt "$deadline" ] || fail "jobs not finished after $timeout s"
  sleep 1
done
bad=$(awk '$3 != "COMPLETED"' <<< "$listing")
[ -z "$bad" ] || fail "jobs did not complete: $bad"
tasks=$(awk -v job="$job" 'index($1, job "_") == 1' <<< "$listing" | wc -l)
[ "$tasks" = "$shards" ] || fail "$tasks array tasks listed, not $shards"
[ -f "$tmp/out/$name.csv" ] || fail "the merge job completed but wrote no $tmp/out/$name.csv"
echo "slurm: $shards shards and the merge completed after $((SECONDS - started)) s"

"$fours" sweep "$sweep" --out "$tmp/local" > "$tmp/log/fours-local.out" 2>&1 \
  || { cat "$tmp/log/fours-local.out"; fail "the local sweep failed"; }
if ! cmp "$tmp/out/$name.csv" "$tmp/local/$name.csv"; then
  diff -u "$tmp/local/$name.csv" "$tmp/out/$name.csv" | head -n 40 || true
  fail "the merged table differs from the local sweep's"
fi
rows=$(($(wc -l < "$tmp/out/$name.csv") - 1))
echo "slurm: merged table of $rows rows equals the local sweep's byte for byte ($((SECONDS - started)) s)"
