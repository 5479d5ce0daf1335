#!/usr/bin/env bash
# test-slurm.sh: smoke test of the local Slurm cluster (scripts/slurm-local.sh),
# bounded in time (every wait has a limit; the whole run stays under 3 min).
#
#   1. start the cluster (installs Slurm + munge when missing)
#   2. an array job (4 tasks) and a job depending on it (afterany): wait,
#      check every output file byte for byte
#   3. afterok on a failing job: the dependent is cancelled, not left pending
#   4. a 2-task array of long tasks: scancel one running task, check it is
#      CANCELLED and its process gone, requeue it and check it runs again
#      with SLURM_RESTART_COUNT=1
#   5. artpilot submit: configs/quick-2d.toml and a 2-point sweep through Slurm,
#      byte for byte equal to local `artpilot run`s (metrics.csv but its wall
#      time, generalization.csv, the final model); a second submit while tasks
#      are queued is refused; one task cancelled mid-run (it checkpoints on
#      SIGTERM) and the experiment resubmitted finishes with the same bytes
#   6. stop the cluster (only if this script started it), check it is down
#
# Exits 0 and prints "N passed, 0 failed" when all is well; on the first
# failure prints the reason with the job's and daemons' state, cleans up and
# exits 1. Safe to run twice: each run works in a fresh directory and a
# cluster found running is reused and left running.
#
# Environment: ARTPILOT_SLURM_DIR etc. as for slurm-local.sh;
# ARTPILOT_SLURM_TEST_LIMIT overall seconds for the waits (default 165).
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
CLUSTER="$HERE/slurm-local.sh"
DIR=${ARTPILOT_SLURM_DIR:-/tmp/artpilot-slurm}
T_START=$(date +%s%N)
# every wait below also stops at this overall deadline; start gets 2/3 of
# it. The final stop takes ~1 s more (bounded at ~45 s if daemons hang).
LIMIT=${ARTPILOT_SLURM_TEST_LIMIT:-170}
ROOT=$(cd "$HERE/.." && pwd)
ARTPILOT=${ARTPILOT_BIN:-$ROOT/target/release/artpilot}
DEADLINE=$(($(date +%s) + LIMIT))
PASSED=0
STARTED_BY_US=0
WORK=""
JOBS=()

# until SECONDS: the epoch second at which a wait of SECONDS ends, capped
# by the overall deadline.
until_() {
    local d=$(($(date +%s) + $1))
    [ "$d" -le "$DEADLINE" ] || d=$DEADLINE
    echo "$d"
}

say() { printf '[test-slurm %s] %s\n' "$(date +%H:%M:%S)" "$*"; }
elapsed_ms() { echo $((($(date +%s%N) - $1) / 1000000)); }
secs() { printf '%d.%03d s' $(($1 / 1000)) $(($1 % 1000)); }

