"""Tests for the D4PG family: config checks, variant defaults, the training loop, learning."""

import dataclasses
import functools
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms.d4pg import replay as replay_lib
from algorithms.d4pg.config import D4PGConfig
from algorithms.d4pg.learner import preactivation_penalty
from algorithms.d4pg.variants import build, defaults
from tasks.env import MAX_OBS
from tasks.registry import get_task

# ---------------------------------------------------------------- config and variants


@pytest.mark.parametrize("overrides,message", [
    (dict(num_atoms=1), "num_atoms must be >= 2, got 1"),
    (dict(v_min=10.0, v_max=10.0), "v_min (10.0) must be < v_max (10.0)"),
    (dict(v_min=5.0, v_max=-5.0), "v_min (5.0) must be < v_max (-5.0)"),
    (dict(batch_size=2048, replay_size=1024, min_replay_size=100, num_envs=1),
     "batch_size (2048) must be <= replay_size (1024)"),
    (dict(n_step=0), "n_step must be >= 1, got 0"),
    (dict(max_grad_norm=0.0), "max_grad_norm must be > 0 or None, got 0.0"),
    (dict(critic="quantile"),
     "critic must be one of categorical, mixture_of_gaussians, scalar, got 'quantile'"),
    (dict(replay_size=4096, min_replay_size=100, num_envs=1024),
     "replay_size (4096) must hold more than max(n_step, unroll_length) steps"),
    (dict(discount=1.5), "discount must be in [0, 1], got 1.5"),
    (dict(min_replay_size=2_000_000), "min_replay_size (2000000) must be <= replay_size"),
    (dict(mog_init="quantiles"), "mog_init must be one of zero, support, got 'quantiles'"),
    (dict(mog_priority="loss"), "mog_priority must be one of mean_td, kl, got 'loss'"),
    (dict(mog_samples=0), "mog_samples must be >= 1, got 0"),
    (dict(mog_min_scale=0.0), "mog_min_scale must be > 0, got 0.0"),
    (dict(importance_anneal_steps=-1), "importance_anneal_steps must be >= 0, got -1"),
    (dict(priority_floor=0.0), "priority_floor must be > 0, got 0.0"),
    (dict(importance_exponent=1.5, importance_anneal_steps=100),
     "importance_exponent (1.5) must be <= 1 when importance_anneal_steps > 0"),
    (dict(actor_preactivation_penalty=-1.0), "actor_preactivation_penalty must be >= 0, got -1.0"),
    (dict(actor_preactivation_margin=-0.5), "actor_preactivation_margin must be >= 0, got -0.5"),
    (dict(compute_dtype="float16"),
     "compute_dtype must be one of float32, bfloat16, got 'float16'"),
])
def test_impossible_config_raises_with_a_clear_message(overrides, message):
  """Each impossible value raises ValueError naming the field and the offending value."""
  with pytest.raises(ValueError, match=re.escape(message)):
    D4PGConfig(**overrides)


def test_variant_defaults():
  """d4pg / d3pg / ddpg switches, and the paper's simple vs hard hyperparameter groups."""
  simple, hard = get_task("cartpole_swingup"), get_task("humanoid_run")
  got = {name: defaults(name, simple) for name in ("d4pg", "d3pg", "ddpg")}
  summary = {n: (c.critic, c.n_step, c.prioritized, c.num_envs) for n, c in got.items()}
  assert summary == {"d4pg": ("categorical", 5, True, 1024), "d3pg": ("scalar", 5, True, 1024),
                     "ddpg": ("scalar", 1, False, 1)}
  # DDPG: one update per env step, i.e. 64 updates of 256 per 64-step unroll of one actor.
  assert got["ddpg"].updates_per_iteration == 64 and got["ddpg"].effective_replay_ratio == 256
  # Simple group; support = [0, 1] x (1 - 0.99^1000) / 0.01 = [0, 99.996] rounded out to 100.
  c = got["d4pg"]
  assert (c.actor_lr, c.critic_lr, c.batch_size, c.num_atoms) == (1e-4, 1e-4, 256, 51)
  assert (c.v_min, c.v_max, c.discount) == (0.0, 100.0, 0.99)
  for name in ("d4pg", "d3pg", "ddpg"):
    h = defaults(name, hard)
    assert (h.actor_lr, h.critic_lr, h.batch_size, h.num_atoms) == (5e-5, 5e-5, 512, 101), name
    assert (h.v_min, h.v_max) == (0.0, 100.0), name
  with pytest.raises(ValueError, match="unknown variant 'd5pg'"):
    defaults("d5pg", simple)


