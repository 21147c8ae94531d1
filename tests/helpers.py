"""Helpers that several test modules use (``from helpers import ...``).

A module rather than fixtures in conftest.py: tests/test_sharding.py also runs as a script,
where fixtures do not exist, and imports it from there too (tests/ is then ``sys.path[0]``).
"""

from __future__ import annotations

import dataclasses

import flax.struct
import jax
import jax.numpy as jnp
import pytest

import tasks
from tasks.env import BatchedEnv


def warp_env(spec: tasks.TaskSpec) -> BatchedEnv:
  """``spec``'s env on MuJoCo Warp; the test is skipped where Warp cannot run."""
  try:
    return tasks.make_env(spec, "warp")
  except RuntimeError as e:  # no Warp here: the error must say so in one line
    assert "warp" in str(e) and "\n" not in str(e)
    pytest.skip(f"MuJoCo Warp cannot run here: {e}")


def random_policy_params(env: BatchedEnv, keys: jax.Array):
  """(the random policy, its parameters for each of ``keys``), from one jitted init: eagerly,
  init's reset of the envs compiles its ops one by one (~40 s); under jit XLA drops it, as
  the parameters (a key) do not depend on it."""
  from algorithms.random.random_policy import RandomConfig, RandomPolicy
  rand = RandomPolicy(env, RandomConfig())
  return rand, jax.jit(jax.vmap(lambda k: rand.policy_params(rand.init(k))))(keys)


def rollout(env: BatchedEnv, num_envs: int, num_steps: int, actions: str = "zeros"):
  """``run(key)``: reset ``num_envs`` envs and step them ``num_steps`` times in one scan, with
  zero or (``actions="uniform"``) uniform random actions; returns (first state, last state,
  per-step (result, obs, episode_step, episode_return))."""
  a = env.spec.action_size

  def run(key):
    first = env.reset(key, num_envs)
    if actions == "zeros":
      acts = jnp.zeros((num_steps, num_envs, a))
    else:
      acts = jax.random.uniform(jax.random.fold_in(key, 1), (num_steps, num_envs, a),
                                minval=-1.0, maxval=1.0)

    def body(state, action):
      state, result = env.step(state, action)
      return state, (result, state.obs, state.episode_step, state.episode_return)

    last, per_step = jax.lax.scan(body, first, acts)
    return first, last, per_step

  return run


@flax.struct.dataclass
class ToyState:
  """The physics state of a toy ``BatchedEnv``: what the env reads (obs, reward, done) and a
  step count. Toys that need more subclass it."""
  obs: jax.Array
  reward: jax.Array
  done: jax.Array
  t: jax.Array


def make_toy_env(task: str, episode_length: int, reset, step) -> BatchedEnv:
  """A ``BatchedEnv`` of the pure ``reset(key)`` and ``step(state, action)``, with ``task``'s
  spec (its |A| and |X|) and ``episode_length``."""
  spec = dataclasses.replace(tasks.get_task(task), episode_length=episode_length)
  return BatchedEnv(spec=spec, backend="mjx", _reset_one=reset, _step_one=step)
