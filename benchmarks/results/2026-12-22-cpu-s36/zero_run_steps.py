"""How many tables of ``test_inverse_cdf_never_draws_a_zero_run_inside_xlas_cumsum`` (tests/
test_replay.py: 200 tables of 2 048 weights, a run of 4 zeros inside each, the same RNG) have
a jitted cumsum that steps up across a zero weight: the cases that test can catch.

  python benchmarks/results/2026-12-22-cpu-s36/zero_run_steps.py
"""

import jax
import jax.numpy as jnp
import numpy as np


def main():
  rng = np.random.default_rng(0)
  cumsum = jax.jit(lambda w: jnp.cumsum(w, axis=-1))
  stepped = 0
  for _ in range(200):
    w = (rng.uniform(0.3, 1.0, 2048) ** 0.6).astype(np.float32)
    start = int(rng.integers(1, 2040))
    w[start:start + 4] = 0.0
    cdf = np.asarray(cumsum(jnp.asarray(w)))
    stepped += any(cdf[j] != cdf[j - 1] for j in range(start, start + 4))
  print(f"jax {jax.__version__}, {jax.devices()[0].platform}: {stepped} of 200 tables step "
        "across a zero weight")


if __name__ == "__main__":
  main()
