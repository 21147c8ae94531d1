#!/usr/bin/env bash
# Issue 7's headline on this CPU, at small size: D4PG (bench-quick's settings, as in
# sweeps/quick.toml) against Brax SAC (Playground's config) on cartpole_swingup, mjx, the same
# 6 minutes of training time per run, one seed per process, both evaluated deterministically
# on 128 episodes every ~40 000 env steps; then Brax SAC at D4PG's sizes (32 envs, batch 128,
# 2 updates per env step = 8 samples per insert, lr 3e-4, 1 000 transitions before learning),
# so that the gap is the algorithm, not Playground's GPU-sized config. Run from the repository
# root, alone on the machine.
set -euo pipefail
OUT=${1:-benchmarks/results/2026-12-18-cpu-s20/runs}
MATCHED=${2:-benchmarks/results/2026-12-18-cpu-s20/runs_matched}
Q="--num-envs 32 --unroll-length 4 --replay-size 100000 --min-replay-size 1000 --replay-ratio 8
   --batch-size 128 --actor-lr 3e-4 --critic-lr 3e-4"
for seed in 0 1 2; do
  python -m harness.cli train --algo d4pg --task cartpole_swingup --backend mjx --seed $seed \
    --minutes 6 --env-steps 10000000 --eval-every 40000 --eval-envs 128 --out "$OUT" \
    --name d4pg_quick --progress plain --compile-cache "" $Q
  python -m benchmarks.anchor_brax --algo sac --task cartpole_swingup --backend mjx --seed $seed \
    --minutes 6 --num-evals 50 --out "$OUT" --set num_timesteps=2000000 num_eval_envs=128
done
python -m benchmarks.anchor_brax --algo sac --task cartpole_swingup --backend mjx --seed 0 \
  --minutes 6 --num-evals 250 --out "$MATCHED" --set num_timesteps=10000000 num_eval_envs=128 \
  num_envs=32 batch_size=128 grad_updates_per_step=2 learning_rate=0.0003 min_replay_size=1000 \
  max_replay_size=100000
