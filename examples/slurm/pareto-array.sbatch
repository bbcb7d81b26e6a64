#!/usr/bin/env bash
# Trace a Pareto front as a Slurm job array, one shard per array task, then merge.
#
#   sbatch --array=1-4 examples/slurm/pareto-array.sbatch problems/pareto-f1-vs-tip-deflection.toml out/front
#
# Each task K of N writes out/front.shards/K (a complete result set for its share of the
# points); the task that finishes last merges them into out/front, byte for byte what a
# single `linkopt pareto` run writes. The same pattern serves `linkopt sweep --shard K/N`
# (pieces are CSV files) and `linkopt optimise --starts S --shard K/N` (multi-start).
#SBATCH --job-name=linkopt-pareto
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=linkopt-pareto-%A_%a.log
set -euo pipefail

problem=${1:?usage: sbatch --array=1-N pareto-array.sbatch PROBLEM.toml OUT_DIR}
out=${2:?usage: sbatch --array=1-N pareto-array.sbatch PROBLEM.toml OUT_DIR}
k=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=1-N)}
linkopt=${LINKOPT:-linkopt}
shards="$out.shards"
mkdir -p "$shards"

export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
"$linkopt" pareto "$problem" --quiet --shard "$k/$n" --out "$shards/$k"
touch "$shards/$k.done"

# The last task to finish merges (the lock makes exactly one of them do it).
exec 9>"$shards/merge.lock"
flock 9
done_count=$(find "$shards" -maxdepth 1 -name '*.done' | wc -l)
if [ "$done_count" -eq "$n" ] && [ ! -e "$out/pareto.json" ]; then
    pieces=()
    for i in $(seq 1 "$n"); do pieces+=("$shards/$i"); done
    "$linkopt" merge "${pieces[@]}" --out "$out"
    echo "merged $n shards into $out"
fi