# ---------------------------------------------------------------- on the MJX env

_SEEDS = 2
# The learning-test size (one compile per variant, shared by the smoke and seed tests):
# 32 envs x 4 steps per iteration, 8 updates of 128 (replay ratio 8), Acme's network sizes.
# (Actor 64-64 / critic 128-128 halves the time but reached only ~120-280 in 1000 iterations.)
_CI = dict(num_envs=32, unroll_length=4, replay_size=100_000, min_replay_size=1000,
           replay_ratio=8, batch_size=128, actor_lr=3e-4, critic_lr=3e-4)
# Tiny size for the mixture head, the target / actor refresh periods and beta's annealing:
# 4 envs x 2 steps, 2 updates of 8 per iteration, targets copied every 3 learner steps,
# actors every 4, beta from 0.5 to 1 over 8 learner steps.
_TINY = dict(critic="mixture_of_gaussians", num_envs=4, unroll_length=2, replay_size=256,
             min_replay_size=16, replay_ratio=2, batch_size=8, actor_layers=(16, 16),
             critic_layers=(16, 16), t_target=3, t_actors=4, importance_exponent=0.5,
             importance_anneal_steps=8)


@functools.lru_cache(maxsize=None)
def _agent(name):
  """(env, algo, jit(vmap(init)), jit(vmap(train_iteration))) for 'd4pg', 'd3pg' or 'tiny'."""
  from tasks.env import make_env
  spec = get_task("cartpole_swingup")
  env = make_env(spec, "mjx")
  if name == "tiny":
    algo = build(env, dataclasses.replace(defaults("d4pg", spec), **_TINY), "tiny")
  else:
    algo = build(env, dataclasses.replace(defaults(name, spec), **_CI), name)
  return env, algo, jax.jit(jax.vmap(algo.init)), jax.jit(jax.vmap(algo.train_iteration))


@functools.lru_cache(maxsize=None)
def _jitted_update(name):
  """jit(algo._update) of ``_agent(name)``, one compile for every test that calls it."""
  return jax.jit(_agent(name)[1]._update)


def _keys(seed):
  return jax.random.split(jax.random.PRNGKey(seed), _SEEDS)


def _equal(a, b):
  return all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


@pytest.mark.parametrize("name,critic,first_ready", [
    # CI: ready once (4 i - (5 - 1)) x 32 >= 1000 items, i.e. at iteration 9 (4 i - 4 >= 31.25).
    ("d4pg", "categorical", 9), ("d3pg", "scalar", 9),
    # Tiny: (2 i - 4) x 4 >= 16 at iteration 4.
    ("tiny", "mixture_of_gaussians", 4)])
