"""PPO (clipped surrogate, GAE(lambda)) on the batched env: config, state and the train step.

One ``train_iteration`` is one PPO iteration, a single pure program:

1. act for ``rollout_length`` = unroll_length * num_unrolls steps in each of the K envs with
   the current stochastic policy (``lax.scan``), recording pre-squash actions and log pi_old;
2. merge the rollout's observations into the running normaliser;
3. cut the rollout into its unrolls of ``unroll_length`` steps;
4. ``num_updates_per_batch`` epochs, each a fresh shuffle of the unrolls into
   ``num_minibatches`` minibatches and one Adam step on each (nested ``lax.scan``); each
   minibatch's loss first computes V(x_tm1), V(x_t) (x_t the true next state;
   ``rollout_values``: one pass, not two) with the value net as it is at that step, then GAE
   advantages and lambda-returns over each unroll, bootstrapping at its end (Brax PPO's way).

With ``gae_per_minibatch=False``, steps 3-4 are instead: the values and GAE once, over the
whole rollout, with the value net that collected it; then epochs that shuffle single
transitions.

The loss of a minibatch is

  L = L_clip(rho, A_hat) + c_V L_V - c_H H[pi],   rho = exp(log pi(a|x) - log pi_old(a|x)),

with A_hat the advantages normalised over the minibatch (see ``losses``).

With ``num_devices = D > 1`` it is the program of one of D devices (``algorithms.common.
sharding``): K / D envs and their rollout; the normaliser merges the moments of all devices'
observations; each minibatch is B / D transitions of every device (each shuffles its own
share), normalised with the whole minibatch's advantage moments, and the gradients are
averaged over devices, so every device takes the step the whole minibatch gives.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import chex
import flax.linen as nn
import flax.struct
import jax
import jax.numpy as jnp
import optax

from algorithms.common import episodes, normalization, optim, sharding
from algorithms.ppo import losses
from algorithms.ppo.networks import PolicyNetwork, TanhNormal, ValueNetwork
from tasks.env import BatchedEnv, EnvState

@dataclasses.dataclass(frozen=True)
class PPOConfig:
  """PPO hyperparameters. Defaults: Playground's tuned DM Control PPO (see ``variants``)."""

  num_envs: int = 2048
  """K: parallel environments stepped together (Playground: 2048)."""
  unroll_length: int = 30
  """Env steps per env in one unroll (Playground: 30)."""
  batch_size: int = 1024
  """Unrolls (of ``unroll_length`` steps) per minibatch, as in Brax (Playground: 1024)."""
  num_minibatches: int = 32
  """Minibatches per epoch (Playground: 32). One iteration collects batch_size x
  num_minibatches unrolls, i.e. batch_size x num_minibatches / num_envs unrolls per env."""
  num_updates_per_batch: int = 16
  """Epochs over each collected batch (Playground: 16)."""
  learning_rate: float = 1e-3
  """Adam step size, constant (Playground: 1e-3)."""
  discount: float = 0.995
  """gamma of the advantages (Playground: 0.995; 0.95 for BallInCup and FingerSpin)."""
  gae_lambda: float = 0.95
  """GAE's lambda (Brax PPO default: 0.95; Playground keeps it)."""
  clipping_epsilon: float = 0.3
  """eps of the clipped surrogate (Brax PPO default: 0.3; Playground keeps it)."""
  value_clipping_epsilon: float | None = None
  """eps of the clipped value loss, in scaled-reward units; None: unclipped (Brax default)."""
  entropy_cost: float = 1e-2
  """c_H, weight of the entropy bonus (Playground: 1e-2)."""
  value_loss_coefficient: float = 0.5
  """c_V, weight of 1/2 (G - V)^2 (Brax PPO default: 0.5)."""
  reward_scaling: float = 10.0
  """Rewards are multiplied by this before GAE and the value loss (Playground: 10)."""
  normalize_observations: bool = True
  """Whiten observations with running statistics of everything seen (Playground: True)."""
  normalize_advantage: bool = True
  """Standardise advantages within each minibatch (Brax PPO default: True)."""
  gae_per_minibatch: bool = True
  """Compute GAE in every minibatch, over whole unrolls, with the value net of that step
  (Brax PPO), instead of once per rollout with the value net that collected it; then the
  epochs shuffle unrolls, not transitions, and there is no V_old for a clipped value loss.
  At Playground's 16 epochs of 32 minibatches on walker_walk, once per rollout fell behind
  Brax PPO and this did not (benchmarks/results/2026-12-20-cpu-s27/)."""
  max_grad_norm: float | None = None
  """Clip the global gradient norm to this; None: no clipping (Brax default; Playground
  sets none for DM Control)."""
  policy_layer_sizes: tuple[int, ...] = (32, 32, 32, 32)
  """Policy MLP hidden widths (Brax make_ppo_networks default; Playground keeps it)."""
  value_layer_sizes: tuple[int, ...] = (256, 256, 256, 256, 256)
  """Value MLP hidden widths (Brax make_ppo_networks default; Playground keeps it)."""
  activation: str = "swish"
  """Hidden activation, a flax.linen name (Brax make_ppo_networks default: swish)."""
  terrain_layers: tuple[int, ...] = ()
  """Stack the terrain entries of the observation (the task's ``terrain_size`` last ones) go
  through before they join the proprioception, in policy and value (the paper's parkour
  networks; networks.TERRAIN_LAYERS on tasks with terrain). Ignored on tasks without
  terrain; empty: no stack."""
  min_std: float = 1e-3
  """sigma_min of the tanh-Gaussian (Brax NormalTanhDistribution default)."""
  suggested_env_steps: int = 60_000_000
  """Env-step budget the defaults were tuned for; advice to the harness, unused here
  (Playground: 60M; 100M for AcrobotSwingup*, Swimmer*, WalkerRun)."""

  def __post_init__(self):
    _check(self.num_envs >= 1, f"num_envs must be >= 1, got {self.num_envs}")
    _check(self.unroll_length >= 1, f"unroll_length must be >= 1, got {self.unroll_length}")
    _check(self.batch_size >= 1, f"batch_size must be >= 1, got {self.batch_size}")
    _check(self.num_minibatches >= 1,
           f"num_minibatches must be >= 1, got {self.num_minibatches}")
    _check(self.num_updates_per_batch >= 1,
           f"num_updates_per_batch must be >= 1, got {self.num_updates_per_batch}")
    _check((self.batch_size * self.num_minibatches) % self.num_envs == 0,
           f"batch_size x num_minibatches ({self.batch_size * self.num_minibatches}) must be "
           f"a multiple of num_envs ({self.num_envs})")
    _check(self.learning_rate > 0, f"learning_rate must be > 0, got {self.learning_rate}")
    _check(0 < self.discount <= 1, f"discount must be in (0, 1], got {self.discount}")
    _check(0 <= self.gae_lambda <= 1, f"gae_lambda must be in [0, 1], got {self.gae_lambda}")
    _check(self.clipping_epsilon > 0,
           f"clipping_epsilon must be > 0, got {self.clipping_epsilon}")
    _check(self.value_clipping_epsilon is None or self.value_clipping_epsilon > 0,
           f"value_clipping_epsilon must be > 0 or None, got {self.value_clipping_epsilon}")
    _check(not (self.gae_per_minibatch and self.value_clipping_epsilon is not None),
           "value_clipping_epsilon needs V_old, which gae_per_minibatch does not keep: "
           "set one of them")
    _check(self.entropy_cost >= 0, f"entropy_cost must be >= 0, got {self.entropy_cost}")
    _check(self.value_loss_coefficient > 0,
           f"value_loss_coefficient must be > 0, got {self.value_loss_coefficient}")
    _check(self.reward_scaling > 0, f"reward_scaling must be > 0, got {self.reward_scaling}")
    _check(self.max_grad_norm is None or self.max_grad_norm > 0,
           f"max_grad_norm must be > 0 or None, got {self.max_grad_norm}")
    _check(self.min_std > 0, f"min_std must be > 0, got {self.min_std}")
    for name in ("policy_layer_sizes", "value_layer_sizes"):
      sizes = getattr(self, name)
      _check(len(sizes) > 0 and all(s >= 1 for s in sizes),
             f"{name} must be a non-empty tuple of positive widths, got {sizes}")
    _check(all(s >= 1 for s in self.terrain_layers),
           f"terrain_layers must be a tuple of positive widths, got {self.terrain_layers}")
    _check(callable(getattr(nn, self.activation, None)),
           f"activation '{self.activation}' is not a flax.linen function")

  @property
  def num_unrolls(self) -> int:
    """Unrolls per env in one iteration (Brax's batch_size x num_minibatches / num_envs)."""
    return self.batch_size * self.num_minibatches // self.num_envs

  @property
  def rollout_length(self) -> int:
    """Env steps per env in one iteration."""
    return self.unroll_length * self.num_unrolls

  @property
  def minibatch_size(self) -> int:
    """Transitions per gradient step."""
    return self.batch_size * self.unroll_length


