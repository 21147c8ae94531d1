"""The largest finite |observation| a task's physics returns under bang-bang actions (mjx).

  python benchmarks/results/2026-12-22-cpu-s34/obs_probe.py [TASK [CHUNKS]]

Per chunk of 500 steps x 512 envs: the largest finite |obs| before the env's blow-up check,
the count of steps it ended as blow-ups, and the largest |obs| it passed on (README here).
"""

import pathlib
import sys
import time

import jax
import jax.numpy as jnp

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3]))
from tasks import get_task, make_env  # noqa: E402

NUM_ENVS, STEPS = 512, 500


def main(task: str, chunks: int) -> None:
  spec = get_task(task)
  env = make_env(spec, "mjx")

  @jax.jit
  def chunk(state, key):
    def body(s, k):
      action = jnp.sign(jax.random.normal(k, (NUM_ENVS, spec.action_size)))
      s, r = env.step(s, action)
      raw = s.physics.obs
      return s, (jnp.max(jnp.where(jnp.isfinite(raw), jnp.abs(raw), 0.0)), r.nonfinite.sum(),
                 jnp.max(jnp.abs(r.final_obs)))
    return jax.lax.scan(body, state, jax.random.split(key, STEPS))

  state, key, tic = env.reset(jax.random.PRNGKey(0), NUM_ENVS), jax.random.PRNGKey(1), time.time()
  for i in range(chunks):
    key, sub = jax.random.split(key)
    state, (raw_max, nonfinite, stored_max) = chunk(state, sub)
    print(f"chunk {i}: {NUM_ENVS * STEPS * (i + 1)} steps, raw finite |obs| max "
          f"{float(raw_max.max()):.3g}, nonfinite {int(nonfinite.sum())}, stored |obs| max "
          f"{float(stored_max.max()):.3g}, {time.time() - tic:.0f} s", flush=True)


if __name__ == "__main__":
  main(sys.argv[1] if len(sys.argv) > 1 else "walker_walk",
       int(sys.argv[2]) if len(sys.argv) > 2 else 8)
