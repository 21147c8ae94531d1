# Session 11's throwaway measurement (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-17-cpu-s11/ppo_parts.py
import time, jax, jax.numpy as jnp, dataclasses
from tasks.registry import get_task
from tasks.env import make_env
from algorithms.ppo.ppo import PPOConfig, build
spec = get_task("cartpole_swingup")
env = make_env(spec, "mjx")
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64, num_minibatches=8, num_updates_per_batch=4)
algo = build(env, cfg)
state = jax.jit(algo.init)(jax.random.key(0))
def timeit(name, f, *args):
  t = time.time(); c = jax.jit(f).lower(*args).compile(); ct = time.time() - t
  jax.block_until_ready(c(*args)); ts = []
  for i in range(5):
    t = time.time(); jax.block_until_ready(c(*args)); ts.append(time.time() - t)
  print(f"{name}: compile {ct:.1f} s, run {min(ts)*1e3:.0f} ms (median {sorted(ts)[2]*1e3:.0f})", flush=True)
timeit("iteration", algo.train_iteration, state)
timeit("rollout", lambda s: algo._rollout(s, s.key)[1], state)
_, rollout, _ = jax.jit(lambda s: algo._rollout(s, s.key))(state)
timeit("make_batch", lambda s, r: algo._make_batch(s.params.value, s.obs_stats, r)[0], state, rollout)
batch, _ = jax.jit(lambda s, r: algo._make_batch(s.params.value, s.obs_stats, r))(state, rollout)
timeit("epochs", lambda s, b: jax.lax.scan(lambda c, k: algo._epoch(c, b, k), (s.params, s.opt_state), jax.random.split(s.key, cfg.num_updates_per_batch))[0], state, batch)
from tasks.env import SEED_AXIS
states = jax.jit(jax.vmap(algo.init))(jnp.stack([jax.random.PRNGKey(0)]))
timeit("vmapped iteration (1 seed)", jax.vmap(algo.train_iteration, axis_name=SEED_AXIS), states)
timeit("iteration again", algo.train_iteration, state)
