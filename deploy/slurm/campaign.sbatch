#!/bin/bash
# A sharded swarmcheck campaign as a Slurm array: one array task per shard, then a merge
# job that waits for all of them. Submit from the repository's root:
#
#     cargo build --release
#     jid=$(sbatch --parsable deploy/slurm/campaign.sbatch)
#     sbatch --dependency=afterany:$jid --wrap "target/release/swarmcheck merge campaign/report-*.json -o campaign/merged.json --junit campaign/junit.xml"
#
# `--shard auto` reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT,
# so the array range alone decides the split: --array=1-16 makes 16 shards.
#SBATCH --job-name=swarmcheck
#SBATCH --array=1-4
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=campaign/slurm-%A_%a.out
set -euo pipefail
mkdir -p campaign
# Exit 1 means a run failed: a finding, kept in the report and the corpus, not a job error.
target/release/swarmcheck check specs/pentagram.toml specs/ring.toml specs/corridor.toml \
    --seeds 0..10000 --shard auto --jobs "${SLURM_CPUS_PER_TASK:-0}" \
    --corpus "campaign/corpus-${SLURM_ARRAY_TASK_ID}" \
    --json-report "campaign/report-${SLURM_ARRAY_TASK_ID}.json" || [ $? -eq 1 ]
