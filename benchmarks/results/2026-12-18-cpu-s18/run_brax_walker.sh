#!/usr/bin/env bash
# Session 17's Brax PPO runs on walker_walk (../2026-12-18-cpu-s17/run_walker.sh), again, now
# that the anchor evaluates Brax's deterministic policy, as the harness evaluates ours. Same
# settings, seeds and budget; run from the repository root.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s18/runs}
for seed in 0 1 2; do
  python -m benchmarks.anchor_brax --algo ppo --task walker_walk --backend mjx --seed $seed \
    --num-evals 6 --out "$OUT" --set num_envs=128 unroll_length=20 batch_size=64 \
    num_minibatches=8 num_updates_per_batch=4 num_timesteps=1024000 num_eval_envs=32
done
