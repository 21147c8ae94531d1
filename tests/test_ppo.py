"""Tests for PPO: GAE, the loss terms, config checks, learning (the normaliser and episode
metrics it shares: tests/test_common.py)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import rlax

from algorithms.common import normalization
from algorithms.ppo import losses, ppo
from algorithms.ppo.networks import TanhNormal
from algorithms.ppo.ppo import PPOConfig, build
from algorithms.registry import get_algorithm
from tasks.registry import REGISTRY, get_task


def _f32(x):
  return jnp.asarray(x, jnp.float32)


# ---------------------------------------------------------------- GAE


def test_gae_truncation_bootstraps_from_final_obs_and_termination_does_not():
  gamma, lam = 0.9, 0.5
  # Columns: a time limit after step 1, a termination after step 1, no episode end.
  # v_t[1] = 4 is V(final_obs) at the cut; v_tm1[2] = 2 is the value of the reset state.
  r_t = _f32([[1.0] * 3, [2.0] * 3, [3.0] * 3])
  v_tm1 = _f32([[0.5] * 3, [1.0] * 3, [2.0] * 3])
  v_t = _f32([[1.0] * 3, [4.0] * 3, [3.0] * 3])
  termination = _f32([[0, 0, 0], [0, 1, 0], [0, 0, 0]])
  truncation = _f32([[0, 0, 0], [1, 0, 0], [0, 0, 0]])
  done = jnp.maximum(termination, truncation)
  adv = losses.generalized_advantage_estimation(
      r_t, gamma * (1 - termination), gamma * (1 - done), v_tm1, v_t, lam)
  # delta = r + gamma (1 - term) v_t - v_tm1:  1.4, 4.6 (truncated) or 1.0 (terminated), 3.7.
  # A_2 = 3.7; A_1 = delta_1 (+ 0.45 A_2 only without an episode end); A_0 = 1.4 + 0.45 A_1.
  expected = np.array([[1.4 + 0.45 * 4.6, 1.4 + 0.45 * 1.0, 1.4 + 0.45 * (4.6 + 0.45 * 3.7)],
                       [4.6, 1.0, 4.6 + 0.45 * 3.7],
                       [3.7, 3.7, 3.7]])
  np.testing.assert_allclose(adv, expected, rtol=1e-6)


def test_gae_without_episode_ends_matches_rlax():
  key = jax.random.PRNGKey(0)
  r_t, values = jax.random.normal(key, (2, 7))
  values = jnp.concatenate([values, _f32([0.3])])
  discount = jnp.full((7,), 0.97)
  ours = losses.generalized_advantage_estimation(
      r_t[:, None], discount[:, None], discount[:, None], values[:-1, None], values[1:, None],
      0.8)[:, 0]
  theirs = rlax.truncated_generalized_advantage_estimation(r_t, discount, 0.8, values)
  np.testing.assert_allclose(ours, theirs, rtol=1e-5, atol=1e-6)


def _rollout_with_episode_ends(num_steps, num_envs, episode_length, seed=0):
  """Observations, terminations and truncations of a [T, K] rollout whose envs reset as
  BatchedEnv's do: at a termination (probability 0.2 a step) or after L steps, from
  episode counters that start anywhere in [0, L)."""
  rng = np.random.default_rng(seed)
  obs_tm1, obs_t = np.zeros((2, num_steps, num_envs, 2), np.float32)
  termination, truncation = np.zeros((2, num_steps, num_envs), np.float32)
  for k in range(num_envs):
    x, step = rng.normal(size=2), rng.integers(episode_length)
    for t in range(num_steps):
      obs_tm1[t, k], obs_t[t, k] = x, rng.normal(size=2)
      step += 1
      termination[t, k] = rng.random() < 0.2
      truncation[t, k] = step >= episode_length and not termination[t, k]
      x = obs_t[t, k]
      if termination[t, k] or truncation[t, k]:
        x, step = rng.normal(size=2), 0
  return obs_tm1, obs_t, termination, truncation


@pytest.mark.parametrize("episode_length", [1, 2, 3, 1000])  # 1: the two-pass branch
def test_rollout_values_equal_two_passes_wherever_gae_reads_them(episode_length):
  # Two seeds under jit and vmap, as the harness runs them, each with its own episode ends.
  seeds = [_rollout_with_episode_ends(9, 4, episode_length, seed) for seed in (0, 1)]
  obs_tm1, obs_t, termination, truncation = (np.stack(x) for x in zip(*seeds))
  assert episode_length == 1000 or truncation[:, :-1].sum() >= 4
  value_fn = lambda x: jnp.tanh(x) @ _f32([1.0, -2.0])
  v_tm1, v_t = jax.jit(jax.vmap(lambda *a: ppo.rollout_values(value_fn, *a, episode_length)))(
      obs_tm1, obs_t, truncation)
  np.testing.assert_allclose(v_tm1, value_fn(obs_tm1), rtol=1e-6)
  # After a termination V(x_t) meets a zero discount; everywhere else it must be exact.
  alive = termination == 0
  np.testing.assert_allclose(np.where(alive, v_t, 0.0), np.where(alive, value_fn(obs_t), 0.0),
                             rtol=1e-6)


# ---------------------------------------------------------------- losses


def test_clipped_surrogate_by_hand():
  log_ratio = jnp.log(_f32([0.5, 1.0, 1.5, 1.5]))
  adv = _f32([1.0, -1.0, 1.0, -1.0])
  # min(rho A, clip(rho) A): 0.5, -1, 1.2 (clipped gain), -1.5 (unclipped loss).
  loss = losses.clipped_surrogate_loss(log_ratio, adv, 0.2)
  np.testing.assert_allclose(loss, -(0.5 - 1.0 + 1.2 - 1.5) / 4, rtol=1e-6)
  np.testing.assert_allclose(losses.clip_fraction(log_ratio, 0.2), 0.75)
  # The clipped gain has no gradient; the others have A rho / N.
  grad = jax.grad(losses.clipped_surrogate_loss)(log_ratio, adv, 0.2)
  np.testing.assert_allclose(grad, [-0.5 / 4, 1.0 / 4, 0.0, 1.5 / 4], rtol=1e-6)


def test_value_loss_by_hand():
  v, g, v_old = _f32([2.5, 1.0]), _f32([3.0, 2.0]), _f32([1.0, 1.0])
  # Unclipped: 1/2 mean(0.25, 1.0). Clipped (eps 0.5): V -> 1.5, 1.0; max(0.25, 2.25), 1.0.
  np.testing.assert_allclose(losses.value_loss(v, g, v_old, None), 0.5 * 1.25 / 2, rtol=1e-6)
  np.testing.assert_allclose(losses.value_loss(v, g, v_old, 0.5), 0.5 * 3.25 / 2, rtol=1e-6)


def test_approx_kl_and_advantage_normalisation():
  np.testing.assert_allclose(losses.approx_kl(jnp.log(_f32([2.0]))), 1.0 - math.log(2.0),
                             rtol=1e-6)
  a = losses.normalize_advantages(_f32([1.0, 2.0, 3.0, 6.0]))
  np.testing.assert_allclose([a.mean(), a.std()], [0.0, 1.0], atol=1e-6)


def test_tanh_normal_log_prob_is_the_change_of_variables():
  dist = TanhNormal(min_std=1e-3)
  params = _f32([[0.3, -1.0, 0.5, 0.2]])  # mu = (0.3, -1.0), rho = (0.5, 0.2)
  u = _f32([[0.1, -2.0]])
  mu, sigma = np.array([0.3, -1.0]), np.log1p(np.exp([0.5, 0.2])) + 1e-3
  a = np.tanh(np.array([0.1, -2.0]))
  gauss = -0.5 * ((np.array([0.1, -2.0]) - mu) / sigma) ** 2 - np.log(sigma * np.sqrt(2 * np.pi))
  expected = np.sum(gauss - np.log(1 - a**2))
  np.testing.assert_allclose(dist.log_prob(params, u), [expected], rtol=1e-5)
  np.testing.assert_allclose(dist.mode(params), np.tanh([[0.3, -1.0]]), rtol=1e-6)


def test_tanh_normal_entropy_estimate_matches_quadrature():
  dist = TanhNormal(min_std=1e-3)
  mu, rho = 0.7, -0.3
  sigma = math.log1p(math.exp(rho)) + 1e-3
  # H[tanh(U)] = -int p_U(u) [log p_U(u) - log(1 - tanh(u)^2)] du on a fine grid.
  u = np.linspace(mu - 12 * sigma, mu + 12 * sigma, 200_001)
  log_p = -0.5 * ((u - mu) / sigma) ** 2 - np.log(sigma * np.sqrt(2 * np.pi))
  integrand = np.exp(log_p) * -(log_p - np.log1p(-np.tanh(u) ** 2))
  exact = np.sum(integrand) * (u[1] - u[0])
  params = jnp.tile(_f32([[mu, rho]]), (50_000, 1))
  estimate = jnp.mean(dist.entropy(params, jax.random.PRNGKey(3)))
  np.testing.assert_allclose(estimate, exact, atol=0.01)


# ---------------------------------------------------------------- GAE per minibatch


def _toy_env(episode_length: int = 5):
  """Random starts, a reward for actions near 0.5, a termination when obs[0] passes 1.2 and
  truncations every ``episode_length`` steps: both kinds of episode end inside an unroll."""
  from helpers import ToyState, make_toy_env

  def reset(key):
    return ToyState(obs=jax.random.normal(key, (3,)), reward=jnp.float32(0),
                    done=jnp.float32(0), t=jnp.float32(0))

  def step(s, action):
    t = s.t + 1
    obs = jnp.stack([s.obs[0] + 0.3 * action[0], jnp.sin(t + s.obs[1]), s.obs[2]])
    return ToyState(obs=obs, reward=1.0 - jnp.square(action[0] - 0.5),
                    done=(obs[0] > 1.2).astype(jnp.float32), t=t)

  return make_toy_env("pendulum_swingup", episode_length, reset, step)


def test_unrolls_are_consecutive_steps_of_one_env():
  cfg = PPOConfig(num_envs=2, unroll_length=3, batch_size=2, num_minibatches=3,
                  gae_per_minibatch=True)
  assert cfg.num_unrolls == 3
  step_id = (10 * jnp.arange(9)[:, None] + jnp.arange(2)[None]).astype(jnp.float32)  # 10 t + k
  rollout = ppo.Rollout(obs=jnp.repeat(step_id[..., None], 3, -1), raw_action=step_id[..., None],
                        log_prob=step_id, reward=step_id, termination=0 * step_id,
                        truncation=0 * step_id, next_obs=jnp.repeat(step_id[..., None], 3, -1) + 1)
  unrolls = build(_toy_env(), cfg)._make_unrolls(normalization.init(3), rollout)
  assert unrolls.log_prob.shape == (3, 6) and unrolls.obs.shape == (3, 6, 3)
  for column in range(6):  # column u K + k: steps u L .. u L + L - 1 of env k
    u, k = divmod(column, 2)
    want = [10 * (3 * u + i) + k for i in range(3)]
    np.testing.assert_array_equal(unrolls.log_prob[:, column], want)
    np.testing.assert_array_equal(unrolls.next_obs[:, column, 0], np.add(want, 1))


def test_gae_per_minibatch_with_one_unroll_is_the_per_rollout_loss():
  """With one unroll per env taken as one minibatch, the value net of the step is the one
  that collected the rollout: both ways give the same advantages, loss and gradient."""
  base = dict(num_envs=4, unroll_length=12, batch_size=4, num_minibatches=1,
              policy_layer_sizes=(8,), value_layer_sizes=(8,))
  env = _toy_env()
  per_rollout, per_minibatch = (build(env, PPOConfig(**base, gae_per_minibatch=flag))
                                for flag in (False, True))
  state = per_rollout.init(jax.random.PRNGKey(0))
  _, rollout, _ = per_rollout._rollout(state, jax.random.PRNGKey(1))
  assert float(rollout.truncation.sum()) > 0 and float(rollout.termination.sum()) > 0
  stats = normalization.update(state.obs_stats, rollout.obs)
  batch, batch_metrics = per_rollout._make_batch(state.params.value, stats, rollout)
  unrolls = per_minibatch._make_unrolls(stats, rollout)
  # One step later the value net has moved: perturb it, so that the two ways must differ.
  moved = state.params.replace(value=jax.tree.map(lambda x: x + 0.1, state.params.value))
  key = jax.random.PRNGKey(2)
  (loss_a, metrics_a), grad_a = jax.value_and_grad(per_rollout._loss, has_aux=True)(
      state.params, batch, key)
  (loss_b, metrics_b), grad_b = jax.value_and_grad(per_minibatch._loss, has_aux=True)(
      state.params, unrolls, key)
  np.testing.assert_allclose(loss_a, loss_b, rtol=1e-5)
  for a, b in zip(jax.tree.leaves(grad_a), jax.tree.leaves(grad_b)):
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-6)
  for name in ("value_mean", "advantage_std", "explained_variance"):
    np.testing.assert_allclose(batch_metrics[name], metrics_b[name], rtol=1e-5, err_msg=name)
  loss_moved, _ = per_minibatch._loss(moved, unrolls, key)
  stale, _ = per_rollout._loss(moved, batch, key)
  assert abs(float(loss_moved) - float(stale)) > 1e-3  # advantages follow the value net


def test_gae_per_minibatch_trains_under_vmap():
  cfg = PPOConfig(num_envs=4, unroll_length=5, batch_size=4, num_minibatches=3,
                  num_updates_per_batch=2, gae_per_minibatch=True, policy_layer_sizes=(8,),
                  value_layer_sizes=(8,))
  algo = build(_toy_env(), cfg)
  state = jax.jit(jax.vmap(algo.init))(jax.random.split(jax.random.PRNGKey(0), 2))
  state, metrics = jax.jit(jax.vmap(algo.train_iteration))(state)
  assert int(state.learner_steps[0]) == 6 and int(state.actor_steps[0]) == 4 * 15
  for name in ("value_mean", "explained_variance", "policy_loss", "approx_kl"):
    assert metrics[name].shape == (2,) and np.isfinite(metrics[name]).all(), name


# ---------------------------------------------------------------- config and defaults


@pytest.mark.parametrize("field,value,message", [
    ("num_envs", 0, "num_envs"), ("unroll_length", 0, "unroll_length"),
    ("num_minibatches", 0, "num_minibatches"), ("batch_size", 0, "batch_size"),
    ("num_updates_per_batch", 0, "num_updates_per_batch"),
    ("num_envs", 3, "multiple of num_envs"), ("learning_rate", 0.0, "learning_rate"),
    ("clipping_epsilon", 0.0, "clipping_epsilon"),
    ("value_clipping_epsilon", -1.0, "value_clipping_epsilon"), ("discount", 1.5, "discount"),
    ("gae_lambda", -0.1, "gae_lambda"), ("entropy_cost", -1.0, "entropy_cost"),
    ("reward_scaling", 0.0, "reward_scaling"), ("max_grad_norm", 0.0, "max_grad_norm"),
    ("policy_layer_sizes", (), "policy_layer_sizes"), ("activation", "nope", "activation"),
])
def test_impossible_config_raises(field, value, message):
  with pytest.raises(ValueError, match=message):
    PPOConfig(**{field: value})


def test_gae_per_minibatch_refuses_a_clipped_value_loss():
  with pytest.raises(ValueError, match="V_old"):
    PPOConfig(gae_per_minibatch=True, value_clipping_epsilon=0.2)


def test_dm_control_defaults_match_playground():
  params = pytest.importorskip("mujoco_playground.config.dm_control_suite_params")
  entry = get_algorithm("ppo")
  for spec in REGISTRY.values():
    if not spec.available or "mjx" not in spec.backends or spec.factory:
      continue  # Playground's table covers its own DM Control tasks, not our ports
    ours, theirs = entry.defaults(spec), params.brax_ppo_config(spec.source_name)
    assert theirs.action_repeat == 1 and theirs.normalize_observations, spec.name
    got = (ours.num_envs, ours.unroll_length, ours.batch_size, ours.num_minibatches,
           ours.num_updates_per_batch, ours.learning_rate, ours.discount, ours.entropy_cost,
           ours.reward_scaling, ours.suggested_env_steps)
    want = (theirs.num_envs, theirs.unroll_length, theirs.batch_size, theirs.num_minibatches,
            theirs.num_updates_per_batch, theirs.learning_rate, theirs.discounting,
            theirs.entropy_cost, theirs.reward_scaling, theirs.num_timesteps)
    assert got == want, spec.name


def test_networks_initialise_as_brax_ppo():
  """Layer by layer, our policy and value kernels have the shapes and the uniform range
  (+-sqrt(3 / fan_in), LeCun) of Brax's ``make_ppo_networks`` at the same sizes: the largest
  |w| of each is within 10 % of the bound (the smallest kernel has 64 draws: 0.9^64 ~ 1e-3
  chance of a miss, for this fixed key none). At Acme's scale 1/3 every bound is 0.58x."""
  brax_ppo = pytest.importorskip("brax.training.agents.ppo.networks")
  from algorithms.ppo.networks import PolicyNetwork, ValueNetwork
  obs_size, action_size, cfg = 5, 1, PPOConfig()
  theirs = brax_ppo.make_ppo_networks(obs_size, action_size)
  key, dummy = jax.random.PRNGKey(0), jnp.zeros((1, obs_size))
  ours = {"policy": PolicyNetwork(action_size, cfg.policy_layer_sizes).init(key, dummy),
          "value": ValueNetwork(cfg.value_layer_sizes).init(key, dummy)}
  theirs = {"policy": theirs.policy_network.init(key), "value": theirs.value_network.init(key)}

  def kernels(params):  # in depth order: the layer names (Dense_i, hidden_i) sort by i < 10
    return [np.asarray(leaf) for path, leaf in jax.tree_util.tree_flatten_with_path(params)[0]
            if "kernel" in jax.tree_util.keystr(path)]

  for net in ("policy", "value"):
    a, b = kernels(ours[net]), kernels(theirs[net])
    assert [k.shape for k in a] == [k.shape for k in b], net
    for k_ours, k_theirs in zip(a, b):
      bound = math.sqrt(3.0 / k_ours.shape[0])
      for k in (k_ours, k_theirs):
        assert 0.9 * bound < np.abs(k).max() <= bound, (net, k.shape)


