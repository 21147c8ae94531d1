"""Critic output heads for D4PG: scalar, categorical and mixture-of-Gaussians.

The critic network ends in a linear layer of width ``head.num_outputs``; the head
turns that raw output into a return distribution, gives its mean (which the actor
maximises, the deterministic policy gradient through the critic), and the per-sample
distributional TD loss and replay priority.

See "Distributed Distributional Deterministic Policy Gradients" by Barth-Maron et
al. (https://arxiv.org/abs/1804.08617), Sec. 3 (categorical and scalar critics) and
the appendix "Mixture of Gaussians"; the categorical projection follows "A
Distributional Perspective on Reinforcement Learning" by Bellemare et al.
(https://arxiv.org/abs/1707.06887), Algorithm 1.

Every head is a frozen (hence hashable) dataclass, so it can sit in a static field
of a jitted program; it holds no arrays.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import chex
import jax
import jax.numpy as jnp

Array = chex.Array

HEADS = ("categorical", "mixture_of_gaussians", "scalar")
"""Names ``make_head`` accepts."""
MOG_INITS = ("zero", "support")
"""Where ``make_head``'s mixture starts its components (``MixtureOfGaussiansHead``)."""
MOG_PRIORITIES = ("mean_td", "kl")
"""The mixture's replay priorities (``MixtureOfGaussiansHead.loss``)."""


class CriticHead(Protocol):
  """What the D4PG learner needs from a critic head."""

  num_outputs: int
  """Width of the critic network's final linear layer."""

  output_bias: tuple[float, ...] | None
  """Initial biases of that layer (None: zeros)."""

  def mean(self, out: Array) -> Array:
    """``out`` [B, num_outputs] -> E[Z] [B]; the actor maximises this."""

  def loss(
      self,
      out_tm1: Array,
      r_t: Array,
      discount_t: Array,
      out_t: Array,
      key: chex.PRNGKey,
  ) -> tuple[Array, Array]:
    """Per-sample (loss [B], priority [B]), unweighted.

    ``out_tm1`` is the online critic output at (x_tm1, a_tm1), ``r_t`` the
    (N-step) return, ``discount_t`` = gamma^N (1 - terminated) and ``out_t`` the
    target critic output at the bootstrap state and action; heads stop gradients
    through ``out_t``. The caller applies importance weights and averages.
    """


def categorical_projection(z_p: Array, probs: Array, z_q: Array) -> Array:
  """Projects categorical distributions (z_p, probs) onto an even support z_q.

  For each sample the source distribution puts mass p_j on atom z_p[j] (usually
  the transformed atoms r + gamma^N z). With z_q[i] = v_min + i Delta,
  i = 0..m-1, each atom is clipped to [v_min, v_max] and split between its two
  neighbouring target atoms in proportion to proximity (Bellemare et al. 2017,
  Algorithm 1):

    b_j = (clip(z_p[j], v_min, v_max) - v_min) / Delta
    l_j = floor(b_j),   u_j = min(l_j + 1, m - 1)
    m[l_j] += p_j (1 - (b_j - l_j)),   m[u_j] += p_j (b_j - l_j)

  This is the Cramer (L2-CDF) projection, so it equals
  ``jax.vmap(rlax.categorical_l2_project, (0, 0, None))`` for an even support,
  but costs O(B n) scatter-adds instead of rlax's O(B n m) dense formula.
  Defining u = l + 1 (rather than ceil(b)) keeps the full mass when b_j is an
  integer: Bellemare's original writes m[l] += p (u - b) and m[u] += p (b - l),
  which both vanish when l == u and silently drop that mass. Clipping first
  also covers a zero discount, where every z_p[j] = r.

  Args:
    z_p: atom positions of the source distributions, [B, n].
    probs: their probabilities, [B, n].
    z_q: the target support, [m], m >= 2, evenly spaced and increasing
      (``jnp.linspace(v_min, v_max, m)``); only z_q[0], z_q[-1] and m are read.

  Returns:
    Probabilities over z_q, [B, m]. Differentiable in ``probs`` and ``z_p``.
  """
  chex.assert_rank([z_p, probs, z_q], [2, 2, 1])
  chex.assert_equal_shape([z_p, probs])
  chex.assert_type([z_p, probs, z_q], float)
  batch_size, _ = z_p.shape
  num_atoms = z_q.shape[0]
  if num_atoms < 2:
    raise ValueError(f"categorical_projection needs >= 2 target atoms, got {num_atoms}")

  v_min, v_max = z_q[0], z_q[-1]
  delta = (v_max - v_min) / (num_atoms - 1)
  # Clip b as well as z_p: rounding in the division can push b a hair outside
  # [0, m-1], and floor(-1e-7) = -1 would index out of range.
  b = jnp.clip((jnp.clip(z_p, v_min, v_max) - v_min) / delta, 0., num_atoms - 1.)
  lower = jnp.floor(b)
  weight_upper = b - lower
  weight_lower = 1. - weight_upper
  lower = lower.astype(jnp.int32)
  # At b = m-1 the upper neighbour would be m; its weight is 0 there, so clamping
  # it onto the last atom adds nothing and keeps the index valid.
  upper = jnp.minimum(lower + 1, num_atoms - 1)

  rows = jnp.broadcast_to(jnp.arange(batch_size)[:, None], lower.shape)
  out = jnp.zeros((batch_size, num_atoms), probs.dtype)
  out = out.at[rows, lower].add(probs * weight_lower.astype(probs.dtype))
  out = out.at[rows, upper].add(probs * weight_upper.astype(probs.dtype))
  return out


