"""CPU time of one prioritized draw (``replay._two_level_draw``, R = 999 424 items) with four
forms of the in-block search: the count of cdf <= target that session 36 replaced (it could
pick a zero-weight item), and three that cannot: ``replay._first_above`` (argmax of the hits,
``any``, and a reversed argmax for the last positive weight), the first hit as a min over
indices with a separate max for the last positive weight, and both in one max reduction.
15 x 10 draws each, interleaved, median reported; the indices of the four are compared on one
draw. A CPU figure only: on a GPU the search is one or two fused reductions either way.

  python benchmarks/results/2026-12-22-cpu-s37/search_forms.py 4096
  python benchmarks/results/2026-12-22-cpu-s37/search_forms.py 256
"""

import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.d4pg import replay
from benchmarks.bench_learner import _count_search, _with_search


def min_index(weights, cdf, target):
  """The first hit as min(i where hit, else L); the last positive weight as a max."""
  n = weights.shape[-1]
  i = jnp.arange(n)
  positive = weights > 0
  first = jnp.min(jnp.where((cdf > target) & positive, i, n), axis=-1)
  last = jnp.max(jnp.where(positive, i, -1), axis=-1)
  return jnp.where(first < n, first, last)


def one_max(weights, cdf, target):
  """Both in one reduction: a hit at i keys 2L - i (> L), any other positive weight keys i."""
  n = weights.shape[-1]
  i = jnp.arange(n)
  positive = weights > 0
  key = jnp.where((cdf > target) & positive, 2 * n - i, jnp.where(positive, i, -1))
  m = jnp.max(key, axis=-1)
  return jnp.where(m > n, 2 * n - m, m)


SEARCHES = {"count (before s36)": _count_search, "_first_above (argmax)": replay._first_above,
            "min index + max": min_index, "one max": one_max}

if __name__ == "__main__":
  batch = int(sys.argv[1])
  p = jnp.asarray(np.random.default_rng(0).uniform(0.1, 1.0, 999_424).astype(np.float32))
  key = jax.random.PRNGKey(0)
  draws = {}
  for name, search in SEARCHES.items():
    draws[name] = jax.jit(_with_search(search, lambda p, k: replay._two_level_draw(p, k, batch)))
    jax.block_until_ready(draws[name](p, key))  # traced now, with this search
  idx = [np.asarray(d(p, jax.random.fold_in(key, 3))[0]) for d in draws.values()]
  differing = [int((x != idx[0]).sum()) for x in idx]
  print(f"B = {batch}: indices differing from the count's:", differing)
  ms = {name: [] for name in draws}
  for _ in range(15):
    for name, draw in draws.items():
      start = time.perf_counter()
      for i in range(10):
        jax.block_until_ready(draw(p, jax.random.fold_in(key, i)))
      ms[name].append((time.perf_counter() - start) / 10 * 1e3)
  base = np.median(ms["count (before s36)"])
  for name, times in ms.items():
    print(f"B = {batch}, {name}: median {np.median(times):.2f} ms per draw, "
          f"{np.median(times) / base:.2f}x the count")