# ---------------------------------------------------------------- on the MJX env

# CI size: 128 envs x 80 steps per iteration (4 unrolls of 20), 8 minibatches x 4 epochs;
# narrower networks than the Playground defaults so that 2 CPU cores train 3 seeds at once.
_CI = PPOConfig(num_envs=128, unroll_length=20, batch_size=64, num_minibatches=8,
                num_updates_per_batch=4, discount=0.99, policy_layer_sizes=(32, 32),
                value_layer_sizes=(64, 64))
_SEEDS = 3
_ITERATIONS = 70  # 716,800 env steps per seed


@pytest.fixture(scope="module")
def cartpole():
  from tasks.env import make_env
  env = make_env(get_task("cartpole_swingup"), "mjx")
  algo = build(env, _CI)
  init = jax.jit(jax.vmap(algo.init))
  step = jax.jit(jax.vmap(algo.train_iteration))
  return env, algo, init, step


def test_same_seed_same_result(cartpole):
  _, _, init, step = cartpole
  keys = jax.random.split(jax.random.PRNGKey(7), _SEEDS)

  def run():
    state = init(keys)
    for _ in range(2):
      state, metrics = step(state)
    return state, metrics

  (a, ma), (b, mb) = run(), run()
  for x, y in zip(jax.tree.leaves(a.params), jax.tree.leaves(b.params)):
    np.testing.assert_array_equal(x, y)
  np.testing.assert_array_equal(a.obs_stats.mean, b.obs_stats.mean)
  assert int(a.actor_steps[0]) == 2 * _CI.num_envs * _CI.rollout_length
  assert int(a.learner_steps[0]) == 2 * _CI.num_updates_per_batch * _CI.num_minibatches
  for name, value in ma.items():
    assert value.shape == (_SEEDS,), name
    # episode_return is NaN exactly when no training episode ended in the rollout.
    finite = ma["episodes"] > 0 if name == "episode_return" else True
    np.testing.assert_array_equal(np.isfinite(value), finite, err_msg=name)
    np.testing.assert_array_equal(value, mb[name])
  # Different seeds in the batch learn differently.
  assert not np.array_equal(a.params.policy["params"]["MLP_0"]["Dense_0"]["kernel"][0],
                            a.params.policy["params"]["MLP_0"]["Dense_0"]["kernel"][1])


