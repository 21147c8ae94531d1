"""How large do walker_walk's finite observations get under bang-bang actions (MJX, CPU)?"""
import sys, time
import jax, jax.numpy as jnp, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[3]))
from tasks import get_task, make_env
task = sys.argv[1] if len(sys.argv) > 1 else "walker_walk"
env = make_env(get_task(task), "mjx")
n, T = 512, 500
state = env.reset(jax.random.PRNGKey(0), n)
adim = env.action_size if hasattr(env, "action_size") else get_task(task).action_size

@jax.jit
def chunk(state, key):
  def body(s, k):
    a = jnp.sign(jax.random.normal(k, (n, adim)))
    s, r = env.step(s, a)
    raw = s.physics.obs
    return s, (jnp.max(jnp.where(jnp.isfinite(raw), jnp.abs(raw), 0.)), r.nonfinite.sum(),
               jnp.max(jnp.abs(r.final_obs)))
  return jax.lax.scan(body, state, jax.random.split(key, T))

key = jax.random.PRNGKey(1)
tic = time.time()
for i in range(int(sys.argv[2]) if len(sys.argv) > 2 else 8):
  key, sub = jax.random.split(key)
  state, (raw_max, nonfinite, stored_max) = chunk(state, sub)
  print(f"chunk {i}: {n*T*(i+1)} steps, raw finite |obs| max {float(raw_max.max()):.3g}, "
        f"nonfinite {int(nonfinite.sum())}, stored |obs| max {float(stored_max.max()):.3g}, "
        f"{time.time()-tic:.0f} s", flush=True)
