#!/usr/bin/env bash
# Brax PPO runs still missing a deterministic evaluation (session 18 found the anchors had
# evaluated Brax's stochastic policy): cartpole_swingup at ../2026-12-17-cpu-ppo-anchor's
# settings (3 seeds), and walker_walk's seed 2 at ../2026-12-18-cpu-s18's (its seeds 0 and 1
# ran there). Run from the repository root; the anchor now evaluates deterministically.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s19/runs}
Q="num_envs=128 unroll_length=20 batch_size=64 num_minibatches=8 num_updates_per_batch=4"
for seed in 0 1 2; do
  python -m benchmarks.anchor_brax --algo ppo --task cartpole_swingup --backend mjx --seed $seed \
    --num-evals 11 --out "$OUT" --set $Q num_timesteps=1000000 num_eval_envs=128
done
python -m benchmarks.anchor_brax --algo ppo --task walker_walk --backend mjx --seed 2 \
  --num-evals 6 --out "$OUT" --set $Q num_timesteps=1024000 num_eval_envs=32
