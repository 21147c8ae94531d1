#!/usr/bin/env bash
# Session 33 (2026-12-21, CPU, 2 cores): PPO with --distributed in 2 processes of 2 CPU devices
# (Gloo), on brax (hopper) and mjx (cartpole_swingup); tests/test_distributed.py covers mjx in
# CI. warp is refused now (harness/config.py); before that refusal it failed at the first
# iteration: "Computation compiled for 275 inputs but called with 273". Pass/fail only.
#   bash benchmarks/results/2026-12-21-cpu-s33/distributed_backends.sh OUT
set -uo pipefail
out=${1:?usage: distributed_backends.sh OUT}
export XLA_FLAGS=--xla_force_host_platform_device_count=2 JAX_CPU_COLLECTIVES_IMPLEMENTATION=gloo
export JAX_NUM_PROCESSES=2 JAX_PLATFORMS=cpu
flags=(--algo ppo --seeds 1 --env-steps 2000 --eval-every 1000 --num-envs 4 --unroll-length 5
       --batch-size 4 --num-minibatches 1 --num-updates-per-batch 1 --eval-envs 2 --distributed)
port=23500
for place in "hopper brax" "cartpole_swingup mjx" "cartpole_swingup warp"; do
  set -- $place
  port=$((port + 1))
  for i in 1 0; do  # process 0 in the foreground: its exit status is the run's
    JAX_COORDINATOR_ADDRESS=localhost:$port JAX_PROCESS_ID=$i \
      d4pg-bench train "${flags[@]}" --task "$1" --backend "$2" --out "$out" \
      > "$out-$1-$2-process$i.log" 2>&1 &
  done
  wait %1; p1=$?; wait %2; p0=$?
  echo "$1 $2: process 0 exit $p0, process 1 exit $p1; $(grep -h 'steps\|error' "$out-$1-$2-process0.log" | tail -n 1)"
done
