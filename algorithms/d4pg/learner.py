"""The DDPG-family agent: D4PG, D3PG and DDPG are this one learner with different heads.

Algorithm 1 of Barth-Maron et al. (2018), batched: K actors step K envs in lockstep and write
one replay table; the learner samples (prioritized) N-step transitions, updates the
distributional critic and the deterministic actor, writes back priorities, and periodically
copies target and actor parameters. One ``train_iteration`` does all of it as one program.

With ``num_devices = D > 1`` it is the program of one of D devices (``algorithms.common.
sharding``): K / D actors and their replay columns, B / D of each minibatch drawn from its own
columns (stratified prioritized sampling, ``replay.sample_indices``), gradients averaged over
the devices, priorities written back into the shard their items came from.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import flax.struct
import jax
import jax.numpy as jnp
import optax

from algorithms.common import episodes, optim, sharding
from algorithms.common.networks import Critic, DeterministicActor
from algorithms.d4pg import replay as replay_lib
from algorithms.d4pg.config import D4PGConfig
from algorithms.d4pg.heads import CriticHead, make_head
from tasks.env import BatchedEnv, EnvState


@flax.struct.dataclass
class Params:
  actor: Any
  critic: Any


@flax.struct.dataclass
class CriticOutputs:
  """The critic head's outputs at the three points the losses read.

  ``tm1``: Z_w(x_tm1, a_tm1), the prediction; ``t``: Z_w'(x_t, pi_theta'(x_t)), the N-step
  bootstrap; ``pi``: Z_sg(w)(x_tm1, pi_theta(x_tm1)), through which only the actor learns;
  ``u_pi``: the actor's pre-activations at x_tm1, pi_theta(x_tm1) = tanh(u_pi), for
  ``saturation`` and the actor's penalty.
  """
  tm1: Any
  t: Any
  pi: Any
  u_pi: jax.Array


SATURATED = 0.99
"""|a| past which an action component counts as saturated: tanh's derivative there, 1 - a^2,
is under 2 % of its value at 0, so the actor's gradient through it has all but vanished."""


def saturation(a_pi: jax.Array) -> jax.Array:
  """The fraction of action components with |a| > ``SATURATED``.

  A tanh actor that runs into its bounds stops learning: on one H100 (session 47) a
  cartpole_swingup seed at Adam 1e-3 went to 0 actor gradient norm by 1.5 M env steps and
  stayed at return 76 for the rest of its minute. This statistic names that failure.

  >>> float(saturation(jnp.array([[0.0, 0.995], [-1.0, 0.5]])))
  0.5
  """
  return jnp.mean(jnp.abs(a_pi) > SATURATED)


def preactivation_penalty(u: jax.Array, margin: float = 0.0) -> jax.Array:
  """E[max(|u| - margin, 0)^2] over a tanh actor's pre-activations u (pi = tanh(u)).

  Not in the paper: it keeps u where tanh'(u) still passes the critic's gradient on
  (``saturation``). ``margin`` is a static config value.

  >>> float(preactivation_penalty(jnp.array([[0.5, -4.0], [3.0, 2.0]]), margin=2.0))
  1.25
  """
  if margin == 0:
    # E[u^2] as written before the margin existed: the same value through relu(|u|) would
    # reach XLA as other operations, whose gradient rounds differently (a changed learner).
    return jnp.mean(jnp.square(u))
  return jnp.mean(jnp.square(jax.nn.relu(jnp.abs(u) - margin)))


@flax.struct.dataclass
class D4PGState:
  params: Params
  """Online parameters (theta, w)."""
  target: Params
  """Target parameters (theta', w')."""
  behaviour: Any
  """Actor parameters the K actors act with, refreshed every t_actors learner steps; None
  with t_actors = 1, where they act with the online actor: a copy of it carried beside it
  would cost a copy kernel per parameter array per learner step (a GPU trace showed them)."""
  actor_opt: Any
  critic_opt: Any
  replay: replay_lib.Replay
  env_state: EnvState
  noise: jax.Array
  """[K, |A|] Ornstein-Uhlenbeck state (zero for Gaussian exploration)."""
  key: jax.Array
  actor_steps: jax.Array
  learner_steps: jax.Array


