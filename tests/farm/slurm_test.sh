#!/usr/bin/env bash
# slurm_test.sh HANDFACTORY_BINARY REPO_DIR: the render farm (issue 9) end to end, on a real
# one-node Slurm cluster started for the test (tests/farm/slurm_cluster.sh) in a temporary directory.
#
#   1. A reference render, locally, into A.
#   2. The same frames through `handfactory farm submit --tasks 4 --wait` (farm/slurm/render.sbatch)
#      into B: every file equals A's, every frame was rendered once, by the task its chunk names.
#   3. A slower render through 2 tasks into C, with task 2 killed (scancel --signal=KILL) once it
#      has rendered its first frame: frames are missing and the submit reports failure. The same
#      submit again renders exactly the missing frames (the record says so) and C equals a local
#      reference D.
#
# Fails (never skips) when Slurm cannot start or a step fails, printing the daemon logs and the job
# logs. Needs the Debian packages slurm-wlm and munge, and root. Takes about 40 s.
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: bash tests/farm/slurm_test.sh HANDFACTORY_BINARY REPO_DIR" >&2
  exit 2
fi
hf="$(realpath "$1")"
repo="$(realpath "$2")"
script="$repo/scripts/fist.hf"

# Nothing from a surrounding Slurm job or the caller's sbatch defaults may leak into the renders
# (a SLURM_ARRAY_TASK_ID would make the local reference render a single chunk).
while read -r name; do unset "$name"; done < <(compgen -v | grep -E '^(SLURM|SBATCH|SALLOC|SRUN)_' || true)
unset HF_RECORD HANDFACTORY

# shellcheck source=slurm_cluster.sh
source "$repo/tests/farm/slurm_cluster.sh"

work="$(mktemp -d "${TMPDIR:-/tmp}/handfactory-slurm-test.XXXXXX")"
chmod 0755 "$work"            # munged's socket lives below: every directory up to / searchable
jobs_dir="$work/jobs"         # sbatch runs here: the tasks' logs land here
mkdir -p "$jobs_dir" "$work/A" "$work/B" "$work/C" "$work/D"
step="start"

dump_logs() {
  echo "===== slurm_test: failed at: $step; work directory kept: $work =====" >&2
  # slurm_cluster_start has printed them already when it failed.
  [ "$step" = "starting the Slurm cluster" ] || slurm_cluster_logs "$work/cluster"
  local log
  for log in "$jobs_dir"/*; do
    [ -f "$log" ] || continue
    echo "===== job log ${log#"$work"/} =====" >&2
    tail -n 100 "$log" >&2 || true
  done
  for log in "$work"/*.jsonl; do
    [ -f "$log" ] || continue
    echo "===== record ${log#"$work"/} =====" >&2
    cat "$log" >&2 || true
  done
}

on_exit() {
  local rc=$?
  trap - EXIT INT TERM
  if [ "$rc" -ne 0 ]; then dump_logs; fi
  slurm_cluster_stop || true
  if [ "$rc" -eq 0 ]; then rm -rf "$work"; fi
  exit "$rc"
}
trap on_exit EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

fail() {
  echo "slurm_test: FAIL: $*" >&2
  exit 1
}
say() { echo "slurm_test: [$((SECONDS - ${t0:-$SECONDS})) s] $*"; }

# --- the record (JSON lines, one object per frame; see docs of --record) -----------------------

# record_frames FILE STATUS [JOB]: the frame numbers with that status (of that job), one a line.
record_frames() {
  local file="$1" status="$2" job="${3:-}"
  [ -f "$file" ] || return 0
  grep -E "\"status\" *: *\"$status\"" "$file" |
    { if [ -n "$job" ]; then grep -E "\"job\" *: *\"$job\""; else cat; fi; } |
    sed -nE 's/.*"frame" *: *([0-9]+).*/\1/p' | sort -n || true
}

