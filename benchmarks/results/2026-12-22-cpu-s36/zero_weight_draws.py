"""How often the old inverse-CDF search drew a zero-weight item from a wrapped D4PG table.

The table of ``d4pg_b4096_lr3e-4`` (replay 1e6, K = 1024 actors, N = 5, alpha = 0.6), full
and wrapped, so that the N - 1 = 4 too-young rows are a zero run inside it. For every one of
the T insertion rows this computes, exactly, the share of u in [0, 1) for which the block
level of ``_two_level_draw`` lands on a zero-mass block: under the old search (count of
cdf <= target) and under ``replay._first_above``. The cumulative sums are XLA's, jitted, as
in training. Priorities: log-normal around the s36 run's priority_mean (~0.5), the newest
rows at the max priority, as new items enter.

  python benchmarks/results/2026-12-22-cpu-s36/zero_weight_draws.py
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.d4pg import replay
from benchmarks.bench_learner import _count_search

K, CAPACITY, N_STEP, ALPHA, BATCH, UPDATES_PER_ITER = 1024, 1_000_000, 5, 0.6, 4096, 8


@jax.jit
def _block_cdf(priority, insert_row):
  table = replay.init(CAPACITY, K, 1, 1).replace(
      priority=priority, insert_row=insert_row, num_rows=jnp.int32(CAPACITY // K))
  mask = replay.sampleable(table, N_STEP).reshape(-1)
  p = jnp.where(mask, table.priority.reshape(-1) ** ALPHA, 0.0)
  size = 1 << max(0, math.ceil(math.log2(math.sqrt(p.shape[0]))))
  sums = jnp.pad(p, (0, -p.shape[0] % size)).reshape(-1, size).sum(1)
  return sums, jnp.cumsum(sums)


def _zero_share(search, sums, cdf):
  """The measure of u in [0, 1) whose draw is a zero-mass block: the search is a step function
  of the target, constant between consecutive distinct cdf values, so probing one target per
  interval (its midpoint) and each breakpoint itself is exact."""
  total = float(cdf[-1])
  points = np.unique(np.asarray(cdf, np.float64))
  points = points[points < total]
  lo = np.concatenate([[0.0], points])
  hi = np.concatenate([points, [total]])
  mid = jnp.asarray(((lo + hi) / 2).astype(np.float32))
  idx = np.asarray(jax.jit(search)(sums, cdf, mid[:, None]))
  zero = np.asarray(sums)[idx] == 0
  return float(np.sum((hi - lo)[zero]) / total)


def main():
  rng = np.random.default_rng(0)
  rows = CAPACITY // K
  shares = {"old": [], "new": []}
  for insert_row in range(rows):
    prio = rng.lognormal(np.log(0.5), 0.7, (rows, K)).astype(np.float32)
    newest = (insert_row - 1 - np.arange(100)) % rows
    prio[newest] = 5.0
    sums, cdf = _block_cdf(jnp.asarray(prio), jnp.int32(insert_row))
    shares["old"].append(_zero_share(_count_search, sums, cdf))
    shares["new"].append(_zero_share(replay._first_above, sums, cdf))
  old = np.array(shares["old"])
  print(f"insertion rows: {rows}; jax {jax.__version__}, {jax.devices()[0].platform}")
  print(f"old search: zero-mass draws possible at {np.mean(old > 0):.1%} of the rows; "
        f"chance per draw {old.mean():.3g} (max {old.max():.3g})")
  per_iter = old.mean() * BATCH * UPDATES_PER_ITER
  print(f"  so a NaN batch about every {1 / per_iter:,.0f} iterations of {K} env steps "
        f"(~{K / per_iter / 1e6:.2f} M env steps per seed, after the first wrap at 1 M)")
  print(f"new search: chance per draw {np.mean(shares['new']):.3g}")


if __name__ == "__main__":
  main()
