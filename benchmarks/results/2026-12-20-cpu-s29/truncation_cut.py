"""Does the truncation bootstrap cost time? Time 16 epochs of 32 minibatches on one fixed
walker_walk rollout, with ``rollout_values`` as now (one pass over T + 1 rows, then a fixed-size
gather of the cut states and one more forward on them) or as Brax PPO does it (the one pass
only: no value of the cut states; the maths differs, the work is Brax's)."""
import pathlib, sys
import jax.numpy as jnp
from algorithms.ppo import ppo as ppo_lib
sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "2026-12-20-cpu-s28"))
from unroll_layout import time_learning  # session 28's timing, the same rollout and sizes

class NoCut(ppo_lib.PPO):
  def _values(self, value_params, obs_tm1, obs_t, truncation):
    v = self._value_net.apply(value_params, jnp.concatenate([obs_tm1, obs_t[-1:]]))
    return v[:-1], v[1:]

if __name__ == "__main__":
  which = sys.argv[1]
  time_learning(NoCut if which == "no_cut" else ppo_lib.PPO, which)