@pytest.mark.slow
def test_ppo_beats_random_on_cartpole_swingup(cartpole):
  from helpers import random_policy_params
  from harness.evaluation import evaluate

  env, algo, init, step = cartpole
  state = init(jax.random.split(jax.random.PRNGKey(0), _SEEDS))
  for _ in range(_ITERATIONS):
    state, _ = step(state)

  def score(agent, params, key):
    return evaluate(env, agent.policy, params, key, 16).returns.mean()

  eval_keys = jax.random.split(jax.random.PRNGKey(1), _SEEDS)
  ppo = jax.jit(jax.vmap(lambda p, k: score(algo, p, k)))(
      jax.vmap(algo.policy_params)(state), eval_keys)
  rand, rand_params = random_policy_params(env, jax.random.split(jax.random.PRNGKey(0), _SEEDS))
  baseline = jax.jit(jax.vmap(lambda p, k: score(rand, p, k)))(rand_params, eval_keys)
  ppo, baseline = float(np.median(ppo)), float(np.median(baseline))
  print(f"cartpole_swingup median return: ppo {ppo:.1f}, random {baseline:.1f}")
  # Random scores ~25 of 1000; PPO reaches ~200 here (see README).
  assert ppo > 3.0 * baseline + 50.0, (ppo, baseline)