def test_train_iteration_runs_and_counts(name, critic, first_ready):
  """Each head trains: finite metrics; actor steps +K*unroll, learner steps +U once ready."""
  _, algo, init, step = _agent(name)
  c = algo.config
  assert c.critic == critic
  k_u = c.num_envs * c.unroll_length
  updates = c.updates_per_iteration
  assert updates == {"tiny": 2}.get(name, 8)
  state = init(_keys(0))
  learned = 0
  for i in range(1, first_ready + 2):
    state, metrics = step(state)
    learned += updates if i >= first_ready else 0
    np.testing.assert_array_equal(state.actor_steps, i * k_u)
    np.testing.assert_array_equal(state.learner_steps, learned)
    for key, value in metrics.items():
      assert value.shape == (_SEEDS,), key
      # NaN while no training episode has ended yet, and the learner's statistics until it
      # starts (its losses are 0 then).
      if key != "episode_return" and (i >= first_ready or key.endswith("loss")):
        assert np.all(np.isfinite(value)), (i, key, value)
    if i < first_ready:
      assert np.all(metrics["critic_loss"] == 0.0), i
      assert np.all(np.isnan(metrics["importance_ess"])), i
      continue
    if name == "tiny":  # the mean of beta_t = 0.5 + 0.5 t / 8 over this iteration's 2 steps
      t = learned - updates + 0.5
      np.testing.assert_allclose(metrics["importance_exponent"], 0.5 + 0.5 * t / 8, rtol=1e-6)
    else:
      np.testing.assert_array_equal(metrics["importance_exponent"], 1.0)  # the paper's beta
    assert np.all((metrics["importance_ess"] > 0.) & (metrics["importance_ess"] <= 1. + 1e-6))
  assert np.all(metrics["critic_loss"] != 0.0)
  # N-step discounts 0.99^5 = 0.951 (no episode ends within 1000 steps of cartpole).
  np.testing.assert_allclose(metrics["n_step_discount_mean"], 0.99**5, rtol=1e-5)
  assert np.all((metrics["actor_saturation"] >= 0.0) & (metrics["actor_saturation"] <= 1.0))
  np.testing.assert_array_equal(
      replay_lib.num_sampleable(jax.tree.map(lambda x: x[0], state.replay), c.n_step),
      (c.unroll_length * (first_ready + 1) - (c.n_step - 1)) * c.num_envs)


def test_one_seed_program_is_the_vmapped_program_of_one_seed():
  """The harness runs a state of one seed through the iteration itself (``Layout.over_seeds``),
  not a vmap of one: the same learning as ``jit(vmap(train_iteration))``, up to float
  rounding, through the first 6 updates (2 per iteration from iteration 4)."""
  from harness.devices import Layout
  from tasks.env import SEED_AXIS
  _, algo, init, _ = _agent("tiny")
  vmapped = jax.jit(jax.vmap(algo.train_iteration, axis_name=SEED_AXIS))
  plain = Layout(algo).step_program()
  a = init(_keys(2)[:1])
  b = jax.tree.map(jnp.copy, a)  # the step program donates its state
  for _ in range(6):
    (a, metrics_a), (b, metrics_b) = vmapped(a), plain(b)
  assert int(b.learner_steps[0]) == 6
  for x, y in zip(jax.tree.leaves((a, metrics_a)), jax.tree.leaves((b, metrics_b))):
    assert x.shape == y.shape and x.dtype == y.dtype
    np.testing.assert_allclose(x, y, rtol=1e-4, atol=1e-5)


def test_target_and_actor_params_refresh_on_their_periods():
  """t_target = 3: target == online exactly at learner steps 0, 3, 6, ...; t_actors = 4 alike."""
  _, algo, init, step = _agent("tiny")
  state = init(_keys(1))
  for _ in range(3):  # 6 rows written, 8 items sampleable, no learning yet
    state, _ = step(state)
  assert int(state.learner_steps[0]) == 0
  learner_step = jax.jit(jax.vmap(algo._learner_step))
  history = [state.params]
  for s in range(1, 8):
    state, _ = learner_step(state, jax.vmap(jax.random.fold_in, (0, None))(_keys(2), s))
    history.append(state.params)
    assert int(state.learner_steps[0]) == s
    assert not _equal(history[s], history[s - 1]), s  # online params move every step
    # The target is the online params of the last multiple of 3, the actors' of 4.
    assert _equal(state.target, history[s - s % 3]), s
    assert _equal(state.target, state.params) == (s % 3 == 0), s
    assert _equal(state.behaviour, history[s - s % 4].actor), s
    assert _equal(state.behaviour, state.params.actor) == (s % 4 == 0), s
  # Through train_iteration (2 updates each): learner steps 2, 4, 6.
  state = init(_keys(1))
  for i in range(1, 7):
    state, _ = step(state)
    steps = int(state.learner_steps[0])
    assert steps == max(0, 2 * (i - 3)), i
    assert _equal(state.target, state.params) == (steps % 3 == 0), i
    assert _equal(state.behaviour, state.params.actor) == (steps % 4 == 0), i


