"""Session 55: one call of the harness's compiled evaluation (harness.train.eval_program) on
cheetah_run at 1, 2 and 5 policies per call, one seed, 10 envs, untrained D4PG actor; and the
same for cartpole_swingup. On one H100 (../2026-12-25-h100-s55/) cheetah_run's first call of
five took 189 s, its single evaluations 1.4 s each.

    python benchmarks/results/2026-12-25-cpu-s55/eval_batch_cheetah.py [TASK...]
"""
import dataclasses
import sys
import time

import jax
import jax.numpy as jnp

from algorithms.registry import get_algorithm
from harness import train
from tasks.env import make_env
from tasks.registry import get_task


def main(tasks):
  for task in tasks:
    spec = get_task(task)
    env = make_env(spec, "mjx")
    entry = get_algorithm("d4pg")
    config = dataclasses.replace(entry.defaults(spec), num_envs=16, replay_size=10_000,
                                 min_replay_size=1_000)
    algo = entry.build(env, config)
    keys = jnp.stack([jax.random.PRNGKey(0)])
    params = jax.vmap(algo.policy_params)(jax.vmap(algo.init)(keys))
    fn = train.eval_program(env, algo, 10)
    for batch in (1, 2, 5):
      args = (jax.tree.map(lambda x: jnp.stack([x] * batch), params), jnp.stack([keys] * batch))
      t = time.perf_counter()
      compiled = fn.lower(*args).compile()
      c = time.perf_counter() - t
      times = []
      for _ in range(2):
        t = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        times.append(time.perf_counter() - t)
      print(f"{task} batch {batch}: compile {c:.1f} s, calls "
            + ", ".join(f"{x:.2f} s" for x in times), flush=True)


if __name__ == "__main__":
  main(sys.argv[1:] or ["cheetah_run", "cartpole_swingup"])
