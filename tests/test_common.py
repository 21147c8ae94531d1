"""Tests for what the algorithms share (algorithms/common): the training-episode metrics and
the observation normaliser."""

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.common import episodes, normalization, sharding
from tasks.env import StepResult


def _f32(x):
  return jnp.asarray(x, jnp.float32)


# ---------------------------------------------------------------- training-episode metrics


def test_episode_metrics_by_hand():
  # Three steps of two envs: env 0 ends an episode of return 5 at t=1, env 1 one of return 2
  # at t=2 after a physics blow-up.
  nonfinite = _f32([[0, 0], [0, 0], [0, 1]])
  result = StepResult(
      reward=_f32([[1, 1], [4, 0], [0, 1]]), termination=nonfinite,
      truncation=_f32([[0, 0], [1, 0], [0, 0]]),
      final_obs=_f32([[[0.5], [-1]], [[2], [0]], [[-3], [0]]]),
      episode_return=_f32([[1, 1], [5, 1], [0, 2]]), episode_length=jnp.ones((3, 2)),
      nonfinite=nonfinite)
  m = episodes.episode_metrics(result, sharding.Shards(1))
  np.testing.assert_allclose(m["episodes"], 2)
  np.testing.assert_allclose(m["episode_return"], (5 + 2) / 2)
  np.testing.assert_allclose(m["reward_mean"], 7 / 6)
  np.testing.assert_allclose(m["nonfinite_steps"], 1)
  np.testing.assert_allclose(m["obs_abs_max"], 3)
  # No episode ended: NaN, which the harness's mean over iterations skips (a 0 would count).
  none = episodes.episode_metrics(
      result.replace(termination=jnp.zeros((3, 2)), truncation=jnp.zeros((3, 2))),
      sharding.Shards(1))
  assert none["episodes"] == 0 and np.isnan(none["episode_return"])


# ---------------------------------------------------------------- normaliser


def test_normaliser_matches_numpy_over_several_updates():
  rng = np.random.default_rng(0)
  state = normalization.init(3)
  np.testing.assert_allclose(normalization.normalize(state, _f32([[1.0, 2.0, 3.0]])),
                             [[1.0, 2.0, 3.0]])
  update = jax.jit(normalization.update)
  seen = []
  for shape in [(5, 3), (2, 7, 3), (1, 3), (40, 3)]:
    x = rng.normal([100.0, -3.0, 0.0], [0.01, 2.0, 5.0], size=shape).astype(np.float32)
    state = update(state, x)
    seen.append(x.reshape(-1, 3))
  seen = np.concatenate(seen).astype(np.float64)
  np.testing.assert_allclose(state.count, len(seen))
  np.testing.assert_allclose(state.mean, seen.mean(0), rtol=1e-5)
  np.testing.assert_allclose(state.var, seen.var(0), rtol=1e-3)
  y = normalization.normalize(state, _f32(seen))
  np.testing.assert_allclose(np.mean(y, 0), 0.0, atol=1e-3)
  np.testing.assert_allclose(np.std(y, 0), 1.0, rtol=1e-3)


def test_normaliser_mask_drops_samples():
  x = _f32([[1.0], [3.0], [100.0]])
  state = normalization.update(normalization.init(1), x, mask=_f32([1, 1, 0]))
  np.testing.assert_allclose([state.count, state.mean[0], state.var[0]], [2.0, 2.0, 1.0])
  empty = normalization.update(normalization.init(1), x, mask=jnp.zeros(3))
  np.testing.assert_allclose([empty.count, empty.mean[0], empty.var[0]], [0.0, 0.0, 1.0])
