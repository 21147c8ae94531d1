# Session 17's measurement (see README.md here): where one PPO iteration's time goes, at
# bench-quick's PPO sizes, on TASK (mjx). Run from the repo root:
#   python benchmarks/results/2026-12-18-cpu-s17/ppo_parts.py TASK
import dataclasses, statistics, sys, time
import jax
from algorithms.common import normalization
from algorithms.ppo.ppo import PPOConfig, build
from tasks.env import make_env
from tasks.registry import get_task

spec = get_task(sys.argv[1])
env = make_env(spec, "mjx")
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64,
                          num_minibatches=8, num_updates_per_batch=4)
algo = build(env, cfg)
state = jax.jit(algo.init)(jax.random.key(0))


def timeit(name, f, *args, runs=7):
  t = time.time()
  c = jax.jit(f).lower(*args).compile()
  compile_s = time.time() - t
  jax.block_until_ready(c(*args))
  ts = []
  for _ in range(runs):
    t = time.time()
    jax.block_until_ready(c(*args))
    ts.append(time.time() - t)
  print(f"{spec.name} {name}: compile {compile_s:.1f} s, median {statistics.median(ts) * 1e3:.0f} ms"
        f" (best {min(ts) * 1e3:.0f})", flush=True)


rollout_fn = lambda s: algo._rollout(s, s.key)
timeit("iteration", algo.train_iteration, state)
timeit("rollout", lambda s: rollout_fn(s)[1], state)
_, rollout, _ = jax.jit(rollout_fn)(state)
stats = normalization.update(state.obs_stats, rollout.obs)
timeit("make_batch", lambda s, r: algo._make_batch(s.params.value, stats, r)[0], state, rollout)
batch, _ = jax.jit(lambda s, r: algo._make_batch(s.params.value, stats, r))(state, rollout)
timeit("epochs", lambda s, b: jax.lax.scan(
    lambda c, k: algo._epoch(c, b, k), (s.params, s.opt_state),
    jax.random.split(s.key, cfg.num_updates_per_batch))[0], state, batch)
timeit("iteration again", algo.train_iteration, state)
# As the harness runs it: vmapped over a seed axis of one seed.
from tasks.env import SEED_AXIS
import jax.numpy as jnp
states = jax.jit(jax.vmap(algo.init))(jnp.stack([jax.random.PRNGKey(0)]))
timeit("vmapped iteration (1 seed)", jax.vmap(algo.train_iteration, axis_name=SEED_AXIS), states)