cleanup() {
    local rc=$?
    if [ ${#JOBS[@]} -gt 0 ] && [ "$STARTED_BY_US" -eq 0 ] && command -v scancel >/dev/null 2>&1; then
        scancel "${JOBS[@]}" 2>/dev/null || true
    fi
    if [ "$STARTED_BY_US" -eq 1 ]; then
        "$CLUSTER" stop >/dev/null 2>&1 || true
    fi
    if [ -n "$WORK" ] && [ $rc -eq 0 ]; then rm -rf "$WORK"; fi
    exit $rc
}
trap cleanup EXIT

fail() {
    printf '[test-slurm] FAILED: %s\n' "$*" >&2
    {
        echo "--- squeue ---"
        squeue -t all 2>&1 || true
        echo "--- sinfo ---"
        sinfo 2>&1 || true
        local f
        for f in "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log"; do
            if [ -s "$f" ]; then
                echo "--- last lines of $f ---"
                tail -n 10 "$f"
            fi
        done
        [ -z "$WORK" ] || echo "(job files kept in $WORK)"
    } >&2
    printf '%d passed, 1 failed\n' "$PASSED"
    exit 1
}

pass() {
    PASSED=$((PASSED + 1))
    say "ok: $*"
}

job_state() {
    scontrol show job -o "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2 || true
}

# wait_state JOB STATE SECONDS: poll until JOB is in STATE, else fail.
wait_state() {
    local job=$1 want=$2 limit=$3 deadline s=""
    deadline=$(until_ "$limit")
    while [ "$(date +%s)" -lt "$deadline" ]; do
        s=$(job_state "$job")
        [ "$s" = "$want" ] && return 0
        case $s in
            FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
                [ "$want" = "$s" ] || fail "job $job ended $s while waiting for $want: $(scontrol show job -o "$job" 2>&1 | grep -oE 'Reason=\S+|ExitCode=\S+' | tr '\n' ' ')"
                ;;
        esac
        sleep 0.1
    done
    [ "$(date +%s)" -lt "$DEADLINE" ] || fail "overall limit of $LIMIT s reached waiting for job $job to be $want (state: ${s:-unknown})"
    fail "job $job not $want within $limit s (state: ${s:-unknown})"
}

# wait_file PATH SECONDS: poll until PATH is non-empty, else fail.
wait_file() {
    local deadline
    deadline=$(until_ "$2")
    while [ "$(date +%s)" -lt "$deadline" ]; do
        [ -s "$1" ] && return 0
        sleep 0.1
    done
    fail "$1 not written within $2 s"
}

# submit VAR ARGS...: sbatch --parsable ARGS, the job id into VAR, and
# remembered for cleanup.
submit() {
    local var=$1 out
    shift
    out=$(sbatch --parsable "$@" 2>&1) || fail "sbatch $* failed: $out"
    out=${out%%;*}
    case $out in
        '' | *[!0-9]*) fail "sbatch $* printed no job id: $out" ;;
    esac
    JOBS+=("$out")
    printf -v "$var" '%s' "$out"
}

expect_file() {
    local path=$1 want=$2 got
    [ -e "$path" ] || fail "$path missing"
    got=$(cat "$path")
    [ "$got" = "$want" ] || fail "$path holds '$got', expected '$want'"
}

# --- 1. cluster up ------------------------------------------------------------
if "$CLUSTER" status >/dev/null 2>&1; then
    say "cluster already running; reusing it and leaving it running"
else
    STARTED_BY_US=1
    t=$(date +%s%N)
    # bounded: a hanging package download must not hold CI
    timeout --kill-after=5 $((LIMIT * 2 / 3)) "$CLUSTER" start ||
        fail "slurm-local.sh start failed or took over $((LIMIT * 2 / 3)) s"
    say "cluster started in $(secs "$(elapsed_ms "$t")")"
fi
for c in sbatch squeue sinfo scancel scontrol; do
    command -v "$c" >/dev/null || fail "$c not on PATH after start"
done
# the client commands must work with no extra environment
env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin sinfo -h -o '%T' | grep -qE '^(idle|mixed|allocated)$' ||
    fail "sinfo from a clean environment does not show the node up"
pass "cluster up, clients work from a clean environment"

WORK=$(mktemp -d /tmp/artpilot-slurm-test.XXXXXX)
chmod 0755 "$WORK"
TOKEN=$(basename "$WORK")

# --- 2. array + dependent -----------------------------------------------------
t=$(date +%s%N)
submit A --chdir="$WORK" --output="$WORK/array-%A_%a.log" --array=0-3 \
    --wrap "echo \"$TOKEN \$SLURM_ARRAY_TASK_ID\" > $WORK/out.\$SLURM_ARRAY_TASK_ID"
submit D --chdir="$WORK" --output="$WORK/dep.log" --dependency="afterany:$A" \
    --wrap "cat $WORK/out.0 $WORK/out.1 $WORK/out.2 $WORK/out.3 > $WORK/summary"
wait_state "$D" COMPLETED 60
for i in 0 1 2 3; do
    wait_state "${A}_$i" COMPLETED 5
    expect_file "$WORK/out.$i" "$TOKEN $i"
done
expect_file "$WORK/summary" "$(printf '%s 0\n%s 1\n%s 2\n%s 3' "$TOKEN" "$TOKEN" "$TOKEN" "$TOKEN")"
pass "array of 4 + afterany dependent finished and wrote the expected files in $(secs "$(elapsed_ms "$t")")"

# --- 3. afterok on a failing job ------------------------------------------------
t=$(date +%s%N)
submit F --chdir="$WORK" --output="$WORK/fail.log" --wrap 'exit 3'
submit G --chdir="$WORK" --output="$WORK/never.log" --dependency="afterok:$F" --wrap "touch $WORK/never"
wait_state "$F" FAILED 30
wait_state "$G" CANCELLED 30
[ ! -e "$WORK/never" ] || fail "the afterok dependent of a failed job ran"
scontrol show job -o "$G" | grep -q 'Reason=DependencyNeverSatisfied' ||
    fail "dependent cancelled for an unexpected reason: $(scontrol show job -o "$G" | grep -oE 'Reason=\S+')"
pass "afterok dependent of a failed job cancelled (DependencyNeverSatisfied) in $(secs "$(elapsed_ms "$t")")"

# --- 4. cancel a running task, requeue it ---------------------------------------
t=$(date +%s%N)
# two tasks side by side need 2 CPUs; on a 1-CPU node use one task
CPUS=$(sinfo -h -o '%c' | head -n 1)
LAST=1
[ "${CPUS:-1}" -ge 2 ] || LAST=0
submit L --chdir="$WORK" --output="$WORK/long-%a.log" --array=0-$LAST \
    --wrap "echo \"\$\$ \${SLURM_RESTART_COUNT:-0}\" >> $WORK/long.\$SLURM_ARRAY_TASK_ID; sleep 60"
wait_state "${L}_0" RUNNING 30
wait_file "$WORK/long.0" 10
PID=$(cut -d' ' -f1 "$WORK/long.0")
[ -d "/proc/$PID" ] || fail "task ${L}_0 reported pid $PID, which is not running"
t_cancel=$(date +%s%N)
scancel "${L}_0" || fail "scancel ${L}_0 failed"
wait_state "${L}_0" CANCELLED 30
for _ in $(seq 1 100); do
    [ -d "/proc/$PID" ] || break
    sleep 0.1
done
[ ! -d "/proc/$PID" ] || fail "task ${L}_0 is CANCELLED but its shell (pid $PID) still runs"
if [ $LAST -eq 1 ]; then
    [ "$(job_state "${L}_1")" = RUNNING ] || fail "cancelling ${L}_0 disturbed ${L}_1 (now $(job_state "${L}_1"))"
fi
pass "scancel of running task ${L}_0: CANCELLED and its process gone in $(secs "$(elapsed_ms "$t_cancel")")"

t_req=$(date +%s%N)
scontrol requeue "${L}_0" || fail "scontrol requeue ${L}_0 failed"
# a requeued job may start again after AuthInfo cred_expire (10 s) + 1 s
wait_state "${L}_0" RUNNING 40
for _ in $(seq 1 100); do
    [ "$(wc -l <"$WORK/long.0")" -ge 2 ] && break
    sleep 0.1
done
[ "$(sed -n 2p "$WORK/long.0" | cut -d' ' -f2)" = 1 ] ||
    fail "requeued task did not run again with SLURM_RESTART_COUNT=1: $(tr '\n' '|' <"$WORK/long.0")"
pass "cancelled task requeued and running again (restart 1) in $(secs "$(elapsed_ms "$t_req")")"
scancel "$L" || fail "scancel $L failed"
wait_state "${L}_0" CANCELLED 30
[ $LAST -eq 0 ] || wait_state "${L}_1" CANCELLED 30
say "section 4 took $(secs "$(elapsed_ms "$t")")"

# --- 5. artpilot submit -----------------------------------------------------------
[ -x "$ARTPILOT" ] || (cd "$ROOT" && cargo build --release -q -p runner --bin artpilot) ||
    fail "no artpilot binary at $ARTPILOT and building it failed"
t=$(date +%s%N)
QUICK="$ROOT/configs/quick-2d.toml"
# the report job's id from `artpilot submit` output
report_job() { sed -n 's/^submitted report job \([0-9]*\) .*/\1/p' "$1"; }
# same_runs A B LABEL...: every run byte for byte (metrics.csv but its wall time)
same_runs() {
    local a=$1 b=$2 r
    shift 2
    for r in "$@"; do
        [ -f "$b/$r/result.json" ] || fail "$b/$r did not finish"
        cmp -s <(sed 's/,[^,]*$//' "$a/$r/metrics.csv") <(sed 's/,[^,]*$//' "$b/$r/metrics.csv") ||
            fail "$r: metrics.csv differs between $a and $b"
        cmp -s "$a/$r/generalization.csv" "$b/$r/generalization.csv" || fail "$r: generalization.csv differs"
        diff -r "$a/$r/final" "$b/$r/final" >/dev/null || fail "$r: the final model differs"
    done
}
ARMS="DDPG FARTDDPG curiosity-FARTDDPG"
labels() { local p=$1 s=$2 a k; for a in $ARMS; do for k in $s; do echo "$p$a/seed-$k"; done; done; }
"$ARTPILOT" run "$QUICK" --out "$WORK/local" --jobs 2 --quiet >"$WORK/local.log" 2>&1 || fail "local quick-2d run failed: $(tail -n 3 "$WORK/local.log")"
"$ARTPILOT" submit "$QUICK" --out "$WORK/slurm" --time 0:05:00 >"$WORK/submit.log" 2>&1 ||
    fail "artpilot submit failed: $(cat "$WORK/submit.log")"
R=$(report_job "$WORK/submit.log")
[ -n "$R" ] || fail "artpilot submit printed no report job: $(cat "$WORK/submit.log")"
JOBS+=("$R" "$(sed -n 's/^submitted job array \([0-9]*\):.*/\1/p' "$WORK/submit.log")")
if "$ARTPILOT" submit "$QUICK" --out "$WORK/slurm" >"$WORK/again.log" 2>&1; then
    [ "$(job_state "$R")" = COMPLETED ] || fail "a second submit while tasks were queued was not refused: $(cat "$WORK/again.log")"
else
    grep -q "still queued or running" "$WORK/again.log" || fail "second submit refused for another reason: $(cat "$WORK/again.log")"
fi
wait_state "$R" COMPLETED 60
# shellcheck disable=SC2046
same_runs "$WORK/local/quick-2d" "$WORK/slurm/quick-2d" $(labels "" "0 1 2")
[ -f "$WORK/slurm/quick-2d/report.md" ] || fail "the report job wrote no report.md"
"$ARTPILOT" status "$WORK/slurm/quick-2d" | tail -n 1 | grep -q '^9 runs: 9 finished' ||
    fail "artpilot status: $("$ARTPILOT" status "$WORK/slurm/quick-2d" | tail -n 1)"
pass "artpilot submit quick-2d: 9 tasks + report, byte-identical to a local run, in $(secs "$(elapsed_ms "$t")")"

t=$(date +%s%N)
sed 's/^name = "quick-2d"/name = "quick-sweep"/' "$QUICK" >"$WORK/sweep.toml"
printf '\n[sweep.grid]\n"agent.warmup_steps" = [200, 400]\n' >>"$WORK/sweep.toml"
"$ARTPILOT" run "$WORK/sweep.toml" --seeds 1 --out "$WORK/local" --jobs 2 --quiet >"$WORK/local-sweep.log" 2>&1 ||
    fail "local sweep run failed: $(tail -n 3 "$WORK/local-sweep.log")"
"$ARTPILOT" submit "$WORK/sweep.toml" --seeds 1 --out "$WORK/slurm" >"$WORK/submit-sweep.log" 2>&1 ||
    fail "artpilot submit of the sweep failed: $(cat "$WORK/submit-sweep.log")"
R=$(report_job "$WORK/submit-sweep.log")
JOBS+=("$R")
wait_state "$R" COMPLETED 60
# shellcheck disable=SC2046
same_runs "$WORK/local/quick-sweep" "$WORK/slurm/quick-sweep" $(labels warmup_steps-200/ 0) $(labels warmup_steps-400/ 0)
[ -f "$WORK/slurm/quick-sweep/sweep.md" ] || fail "the report job wrote no sweep.md"
pass "artpilot submit of a 2-point sweep: 6 tasks, byte-identical to a local run, in $(secs "$(elapsed_ms "$t")")"

t=$(date +%s%N)
LONG=(--seeds 1 --steps 100000)
"$ARTPILOT" submit "$QUICK" "${LONG[@]}" --out "$WORK/cancel" >"$WORK/submit-long.log" 2>&1 ||
    fail "artpilot submit (long) failed: $(cat "$WORK/submit-long.log")"
R=$(report_job "$WORK/submit-long.log")
A=$(sed -n 's/^submitted job array \([0-9]*\):.*/\1/p' "$WORK/submit-long.log")
JOBS+=("$R" "$A")
RUN="$WORK/cancel/quick-2d/DDPG/seed-0"
wait_file "$RUN/checkpoint.bin" 30
[ ! -e "$RUN/result.json" ] || fail "DDPG/seed-0 finished before it could be cancelled"
scancel "${A}_0" || fail "scancel ${A}_0 failed"
wait_state "${A}_0" CANCELLED 30
# the report job after it ends either way (its report misses a run): wait for that
deadline=$(until_ 60)
while [ "$(date +%s)" -lt "$deadline" ]; do
    case $(job_state "$R") in COMPLETED | FAILED) break ;; esac
    sleep 0.1
