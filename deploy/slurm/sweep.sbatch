#!/usr/bin/env bash
# A sweep as a Slurm array job: each array task runs one slice of the trial list into the same
# directory on a shared file system; `mason sweep` reads SLURM_ARRAY_TASK_ID, _COUNT and _MIN
# itself. Every task rewrites the summary from the reports there, so once the last one ends
# `summary.md` covers the whole sweep; a task that was lost is rerun by resubmitting (its
# finished trials are skipped).
#
#   sbatch deploy/slurm/sweep.sbatch
#
#SBATCH --job-name=mason-sweep
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=sweep-%A_%a.log
set -euo pipefail

# The release binary, built once where the cluster can reach it: cargo build --release -p mason
MASON="${MASON:-./target/release/mason}"
OUT="${OUT:-sweeps/trip-load}"

"$MASON" sweep \
    --seeds 1..256 \
    --set planner.ugv_trip_load=2,3,4 \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$OUT"
