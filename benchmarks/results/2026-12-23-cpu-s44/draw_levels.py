"""The prioritized draw alone (``replay._nested_draw``) in 2, 3 and 4 levels, on the CPU.

R uniform random priorities, B draws; the median of 7 calls after a compile. Two levels is
the draw before session 44 (blocks of the power of two at or above sqrt(R)).

  PYTHONPATH=../../.. python draw_levels.py > draw_levels.log
"""

import time

import jax
import numpy as np

from algorithms.d4pg import replay

for size in (1_000_000, 4_000_000):
  p = jax.random.uniform(jax.random.PRNGKey(0), (size,))
  for batch in (256, 4096):
    line = []
    for levels in (2, 3, 4):
      draw = jax.jit(lambda p, k, levels=levels: replay._nested_draw(p, k, batch, levels))
      jax.block_until_ready(draw(p, jax.random.PRNGKey(1)))
      times = []
      for i in range(7):
        start = time.perf_counter()
        jax.block_until_ready(draw(p, jax.random.PRNGKey(i)))
        times.append(time.perf_counter() - start)
      line.append(f"{levels} levels {1e3 * np.median(times):6.2f} ms")
    print(f"R = {size:>9,}, B = {batch:>4}: " + ", ".join(line), flush=True)
