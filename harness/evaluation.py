"""Evaluation: the paper's "snapshot the policy and test it without exploration noise"."""

from __future__ import annotations

from typing import Any, Callable

import flax.struct
import jax
import jax.numpy as jnp

from tasks.env import BatchedEnv


@flax.struct.dataclass
class EvalResult:
  returns: jax.Array
  """[num_envs] undiscounted return of one full episode per eval env."""
  lengths: jax.Array
  """[num_envs] its length (episode_length unless it terminated early)."""


def evaluate(env: BatchedEnv, policy: Callable[[Any, jax.Array], jax.Array], params: Any,
             key: jax.Array, num_envs: int) -> EvalResult:
  """Runs one full episode in each of ``num_envs`` envs with the deterministic policy.

  Each env runs until its first termination or the time limit; later (auto-reset) steps are
  masked out, so every env contributes exactly one complete episode.
  """
  state = env.reset(key, num_envs)

  def step(carry, _):
    state, alive, ret, length = carry
    state, result = env.step(state, policy(params, state.obs))
    ret = ret + alive * result.reward
    length = length + alive.astype(jnp.int32)
    alive = alive * (1.0 - result.done)
    return (state, alive, ret, length), None

  init = (state, jnp.ones(num_envs), jnp.zeros(num_envs), jnp.zeros(num_envs, jnp.int32))
  (_, _, returns, lengths), _ = jax.lax.scan(step, init, None, length=env.spec.episode_length)
  return EvalResult(returns=returns, lengths=lengths)