def _check(ok: bool, message: str) -> None:
  if not ok:
    raise ValueError(message)


@flax.struct.dataclass
class PPOParams:
  policy: Any
  value: Any


@flax.struct.dataclass
class PolicyParams:
  """What the deterministic policy needs: the observation statistics and the policy net."""
  obs_stats: normalization.RunningStatistics
  policy: Any


@flax.struct.dataclass
class PPOState:
  params: PPOParams
  opt_state: optax.OptState
  obs_stats: normalization.RunningStatistics
  env_state: EnvState
  key: jax.Array
  actor_steps: jax.Array
  learner_steps: jax.Array


@flax.struct.dataclass
class Rollout:
  """Time-major [T, K, ...] record of one rollout."""
  obs: jax.Array
  """x_tm1, the raw observation acted on."""
  raw_action: jax.Array
  """u_tm1, the pre-tanh action (a_tm1 = tanh(u_tm1))."""
  log_prob: jax.Array
  """log pi_old(a_tm1|x_tm1)."""
  reward: jax.Array
  termination: jax.Array
  truncation: jax.Array
  next_obs: jax.Array
  """x_t, the true next observation (``final_obs``, before any reset)."""


@flax.struct.dataclass
class Batch:
  """Flat [N, ...] transitions the epochs shuffle."""
  obs: jax.Array
  """Normalised x_tm1."""
  raw_action: jax.Array
  log_prob: jax.Array
  advantage: jax.Array
  returns: jax.Array
  value: jax.Array
  """V_old(x_tm1), for the clipped value loss."""


