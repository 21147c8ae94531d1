"""The new search draws what the old one did wherever the cumulative sum is flat: both
compiled into ``sample_indices`` on bench-quick's table (1e5 items, K = 32, N = 5,
alpha = 0.6, batch 128), partly filled and full and wrapped, 2 000 keys each; the count of
indices that differ.

  python benchmarks/results/2026-12-22-cpu-s36/same_draws.py
"""

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.d4pg import replay
from benchmarks.bench_learner import _count_search, _with_search

K, CAPACITY, N_STEP, ALPHA, BATCH, KEYS = 32, 100_000, 5, 0.6, 128, 2000


def _compiled(search, table):
  """``sample_indices`` jitted with ``search`` as the replay's search, traced now."""
  draw = jax.jit(_with_search(
      search, lambda t, key: replay.sample_indices(t, key, BATCH, N_STEP, ALPHA, 1.0)[0]))
  draw(table, jax.random.PRNGKey(0))
  return draw


def main():
  rng = np.random.default_rng(0)
  rows = CAPACITY // K
  for filled, insert_row in ((1000, 1000), (rows, 700)):
    prio = rng.lognormal(np.log(0.5), 0.7, (rows, K)).astype(np.float32)
    table = replay.init(CAPACITY, K, 1, 1).replace(
        priority=jnp.asarray(prio), insert_row=jnp.int32(insert_row),
        num_rows=jnp.int32(filled))
    old, new = _compiled(_count_search, table), _compiled(replay._first_above, table)
    differ = sum(int(np.sum(np.asarray(old(table, k)) != np.asarray(new(table, k))))
                 for k in map(jax.random.PRNGKey, range(KEYS)))
    print(f"rows filled {filled} of {rows}: {differ} of {KEYS * BATCH} indices differ")


if __name__ == "__main__":
  main()