@dataclasses.dataclass(frozen=True)
class D4PG(sharding.Sharded):
  """The agent; ``name`` is the variant it was built as (d4pg, d3pg, ddpg, ...)."""
  env: BatchedEnv
  config: D4PGConfig
  name: str = "d4pg"
  num_devices: int = 1
  """D: with D > 1 this is one device's program inside ``shard_map`` (module docstring)."""

  # -- networks ------------------------------------------------------------------------
  @property
  def head(self) -> CriticHead:
    c = self.config
    return make_head(c.critic, num_atoms=c.num_atoms, v_min=c.v_min, v_max=c.v_max,
                     num_components=c.num_components, mog_init=c.mog_init,
                     mog_priority=c.mog_priority, mog_samples=c.mog_samples,
                     mog_min_scale=c.mog_min_scale)

  @property
  def actor_net(self) -> DeterministicActor:
    return DeterministicActor(self.env.spec.action_size, self.config.actor_layers,
                              self.config.layer_norm, self.env.spec.terrain_size,
                              self.config.terrain_layers, dtype=self._dtype)

  @property
  def actor_preactivations(self) -> DeterministicActor:
    """``actor_net`` without its tanh: u(x), with pi(x) = tanh(u(x)) and the same params."""
    return self.actor_net.clone(squash=False)

  @property
  def critic_net(self) -> Critic:
    head = self.head
    return Critic(head.num_outputs, self.config.critic_layers, self.config.layer_norm,
                  self.env.spec.terrain_size, self.config.terrain_layers, head.output_bias,
                  dtype=self._dtype)

  @property
  def _dtype(self):
    return jnp.dtype(self.config.compute_dtype)

  @property
  def steps_per_iteration(self) -> int:
    return self.config.num_envs * self.config.unroll_length

  @property
  def shard_sizes(self) -> dict[str, int]:
    """Split across devices: the K actors and the minibatch."""
    return {"num_envs": self.config.num_envs, "batch_size": self.config.batch_size}

  def state_specs(self, state: D4PGState) -> D4PGState:
    """Per-actor arrays (env state, OU noise, the replay table's columns) are split over the
    devices; parameters, optimiser states, RNG and counters are replicated."""
    return sharding.replicated(state).replace(
        replay=replay_lib.partition_specs(sharding.AXIS),
        env_state=sharding.env_specs(state.env_state, self.config.num_envs),
        noise=jax.sharding.PartitionSpec(sharding.AXIS))

  def _optimizers(self):
    c = self.config
    clip = [optim.clip_by_global_norm(c.max_grad_norm)] if c.max_grad_norm is not None else []
    return (optax.chain(*clip, optax.adam(c.actor_lr)),
            optax.chain(*clip, optax.adam(c.critic_lr)))

  # -- interface -----------------------------------------------------------------------
  def init(self, key: jax.Array) -> D4PGState:
    spec, c = self.env.spec, self.config
    key, k_actor, k_critic, k_env = jax.random.split(key, 4)
    obs = jnp.zeros((1, spec.observation_size))
    act = jnp.zeros((1, spec.action_size))
    params = Params(actor=self.actor_net.init(k_actor, obs),
                    critic=self.critic_net.init(k_critic, obs, act))
    actor_opt, critic_opt = self._optimizers()
    return D4PGState(
        params=params, target=params, behaviour=params.actor if c.t_actors > 1 else None,
        actor_opt=actor_opt.init(params.actor), critic_opt=critic_opt.init(params.critic),
        replay=replay_lib.init(c.replay_size, c.num_envs, spec.observation_size,
                               spec.action_size),
        env_state=self.env.reset(k_env, c.num_envs),
        noise=jnp.zeros((c.num_envs, spec.action_size)), key=key,
        actor_steps=jnp.int32(0), learner_steps=jnp.int32(0))

  def policy_params(self, state: D4PGState) -> Any:
    return state.params.actor

  def policy(self, params: Any, obs: jax.Array) -> jax.Array:
    return self.actor_net.apply(params, obs)

  def acting_params(self, state: D4PGState) -> Any:
    """The actor parameters the K actors explore with (the paper's actor/learner lag)."""
    return state.params.actor if state.behaviour is None else state.behaviour

  def train_iteration(self, state: D4PGState) -> tuple[D4PGState, dict[str, jax.Array]]:
    state, act_metrics = self._act(state)
    # Every shard holds the same number of rows, so the table's total is D times a shard's.
    sampleable = replay_lib.num_sampleable(state.replay, self.config.n_step) * self.num_devices
    ready = sampleable >= max(self.config.min_replay_size, 1)
    state, learn_metrics = jax.lax.cond(ready, self._learn, self._skip_learning, state)
    return state, {**act_metrics, **learn_metrics}

  # -- acting --------------------------------------------------------------------------
  def _act(self, state: D4PGState):
    """Unrolls the K actors for ``unroll_length`` steps and writes the steps to replay."""
    c, acting = self.config, self.acting_params(state)

    def step(carry, key):
      env_state, noise = carry
      obs = env_state.obs
      with jax.named_scope("policy"):  # scopes name the loop's parts in profiles
        noise = self._next_noise(noise, key)
        action = jnp.clip(self.policy(acting, obs) + noise, -1.0, 1.0)
      env_state, result = self.env.step(env_state, action)
      # OU noise restarts with each episode; Gaussian noise has no memory anyway.
      noise = noise * (1.0 - result.done)[:, None]
      stored = (obs, action, result.reward, result.termination, result.truncation,
                result.final_obs)
      return (env_state, noise), (stored, result)

    key, sub = jax.random.split(state.key)

    def unroll(env_state):
      (env_state, noise), out = jax.lax.scan(
          step, (env_state, state.noise), jax.random.split(sub, c.unroll_length))
      return self.env.refill(env_state), (noise, out)

    env_state, (noise, (stored, results)) = self.shards.run_envs(state.env_state, unroll)
    with jax.named_scope("insert"):
      replay = replay_lib.insert(state.replay, *stored)
    state = state.replace(env_state=env_state, noise=noise, replay=replay, key=key,
                          actor_steps=state.actor_steps + self.steps_per_iteration)
    return state, episodes.episode_metrics(results, self.shards)

  def _next_noise(self, noise: jax.Array, key: jax.Array) -> jax.Array:
    c = self.config
    # Drawn for all K actors and sliced, so that D devices act exactly as one does.
    eps = c.sigma * self.shards.own_part(
        jax.random.normal(key, (c.num_envs,) + noise.shape[1:]))
    if c.noise == "ou":
      return (1.0 - c.ou_theta) * noise + eps
    return eps

  # -- learning ------------------------------------------------------------------------
  def _learn(self, state: D4PGState):
    key, sub = jax.random.split(state.key)
    state, metrics = jax.lax.scan(
        self._learner_step, state.replace(key=key),
        jax.random.split(sub, self.config.updates_per_iteration))
    return state, jax.tree.map(jnp.mean, metrics)

  def _skip_learning(self, state: D4PGState):
    """Before min_replay_size: the learner's statistics are undefined, NaN, which the
    harness's per-line mean skips (else the first line averages in zeros: a constant beta
    of 1 logged as 0.97). Losses are 0 instead, as the harness takes a NaN loss for a
    blow-up."""
    shapes = jax.eval_shape(lambda s: self._learn(s)[1], state)
    return state, {k: jnp.full(x.shape, 0. if k.endswith("loss") else jnp.nan, x.dtype)
                   for k, x in shapes.items()}

  def _learner_step(self, state: D4PGState, key: jax.Array):
    c, shards = self.config, self.shards
    k_sample, k_loss = jax.random.split(key)
    alpha, beta = 0.0, 0.0  # uniform replay: every importance weight is 1
    if c.prioritized:
      alpha = c.priority_exponent
      beta = replay_lib.annealed_exponent(c.importance_exponent, c.importance_anneal_steps,
                                          state.learner_steps)
    with jax.named_scope("sample"):
      idx, weights = replay_lib.sample_indices(
          state.replay, shards.fold_in(k_sample), shards.local(c.batch_size), c.n_step, alpha,
          beta, shards.axis_name)
    with jax.named_scope("gather"):
      batch = replay_lib.gather(state.replay, idx, c.n_step, c.discount)
    with jax.named_scope("update"):
      state, priority, metrics = self._update(state, batch, weights, shards.fold_in(k_loss))
    with jax.named_scope("priorities"):
      replay = replay_lib.update_priorities(state.replay, idx, priority, shards.axis_name,
                                            c.priority_floor)
    w_sum, w_sq_sum = shards.sum((weights.sum(), jnp.square(weights).sum()))
    metrics = {**metrics, "priority_mean": shards.mean(priority.mean()),
               "importance_weight_min": shards.min(weights.min()),
               "importance_ess": replay_lib.effective_sample_fraction(
                   w_sum, w_sq_sum, c.batch_size),
               "importance_exponent": jnp.float32(beta)}
    return state.replace(replay=replay), metrics

  def _update(self, state: D4PGState, batch: replay_lib.Batch, weights: jax.Array,
              key: jax.Array):
    """One step of both networks on this device's share of a minibatch (Algorithm 1, l. 7-12).

    Returns the new state, the batch's per-sample priorities and the metrics. Gradients are
    averaged over devices before Adam, so every device's copy of the parameters stays equal.
    """
    c = self.config
    (_, (critic_loss, actor_loss, priority, saturated)), grads = jax.value_and_grad(
        self._loss, has_aux=True)(state.params, state.target, batch, weights, key)
    actor_grads, critic_grads = self.shards.mean((grads.actor, grads.critic))

    actor_opt, critic_opt = self._optimizers()
    a_updates, a_state = actor_opt.update(actor_grads, state.actor_opt)
    c_updates, c_state = critic_opt.update(critic_grads, state.critic_opt)
    params = Params(actor=optax.apply_updates(state.params.actor, a_updates),
                    critic=optax.apply_updates(state.params.critic, c_updates))
    learner_steps = state.learner_steps + 1
    state = state.replace(
        params=params, actor_opt=a_state, critic_opt=c_state,
        target=self._next_target(state.target, params, learner_steps),
        behaviour=(None if state.behaviour is None
                   else _every(learner_steps, c.t_actors, params.actor, state.behaviour)),
        learner_steps=learner_steps)
    metrics = self.shards.mean({"critic_loss": critic_loss, "actor_loss": actor_loss,
                                "n_step_discount_mean": batch.discount_t.mean(),
                                "actor_saturation": saturated})
    # Before clipping: a norm that grows over a run is the first sign of a divergence.
    # The clip's own norms: XLA computes each once.
    metrics.update(actor_grad_norm=optim.global_norm(actor_grads),
                   critic_grad_norm=optim.global_norm(critic_grads))
    return state, priority, metrics

  def _loss(self, params: Params, target: Params, batch: replay_lib.Batch, weights: jax.Array,
            key: jax.Array):
    """L_critic(w) + L_actor(theta), and (L_critic, L_actor, priorities, the actor's
    ``saturation``).

    One function for both, so that one gradient gives each network its own: L_critic does
    not depend on theta, and L_actor sees w through a stop-gradient (Algorithm 1 computes
    both gradients at the same (theta, w)).
    """
    out = self._forward(params, target, batch)
    loss, priority = self.head.loss(out.tm1, batch.reward_t, batch.discount_t, out.t, key)
    critic_loss = jnp.mean(weights * loss)  # Algorithm 1, l. 7-9: importance-weighted.
    actor_loss = -jnp.mean(self.head.mean(out.pi))  # l. 10: through the critic's mean.
    if self.config.actor_preactivation_penalty > 0:  # not in the paper (config)
      actor_loss += self.config.actor_preactivation_penalty * preactivation_penalty(
          out.u_pi, self.config.actor_preactivation_margin)
    return critic_loss + actor_loss, (critic_loss, actor_loss, priority,
                                      saturation(jnp.tanh(out.u_pi)))

  def _forward(self, params: Params, target: Params, batch: replay_lib.Batch) -> CriticOutputs:
    """The critic's three forward passes that the losses read (see ``CriticOutputs``)."""
    a_t = self.actor_net.apply(target.actor, batch.obs_t)
    u_pi = self.actor_preactivations.apply(params.actor, batch.obs_tm1)
    a_pi = jnp.tanh(u_pi)
    return CriticOutputs(
        tm1=self.critic_net.apply(params.critic, batch.obs_tm1, batch.action_tm1),
        t=self.critic_net.apply(target.critic, batch.obs_t, a_t),
        pi=self.critic_net.apply(jax.lax.stop_gradient(params.critic), batch.obs_tm1, a_pi),
        u_pi=u_pi)

  def _next_target(self, target: Params, params: Params, learner_steps: jax.Array) -> Params:
    tau = self.config.target_polyak
    if tau > 0:
      return optax.incremental_update(params, target, tau)
    return _every(learner_steps, self.config.t_target, params, target)


def _every(step: jax.Array, period: int, new: Any, old: Any) -> Any:
  """``new`` on every ``period``-th step, else ``old``."""
  if period == 1:
    return new
  take = step % period == 0
  return jax.tree.map(lambda n, o: jnp.where(take, n, o), new, old)


def build(env: BatchedEnv, config: D4PGConfig, name: str = "d4pg") -> D4PG:
  return D4PG(env, config, name)
