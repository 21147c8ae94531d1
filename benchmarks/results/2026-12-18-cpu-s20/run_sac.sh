#!/usr/bin/env bash
# Issue 7's headline on this CPU, at small size: D4PG (bench-quick's settings) against Brax SAC
# (Playground's config) on cartpole_swingup, mjx, the same 6 minutes of training time per run,
# one seed per process, both evaluated deterministically on 128 episodes every 40 000 env
# steps. Run from the repository root, alone on the machine.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s20/runs}
Q="--num-envs 32 --unroll-length 4 --replay-size 100000 --min-replay-size 1000 --replay-ratio 8
   --batch-size 128 --actor-lr 3e-4 --critic-lr 3e-4"
for seed in 0 1; do
  python -m harness.cli train --algo d4pg --task cartpole_swingup --backend mjx --seed $seed \
    --minutes 6 --env-steps 10000000 --eval-every 40000 --eval-envs 128 --out "$OUT" \
    --name d4pg_quick --progress plain --compile-cache "" $Q
  python -m benchmarks.anchor_brax --algo sac --task cartpole_swingup --backend mjx --seed $seed \
    --minutes 6 --num-evals 50 --out "$OUT" --set num_timesteps=2000000 num_eval_envs=128
done
