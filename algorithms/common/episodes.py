"""Training-episode metrics, one definition for every algorithm."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from algorithms.common import sharding


def episode_metrics(done: jax.Array, episode_return: jax.Array, reward: jax.Array,
                    nonfinite: jax.Array, shards: sharding.Shards) -> dict[str, jax.Array]:
  """Metrics of the training steps of one iteration, reduced over devices.

  Args:
    done, episode_return, nonfinite: ``StepResult`` fields of every step of the iteration,
      any shape (e.g. [T, K]); ``episode_return`` counts where ``done``.
    reward: the steps' rewards.

  ``episode_return`` is the mean return of the episodes that ended in the iteration and NaN
  when none did. Not 0: the K envs start together and run 1000-step episodes, so most
  iterations end none, and the harness's mean over iterations skips NaNs but would count
  zeros, understating the return by the share of iterations without an ending.
  """
  n, total, blown_up = shards.sum((done.sum(), (done * episode_return).sum(), nonfinite.sum()))
  return {"episodes": n,
          "episode_return": jnp.where(n > 0, total / jnp.maximum(n, 1.0), jnp.nan),
          "reward_mean": shards.mean(reward.mean()),
          "nonfinite_steps": blown_up}  # physics blow-ups, ended as terminations (tasks/env.py)
