#!/usr/bin/env bash
# Session 33 (2026-12-21, CPU, 2 cores): real tasks trained on 2 simulated devices, each
# backend once, and a warp run resumed. Before 0f16c6e every one of them died at its second
# iteration (zero-size leaves of MJX's and Warp's data came back from the sharded step
# replicated). Pass/fail only: no speed here is a benchmark.
#   bash benchmarks/results/2026-12-21-cpu-s33/sharded_real_tasks.sh OUT
set -euo pipefail
out=${1:?usage: sharded_real_tasks.sh OUT}
export XLA_FLAGS=--xla_force_host_platform_device_count=2
ppo=(--num-envs 4 --unroll-length 5 --batch-size 2 --num-minibatches 2 --num-updates-per-batch 1)
d4pg=(--num-envs 4 --unroll-length 5 --batch-size 8 --min-replay-size 100 --replay-size 1000)
common=(--devices 2 --eval-every 1000 --eval-envs 2)
d4pg-bench train --algo ppo --task cartpole_swingup --backend mjx --seeds 2 --env-steps 2000 \
  "${common[@]}" "${ppo[@]}" --out "$out"
d4pg-bench train --algo ppo --task cartpole_swingup --backend mjx --restart ahead --seeds 2 \
  --env-steps 2000 "${common[@]}" "${ppo[@]}" --out "$out/ahead"
d4pg-bench train --algo d4pg --task cartpole_swingup --backend warp --seeds 2 --env-steps 1000 \
  "${common[@]}" "${d4pg[@]}" --out "$out"
d4pg-bench train --resume "$out/cartpole_swingup-warp-d4pg-seed0" --env-steps 2000
d4pg-bench train --algo d4pg --task hopper --backend brax --seeds 2 --env-steps 2000 \
  "${common[@]}" "${d4pg[@]}" --out "$out"
d4pg-bench train --algo d4pg --task walker_walk --backend mjx --seeds 1 --env-steps 2000 \
  "${common[@]}" "${d4pg[@]}" --out "$out"