# record_task_frames FILE TASK: the frames that array task TASK recorded as rendered.
record_task_frames() {
  [ -f "$1" ] || return 0
  grep -E "\"status\" *: *\"rendered\"" "$1" | grep -E "\"task\" *: *\"$2\"" |
    sed -nE 's/.*"frame" *: *([0-9]+).*/\1/p' | sort -n || true
}

# frames_missing DIR FIRST LAST: frames whose EXR or PNG is not in DIR.
frames_missing() {
  local frame name
  for frame in $(seq "$2" "$3"); do
    name="$(printf 'f.%04d' "$frame")"
    if [ ! -f "$1/$name.exr" ] || [ ! -f "$1/$name.png" ]; then echo "$frame"; fi
  done
}

# same_frames DIR REF FIRST LAST: every EXR and PNG in DIR is byte-identical to REF's.
same_frames() {
  local frame name ext
  for frame in $(seq "$3" "$4"); do
    name="$(printf 'f.%04d' "$frame")"
    for ext in exr png; do
      [ -f "$1/$name.$ext" ] || fail "$1/$name.$ext is missing"
      cmp "$2/$name.$ext" "$1/$name.$ext" || fail "$1/$name.$ext differs from $2/$name.$ext"
    done
  done
}

lines() { tr '\n' ' ' | sed 's/ $//'; }   # a list on one line, for messages and comparisons

# submit LOG ARGS...: `handfactory farm submit ARGS...` from the jobs directory, output to LOG
# (and ours), within 5 minutes. Returns its exit status.
submit() {
  local log="$1"
  shift
  (cd "$jobs_dir" && timeout 300 "$hf" farm submit "$@") >"$log" 2>&1
}
job_id() { sed -nE 's/^Submitted batch job ([0-9]+).*/\1/p' "$1" | head -n 1; }

# --- 1. the cluster and the local reference ----------------------------------------------------

step="starting the Slurm cluster"
command -v sbatch >/dev/null 2>&1 || PATH="$PATH:/usr/sbin:/sbin"
slurm_cluster_start "$work/cluster" || fail "the Slurm cluster did not start (logs above)"
t0=$SECONDS

small=(--frames 1-8 --resolution 96x72 --spp 2)
step="the local reference render (A)"
"$hf" render "$script" "${small[@]}" -o "$work/A/f.####" --format exr,png -q
[ -z "$(frames_missing "$work/A" 1 8)" ] || fail "the local render left frames out: $(frames_missing "$work/A" 1 8 | lines)"

# --- 2. a whole render through a 4-task array ----------------------------------------------------

step="farm submit --tasks 4 (B)"
record="$work/B.jsonl"
rc=0
submit "$work/submit-B.log" "$script" --tasks 4 --wait --record "$record" -- "${small[@]}" -o "$work/B/f.####" --format exr,png || rc=$?
cat "$work/submit-B.log"
[ "$rc" -eq 0 ] || fail "farm submit --tasks 4 --wait failed (exit $rc)"
grep -qE '^HANDFACTORY=[^ ]+ sbatch .*--array=1-4' "$work/submit-B.log" || fail "farm submit did not print its sbatch --array=1-4 command line"
job_b="$(job_id "$work/submit-B.log")"
[ -n "$job_b" ] || fail "no 'Submitted batch job' in farm submit's output"
step="checking B (job $job_b)"
same_frames "$work/B" "$work/A" 1 8
[ "$(record_frames "$record" rendered "$job_b" | lines)" = "1 2 3 4 5 6 7 8" ] ||
  fail "job $job_b's record does not have each of frames 1-8 rendered once: $(record_frames "$record" rendered "$job_b" | lines)"
for task in 1 2 3 4; do   # chunk i of 4 over 8 frames: 2i-1, 2i
  [ "$(record_task_frames "$record" "$task" | lines)" = "$((2 * task - 1)) $((2 * task))" ] ||
    fail "task $task rendered frames '$(record_task_frames "$record" "$task" | lines)', not its chunk $((2 * task - 1)) $((2 * task))"
  [ -f "$jobs_dir/handfactory-${job_b}_$task.log" ] || fail "no job log handfactory-${job_b}_$task.log"
