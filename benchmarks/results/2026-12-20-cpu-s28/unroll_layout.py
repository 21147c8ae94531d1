"""Does the unrolls' layout cost time? Time 16 epochs of 32 minibatches on one fixed rollout,
with the unrolls time-major [L, N, ...] (as now: shuffled along axis 1) or batch-major
[N, L, ...] (shuffled along axis 0, as Brax does; each minibatch swapped back to time-major).
(Session 29 made the timing a function, for ``../2026-12-20-cpu-s29/truncation_cut.py``.)"""
import sys, time, dataclasses
import jax, jax.numpy as jnp
from tasks import get_task
from tasks.env import make_env
from algorithms.ppo import ppo as ppo_lib
from algorithms.ppo.variants import defaults

class BatchMajor(ppo_lib.PPO):
  def _make_unrolls(self, obs_stats, rollout):
    u = super()._make_unrolls(obs_stats, rollout)
    return jax.tree.map(lambda x: jnp.swapaxes(x, 0, 1), u)
  def _epoch(self, carry, batch, key):
    cfg, shards = self.config, self.shards
    perm_key, loss_key = map(shards.fold_in, jax.random.split(key))
    size = shards.local(cfg.batch_size)
    perm = jax.random.permutation(perm_key, batch.log_prob.shape[0])
    split = lambda x: jnp.reshape(jnp.take(x, perm, axis=0), (cfg.num_minibatches, size) + x.shape[1:])
    return jax.lax.scan(self._sgd_step, carry, (jax.tree.map(split, batch),
                        jax.random.split(loss_key, cfg.num_minibatches)))
  def _unroll_targets(self, value_params, mb):
    return super()._unroll_targets(value_params, jax.tree.map(lambda x: jnp.swapaxes(x, 0, 1), mb))

def time_learning(algo_cls, which):
  """Times 16 epochs of 32 minibatches of ``algo_cls`` on one fixed walker_walk rollout."""
  spec = get_task("walker_walk")
  env = make_env(spec, "mjx")
  cfg = dataclasses.replace(defaults("ppo", spec), num_envs=64, unroll_length=30,
                            batch_size=32, num_minibatches=32, num_updates_per_batch=16)
  algo = algo_cls(env, cfg)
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

if __name__ == "__main__":
  which = sys.argv[1]
  time_learning(BatchMajor if which == "batch_major" else ppo_lib.PPO, which)
