"""Gradient clipping that launches one reduction per tree on a GPU, not one per array.

``optax.global_norm`` sums each leaf's squares apart: on a GPU, where a learner step is a
chain of small kernels, that is a reduction kernel per parameter array. Clipping both D4PG
networks that way cost about 20 of the 138 kernels of an update at batch 512 on an H100
(``benchmarks/results/2026-12-14-h100-s6``). Off the CPU, the squares of all leaves are
concatenated first, which XLA fuses into one reduction. On the CPU a kernel costs little and
the concatenation copies every gradient (it looked slower in a rough timing at batch 16, not
a recorded one), so there the sums stay per leaf. Either way the values are optax's up to
float rounding.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import optax


def one_reduction_norm(tree: Any) -> jax.Array:
  """sqrt(sum of x^2 over every entry of every leaf of ``tree``), as one reduction.

    one_reduction_norm({"a": jnp.array([3.0]), "b": jnp.array([[4.0]])})  # 5.0
  """
  leaves = jax.tree.leaves(tree)
  return jnp.sqrt(jnp.sum(jnp.concatenate([jnp.ravel(x) for x in leaves]) ** 2))


def global_norm(tree: Any) -> jax.Array:
  """The global norm of ``tree``: ``one_reduction_norm`` except on the CPU (module docstring)."""
  return jax.lax.platform_dependent(tree, cpu=optax.global_norm, default=one_reduction_norm)


def clip_by_global_norm(max_norm: float) -> optax.GradientTransformation:
  """g -> g if |g| < max_norm else g max_norm / |g|, with |g| the norm over the whole tree:
  ``optax.clip_by_global_norm``'s rule, with ``global_norm`` above.

    g = {"a": jnp.array([3.0]), "b": jnp.array([4.0])}
    clip_by_global_norm(1.0).update(g, optax.EmptyState())[0]  # {"a": [0.6], "b": [0.8]}
  """

  def update(updates, state, params=None):
    del params
    norm = global_norm(updates)
    clipped = jax.tree.map(
        lambda g: jnp.where(norm < max_norm, g, (g / norm.astype(g.dtype)) * max_norm), updates)
    return clipped, state

  return optax.GradientTransformation(lambda params: optax.EmptyState(), update)