@pytest.mark.parametrize("obs_value,finite", [(MAX_OBS, True), (1e22, False)])
def test_an_update_on_observations_at_the_env_bound_stays_finite(obs_value, finite):
  """An update on observations of +-MAX_OBS, the largest the env lets into replay, is finite;
  at 1e22 the networks' first layer norm computes E[x^2] - E[x]^2 as inf - inf and the update
  is NaN. (Finite here up to 1e20: the bound has ten orders of magnitude to spare.)"""
  env, algo, init, _ = _agent("d4pg")
  state = jax.tree.map(lambda x: x[0], init(_keys(0)))
  b, size = 16, env.spec.observation_size
  obs = jnp.broadcast_to(obs_value * (-1.0) ** jnp.arange(size), (b, size))
  batch = replay_lib.Batch(obs_tm1=obs, action_tm1=jnp.zeros((b, env.spec.action_size)),
                           reward_t=jnp.ones(b), discount_t=jnp.full(b, 0.99**5), obs_t=obs)
  new, priority, metrics = _jitted_update("d4pg")(state, batch, jnp.ones(b), _keys(1)[0])
  values = [metrics["critic_loss"], metrics["actor_loss"], priority, *jax.tree.leaves(new.params)]
  assert all(bool(jnp.all(jnp.isfinite(v))) for v in values) == finite


def _random_batch(env, b=64):
  """b transitions of standard normal observations and uniform actions, reward 1."""
  size, k_obs, k_act, k_next = env.spec.observation_size, *jax.random.split(
      jax.random.PRNGKey(5), 3)
  return replay_lib.Batch(
      obs_tm1=jax.random.normal(k_obs, (b, size)),
      action_tm1=jax.random.uniform(k_act, (b, env.spec.action_size), minval=-1, maxval=1),
      reward_t=jnp.ones(b), discount_t=jnp.full(b, 0.99**5),
      obs_t=jax.random.normal(k_next, (b, size)))


def _saturated(state, action_size, u=8.0):
  """``state`` with the actor's head biased to pre-activation ``u``: pi = tanh(u) ~ 1."""
  actor = state.params.actor["params"]
  head = {**actor["Dense_0"], "bias": jnp.full((action_size,), u)}
  return state.replace(params=state.params.replace(
      actor={"params": {**actor, "Dense_0": head}}))


def test_a_saturated_actor_is_named_and_gets_no_gradient():
  """An actor whose tanh head sits at its bound (pre-activation 8: tanh' = 4.5e-7) logs
  actor_saturation 1 and an actor gradient ~1e-6 of a fresh actor's, whose actions near 0
  log saturation 0: the failure that froze a seed on cartpole_swingup in session 47."""
  env, algo, init, _ = _agent("d4pg")
  fresh = jax.tree.map(lambda x: x[0], init(_keys(0)))
  stuck, batch = _saturated(fresh, env.spec.action_size), _random_batch(env)
  update, weights = _jitted_update("d4pg"), jnp.ones(batch.reward_t.shape)
  _, _, moving = update(fresh, batch, weights, _keys(1)[0])
  _, _, frozen = update(stuck, batch, weights, _keys(1)[0])
  assert float(moving["actor_saturation"]) == 0.0 and float(frozen["actor_saturation"]) == 1.0
  assert float(moving["actor_grad_norm"]) > 0.0
  assert float(frozen["actor_grad_norm"]) < 1e-5 * float(moving["actor_grad_norm"])


