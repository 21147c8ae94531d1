"""Training-episode metrics, one definition for every algorithm."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from algorithms.common import sharding
from tasks.env import StepResult


def episode_metrics(result: StepResult, shards: sharding.Shards) -> dict[str, jax.Array]:
  """Metrics of the training steps of one iteration, reduced over devices.

  Args:
    result: the ``StepResult`` of every step of the iteration, any leading shape (e.g.
      [T, K]); ``episode_return`` counts where ``done``.

  ``episode_return`` is the mean return of the episodes that ended in the iteration and NaN
  when none did. Not 0: the K envs start together and run 1000-step episodes, so most
  iterations end none, and the harness's mean over iterations skips NaNs but would count
  zeros, understating the return by the share of iterations without an ending.
  ``obs_abs_max`` is the largest |observation| the env returned: how near its bound
  (``tasks.env.MAX_OBS``) the physics came, as huge finite values overflow a layer norm.
  """
  done = result.done
  n, total, blown_up = shards.sum((done.sum(), (done * result.episode_return).sum(),
                                   result.nonfinite.sum()))
  return {"episodes": n,
          "episode_return": jnp.where(n > 0, total / jnp.maximum(n, 1.0), jnp.nan),
          "reward_mean": shards.mean(result.reward.mean()),
          "nonfinite_steps": blown_up,  # physics blow-ups, ended as terminations (tasks/env.py)
          "obs_abs_max": shards.max(jnp.abs(result.final_obs).max())}