def _check_loss_inputs(head, out_tm1, r_t, discount_t, out_t):
  chex.assert_rank([out_tm1, r_t, discount_t, out_t], [2, 1, 1, 2])
  chex.assert_shape(out_tm1, (None, head.num_outputs))
  chex.assert_equal_shape([out_tm1, out_t])
  chex.assert_equal_shape([r_t, discount_t])
  chex.assert_equal_shape_prefix([out_tm1, r_t], 1)
  chex.assert_type([out_tm1, r_t, discount_t, out_t], float)


@dataclasses.dataclass(frozen=True)
class ScalarHead:
  """A plain Q(x, a) critic: the DDPG baseline of the D4PG ablations.

  The TD target is y = r_t + discount_t Q'(x_t, a_t) with the target critic Q';
  the loss is 0.5 (y - Q(x_tm1, a_tm1))^2 and the priority |y - Q| (the absolute
  TD error, as in prioritised replay).
  """

  output_bias = None

  @property
  def num_outputs(self) -> int:
    return 1

  def mean(self, out: Array) -> Array:
    """E[Z] = Q, [B, 1] -> [B]."""
    chex.assert_shape(out, (None, 1))
    return out[:, 0]

  def loss(self, out_tm1, r_t, discount_t, out_t, key=None):
    """Per-sample (0.5 td^2, |td|) with td = r_t + discount_t q_t - q_tm1."""
    del key  # Deterministic head.
    _check_loss_inputs(self, out_tm1, r_t, discount_t, out_t)
    q_tm1 = out_tm1[:, 0]
    q_t = jax.lax.stop_gradient(out_t[:, 0])
    td = r_t + discount_t * q_t - q_tm1
    return 0.5 * jnp.square(td), jax.lax.stop_gradient(jnp.abs(td))


