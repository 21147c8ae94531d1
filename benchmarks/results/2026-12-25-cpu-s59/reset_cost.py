"""A fresh start's cost against an episode's steps: Playground's reset of N envs (jitted,
vmapped) beside a scan of S env steps of the same N envs, in one process, alternating."""
import statistics, sys, time
import jax, jax.numpy as jnp
from mujoco_playground import dm_control_suite
name, N, S = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
env = dm_control_suite.load(name, config_overrides={"impl": "jax"})
reset = jax.jit(jax.vmap(env.reset))
step = jax.vmap(env.step)
def episode(s, key):
  acts = jax.random.uniform(key, (S, N, env.action_size), minval=-1, maxval=1)
  return jax.lax.scan(lambda s, a: (step(s, a), None), s, acts)[0]
episode = jax.jit(episode)
keys = jax.random.split(jax.random.PRNGKey(0), N)
s = jax.block_until_ready(reset(keys)); s = jax.block_until_ready(episode(s, jax.random.PRNGKey(1)))
tr, te = [], []
for i in range(5):
  k = jax.random.split(jax.random.PRNGKey(i + 2), N)
  t = time.perf_counter(); jax.block_until_ready(reset(k)); tr.append(time.perf_counter() - t)
  t = time.perf_counter(); s = jax.block_until_ready(episode(s, k[0])); te.append(time.perf_counter() - t)
r, e = statistics.median(tr), statistics.median(te)
print(f"{name}: {N} envs: reset {r*1e3:.1f} ms, {S} steps {e*1e3:.1f} ms: a reset is {r/e*S:.0f} "
      f"steps' time ({r/e:.3f} of {S})", flush=True)
