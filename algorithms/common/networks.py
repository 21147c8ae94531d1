"""Networks shared by every algorithm: MLP torsos, the deterministic actor and the critic.

Defaults follow Acme's D4PG (layer-normed MLPs, actor 300-200, critic 400-300, tanh on the
action): the paper's own architecture figure gives no sizes for the control suite.
"""

from __future__ import annotations

from typing import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp


class MLP(nn.Module):
  """Dense layers with ELU (or ``activation``), optionally layer-normed after the first.

  Acme's ``LayerNormMLP`` normalises the first layer's output and squashes it with tanh
  before the ELU stack; ``layer_norm=True`` reproduces that.
  """
  layer_sizes: Sequence[int]
  layer_norm: bool = True
  activation: str = "elu"
  activate_final: bool = True

  @nn.compact
  def __call__(self, x: jax.Array) -> jax.Array:
    act = getattr(nn, self.activation)
    for i, size in enumerate(self.layer_sizes):
      x = nn.Dense(size, kernel_init=nn.initializers.variance_scaling(
          1.0 / 3.0, "fan_in", "uniform"))(x)
      last = i == len(self.layer_sizes) - 1
      if i == 0 and self.layer_norm:
        x = jnp.tanh(nn.LayerNorm()(x))
      elif not last or self.activate_final:
        x = act(x)
    return x


class DeterministicActor(nn.Module):
  """pi(x) in [-1, 1]^|A|: an MLP torso and a tanh head."""
  action_size: int
  layer_sizes: Sequence[int] = (300, 200)
  layer_norm: bool = True

  @nn.compact
  def __call__(self, obs: jax.Array) -> jax.Array:
    h = MLP(self.layer_sizes, self.layer_norm)(obs)
    return jnp.tanh(nn.Dense(self.action_size, kernel_init=nn.initializers.uniform(1e-3))(h))


class Critic(nn.Module):
  """Critic torso on [x, a] with ``num_outputs`` linear outputs (the head's parameters)."""
  num_outputs: int
  layer_sizes: Sequence[int] = (400, 300)
  layer_norm: bool = True

  @nn.compact
  def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
    h = MLP(self.layer_sizes, self.layer_norm)(jnp.concatenate([obs, action], axis=-1))
    return nn.Dense(self.num_outputs, kernel_init=nn.initializers.uniform(1e-3))(h)
