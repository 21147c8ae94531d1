"""Networks shared by every algorithm: MLP torsos, the deterministic actor and the critic.

Defaults follow Acme's D4PG (layer-normed MLPs, actor 300-200, critic 400-300, tanh on the
action): the paper's own architecture figure gives no sizes for the control suite.

Tasks with terrain (the parkour tasks, ``TaskSpec.terrain_size`` > 0) lay their observation
out as x = [proprioception, terrain]. The paper's parkour networks pass the terrain through
its own stack of layers, down to a few units, before it joins the proprioception; then the
usual MLP follows. ``ObservationTorso`` is that first stage, and every network here starts
with it (it is the identity where a task has no terrain or ``terrain_layers`` is empty).
"""

from __future__ import annotations

from typing import Any, Sequence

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
  kernel_scale: float = 1.0 / 3.0
  """Variance scale s of the kernels, uniform with variance s / fan_in: Acme's 1/3 (as
  PyTorch's default); 1 is LeCun uniform, Brax's."""
  dtype: Any = jnp.float32
  """Dtype the layers compute in; parameters are float32 whatever it is (flax's
  ``param_dtype``), and layer norm's statistics are at least float32."""

  @nn.compact
  def __call__(self, x: jax.Array) -> jax.Array:
    act = getattr(nn, self.activation)
    init = nn.initializers.variance_scaling(self.kernel_scale, "fan_in", "uniform")
    for i, size in enumerate(self.layer_sizes):
      x = nn.Dense(size, kernel_init=init, dtype=self.dtype)(x)
      last = i == len(self.layer_sizes) - 1
      if i == 0 and self.layer_norm:
        x = jnp.tanh(nn.LayerNorm(dtype=self.dtype)(x))
      elif not last or self.activate_final:
        x = act(x)
    return x


TERRAIN_LAYERS = (64, 16)
"""Default terrain stack of tasks with terrain: two layers down to 16 units (our sizes: the
paper's figure gives the structure, not the widths, in our copy)."""


class ObservationTorso(nn.Module):
  """x = [p, t] -> [p, f(t)], t the last ``terrain_size`` entries, f an MLP of
  ``terrain_layers`` (activated output); x unchanged if either is empty."""
  terrain_size: int = 0
  terrain_layers: Sequence[int] = ()
  layer_norm: bool = True
  activation: str = "elu"
  dtype: Any = jnp.float32
  """The terrain stack's compute dtype (``MLP.dtype``); the proprioception passes as it is."""

  @nn.compact
  def __call__(self, obs: jax.Array) -> jax.Array:
    if not self.terrain_size or not self.terrain_layers:
      return obs
    proprio, terrain = split_observation(obs, self.terrain_size)
    encoded = MLP(self.terrain_layers, self.layer_norm, self.activation, dtype=self.dtype,
                  name="terrain")(terrain)
    return jnp.concatenate([proprio, encoded.astype(proprio.dtype)], axis=-1)


def split_observation(obs: jax.Array, terrain_size: int) -> tuple[jax.Array, jax.Array]:
  """(proprioception, terrain) of x = [proprioception, terrain]."""
  if not 0 < terrain_size < obs.shape[-1]:
    raise ValueError(f"terrain_size must be in (0, {obs.shape[-1]}), got {terrain_size}")
  return obs[..., :-terrain_size], obs[..., -terrain_size:]


class DeterministicActor(nn.Module):
  """pi(x) = tanh(u(x)) in [-1, 1]^|A|: the observation torso, an MLP and a tanh head;
  float32 out whatever ``dtype`` the layers compute in (``MLP.dtype``). ``squash=False``
  returns u(x), the head's pre-activations, with the same parameters."""
  action_size: int
  layer_sizes: Sequence[int] = (300, 200)
  layer_norm: bool = True
  terrain_size: int = 0
  terrain_layers: Sequence[int] = ()
  dtype: Any = jnp.float32
  squash: bool = True

  @nn.compact
  def __call__(self, obs: jax.Array) -> jax.Array:
    x = ObservationTorso(self.terrain_size, self.terrain_layers, self.layer_norm,
                         dtype=self.dtype)(obs)
    h = MLP(self.layer_sizes, self.layer_norm, dtype=self.dtype)(x)
    out = nn.Dense(self.action_size, kernel_init=nn.initializers.uniform(1e-3),
                   dtype=self.dtype)(h)
    out = out.astype(jnp.float32)
    return jnp.tanh(out) if self.squash else out


class Critic(nn.Module):
  """Critic torso on [torso(x), a] with ``num_outputs`` linear outputs (the head's
  parameters). Small final weights make ``output_bias`` (zeros if None) the head's
  initial output. The outputs are float32 whatever ``dtype`` the layers compute in
  (``MLP.dtype``): the head's softmax, projection and losses stay in float32."""
  num_outputs: int
  layer_sizes: Sequence[int] = (400, 300)
  layer_norm: bool = True
  terrain_size: int = 0
  terrain_layers: Sequence[int] = ()
  output_bias: tuple[float, ...] | None = None
  dtype: Any = jnp.float32

  @nn.compact
  def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
    x = ObservationTorso(self.terrain_size, self.terrain_layers, self.layer_norm,
                         dtype=self.dtype)(obs)
    h = MLP(self.layer_sizes, self.layer_norm, dtype=self.dtype)(
        jnp.concatenate([x, action], axis=-1))
    bias_init = nn.initializers.zeros
    if self.output_bias is not None:
      bias_init = lambda key, shape, dtype=jnp.float32: jnp.asarray(self.output_bias, dtype)
    out = nn.Dense(self.num_outputs, kernel_init=nn.initializers.uniform(1e-3),
                   bias_init=bias_init, dtype=self.dtype)(h)
    return out.astype(jnp.float32)
