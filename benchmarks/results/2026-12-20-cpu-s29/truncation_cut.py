"""Does the truncation bootstrap cost time? Time 16 epochs of 32 minibatches on one fixed
walker_walk rollout, with ``rollout_values`` as now (one pass over T + 1 rows, then a fixed-size
gather of the cut states and one more forward on them) or as Brax PPO does it (the one pass
only: no value of the cut states; the maths differs, the work is Brax's)."""
import sys, time, dataclasses
import jax, jax.numpy as jnp
from tasks import get_task
from tasks.env import make_env
from algorithms.ppo import ppo as ppo_lib
from algorithms.ppo.variants import defaults

class NoCut(ppo_lib.PPO):
  def _values(self, value_params, obs_tm1, obs_t, truncation):
    v = self._value_net.apply(value_params, jnp.concatenate([obs_tm1, obs_t[-1:]]))
    return v[:-1], v[1:]

spec = get_task("walker_walk")
env = make_env(spec, "mjx")
cfg = dataclasses.replace(defaults("ppo", spec), num_envs=64, unroll_length=30, batch_size=32,
                          num_minibatches=32, num_updates_per_batch=16)
which = sys.argv[1]
algo = (NoCut if which == "no_cut" else ppo_lib.PPO)(env, cfg)
state = algo.init(jax.random.PRNGKey(0))
_, rollout, _ = jax.jit(algo._rollout)(state, jax.random.PRNGKey(1))

def learn(state, rollout, key):
  batch = algo._make_unrolls(state.obs_stats, rollout)
  (params, opt), m = jax.lax.scan(lambda c, k: algo._epoch(c, batch, k),
                                  (state.params, state.opt_state), jax.random.split(key, 16))
  return params, m["total_loss"]
f = jax.jit(learn)
t = time.perf_counter(); out = f(state, rollout, jax.random.PRNGKey(2)); jax.block_until_ready(out)
print(which, "compile+first", round(time.perf_counter() - t, 1), flush=True)
times = []
for i in range(3):
  t = time.perf_counter(); out = f(state, rollout, jax.random.PRNGKey(3 + i)); jax.block_until_ready(out)
  times.append(time.perf_counter() - t)
print(which, "learn s", [round(x, 2) for x in times], "loss", float(out[1][-1, -1]), flush=True)
