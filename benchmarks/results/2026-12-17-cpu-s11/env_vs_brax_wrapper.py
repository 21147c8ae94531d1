# Session 11's throwaway measurement (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-17-cpu-s11/env_vs_brax_wrapper.py
import time, jax, jax.numpy as jnp
from tasks.registry import get_task
from tasks.env import make_env
from mujoco_playground import dm_control_suite, wrapper
K, T = 128, 400
spec = get_task("cartpole_swingup")
ours = make_env(spec, "mjx")
def run_ours(key):
  s = ours.reset(key, K)
  def step(s, k):
    a = jax.random.uniform(k, (K, spec.action_size), minval=-1, maxval=1)
    s, r = ours.step(s, a)
    return s, r.reward
  return jax.lax.scan(step, s, jax.random.split(key, T))[1].sum()
env = wrapper.wrap_for_brax_training(dm_control_suite.load("CartpoleSwingup", config_overrides={"impl": "jax"}), episode_length=1000, action_repeat=1)
def run_brax(key):
  s = env.reset(jax.random.split(key, K))
  def step(s, k):
    a = jax.random.uniform(k, (K, spec.action_size), minval=-1, maxval=1)
    s = env.step(s, a)
    return s, s.reward
  return jax.lax.scan(step, s, jax.random.split(key, T))[1].sum()
for name, f in [("ours", run_ours), ("brax", run_brax)]:
  t = time.time(); c = jax.jit(f).lower(jax.random.PRNGKey(0)).compile(); print(name, "compile", time.time()-t, flush=True)
  c(jax.random.PRNGKey(1)).block_until_ready()
  ts = []
  for i in range(3):
    t = time.time(); c(jax.random.PRNGKey(i)).block_until_ready(); ts.append(time.time()-t)
  print(name, "steps/s", K*T/min(ts), flush=True)