@dataclasses.dataclass(frozen=True)
class CategoricalHead:
  """Categorical return distribution on a fixed support (D4PG, Sec. 3).

  The critic outputs logits over atoms z_i = v_min + i Delta, with
  Delta = (v_max - v_min) / (num_atoms - 1). Returns outside [v_min, v_max] are
  clipped onto the end atoms by the projection, so the support should cover the
  task's discounted return range.
  """

  num_atoms: int
  v_min: float
  v_max: float

  def __post_init__(self):
    n = self.num_atoms
    if isinstance(n, bool) or int(n) != n or n < 2:
      raise ValueError(f"num_atoms must be an integer >= 2, got {self.num_atoms!r}")
    if not float(self.v_min) < float(self.v_max):
      raise ValueError(f"need v_min < v_max, got v_min={self.v_min!r}, v_max={self.v_max!r}")
    # Normalise to Python scalars so equal heads hash equal and numpy / concrete
    # jax scalars do not make the dataclass unhashable as a static field.
    object.__setattr__(self, "num_atoms", int(self.num_atoms))
    object.__setattr__(self, "v_min", float(self.v_min))
    object.__setattr__(self, "v_max", float(self.v_max))

  output_bias = None  # zero logits: near-uniform over the support

  @property
  def num_outputs(self) -> int:
    return self.num_atoms

  def atoms(self, dtype=jnp.float32) -> Array:
    """The support z, [num_atoms]."""
    return jnp.linspace(self.v_min, self.v_max, self.num_atoms, dtype=dtype)

  def mean(self, out: Array) -> Array:
    """E[Z] = sum_i softmax(logits)_i z_i, [B, num_atoms] -> [B]."""
    chex.assert_shape(out, (None, self.num_atoms))
    return jnp.sum(jax.nn.softmax(out, axis=-1) * self.atoms(out.dtype), axis=-1)

  def loss(self, out_tm1, r_t, discount_t, out_t, key=None):
    """Distributional TD loss (D4PG, Eq. 3 with the cross-entropy d).

      target = Phi(r_t + discount_t z, softmax(logits_t))   (projection onto z)
      loss   = -sum_i target_i log softmax(logits_tm1)_i

    The priority is the same per-sample loss, as in the paper. It includes the
    target's entropy, so it stays positive even for a perfect fit.
    """
    del key  # Deterministic head.
    _check_loss_inputs(self, out_tm1, r_t, discount_t, out_t)
    z = self.atoms(out_tm1.dtype)
    probs_t = jax.nn.softmax(jax.lax.stop_gradient(out_t), axis=-1)
    z_t = r_t[:, None] + discount_t[:, None] * z[None, :]
    # The target is a fixed label for the online logits; r_t and discount_t carry
    # no parameters, but stopping here keeps that true whatever the caller passes.
    target = jax.lax.stop_gradient(categorical_projection(z_t, probs_t, z))
    loss = -jnp.sum(target * jax.nn.log_softmax(out_tm1, axis=-1), axis=-1)
    return loss, jax.lax.stop_gradient(loss)


def _check_mixture(logits, means, scales):
  chex.assert_rank([logits, means, scales], 2)
  chex.assert_equal_shape([logits, means, scales])
  chex.assert_type([logits, means, scales], float)


def mog_log_prob(logits: Array, means: Array, scales: Array, y: Array) -> Array:
  """Log density of a batch of univariate Gaussian mixtures at points y.

    log p(y) = logsumexp_k [ log w_k + log N(y; mu_k, sigma_k^2) ],
    w = softmax(logits),
    log N(y; mu, sigma^2) = -0.5 ((y - mu) / sigma)^2 - log sigma - 0.5 log(2 pi).

  logsumexp keeps it finite where every component's density underflows.

  Args:
    logits: unnormalised log mixture weights, [B, M].
    means: component means mu, [B, M].
    scales: component standard deviations sigma > 0, [B, M].
    y: points, [B, S] (S evaluation points per mixture).

  Returns:
    log p(y), [B, S].
  """
  _check_mixture(logits, means, scales)
  chex.assert_rank(y, 2)
  chex.assert_equal_shape_prefix([logits, y], 1)
  log_w = jax.nn.log_softmax(logits, axis=-1)[:, None, :]
  mu, sigma = means[:, None, :], scales[:, None, :]
  z = (y[:, :, None] - mu) / sigma
  log_n = -0.5 * jnp.square(z) - jnp.log(sigma) - 0.5 * math.log(2 * math.pi)
  return jax.nn.logsumexp(log_w + log_n, axis=-1)


def mog_sample(key: chex.PRNGKey, logits: Array, means: Array, scales: Array,
               num_samples: int) -> Array:
  """Draws samples z ~ sum_k w_k N(mu_k, sigma_k^2) from each mixture.

  Ancestral sampling: k ~ Categorical(softmax(logits)), then z = mu_k + sigma_k e
  with e ~ N(0, 1). Gradients reach mu and sigma through the reparameterisation
  but not the weights (the component draw is discrete).

  Args:
    key: PRNG key.
    logits: unnormalised log mixture weights, [B, M].
    means: component means, [B, M].
    scales: component standard deviations, [B, M].
    num_samples: samples per mixture, S.

  Returns:
    Samples, [B, S].
  """
  _check_mixture(logits, means, scales)
  batch_size = logits.shape[0]
  key_k, key_e = jax.random.split(key)
  k = jax.random.categorical(key_k, logits[:, None, :], axis=-1,
                             shape=(batch_size, num_samples))
  eps = jax.random.normal(key_e, (batch_size, num_samples), means.dtype)
  mu = jnp.take_along_axis(means, k, axis=-1)
  sigma = jnp.take_along_axis(scales, k, axis=-1)
  return mu + sigma * eps


