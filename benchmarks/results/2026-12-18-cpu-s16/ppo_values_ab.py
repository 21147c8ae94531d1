# Session 16's A/B of PPO's rollout values (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-18-cpu-s16/ppo_values_ab.py
# One process, bench-quick's PPO sizes: the train iteration with `rollout_values` (one value
# pass over the rollout plus its truncated steps) against the two passes it replaced, both
# compiled first, then timed in alternation.
import dataclasses, time
import jax
from algorithms.ppo import ppo
from algorithms.ppo.ppo import PPOConfig, build
from tasks.env import make_env
from tasks.registry import get_task

cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64,
                          num_minibatches=8, num_updates_per_batch=4)
algo = build(make_env(get_task("cartpole_swingup"), "mjx"), cfg)
state = jax.jit(algo.init)(jax.random.key(0))
one_pass = ppo.rollout_values
two_passes = lambda value_fn, obs_tm1, obs_t, *_: (value_fn(obs_tm1), value_fn(obs_t))
programs = {}
for name, fn in (("two passes", two_passes), ("rollout_values", one_pass)):
  ppo.rollout_values = fn  # read when _make_batch is traced
  programs[name] = jax.jit(algo.train_iteration).lower(state).compile()
  jax.block_until_ready(programs[name](state))
ppo.rollout_values = one_pass
times = {name: [] for name in programs}
for _ in range(12):
  for name, program in programs.items():
    t = time.perf_counter()
    jax.block_until_ready(program(state))
    times[name].append(time.perf_counter() - t)
for name, ts in times.items():
  ts = sorted(ts)
  median = ts[len(ts) // 2]
  print(f"{name}: median {median * 1e3:.0f} ms, best {ts[0] * 1e3:.0f} ms, "
        f"{cfg.num_envs * cfg.rollout_length / median:.0f} env steps/s at the median", flush=True)