done
case $(job_state "$R") in COMPLETED | FAILED) ;; *) fail "report job $R did not end: $(job_state "$R")" ;; esac
[ ! -e "$RUN/result.json" ] || fail "the cancelled task finished its run anyway"
[ -f "$RUN/checkpoint.bin" ] || fail "the cancelled task left no checkpoint"
"$ARTPILOT" status "$WORK/cancel/quick-2d" | grep -q '^DDPG/seed-0 .*checkpoint at step' ||
    fail "status does not show the cancelled run's checkpoint: $("$ARTPILOT" status "$WORK/cancel/quick-2d")"
"$ARTPILOT" submit "$QUICK" "${LONG[@]}" --out "$WORK/cancel" >"$WORK/resubmit.log" 2>&1 ||
    fail "artpilot resubmit failed: $(cat "$WORK/resubmit.log")"
grep -q '^submitted job array [0-9]*: 1 task(s)$' "$WORK/resubmit.log" ||
    fail "the resubmission is not the one unfinished run: $(cat "$WORK/resubmit.log")"
R=$(report_job "$WORK/resubmit.log")
JOBS+=("$R")
wait_state "$R" COMPLETED 90
"$ARTPILOT" run "$QUICK" "${LONG[@]}" --out "$WORK/local-long" --jobs 2 --quiet >"$WORK/local-long.log" 2>&1 ||
    fail "local long run failed: $(tail -n 3 "$WORK/local-long.log")"