@dataclasses.dataclass(frozen=True)
class MixtureOfGaussiansHead:
  """Mixture-of-Gaussians return distribution (D4PG appendix, "Mixture of Gaussians").

  The critic output is [logits (M), means (M), pre-scales (M)], so
  num_outputs = 3M, and component scale sigma_k = softplus(pre_k) + min_scale.

  ``min_scale`` matters for terminal transitions: with discount_t = 0 every target
  sample is exactly r_t, and -log p(r_t) -> -inf as a component's sigma -> 0, so
  without a floor the loss is unbounded below and the critic collapses. With it,
  the density is at most 1 / (min_scale sqrt(2 pi)).

  Initialisation: the final layer's weights are small, so its biases set the
  initial mixture. With ``init_range`` = None they are 0: near-uniform weights,
  means near 0 and sigma near softplus(0) = 0.69, every component a unit-ish
  Gaussian at 0. With ``init_range`` = (lo, hi) component k starts centred on the
  k-th of M equal slices of [lo, hi], its sigma the slice's width: a mixture
  spread over the return range, as the categorical head's zero logits start
  near-uniform over its support. On cartpole_swingup the spread start learned no
  better than the zero one (4 seeds each, ``benchmarks/results/2026-12-18-cpu-s22``).

  Attributes:
    num_components: M.
    num_samples: target samples per transition for the sample-based
      cross-entropy; 32 keeps the Monte-Carlo loss's variance well below the
      minibatch noise at negligible cost (B x 32 x M densities).
    min_scale: floor on each component's standard deviation.
    init_range: (lo, hi) over which the components start, or None (all at 0).
    priority: the replay priority, "mean_td" or "kl" (``loss``'s docstring).
  """

  num_components: int = 5
  num_samples: int = 32
  min_scale: float = 1e-3
  init_range: tuple[float, float] | None = None
  priority: str = "mean_td"

  def __post_init__(self):
    for name in ("num_components", "num_samples"):
      v = getattr(self, name)
      if isinstance(v, bool) or int(v) != v or v < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
      object.__setattr__(self, name, int(v))
    if not float(self.min_scale) > 0.:
      raise ValueError(f"min_scale must be > 0, got {self.min_scale!r}")
    object.__setattr__(self, "min_scale", float(self.min_scale))
    if self.init_range is not None:
      lo, hi = map(float, self.init_range)
      if not lo < hi:
        raise ValueError(f"init_range must be (lo, hi) with lo < hi, got {self.init_range!r}")
      object.__setattr__(self, "init_range", (lo, hi))
    if self.priority not in MOG_PRIORITIES:
      raise ValueError(f"unknown MoG priority {self.priority!r}. "
                       f"Valid: {', '.join(MOG_PRIORITIES)}")

  @property
  def num_outputs(self) -> int:
    return 3 * self.num_components

  @property
  def output_bias(self) -> tuple[float, ...] | None:
    """[0] * M logits, slice centres as means, pre-scales with softplus(pre) + min_scale =
    the slice's width (``init_range`` = None: no biases)."""
    if self.init_range is None:
      return None
    lo, hi = self.init_range
    m = self.num_components
    width = (hi - lo) / m
    means = [lo + (k + 0.5) * width for k in range(m)]
    pre = math.log(math.expm1(max(width - self.min_scale, 1e-6)))  # softplus^-1
    return (0.0,) * m + tuple(means) + (pre,) * m

  def split(self, out: Array) -> tuple[Array, Array, Array]:
    """[B, 3M] -> (logits, means, scales), each [B, M]."""
    chex.assert_shape(out, (None, self.num_outputs))
    logits, means, pre = jnp.split(out, 3, axis=-1)
    return logits, means, jax.nn.softplus(pre) + self.min_scale

  def mean(self, out: Array) -> Array:
    """E[Z] = sum_k softmax(logits)_k mu_k, [B, 3M] -> [B]."""
    logits, means, _ = self.split(out)
    return jnp.sum(jax.nn.softmax(logits, axis=-1) * means, axis=-1)

  def loss(self, out_tm1, r_t, discount_t, out_t, key):
    """Sample-based cross-entropy between the target and online mixtures.

      z_j ~ p_t (target mixture, j = 1..S),   y_j = r_t + discount_t z_j,
      loss = -(1/S) sum_j log p_tm1(y_j),

    an unbiased estimate of the cross-entropy H(T p_t, p_tm1) of the Bellman
    target T p_t, whose gradient in the online parameters is that of
    KL(T p_t || p_tm1). Unlike the categorical loss it is a differential
    cross-entropy, negative once the mixtures are narrow (sigma < 1/sqrt(2 pi)),
    so it cannot be a proportional priority (the paper does not say how its MoG
    priorities were formed). Two non-negative ones, each zero when the online
    critic already predicts the target:

    - "mean_td": the absolute TD error of the means,
      |r_t + discount_t E[Z_t] - E[Z_tm1]|, blind to every moment but the first;
    - "kl": the same samples' estimate of the distributional TD error
      KL(T p_t || p_tm1) = (1/S) sum_j [log q(y_j) - log p_tm1(y_j)], clipped at 0
      (a Monte-Carlo estimate can fall below). q is the density of T p_t, the
      mixture with components at r_t + discount_t mu_k and widths
      sqrt((discount_t sigma_k)^2 + min_scale^2): the floor gives a terminal's
      point-mass target (discount_t = 0) a density, and there the priority is
      exactly -log p_tm1(r_t) - log(min_scale sqrt(2 pi)) >= 0, since no online
      component is narrower than min_scale. It is the categorical priority (the
      cross-entropy) less the target's entropy, which a differential entropy makes
      unbounded below.
    """
    _check_loss_inputs(self, out_tm1, r_t, discount_t, out_t)
    logits_t, means_t, scales_t = self.split(jax.lax.stop_gradient(out_t))
    z_t = mog_sample(key, logits_t, means_t, scales_t, self.num_samples)
    y = jax.lax.stop_gradient(r_t[:, None] + discount_t[:, None] * z_t)
    log_p_tm1 = mog_log_prob(*self.split(out_tm1), y)
    loss = -jnp.mean(log_p_tm1, axis=-1)
    if self.priority == "kl":
      d = discount_t[:, None]
      scales_q = jnp.sqrt(jnp.square(d * scales_t) + self.min_scale**2)
      log_q = mog_log_prob(logits_t, r_t[:, None] + d * means_t, scales_q, y)
      priority = jnp.maximum(jnp.mean(log_q - log_p_tm1, axis=-1), 0.)
    else:
      priority = jnp.abs(r_t + discount_t * self.mean(out_t) - self.mean(out_tm1))
    return loss, jax.lax.stop_gradient(priority)


