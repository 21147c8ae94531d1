"""PPO's networks: a tanh-squashed Gaussian policy and a state-value function.

The policy is Brax PPO's default (``NormalTanhDistribution``): an MLP maps the normalised
observation to (mu, rho) in R^{2|A|}, the pre-squash action is u ~ N(mu, sigma^2) with
sigma = softplus(rho) + sigma_min, and the action is a = tanh(u) in (-1, 1)^|A|. Why tanh
rather than a clipped Gaussian: the log-likelihood is that of the action the env actually
executes (a clipped Gaussian would credit the ratio with noise the clip erased), and
the deterministic policy tanh(mu) is inside the action box by construction.

By the change of variables a = tanh(u),

  log pi(a|x) = sum_i [ log N(u_i; mu_i, sigma_i^2) - log(1 - tanh(u_i)^2) ],
  log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))      (stable for large |u|).

PPO stores u (not a) from acting, so the ratio never needs arctanh of a saturated action.
The entropy has no closed form; it is estimated with one reparameterised sample,

  H[pi(.|x)] = sum_i [ 1/2 log(2 pi e sigma_i^2) + E_u log(1 - tanh(u_i)^2) ]
             ~= sum_i [ 1/2 log(2 pi e sigma_i^2) + log(1 - tanh(u_i)^2) ],   u ~ N(mu, sigma^2).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import chex
import flax.linen as nn
import jax
import jax.numpy as jnp

from algorithms.common.networks import MLP, ObservationTorso

Array = chex.Array

BRAX_KERNEL_SCALE = 1.0
"""Brax's ``make_ppo_networks`` initialises every kernel LeCun uniform (variance 1 / fan_in),
three times the variance of the shared MLP's Acme default. At 1/3 each layer's output is
1/sqrt(3) of Brax's, about (1/sqrt(3))^5 ~ 0.06 through the policy's five: untrained, our
deterministic policy scored 0.0 on cartpole_swingup where Brax's scored 27-55
(``benchmarks/results/2026-12-17-cpu-ppo-anchor``)."""


class PolicyNetwork(nn.Module):
  """x -> (mu, rho) [..., 2|A|]: Brax's policy MLP (hidden layers, then a linear output),
  after the observation torso (the terrain stack of tasks with terrain)."""
  action_size: int
  layer_sizes: Sequence[int] = (32, 32, 32, 32)
  activation: str = "swish"
  terrain_size: int = 0
  terrain_layers: Sequence[int] = ()

  @nn.compact
  def __call__(self, obs: Array) -> Array:
    x = ObservationTorso(self.terrain_size, self.terrain_layers, layer_norm=False,
                         activation=self.activation)(obs)
    return MLP((*self.layer_sizes, 2 * self.action_size), layer_norm=False,
               activation=self.activation, activate_final=False,
               kernel_scale=BRAX_KERNEL_SCALE)(x)


class ValueNetwork(nn.Module):
  """x -> V(x) [...]: the observation torso, then an MLP with a scalar linear output."""
  layer_sizes: Sequence[int] = (256, 256, 256, 256, 256)
  activation: str = "swish"
  terrain_size: int = 0
  terrain_layers: Sequence[int] = ()

  @nn.compact
  def __call__(self, obs: Array) -> Array:
    x = ObservationTorso(self.terrain_size, self.terrain_layers, layer_norm=False,
                         activation=self.activation)(obs)
    out = MLP((*self.layer_sizes, 1), layer_norm=False, activation=self.activation,
              activate_final=False, kernel_scale=BRAX_KERNEL_SCALE)(x)
    return jnp.squeeze(out, axis=-1)


@dataclasses.dataclass(frozen=True)
class TanhNormal:
  """The tanh-squashed diagonal Gaussian over actions, given the policy's raw output.

  Holds no arrays (hashable: it can sit in a static field of a jitted program).
  """
  min_std: float = 1e-3
  """sigma_min added to softplus(rho): keeps log pi finite as the policy sharpens (Brax)."""

  def loc_scale(self, params: Array) -> tuple[Array, Array]:
    """params [..., 2|A|] -> (mu, sigma), each [..., |A|]."""
    loc, rho = jnp.split(params, 2, axis=-1)
    return loc, jax.nn.softplus(rho) + self.min_std

  def sample_raw(self, params: Array, key: chex.PRNGKey) -> Array:
    """u ~ N(mu, sigma^2), before the squash."""
    loc, scale = self.loc_scale(params)
    return loc + scale * jax.random.normal(key, loc.shape, loc.dtype)

  def log_prob(self, params: Array, raw_action: Array) -> Array:
    """log pi(tanh(u)|x) [...] for pre-squash actions u [..., |A|]."""
    loc, scale = self.loc_scale(params)
    chex.assert_equal_shape([loc, raw_action])
    z = (raw_action - loc) / scale
    log_normal = -0.5 * jnp.square(z) - jnp.log(scale) - 0.5 * math.log(2.0 * math.pi)
    return jnp.sum(log_normal - tanh_log_det_jacobian(raw_action), axis=-1)

  def entropy(self, params: Array, key: chex.PRNGKey) -> Array:
    """One-sample estimate of H[pi(.|x)] [...] (unbiased; reparameterised, so it has a gradient)."""
    _, scale = self.loc_scale(params)
    gaussian = 0.5 + 0.5 * math.log(2.0 * math.pi) + jnp.log(scale)
    u = self.sample_raw(params, key)
    return jnp.sum(gaussian + tanh_log_det_jacobian(u), axis=-1)

  def mode(self, params: Array) -> Array:
    """tanh(mu): the deterministic action (the squashed Gaussian's median)."""
    loc, _ = self.loc_scale(params)
    return jnp.tanh(loc)


def tanh_log_det_jacobian(u: Array) -> Array:
  """log |d tanh(u) / du| = log(1 - tanh(u)^2), elementwise, without cancellation at large |u|."""
  return 2.0 * (math.log(2.0) - u - jax.nn.softplus(-2.0 * u))
