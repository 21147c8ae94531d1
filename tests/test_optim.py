"""The one-reduction global norm and clip against hand values and optax's."""

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import optim


def test_global_norm_by_hand():
  tree = {"a": jnp.array([3.0]), "b": jnp.array([[4.0], [12.0]])}
  np.testing.assert_allclose(optim.global_norm(tree), 13.0)
  # The GPU's form, which CI's CPU would not otherwise run.
  np.testing.assert_allclose(optim.one_reduction_norm(tree), 13.0)
  np.testing.assert_allclose(jax.jit(optim.one_reduction_norm)(tree), 13.0)


def test_clip_by_hand_above_and_below_the_bound():
  g = {"a": jnp.array([3.0]), "b": jnp.array([4.0])}  # norm 5
  clipped, _ = optim.clip_by_global_norm(1.0).update(g, optax.EmptyState())
  np.testing.assert_allclose(clipped["a"], [0.6], rtol=1e-6)
  np.testing.assert_allclose(clipped["b"], [0.8], rtol=1e-6)
  kept, _ = optim.clip_by_global_norm(10.0).update(g, optax.EmptyState())
  assert jax.tree.all(jax.tree.map(lambda x, y: bool(jnp.all(x == y)), kept, g))


def test_same_as_optax_on_a_network_sized_tree():
  keys = jax.random.split(jax.random.PRNGKey(0), 4)
  tree = {"dense": {"kernel": jax.random.normal(keys[0], (17, 30)),
                    "bias": jax.random.normal(keys[1], (30,))},
          "norm": {"scale": jax.random.normal(keys[2], (30,))},
          "out": jax.random.normal(keys[3], (30, 5))}
  np.testing.assert_allclose(optim.global_norm(tree), optax.global_norm(tree), rtol=1e-6)
  np.testing.assert_allclose(optim.one_reduction_norm(tree), optax.global_norm(tree), rtol=1e-6)
  for max_norm in (1.0, 1e3):
    ours, _ = optim.clip_by_global_norm(max_norm).update(tree, optax.EmptyState())
    theirs, _ = optax.clip_by_global_norm(max_norm).update(tree, optax.EmptyState())
    jax.tree.map(lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-6), ours, theirs)
