# Session 11's throwaway measurement (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-17-cpu-s11/env_jit_ab.py
import time, jax, dataclasses
from tasks.registry import get_task
from tasks.env import make_env
K, T = 128, 400
spec = get_task("cartpole_swingup")
jitted = make_env(spec, "mjx")
raw = dataclasses.replace(jitted, _reset_one=jitted._reset_one.__wrapped__, _step_one=jitted._step_one.__wrapped__)
def prog(env):
  def run(key):
    s = env.reset(key, K)
    def step(s, k):
      a = jax.random.uniform(k, (K, spec.action_size), minval=-1, maxval=1)
      s, r = env.step(s, a)
      return s, r.reward
    return jax.lax.scan(step, s, jax.random.split(key, T))[1].sum()
  return jax.jit(run).lower(jax.random.PRNGKey(0)).compile()
cs = {"jitted": prog(jitted), "raw": prog(raw)}
ts = {k: [] for k in cs}
for i in range(8):
  for k, c in cs.items():
    t = time.time(); c(jax.random.PRNGKey(i)).block_until_ready(); ts[k].append(time.time() - t)
for k, v in ts.items():
  v = sorted(v[1:]); print(k, "min", K*T/v[0], "median", K*T/v[len(v)//2])
