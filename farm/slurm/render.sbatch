#!/bin/bash
#SBATCH --job-name=handfactory
#SBATCH --cpus-per-task=1
#SBATCH --output=handfactory-%A_%a.log
#
# handfactory's render farm job for Slurm: each task of a job array renders one chunk of a
# script's frames.
#
#   sbatch --array=1-N farm/slurm/render.sbatch SCRIPT [render options...]
#   handfactory farm submit SCRIPT --tasks N [--wait] [-- render options...]   (the same, spelt out)
#
# Task i of N runs `handfactory render SCRIPT [render options...] --skip-existing`; inside an array
# task handfactory renders only the i-th of N contiguous slices of the frame list (from
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT), so the tasks together render every frame once.
# Frames whose files are all on disk are skipped: after a failed or cancelled task, submit the same
# line again and only the missing frames are rendered.
#
# Relative paths (SCRIPT, -o) are taken from the directory sbatch was run in, as is the log,
# handfactory-<job>_<task>.log. The #SBATCH lines above are defaults: options given to sbatch win,
# e.g. `sbatch --array=1-8 --cpus-per-task=4 --partition=render --time=2:00:00 ...`.
#
# Environment (passed on by sbatch, which exports the caller's environment by default):
#   HANDFACTORY  the handfactory binary (default: handfactory on PATH); farm submit sets it to itself
#   HF_RECORD    a JSON-lines file every task appends one line per frame to (--record), unless the
#                options have a --record already (farm submit --record); unset: no record
#
# Without --threads among the options, handfactory gets --threads SLURM_CPUS_PER_TASK: a task uses
# the CPUs it was given, also where Slurm does not confine it (task/none, no cgroups).
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: sbatch --array=1-N render.sbatch SCRIPT [handfactory render options...]" >&2
  exit 2
fi
script="$1"
shift

handfactory="${HANDFACTORY:-handfactory}"
args=(render "$script" "$@" --skip-existing)
threads_given=0
record_given=0
for arg in "$@"; do
  case "$arg" in
    --threads | --threads=*) threads_given=1 ;;
    --record | --record=*) record_given=1 ;;   # farm submit --record passes it on
  esac
done
if [ -n "${HF_RECORD:-}" ] && [ "$record_given" = 0 ]; then
  args+=(--record "$HF_RECORD")
fi
if [ "$threads_given" = 0 ] && [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
  args+=(--threads "$SLURM_CPUS_PER_TASK")
fi

echo "handfactory farm: job ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname):" \
  "$handfactory ${args[*]}" >&2
# exec: handfactory itself gets Slurm's signals (SIGTERM on scancel, at the time limit).
exec "$handfactory" "${args[@]}"