@flax.struct.dataclass
class Unrolls:
  """[L, N, ...] unrolls of L = ``unroll_length`` consecutive steps of one env, N = K x
  ``num_unrolls`` of them, that the epochs shuffle whole (``gae_per_minibatch``)."""
  obs: jax.Array
  """Normalised x_tm1."""
  next_obs: jax.Array
  """Normalised x_t, the true next state."""
  raw_action: jax.Array
  log_prob: jax.Array
  reward: jax.Array
  termination: jax.Array
  truncation: jax.Array


@dataclasses.dataclass(frozen=True)
class PPO(sharding.Sharded):
  env: BatchedEnv
  config: PPOConfig
  name: str = "ppo"
  num_devices: int = 1
  """D: with D > 1 this is one device's program inside ``shard_map`` (module docstring)."""

  @property
  def steps_per_iteration(self) -> int:
    return self.config.num_envs * self.config.rollout_length

  @property
  def shard_sizes(self) -> dict[str, int]:
    """Split across devices: the K envs and every minibatch (``batch_size`` unrolls)."""
    return {"num_envs": self.config.num_envs, "batch_size": self.config.batch_size}

  def state_specs(self, state: PPOState) -> PPOState:
    """The envs are split over the devices; parameters, optimiser state, the normaliser, RNG
    and counters are replicated."""
    return sharding.replicated(state).replace(
        env_state=sharding.env_specs(state.env_state, self.config.num_envs))

  @property
  def _policy_net(self) -> PolicyNetwork:
    return PolicyNetwork(self.env.spec.action_size, self.config.policy_layer_sizes,
                         self.config.activation, self.env.spec.terrain_size,
                         self.config.terrain_layers)

  @property
  def _value_net(self) -> ValueNetwork:
    return ValueNetwork(self.config.value_layer_sizes, self.config.activation,
                        self.env.spec.terrain_size, self.config.terrain_layers)

  @property
  def _dist(self) -> TanhNormal:
    return TanhNormal(self.config.min_std)

  @property
  def _optimizer(self) -> optax.GradientTransformation:
    adam = optax.adam(self.config.learning_rate)
    if self.config.max_grad_norm is None:
      return adam
    return optax.chain(optim.clip_by_global_norm(self.config.max_grad_norm), adam)

  def init(self, key: jax.Array) -> PPOState:
    key, policy_key, value_key, env_key = jax.random.split(key, 4)
    dummy = jnp.zeros((1, self.env.spec.observation_size), jnp.float32)
    params = PPOParams(policy=self._policy_net.init(policy_key, dummy),
                       value=self._value_net.init(value_key, dummy))
    return PPOState(params=params, opt_state=self._optimizer.init(params),
                    obs_stats=normalization.init(self.env.spec.observation_size),
                    env_state=self.env.reset(env_key, self.config.num_envs), key=key,
                    actor_steps=jnp.int32(0), learner_steps=jnp.int32(0))

  def train_iteration(self, state: PPOState) -> tuple[PPOState, dict[str, jax.Array]]:
    cfg = self.config
    key, rollout_key, epochs_key = jax.random.split(state.key, 3)
    env_state, rollout, episode_metrics = self._rollout(state, rollout_key)

    obs_stats = state.obs_stats
    if cfg.normalize_observations:
      obs_stats = normalization.update(obs_stats, rollout.obs,
                                       axis_name=self.shards.axis_name)
    if cfg.gae_per_minibatch:
      batch, batch_metrics = self._make_unrolls(obs_stats, rollout), {}
    else:
      batch, batch_metrics = self._make_batch(state.params.value, obs_stats, rollout)

    (params, opt_state), update_metrics = jax.lax.scan(
        lambda carry, k: self._epoch(carry, batch, k), (state.params, state.opt_state),
        jax.random.split(epochs_key, cfg.num_updates_per_batch))

    num_updates = cfg.num_updates_per_batch * cfg.num_minibatches
    state = state.replace(params=params, opt_state=opt_state, obs_stats=obs_stats,
                          env_state=env_state, key=key,
                          actor_steps=state.actor_steps + self.steps_per_iteration,
                          learner_steps=state.learner_steps + num_updates)
    metrics = {k: jnp.mean(v) for k, v in update_metrics.items()}
    return state, {**metrics, **batch_metrics, **episode_metrics}

  def policy_params(self, state: PPOState) -> PolicyParams:
    return PolicyParams(obs_stats=state.obs_stats, policy=state.params.policy)

  def policy(self, params: PolicyParams, obs: jax.Array) -> jax.Array:
    out = self._policy_net.apply(params.policy, normalization.normalize(params.obs_stats, obs))
    return self._dist.mode(out)

  # ------------------------------------------------------------------ steps of an iteration

  def _rollout(self, state: PPOState, key: jax.Array):
    """Acts ``rollout_length`` steps in every env with the stochastic policy."""
    policy_params, obs_stats, shards = state.params.policy, state.obs_stats, self.shards
    key = shards.fold_in(key)

    def step(env_state, key):
      obs = env_state.obs
      out = self._policy_net.apply(policy_params, normalization.normalize(obs_stats, obs))
      raw_action = self._dist.sample_raw(out, key)
      log_prob = self._dist.log_prob(out, raw_action)
      env_state, result = self.env.step(env_state, jnp.tanh(raw_action))
      transition = Rollout(obs=obs, raw_action=raw_action, log_prob=log_prob,
                           reward=result.reward, termination=result.termination,
                           truncation=result.truncation, next_obs=result.final_obs)
      return env_state, (transition, result)

    def unroll(env_state):
      env_state, out = jax.lax.scan(step, env_state,
                                    jax.random.split(key, self.config.rollout_length))
      return self.env.refill(env_state), out
    env_state, (rollout, result) = shards.run_envs(state.env_state, unroll)
    metrics = episodes.episode_metrics(result, shards)
    return env_state, rollout, metrics

  def _values(self, value_params, obs_tm1: jax.Array, obs_t: jax.Array,
              truncation: jax.Array) -> tuple[jax.Array, jax.Array]:
    """V(x_tm1), V(x_t) of time-major [T, B] steps (``rollout_values``)."""
    value_fn = functools.partial(self._value_net.apply, value_params)
    return rollout_values(value_fn, obs_tm1, obs_t, truncation, self.env.spec.episode_length)

  def _advantages(self, reward, termination, truncation, v_tm1, v_t):
    """GAE advantages and lambda-returns [T, B] of time-major steps (values as constants)."""
    cfg = self.config
    v_tm1, v_t = jax.lax.stop_gradient((v_tm1, v_t))
    not_terminated = 1.0 - termination
    not_done = not_terminated * (1.0 - truncation)
    advantages = losses.generalized_advantage_estimation(
        r_t=reward * cfg.reward_scaling, discount_t=cfg.discount * not_terminated,
        trace_t=cfg.discount * not_done, v_tm1=v_tm1, v_t=v_t, lambda_=cfg.gae_lambda)
    return advantages, advantages + v_tm1

  def _make_batch(self, value_params, obs_stats, rollout: Rollout):
    """Advantages and lambda-returns of the rollout, flattened to transitions."""
    obs_tm1 = normalization.normalize(obs_stats, rollout.obs)
    obs_t = normalization.normalize(obs_stats, rollout.next_obs)
    v_tm1, v_t = self._values(value_params, obs_tm1, obs_t, rollout.truncation)
    advantages, returns = self._advantages(rollout.reward, rollout.termination,
                                           rollout.truncation, v_tm1, v_t)
    batch = _transitions(obs_tm1, rollout.raw_action, rollout.log_prob, advantages, returns,
                         v_tm1)
    # Over all devices' rollouts.
    return batch, _value_metrics(v_tm1, advantages, returns, self.shards.mean, self.shards.var)

  def _make_unrolls(self, obs_stats, rollout: Rollout) -> Unrolls:
    """The rollout [U L, K, ...] as its U K unrolls [L, U K, ...]; unroll u of env k is
    column u K + k."""
    length = self.config.unroll_length

    def cut(x):
      x = jnp.reshape(x, (-1, length) + x.shape[1:])  # [U, L, K, ...]
      x = jnp.swapaxes(x, 0, 1)  # [L, U, K, ...]
      return jnp.reshape(x, (length, -1) + x.shape[3:])

    return jax.tree.map(cut, Unrolls(
        obs=normalization.normalize(obs_stats, rollout.obs),
        next_obs=normalization.normalize(obs_stats, rollout.next_obs),
        raw_action=rollout.raw_action, log_prob=rollout.log_prob, reward=rollout.reward,
        termination=rollout.termination, truncation=rollout.truncation))

  def _epoch(self, carry, batch: Batch | Unrolls, key: jax.Array):
    """One shuffle of the batch into minibatches, one gradient step on each.

    Shuffles transitions (``Batch``, axis 0) or whole unrolls (``Unrolls``, axis 1). On D
    devices each shuffles its own into its B / D share of every minibatch.
    """
    cfg, shards = self.config, self.shards
    perm_key, loss_key = map(shards.fold_in, jax.random.split(key))
    axis = 1 if cfg.gae_per_minibatch else 0
    size = shards.local(cfg.batch_size if cfg.gae_per_minibatch else cfg.minibatch_size)
    perm = jax.random.permutation(perm_key, batch.log_prob.shape[axis])
    chex.assert_shape(perm, (cfg.num_minibatches * size,))

    def split(x):  # [..., M size, ...] -> [M, ..., size, ...]
      x = jnp.take(x, perm, axis=axis)
      x = jnp.reshape(x, x.shape[:axis] + (cfg.num_minibatches, size) + x.shape[axis + 1:])
      return jnp.moveaxis(x, axis, 0)

    return jax.lax.scan(self._sgd_step, carry,
                        (jax.tree.map(split, batch),
                         jax.random.split(loss_key, cfg.num_minibatches)))

  def _sgd_step(self, carry, xs):
    params, opt_state = carry
    minibatch, key = xs
    grads, metrics = jax.grad(self._loss, has_aux=True)(params, minibatch, key)
    grads, metrics = self.shards.mean((grads, metrics))
    updates, opt_state = self._optimizer.update(grads, opt_state, params)
    params = optax.apply_updates(params, updates)
    return (params, opt_state), {**metrics, "grad_norm": optim.global_norm(grads)}

  def _unroll_targets(self, value_params, mb: Unrolls) -> tuple[Batch, jax.Array, dict]:
    """A minibatch of unrolls as transitions, with GAE under the current value net; and
    V(x_tm1) with its gradient, for the value loss (``gae_per_minibatch``)."""
    v_tm1, v_t = self._values(value_params, mb.obs, mb.next_obs, mb.truncation)
    advantages, returns = self._advantages(mb.reward, mb.termination, mb.truncation, v_tm1, v_t)
    v_old = jax.lax.stop_gradient(v_tm1)
    batch = _transitions(mb.obs, mb.raw_action, mb.log_prob, advantages, returns, v_old)
    return batch, jnp.reshape(v_tm1, (-1,)), _value_metrics(v_old, advantages, returns)

  def _loss(self, params: PPOParams, mb: Batch | Unrolls, key: jax.Array):
    cfg = self.config
    if cfg.gae_per_minibatch:
      mb, v_tm1, extra = self._unroll_targets(params.value, mb)
    else:
      v_tm1, extra = self._value_net.apply(params.value, mb.obs), {}
    out = self._policy_net.apply(params.policy, mb.obs)
    log_ratio = self._dist.log_prob(out, mb.raw_action) - mb.log_prob
    advantages = (self._normalize_advantages(mb.advantage) if cfg.normalize_advantage
                  else mb.advantage)
    policy_loss = losses.clipped_surrogate_loss(log_ratio, advantages, cfg.clipping_epsilon)
    value_loss = losses.value_loss(v_tm1, mb.returns, mb.value, cfg.value_clipping_epsilon)
    entropy = jnp.mean(self._dist.entropy(out, key))
    total = policy_loss + cfg.value_loss_coefficient * value_loss - cfg.entropy_cost * entropy
    _, scale = self._dist.loc_scale(out)
    return total, {
        **extra,
        "total_loss": total,
        "policy_loss": policy_loss,
        "value_loss": value_loss,
        "entropy": entropy,
        "approx_kl": losses.approx_kl(jax.lax.stop_gradient(log_ratio)),
        "clip_fraction": losses.clip_fraction(jax.lax.stop_gradient(log_ratio),
                                              cfg.clipping_epsilon),
        "policy_std": jnp.mean(scale),
    }

  def _normalize_advantages(self, advantages: jax.Array) -> jax.Array:
    """``losses.normalize_advantages`` over the whole minibatch, all devices' shares."""
    if self.num_devices == 1:
      return losses.normalize_advantages(advantages)
    mean, var = self.shards.mean(jnp.mean(advantages)), self.shards.var(advantages)
    return (advantages - mean) / (jnp.sqrt(var) + 1e-8)


