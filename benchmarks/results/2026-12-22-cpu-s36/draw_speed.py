"""CPU time of one prioritized draw (B = 4096 of R = 999 424 items, ``_two_level_draw``) with
the old search (count of cdf <= target) against ``replay._first_above``; 5 x 10 draws each,
interleaved, median reported. A CPU figure only: the GPU's is bench_learner's to measure.

  python benchmarks/results/2026-12-22-cpu-s36/draw_speed.py
"""

import time

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.d4pg import replay
from benchmarks.bench_learner import _count_search, _with_search


def _compiled(search):
  draw = jax.jit(_with_search(search, lambda p, key: replay._two_level_draw(p, key, 4096)))
  jax.block_until_ready(draw(P, KEY))  # traced now, with this search
  return draw


P = jnp.asarray(np.random.default_rng(0).uniform(0.1, 1.0, 999_424).astype(np.float32))
KEY = jax.random.PRNGKey(0)

if __name__ == "__main__":
  draws = {"old": _compiled(_count_search), "new": _compiled(replay._first_above)}
  ms = {name: [] for name in draws}
  for _ in range(5):
    for name, draw in draws.items():
      start = time.perf_counter()
      for i in range(10):
        jax.block_until_ready(draw(P, jax.random.fold_in(KEY, i)))
      ms[name].append((time.perf_counter() - start) / 10 * 1e3)
  for name, times in ms.items():
    runs = ", ".join(f"{t:.1f}" for t in times)
    print(f"{name}: median {np.median(times):.1f} ms per draw ({runs})")
