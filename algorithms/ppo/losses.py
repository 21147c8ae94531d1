"""PPO's advantage estimator and loss terms, as pure functions of arrays.

Time-major [T, B] arrays. Step t of a rollout is the transition (x_tm1, a_tm1, r_t, x_t):
``v_tm1`` = V(x_tm1) of the state acted in, and ``v_t`` = V(x_t) of the *true* next state
(the env's ``final_obs``, before any automatic reset), so that the bootstrap at a time limit
uses the state the time limit cut, not the first state of the next episode.

See "Proximal Policy Optimization Algorithms" by Schulman et al.
(https://arxiv.org/abs/1707.06347) and "High-Dimensional Continuous Control Using
Generalized Advantage Estimation" by Schulman et al. (https://arxiv.org/abs/1506.02438).
"""

from __future__ import annotations

import chex
import jax
import jax.numpy as jnp

Array = chex.Array


def generalized_advantage_estimation(
    r_t: Array,
    discount_t: Array,
    trace_t: Array,
    v_tm1: Array,
    v_t: Array,
    lambda_: float,
) -> Array:
  """GAE(lambda) advantages [T, B], with separate bootstrap and trace cuts.

    delta_t = r_t + discount_t v_t - v_tm1
    A_t     = delta_t + trace_t lambda A_{t+1},       A_{T+1} = 0

  With gamma the discount, ``discount_t`` = gamma (1 - terminated_t): a termination has no
  future value, a time limit keeps it. ``trace_t`` = gamma (1 - done_t), done = terminated
  or truncated: either way step t+1 belongs to another episode, so the lambda-trace stops.
  At the last step T the trace needs no cut: ``v_t`` already bootstraps the rest.

  Args:
    r_t: [T, B] rewards.
    discount_t: [T, B] gamma times 1 - termination: the weight of ``v_t`` in delta_t.
    trace_t: [T, B] gamma times 1 - done: the weight of A_{t+1} (times lambda) in A_t.
    v_tm1: [T, B] V(x_tm1).
    v_t: [T, B] V(x_t) of the true next state.
    lambda_: the GAE mixing parameter in [0, 1].

  Returns:
    [T, B] advantages (no gradient); lambda-returns are ``advantages + v_tm1``.
  """
  chex.assert_rank([r_t, discount_t, trace_t, v_tm1, v_t], 2)
  chex.assert_equal_shape([r_t, discount_t, trace_t, v_tm1, v_t])
  delta_t = r_t + discount_t * v_t - v_tm1

  def backward(acc, xs):
    delta, trace = xs
    acc = delta + trace * lambda_ * acc
    return acc, acc

  _, advantages = jax.lax.scan(backward, jnp.zeros_like(delta_t[0]), (delta_t, trace_t),
                               reverse=True)
  return jax.lax.stop_gradient(advantages)


def clipped_surrogate_loss(log_ratio: Array, advantages: Array, epsilon: float) -> Array:
  """PPO's clipped policy loss (to minimise), averaged over the batch.

    rho = pi(a|x) / pi_old(a|x)
    L   = -mean[ min(rho A, clip(rho, 1 - eps, 1 + eps) A) ]

  Args:
    log_ratio: [N] log pi(a|x) - log pi_old(a|x).
    advantages: [N] (normalised) advantages, treated as constants.
    epsilon: the clip range eps > 0.
  """
  chex.assert_rank([log_ratio, advantages], 1)
  chex.assert_equal_shape([log_ratio, advantages])
  advantages = jax.lax.stop_gradient(advantages)
  rho = jnp.exp(log_ratio)
  unclipped = rho * advantages
  clipped = jnp.clip(rho, 1.0 - epsilon, 1.0 + epsilon) * advantages
  return -jnp.mean(jnp.minimum(unclipped, clipped))


def value_loss(v_tm1: Array, returns: Array, v_old: Array,
               epsilon: float | None) -> Array:
  """Squared TD(lambda) error, halved, optionally clipped around the acting-time values.

    L = 1/2 mean[ (G - V(x))^2 ]                                          (epsilon None)
    L = 1/2 mean[ max((G - V(x))^2, (G - V_old - clip(V(x) - V_old, -eps, eps))^2) ]

  The clipped form (Schulman et al.'s baselines code) limits how far one batch moves V.

  Args:
    v_tm1: [N] V(x) under the current parameters.
    returns: [N] lambda-returns G (constants).
    v_old: [N] V(x) when the batch was collected (constants).
    epsilon: the value clip range, or None for the plain squared error.
  """
  chex.assert_rank([v_tm1, returns, v_old], 1)
  chex.assert_equal_shape([v_tm1, returns, v_old])
  returns = jax.lax.stop_gradient(returns)
  loss = jnp.square(returns - v_tm1)
  if epsilon is not None:
    v_old = jax.lax.stop_gradient(v_old)
    v_clipped = v_old + jnp.clip(v_tm1 - v_old, -epsilon, epsilon)
    loss = jnp.maximum(loss, jnp.square(returns - v_clipped))
  return 0.5 * jnp.mean(loss)


def normalize_advantages(advantages: Array, epsilon: float = 1e-8) -> Array:
  """(A - mean A) / (std A + epsilon) over the minibatch: a per-update scale-free step size."""
  return (advantages - jnp.mean(advantages)) / (jnp.std(advantages) + epsilon)


def approx_kl(log_ratio: Array) -> Array:
  """KL(pi_old || pi) ~= mean[(rho - 1) - log rho]: unbiased and >= 0 per sample (Schulman's k3)."""
  return jnp.mean(jnp.expm1(log_ratio) - log_ratio)


def clip_fraction(log_ratio: Array, epsilon: float) -> Array:
  """Fraction of samples whose ratio lies outside [1 - eps, 1 + eps]."""
  return jnp.mean((jnp.abs(jnp.exp(log_ratio) - 1.0) > epsilon).astype(jnp.float32))