# shellcheck disable=SC2046
same_runs "$WORK/local-long/quick-2d" "$WORK/cancel/quick-2d" $(labels "" 0)
pass "a task cancelled mid-run, resubmitted: resumed from its checkpoint, byte-identical, in $(secs "$(elapsed_ms "$t")")"

# --- 6. cluster down -------------------------------------------------------------
if [ "$STARTED_BY_US" -eq 1 ]; then
    t=$(date +%s%N)
    "$CLUSTER" stop || fail "slurm-local.sh stop failed"
    STARTED_BY_US=0
    rc=0
    "$CLUSTER" status >/dev/null 2>&1 || rc=$?
    [ $rc -eq 3 ] || fail "after stop, slurm-local.sh status exits $rc (3 = stopped expected)"
    if [ -e /etc/slurm/slurm.conf ] && head -n 1 /etc/slurm/slurm.conf | grep -q 'artpilot scripts/slurm-local.sh'; then
        fail "our /etc/slurm/slurm.conf is still there after stop"
    fi
    pass "cluster stopped, config removed, in $(secs "$(elapsed_ms "$t")")"
else
    JOBS=()
    say "cluster left running (it was running before this test)"
fi

say "all done in $(secs "$(elapsed_ms "$T_START")")"
printf '%d passed, 0 failed\n' "$PASSED"
