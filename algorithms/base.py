"""The interface through which the harness drives every algorithm without knowing which.

An algorithm is built from a task's environment and a config (``build``), and then is four
pure functions. ``train_iteration`` is one jitted program (act in K parallel envs, store or
roll out, learn) and is written so that ``jax.vmap`` over a leading seed axis of the state
runs several seeds at once.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol

import jax

Metrics = Mapping[str, jax.Array]
"""Scalar training metrics of one iteration, logged as ``train/<name>``."""


class TrainState(Protocol):
  """Every algorithm's state carries these counters (int32 scalars)."""
  actor_steps: jax.Array
  """Env steps collected so far, summed over the K parallel actors."""
  learner_steps: jax.Array
  """Gradient updates applied so far."""


class Algorithm(Protocol):
  name: str
  """Registry name (``d4pg``, ``ppo``, ``random``, ...)."""
  steps_per_iteration: int
  """Actor steps one ``train_iteration`` adds (K envs x unroll length)."""

  def init(self, key: jax.Array) -> Any:
    """Fresh state: params, optimiser states, replay or rollout buffers, env state, RNG."""

  def train_iteration(self, state: Any) -> tuple[Any, Metrics]:
    """One iteration of acting and learning. Pure; jit and vmap friendly."""

  def policy_params(self, state: Any) -> Any:
    """The parameters the deterministic evaluation policy uses."""

  def policy(self, params: Any, obs: jax.Array) -> jax.Array:
    """Deterministic action in [-1, 1] for a batch of observations (no exploration noise)."""