def test_the_preactivation_penalty_pulls_a_saturated_actor_back():
  """With lambda E[u^2] in the actor's loss, the head's bias at u ~ 8 has the gradient
  2 lambda E[u] ~ 16 lambda (the critic's share is ~1e-6 of it, the previous test): 0.16 at
  lambda = 0.01, within the 2 % that the head's small kernel adds to u (|W h| <~ 0.2)."""
  env, algo, init, _ = _agent("d4pg")
  stuck = _saturated(jax.tree.map(lambda x: x[0], init(_keys(0))), env.spec.action_size)
  batch, weights = _random_batch(env), jnp.ones(64)
  penalised = build(env, dataclasses.replace(algo.config, actor_preactivation_penalty=0.01),
                    "d4pg")
  grad = jax.jit(jax.grad(lambda p: penalised._loss(p, stuck.target, batch, weights,
                                                    _keys(1)[0])[0]))(stuck.params)
  np.testing.assert_allclose(grad.actor["params"]["Dense_0"]["bias"], [0.16], rtol=0.03)


def test_the_preactivation_penalty_by_hand_and_at_margin_zero():
  """Beyond the margin m the penalty is quadratic in |u| - m, inside it nothing; at m = 0 it is
  E[u^2], gradient 2 u / n (that the whole learner is then bitwise what it was before the
  margin: `benchmarks/results/2026-12-25-cpu-s54/learner_unchanged.py`)."""
  u = jnp.array([[0.5, -4.0], [3.0, 2.0]])
  # m = 2: (0 + 2^2 + 1^2 + 0) / 4; d/du = 2 (|u| - m) sign(u) / 4 beyond m, 0 inside.
  assert float(preactivation_penalty(u, 2.0)) == 1.25
  np.testing.assert_array_equal(jax.grad(preactivation_penalty)(u, 2.0), [[0.0, -1.0], [0.5, 0.0]])
  # m = 0: (0.25 + 16 + 9 + 4) / 4; d/du = 2 u / 4.
  assert float(preactivation_penalty(u)) == 7.3125
  np.testing.assert_array_equal(jax.grad(preactivation_penalty)(u), [[0.25, -2.0], [1.5, 1.0]])


def test_the_penalty_with_a_margin_pulls_a_saturated_actor_back_less():
  """At u ~ 8 and m = 3 the head's bias gets 2 lambda (u - m) ~ 10 lambda: 0.10 at lambda =
  0.01 (0.16 at m = 0, the test above), within the 4 % that |W h| <~ 0.2 adds to u - m."""
  env, algo, init, _ = _agent("d4pg")
  stuck = _saturated(jax.tree.map(lambda x: x[0], init(_keys(0))), env.spec.action_size)
  batch, weights = _random_batch(env), jnp.ones(64)
  penalised = build(env, dataclasses.replace(algo.config, actor_preactivation_penalty=0.01,
                                             actor_preactivation_margin=3.0), "d4pg")
  grad = jax.jit(jax.grad(lambda p: penalised._loss(p, stuck.target, batch, weights,
                                                    _keys(1)[0])[0]))(stuck.params)
  np.testing.assert_allclose(grad.actor["params"]["Dense_0"]["bias"], [0.10], rtol=0.05)