def make_head(name: str, *, num_atoms: int = 51, v_min: float = -150.,
              v_max: float = 150.,
              num_components: int = MixtureOfGaussiansHead.num_components,
              mog_init: str = "zero", mog_priority: str = "mean_td",
              mog_samples: int = MixtureOfGaussiansHead.num_samples,
              mog_min_scale: float = MixtureOfGaussiansHead.min_scale) -> CriticHead:
  """Builds the critic head called ``name`` (one of ``HEADS``).

  Arguments a head does not use are ignored, so one config can carry them all.
  ``mog_init`` = "support" starts the mixture's components over [v_min, v_max];
  ``mog_priority`` is the mixture's replay priority (one of ``MOG_PRIORITIES``);
  ``mog_samples`` and ``mog_min_scale`` are its ``num_samples`` and ``min_scale``.
  """
  if name == "categorical":
    return CategoricalHead(num_atoms=num_atoms, v_min=v_min, v_max=v_max)
  if name == "mixture_of_gaussians":
    if mog_init not in MOG_INITS:
      raise ValueError(f"unknown mog_init {mog_init!r}. Valid: {', '.join(MOG_INITS)}")
    return MixtureOfGaussiansHead(
        num_components=num_components, num_samples=mog_samples, min_scale=mog_min_scale,
        init_range=(v_min, v_max) if mog_init == "support" else None,
        priority=mog_priority)
  if name == "scalar":
    return ScalarHead()
  raise ValueError(f"unknown critic {name!r}. Valid: {', '.join(HEADS)}")
