#!/usr/bin/env bash
# Does our PPO fall behind Brax PPO on walker_walk once each batch gets Playground's 16 epochs
# of 32 minibatches (the GPU run of ../2026-12-20-h200-s27/ did: 59-91 against Brax's 201 near
# 9.8M steps), where session 17's 4 epochs of 8 did not (../2026-12-18-cpu-s17/)? And does
# computing GAE in every minibatch with the current value net, as Brax does
# (--gae-per-minibatch), close the gap? Playground's iteration structure (unroll 30, 32
# minibatches, 16 epochs) at 1/32 of its envs: 64 envs, 32 unrolls per minibatch, 30 720 env
# steps and 512 Adam steps per iteration, 20 iterations (614 400 env steps), evaluated at 0,
# 307 200 and 614 400 (Brax's epochs: 10 iterations each, Playground's num_resets_per_eval)
# on 32 deterministic episodes. One seed per program. Run from the repository root, alone on
# the machine:
#   bash benchmarks/results/2026-12-20-cpu-s27/run.sh brax|ppo|ppo_gae SEED...
set -euo pipefail
OUT=benchmarks/results/2026-12-20-cpu-s27/runs
what=$1; shift
S="--num-envs 64 --unroll-length 30 --batch-size 32 --num-minibatches 32 --num-updates-per-batch 16"
B="num_envs=64 unroll_length=30 batch_size=32 num_minibatches=32 num_updates_per_batch=16"
ours() {  # ours SEED NAME [FLAGS...]
  python -m harness.cli train --algo ppo --task walker_walk --backend mjx --seed "$1" \
    --seeds 1 --env-steps 614400 --eval-every 307200 --eval-envs 32 --out "$OUT" \
    --name "$2" --progress plain --compile-cache "" $S "${@:3}"
}
for seed in "$@"; do
  case $what in
    brax) python -m benchmarks.anchor_brax --algo ppo --task walker_walk --backend mjx \
            --seed "$seed" --num-evals 3 --out "$OUT" --set $B num_timesteps=614400 num_eval_envs=32 ;;
    ppo) ours "$seed" ppo_e16 --no-gae-per-minibatch ;;  # the default before session 27
    ppo_gae) ours "$seed" ppo_e16_gae_mb --gae-per-minibatch ;;
    *) echo "run.sh: unknown '$what' (brax, ppo, ppo_gae)"; exit 2 ;;
  esac
done