done
say "B: 4 tasks rendered frames 1-8, equal to the local render"

# --- 3. a task killed while it renders, and the rerun ---------------------------------------------

# Slow enough frames (about a second each on one core) that task 2 still has three frames to go
# when its first one is recorded; two tasks run side by side on the 2-CPU node.
slow=(--frames 1-8 --resolution 640x480 --spp 32 --threads 1)
step="the local reference render of the slow frames (D)"
"$hf" render "$script" --frames 1-8 --resolution 640x480 --spp 32 -o "$work/D/f.####" --format exr,png -q

step="farm submit --tasks 2 (C), task 2 to be killed"
record="$work/C.jsonl"
( submit "$work/submit-C1.log" "$script" --tasks 2 --wait --record "$record" -- "${slow[@]}" -o "$work/C/f.####" --format exr,png ) &
submit_pid=$!
job_c1=""
for _ in $(seq 600); do   # 60 s
  job_c1="$(job_id "$work/submit-C1.log")"
  [ -n "$job_c1" ] && [ -n "$(record_task_frames "$record" 2)" ] && break
  kill -0 "$submit_pid" 2>/dev/null || break
  sleep 0.1
done
[ -n "$job_c1" ] || { wait "$submit_pid" || true; cat "$work/submit-C1.log" >&2; fail "no job id from farm submit"; }
[ -n "$(record_task_frames "$record" 2)" ] || fail "task 2 of job $job_c1 recorded no frame within 60 s"
scancel --batch --signal=KILL "${job_c1}_2"   # SIGKILL to the task itself (no SIGTERM first): a crash
say "C: killed task 2 of job $job_c1 after its frame $(record_task_frames "$record" 2 | lines)"
rc_c1=0
wait "$submit_pid" || rc_c1=$?
cat "$work/submit-C1.log"
step="checking C after the kill (job $job_c1)"
[ "$rc_c1" -ne 0 ] || fail "farm submit --wait reported success although task 2 of job $job_c1 was killed"
missing="$(frames_missing "$work/C" 1 8 | lines)"
[ -n "$missing" ] || fail "no frame is missing after killing task 2 (it had finished: make the frames slower)"
for frame in $missing; do
  [ "$frame" -ge 5 ] || fail "frame $frame is missing, but it belongs to task 1, which was not killed"
done
say "C: submit failed (exit $rc_c1), frames missing: $missing"

step="farm submit --tasks 2 again (C rerun)"
rc=0
submit "$work/submit-C2.log" "$script" --tasks 2 --wait --record "$record" -- "${slow[@]}" -o "$work/C/f.####" --format exr,png || rc=$?
cat "$work/submit-C2.log"
[ "$rc" -eq 0 ] || fail "the rerun failed (exit $rc)"
job_c2="$(job_id "$work/submit-C2.log")"
[ -n "$job_c2" ] || fail "no 'Submitted batch job' in the rerun's output"
step="checking C after the rerun (job $job_c2)"
rerendered="$(record_frames "$record" rendered "$job_c2" | lines)"
[ "$rerendered" = "$missing" ] || fail "the rerun rendered frames '$rerendered', not exactly the missing '$missing'"
skipped="$(record_frames "$record" skipped "$job_c2" | lines)"
expected_skipped="$(comm -23 <(seq 1 8 | sort) <(tr ' ' '\n' <<<"$missing" | sort) | sort -n | lines)"
[ "$skipped" = "$expected_skipped" ] || fail "the rerun skipped frames '$skipped', not '$expected_skipped'"
[ -z "$(record_frames "$record" failed | lines)" ] || fail "the record has failed frames: $(record_frames "$record" failed | lines)"
same_frames "$work/C" "$work/D" 1 8
say "C: the rerun rendered frames $rerendered, skipped $skipped; all equal the local render"

step="stopping the cluster"
slurm_cluster_stop
say "PASS"
