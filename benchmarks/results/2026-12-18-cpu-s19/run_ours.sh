#!/usr/bin/env bash
# Our PPO on cartpole_swingup at ../2026-12-17-cpu-ppo-anchor's settings, at this commit (that
# directory's runs predate c071fb7's value pass and da264c6's merged seed batch): 3 seeds in
# one program for the returns, 1 seed for env steps/s beside run_brax.sh's Brax runs (one
# seed per process). Run from the repository root, after run_brax.sh, alone on the machine.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s19/runs}
Q="--num-envs 128 --unroll-length 20 --batch-size 64 --num-minibatches 8 --num-updates-per-batch 4"
python -m harness.cli train --algo ppo --task cartpole_swingup --backend mjx --seeds 3 \
  --env-steps 1000000 --eval-every 100000 --eval-envs 128 --out "$OUT" --name ppo_quick \
  --progress plain --compile-cache "" $Q
python -m harness.cli train --algo ppo --task cartpole_swingup --backend mjx --seeds 1 \
  --env-steps 1000000 --eval-every 100000 --eval-envs 128 --out "$OUT" --name ppo_quick_1seed \
  --progress plain --compile-cache "" $Q
