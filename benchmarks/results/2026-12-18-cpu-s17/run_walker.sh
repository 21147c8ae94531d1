#!/usr/bin/env bash
# Issue 4's second task on this CPU: our PPO against Brax PPO on walker_walk (mjx) at
# bench-quick's PPO sizes, 1M env steps, 3 seeds each, evaluated every ~200k steps on 32 full
# episodes of the deterministic policy. Run from the repository root.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s17/runs}
Q="--num-envs 128 --unroll-length 20 --batch-size 64 --num-minibatches 8 --num-updates-per-batch 4"
python -m harness.cli train --algo ppo --task walker_walk --backend mjx --seeds 3 \
  --env-steps 1024000 --eval-every 204800 --eval-envs 32 --out "$OUT" --name ppo_quick \
  --progress plain --compile-cache "" $Q
for seed in 0 1 2; do
  python -m benchmarks.anchor_brax --algo ppo --task walker_walk --backend mjx --seed $seed \
    --num-evals 6 --out "$OUT" --set num_envs=128 unroll_length=20 batch_size=64 \
    num_minibatches=8 num_updates_per_batch=4 num_timesteps=1024000 num_eval_envs=32
done
