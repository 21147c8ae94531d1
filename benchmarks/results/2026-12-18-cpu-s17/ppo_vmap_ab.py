# Session 17's measurement (see README.md here): one PPO iteration as the harness runs it
# (vmapped over a seed axis of one seed) against the same iteration unvmapped, both compiled in
# one process and run alternately, bench-quick's PPO sizes on TASK (mjx). From the repo root:
#   python benchmarks/results/2026-12-18-cpu-s17/ppo_vmap_ab.py TASK [RUNS]
import dataclasses, statistics, sys, time
import jax
import jax.numpy as jnp
from algorithms.ppo.ppo import PPOConfig, build
from tasks.env import SEED_AXIS, make_env
from tasks.registry import get_task

spec = get_task(sys.argv[1])
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 10
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64,
                          num_minibatches=8, num_updates_per_batch=4)
algo = build(make_env(spec, "mjx"), cfg)
plain_state = jax.jit(algo.init)(jax.random.PRNGKey(0))
seeds_state = jax.jit(jax.vmap(algo.init))(jnp.stack([jax.random.PRNGKey(0)]))
programs = {
    "plain": (jax.jit(algo.train_iteration).lower(plain_state).compile(), plain_state),
    "vmapped (1 seed)": (jax.jit(jax.vmap(algo.train_iteration, axis_name=SEED_AXIS))
                         .lower(seeds_state).compile(), seeds_state),
}
times = {name: [] for name in programs}
for name, (c, s) in programs.items():
  programs[name] = (c, jax.block_until_ready(c(s)[0]))
for _ in range(runs):
  for name, (c, s) in programs.items():
    t = time.time()
    s = jax.block_until_ready(c(s)[0])  # the state advances, as in training
    times[name].append(time.time() - t)
    programs[name] = (c, s)
for name, ts in times.items():
  print(f"{spec.name} {name}: median {statistics.median(ts) * 1e3:.0f} ms, best "
        f"{min(ts) * 1e3:.0f} ms ({runs} runs): {cfg.num_envs * cfg.rollout_length / statistics.median(ts):,.0f} env steps/s",
        flush=True)