def test_a_bfloat16_update_keeps_float32_state_and_tracks_float32():
  """compute_dtype="bfloat16": the layers compute in bf16, while parameters, gradients, Adam,
  losses and priorities stay float32; one update from the same state and batch lands within
  bf16's rounding (8 bits of mantissa, ~0.4 %) of the float32 update's losses."""
  env, algo, init, _ = _agent("d4pg")
  state = jax.tree.map(lambda x: x[0], init(_keys(0)))
  bf16 = build(env, dataclasses.replace(algo.config, compute_dtype="bfloat16"), "d4pg")
  b, batch = 64, _random_batch(env, 64)
  key = _keys(1)[0]
  want_state, want_priority, want = _jitted_update("d4pg")(state, batch, jnp.ones(b), key)
  got_state, got_priority, got = jax.jit(bf16._update)(state, batch, jnp.ones(b), key)
  out = bf16.critic_net.apply(state.params.critic, batch.obs_tm1, batch.action_tm1)
  assert out.dtype == jnp.float32 and got_priority.dtype == jnp.float32
  floats = [x for x in jax.tree.leaves((got_state.params, got_state.critic_opt))
            if jnp.issubdtype(x.dtype, jnp.floating)]  # Adam's step count is an int
  assert {x.dtype for x in floats} == {jnp.dtype(jnp.float32)}
  for name in ("critic_loss", "actor_loss"):
    np.testing.assert_allclose(got[name], want[name], rtol=2e-2, err_msg=name)
    assert got[name] != want[name], name  # the layers did compute in bf16
  np.testing.assert_allclose(got_priority, want_priority, rtol=5e-2, atol=1e-3)
  moved = lambda new: jax.tree.map(lambda a, b: a - b, new.params, state.params)
  for a, b_ in zip(jax.tree.leaves(moved(got_state)), jax.tree.leaves(moved(want_state))):
    # Adam's first step is lr * sign(g) almost everywhere: equal signs, as good as equal steps.
    assert np.mean(np.sign(a) == np.sign(b_)) > 0.9


def test_same_seed_same_params():
  """Two independent inits and runs from one seed agree bitwise after learning began."""
  _, _, init, step = _agent("d4pg")

  def run():
    state = init(_keys(7))
    for _ in range(11):  # learning starts at iteration 9: 24 learner steps
      state, _ = step(state)
    return state

  a, b = run(), run()
  assert int(a.learner_steps[0]) == 24
  assert _equal(a.params, b.params) and _equal(a.target, b.target)
  np.testing.assert_array_equal(a.replay.priority, b.replay.priority)
  # The two seeds in the batch differ.
  first = lambda tree, i: jax.tree.map(lambda x: x[i], tree)
  assert not _equal(first(a.params, 0), first(a.params, 1))


# ---------------------------------------------------------------- learning

_ITERATIONS = 1000  # 128k env steps and 8k learner steps per seed
# Measured on five builds of the same maths (each compiles to a different float path, which
# is a different run): random 31.7; D4PG medians 425, 425, 594, 220, 156 (lowest seed 135);
# D3PG 230 (seeds 218, 242). At 128k steps a seed has either swung the pole up (500-900) or
# not yet (130-300), so a margin of 75 over random tells learning from none (an agent that
# does not learn stays at 0-30) without betting on which.
_MARGIN = {"d4pg": 75.0, "d3pg": 75.0}


@pytest.mark.slow
def test_d4pg_and_d3pg_beat_random_on_cartpole_swingup():
  """Median eval return over 2 seeds exceeds the random policy's by a clear margin."""
  from helpers import random_policy_params
  from harness.evaluation import evaluate

  env, d4pg, _, _ = _agent("d4pg")
  _, d3pg, _, _ = _agent("d3pg")
  # Both variants share the actor network, so one evaluation program serves both.
  assert d4pg.actor_net == d3pg.actor_net
  eval_keys = _keys(1)
  score = jax.jit(jax.vmap(lambda p, k: evaluate(env, d4pg.policy, p, k, 8).returns.mean()))
  rand, rand_params = random_policy_params(env, _keys(0))
  baseline = jax.jit(jax.vmap(lambda p, k: evaluate(env, rand.policy, p, k, 8).returns.mean()))(
      rand_params, eval_keys)
  baseline = float(np.median(baseline))
  returns = {}
  for name in ("d4pg", "d3pg"):
    _, algo, init, step = _agent(name)
    state = init(_keys(0))
    for _ in range(_ITERATIONS):
      state, _ = step(state)
    returns[name] = np.asarray(score(jax.vmap(algo.policy_params)(state), eval_keys))
  print(f"cartpole_swingup eval returns: random {baseline:.1f}, "
        + ", ".join(f"{n} {r.round(1).tolist()}" for n, r in returns.items()))
  # Random scores ~25 of 1000.
  for name, r in returns.items():
    assert float(np.median(r)) > baseline + _MARGIN[name], (name, r, baseline)