def _transitions(obs, raw_action, log_prob, advantages, returns, value) -> Batch:
  """Time-major [T, B, ...] steps as a flat [T B, ...] ``Batch``."""
  flat = lambda x: jnp.reshape(x, (-1,) + x.shape[2:])
  return Batch(obs=flat(obs), raw_action=flat(raw_action), log_prob=flat(log_prob),
               advantage=flat(advantages), returns=flat(returns), value=flat(value))


def _value_metrics(v_tm1, advantages, returns, mean=jnp.mean, var=jnp.var):
  """The value net's fit to the lambda-returns; ``mean`` / ``var`` may reduce over devices."""
  return {
      "value_mean": mean(jnp.mean(v_tm1)),
      "advantage_std": jnp.sqrt(var(advantages)),
      "explained_variance": 1.0 - var(returns - v_tm1) / (var(returns) + 1e-8),
  }


def rollout_values(value_fn, obs_tm1: jax.Array, obs_t: jax.Array, truncation: jax.Array,
                   episode_length: int) -> tuple[jax.Array, jax.Array]:
  """V(x_tm1) and V(x_t) of a time-major [T, K] rollout, from T + W + 1 rows of value_fn per
  env instead of 2T (W = ceil((T - 1) / L) windows below; 1 unless T > L + 1).

  Within an env, x_t of step t is x_tm1 of step t + 1 unless the episode ended at t, so there
  V(x_t) = V(x_tm1)[t + 1]; one pass over the T observations gives both, but for the last
  x_t and the ends. Where the episode ended, x_tm1[t + 1] is the reset state. After a
  termination GAE multiplies V(x_t) by a zero discount, so that value is harmless; after a
  truncation it bootstraps from V(x_t) of the cut state, computed apart. A truncation needs
  ``episode_length`` = L steps since the env's last reset, so two cuts of one env are at
  least L steps apart, and each window of min(L, T - 1) consecutive steps of 0 .. T-2 holds
  at most one cut per env: an ``argmax`` per window and env finds it, a fixed-size gather of
  W K rows for W windows (a ``nonzero`` gather and scatter took ~25 more fusions of the
  compiled PPO step, ``benchmarks/bench_ppo_step.py``).

  The cut rows and the last x_t go through value_fn in a pass of their own: GAE stops their
  gradient, so that pass has no backward, where appended to the first it would.
  """
  t, k = truncation.shape
  chex.assert_shape([obs_tm1, obs_t], (t, k, None))
  window = min(episode_length, t - 1)
  if window <= 1:  # L = 1 or T <= 2: the cuts would be a whole pass
    return value_fn(obs_tm1), value_fn(obs_t)
  windows = -(-(t - 1) // window)
  cut = truncation[:-1] > 0
  padded = jnp.pad(cut, ((0, windows * window - (t - 1)), (0, 0)))
  at = jnp.argmax(jnp.reshape(padded, (windows, window, k)), axis=1)  # 0 where none: masked
  steps = jnp.minimum(at + window * jnp.arange(windows)[:, None], t - 2)  # [W, K]
  x_ends = jnp.concatenate([obs_t[steps, jnp.arange(k)], obs_t[-1:]])  # [W + 1, K, ...]
  v_tm1, v_ends = value_fn(obs_tm1), value_fn(x_ends)
  v_cut = jnp.repeat(v_ends[:-1], window, axis=0)[: t - 1]  # each window's cut over its steps
  v_t = jnp.concatenate([jnp.where(cut, v_cut, v_tm1[1:]), v_ends[-1:]])
  return v_tm1, v_t


def build(env: BatchedEnv, config: PPOConfig) -> PPO:
  return PPO(env, config)
