"""Tests for the D4PG critic heads and the categorical projection."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import rlax
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from algorithms.d4pg.heads import (
    HEADS,
    CategoricalHead,
    MixtureOfGaussiansHead,
    ScalarHead,
    categorical_projection,
    make_head,
    mog_log_prob,
    mog_sample,
)

_project = jax.jit(categorical_projection)
_rlax_project = jax.jit(jax.vmap(rlax.categorical_l2_project, in_axes=(0, 0, None)))


def _f32(x):
  return jnp.asarray(x, jnp.float32)


# ---------------------------------------------------------------- projection


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    # A few fixed shapes: each new shape is a fresh compile of both projections.
    shape=st.sampled_from([(1, 3, 2), (3, 5, 7), (2, 4, 11)]),
    v_min=st.floats(-20., 5.),
    width=st.floats(0.5, 30.),
    gamma=st.sampled_from([0., 0.5, 0.99, 1., 1.3]),
)
def test_projection_matches_rlax(seed, shape, v_min, width, gamma):
  batch, n, m = shape
  rng = np.random.default_rng(seed)
  z_q = jnp.linspace(v_min, v_min + width, m, dtype=jnp.float32)
  # Source atoms r + gamma z spread past both ends of the support.
  z = np.linspace(v_min, v_min + width, n)
  r = rng.uniform(-width, width, size=(batch, 1))
  z_p = _f32(r + gamma * z[None, :])
  probs = jax.nn.softmax(_f32(rng.normal(size=(batch, n)) * 2.), axis=-1)
  got = _project(z_p, probs, z_q)
  want = _rlax_project(z_p, probs, z_q)
  np.testing.assert_allclose(got, want, atol=2e-5)
  np.testing.assert_allclose(got.sum(-1), 1., atol=1e-5)
  assert bool(jnp.all(got >= 0.))


def test_projection_target_exactly_on_atom():
  z_q = _f32([0., 1., 2., 3.])
  z_p = _f32([[1., 2.], [0., 3.]])
  probs = _f32([[0.25, 0.75], [0.6, 0.4]])
  got = _project(z_p, probs, z_q)
  np.testing.assert_allclose(got, [[0., 0.25, 0.75, 0.], [0.6, 0., 0., 0.4]], atol=1e-7)
  np.testing.assert_allclose(got, _rlax_project(z_p, probs, z_q), atol=1e-7)


def test_projection_clips_beyond_both_ends():
  z_q = _f32([-1., 0., 1.])
  z_p = _f32([[-5., -1.5, 7., 1.5]])
  probs = _f32([[0.1, 0.2, 0.3, 0.4]])
  got = _project(z_p, probs, z_q)
  np.testing.assert_allclose(got, [[0.3, 0., 0.7]], atol=1e-7)


def test_projection_discount_zero_collapses_to_reward():
  z = jnp.linspace(-2., 2., 5)
  r = _f32([0.5, -2., 9.])
  z_p = r[:, None] + 0. * z[None, :]
  probs = jax.nn.softmax(_f32(np.random.default_rng(0).normal(size=(3, 5))), axis=-1)
  got = _project(z_p, probs, z)
  want = [[0., 0., 0.5, 0.5, 0.], [1., 0., 0., 0., 0.], [0., 0., 0., 0., 1.]]
  np.testing.assert_allclose(got, want, atol=1e-6)


def test_projection_single_sample_by_hand():
  z = _f32([0., 1., 2.])
  z_p = (0.5 + 0. * z)[None, :]
  got = _project(z_p, jnp.full((1, 3), 1. / 3.), z)
  np.testing.assert_allclose(got, [[0.5, 0.5, 0.]], atol=1e-7)
  # gamma = 0.5, r = 0.5: atoms 0.5, 1, 1.5 with 1/3 each -> [1/6, 2/3, 1/6].
  got = _project((0.5 + 0.5 * z)[None, :], jnp.full((1, 3), 1. / 3.), z)
  np.testing.assert_allclose(got, [[1 / 6, 2 / 3, 1 / 6]], atol=1e-6)


def test_projection_rejects_bad_shapes():
  with pytest.raises(AssertionError):
    categorical_projection(jnp.zeros((2, 3)), jnp.zeros((2, 4)), jnp.zeros(5))
  with pytest.raises(ValueError, match="2 target atoms"):
    categorical_projection(jnp.zeros((2, 3)), jnp.zeros((2, 3)), jnp.zeros(1))


# ---------------------------------------------------------------- scalar


def test_scalar_head_loss_and_priority():
  head = ScalarHead()
  assert head.num_outputs == 1
  out_tm1 = _f32([[1.], [2.]])
  out_t = _f32([[3.], [-1.]])
  r_t = _f32([0.5, 1.])
  discount_t = _f32([0.9, 0.])
  loss, priority = head.loss(out_tm1, r_t, discount_t, out_t, None)
  # y = [0.5 + 2.7, 1 + 0] = [3.2, 1]; td = [2.2, -1].
  np.testing.assert_allclose(loss, [0.5 * 2.2**2, 0.5], rtol=1e-6)
  np.testing.assert_allclose(priority, [2.2, 1.], rtol=1e-6)
  np.testing.assert_allclose(head.mean(out_tm1), [1., 2.])


def test_scalar_head_no_gradient_into_target():
  head = ScalarHead()
  f = lambda o_tm1, o_t: head.loss(o_tm1, _f32([1.]), _f32([0.9]), o_t, None)[0].sum()
  g_tm1, g_t = jax.jit(jax.grad(f, argnums=(0, 1)))(_f32([[1.]]), _f32([[2.]]))
  np.testing.assert_allclose(g_t, 0.)
  np.testing.assert_allclose(g_tm1, [[-(1. + 1.8 - 1.)]], rtol=1e-6)


# ---------------------------------------------------------------- categorical


def test_categorical_mean():
  head = CategoricalHead(num_atoms=3, v_min=-1., v_max=1.)
  probs = _f32([[0.2, 0.3, 0.5], [1., 0., 0.]])
  np.testing.assert_allclose(head.mean(jnp.log(probs)), [0.3, -1.], atol=1e-6)


def test_categorical_loss_by_hand():
  head = CategoricalHead(num_atoms=3, v_min=0., v_max=2.)
  logits_tm1 = _f32([[0., 1., 2.]])
  # Target distribution uniform, r = 0.5, discount = 0.5: atoms 0.5, 1, 1.5 ->
  # projected target [1/6, 2/3, 1/6] (see the projection test above).
  logits_t = jnp.zeros((1, 3))
  loss, priority = head.loss(logits_tm1, _f32([0.5]), _f32([0.5]), logits_t, None)
  log_p = np.array([0., 1., 2.]) - np.log(np.exp([0., 1., 2.]).sum())
  want = -(log_p * np.array([1 / 6, 2 / 3, 1 / 6])).sum()
  np.testing.assert_allclose(loss, [want], rtol=1e-6)
  np.testing.assert_allclose(priority, loss)


def test_categorical_no_gradient_into_target():
  head = CategoricalHead(num_atoms=5, v_min=-2., v_max=2.)
  rng = np.random.default_rng(1)
  o_tm1, o_t = _f32(rng.normal(size=(4, 5))), _f32(rng.normal(size=(4, 5)))
  r, d = _f32(rng.normal(size=4)), _f32([0.99, 0.5, 0., 1.])
  f = lambda a, b: head.loss(a, r, d, b, None)[0].sum()
  g_tm1, g_t = jax.jit(jax.grad(f, argnums=(0, 1)))(o_tm1, o_t)
  np.testing.assert_array_equal(g_t, 0.)
  assert float(jnp.abs(g_tm1).sum()) > 0.
  # Cross-entropy gradient in logits is softmax - target, so each row sums to 0.
  np.testing.assert_allclose(g_tm1.sum(-1), 0., atol=1e-6)


def test_categorical_validation_and_hash():
  with pytest.raises(ValueError, match="num_atoms"):
    CategoricalHead(num_atoms=1, v_min=0., v_max=1.)
  with pytest.raises(ValueError, match="v_min"):
    CategoricalHead(num_atoms=5, v_min=1., v_max=1.)
  with pytest.raises(ValueError, match="v_min"):
    CategoricalHead(num_atoms=5, v_min=float("nan"), v_max=1.)
  a = CategoricalHead(num_atoms=np.int64(5), v_min=-1, v_max=np.float32(1.))
  b = CategoricalHead(num_atoms=5, v_min=-1., v_max=1.)
  assert a == b and hash(a) == hash(b)
  assert type(a.num_atoms) is int and type(a.v_max) is float


def test_heads_are_static_jit_fields():
  for head in (ScalarHead(), CategoricalHead(11, -1., 1.), MixtureOfGaussiansHead(3)):
    g = jax.jit(lambda h, o: h.mean(o), static_argnums=0)
    out = jnp.zeros((2, head.num_outputs))
    np.testing.assert_allclose(g(head, out), head.mean(out), atol=1e-6)


# ---------------------------------------------------------------- mixture of Gaussians


def test_mog_log_prob_two_components():
  logits = _f32([[0.3, -0.7]])
  means = _f32([[-1., 2.]])
  scales = _f32([[0.5, 1.5]])
  y = np.array([-1.2, 0., 1.7, 40.])
  w = np.exp([0.3, -0.7]) / np.exp([0.3, -0.7]).sum()
  want = np.log(w[0] * stats.norm.pdf(y, -1., 0.5) + w[1] * stats.norm.pdf(y, 2., 1.5))
  # y = 40 underflows the pdfs in float64 for component 0 only; logsumexp handles it.
  want[-1] = np.logaddexp(np.log(w[0]) + stats.norm.logpdf(40., -1., 0.5),
                          np.log(w[1]) + stats.norm.logpdf(40., 2., 1.5))
  got = mog_log_prob(logits, means, scales, _f32(y[None, :]))
  np.testing.assert_allclose(got[0], want, rtol=1e-5)
  # Far in the tail every density underflows in float32; logsumexp keeps it finite.
  assert bool(jnp.isfinite(mog_log_prob(logits, means, scales, _f32([[1e3]]))).all())


def test_mog_sample_moments():
  logits = _f32([[math.log(0.3), math.log(0.7)]])
  means = _f32([[-2., 1.]])
  scales = _f32([[0.5, 1.]])
  z = mog_sample(jax.random.key(0), logits, means, scales, 40_000)
  assert z.shape == (1, 40_000)
  mean = 0.3 * -2. + 0.7 * 1.
  var = 0.3 * (0.25 + 4.) + 0.7 * (1. + 1.) - mean**2
  np.testing.assert_allclose(float(z.mean()), mean, atol=0.03)
  np.testing.assert_allclose(float(z.var()), var, rtol=0.03)


def _mog_out(logits, means, pre):
  return jnp.concatenate([_f32(logits), _f32(means), _f32(pre)], axis=-1)


def test_mog_mean_and_split():
  head = MixtureOfGaussiansHead(num_components=2)
  assert head.num_outputs == 6
  out = _mog_out([[math.log(0.25), math.log(0.75)]], [[4., -2.]], [[0., -50.]])
  np.testing.assert_allclose(head.mean(out), [0.25 * 4. - 0.75 * 2.], rtol=1e-6)
  _, _, scales = head.split(out)
  np.testing.assert_allclose(scales, [[math.log(2.) + 1e-3, 1e-3]], rtol=1e-5)


def test_mog_loss_one_component_matches_gaussian_cross_entropy():
  head = MixtureOfGaussiansHead(num_components=1, num_samples=20_000)
  # Online N(0.5, s1^2), target N(2, s2^2); r = 1, discount = 0.5 -> target
  # y ~ N(2, (0.5 s2)^2). Cross-entropy E_y[-log N(y; mu1, s1)] in closed form.
  pre1, pre2 = 0.3, 1.2
  s1 = math.log1p(math.exp(pre1)) + 1e-3
  s2 = 0.5 * (math.log1p(math.exp(pre2)) + 1e-3)
  out_tm1 = _mog_out([[0.]], [[0.5]], [[pre1]])
  out_t = _mog_out([[0.]], [[2.]], [[pre2]])
  loss, priority = head.loss(out_tm1, _f32([1.]), _f32([0.5]), out_t, jax.random.key(3))
  want = 0.5 * math.log(2 * math.pi * s1**2) + (s2**2 + (2. - 0.5)**2) / (2 * s1**2)
  np.testing.assert_allclose(loss, [want], rtol=0.02)
  # Priority: |r + discount E[Z_t] - E[Z_tm1]| = |1 + 0.5 * 2 - 0.5|.
  np.testing.assert_allclose(priority, [1.5], rtol=1e-5)


def test_mog_loss_terminal_and_gradients():
  head = MixtureOfGaussiansHead(num_components=3, num_samples=8)
  rng = np.random.default_rng(2)
  o_tm1, o_t = _f32(rng.normal(size=(4, 9))), _f32(rng.normal(size=(4, 9)))
  r, d = _f32([0.1, -1., 2., 0.]), _f32([0.9, 0., 0.5, 1.])
  key = jax.random.key(0)
  f = lambda a, b: head.loss(a, r, d, b, key)[0].sum()
  g_tm1, g_t = jax.jit(jax.grad(f, argnums=(0, 1)))(o_tm1, o_t)
  np.testing.assert_array_equal(g_t, 0.)
  assert bool(jnp.isfinite(g_tm1).all()) and float(jnp.abs(g_tm1).sum()) > 0.
  # discount 0: every sample is r, so the loss is exactly -log p_tm1(r).
  loss, _ = jax.jit(head.loss)(o_tm1, r, d, o_t, key)
  want = -mog_log_prob(*head.split(o_tm1[1:2]), r[1:2, None])[0, 0]
  np.testing.assert_allclose(loss[1], want, rtol=1e-5)


def test_mog_kl_priority_one_component_matches_gaussian_kl():
  """Target y ~ N(2, s2^2) (r = 1, discount 0.5), online N(0.5, s1^2): the priority is
  KL(N(2, s2^2) || N(0.5, s1^2)) = log(s1 / s2) + (s2^2 + 1.5^2) / (2 s1^2) - 1/2 (up to
  the min_scale floor, 1e-3 against s2 ~ 0.7, and 20 000 samples' noise). The loss is the
  one "mean_td" gives."""
  head = MixtureOfGaussiansHead(num_components=1, num_samples=20_000, priority="kl")
  pre1, pre2 = 0.3, 1.2
  s1 = math.log1p(math.exp(pre1)) + 1e-3
  s2 = 0.5 * (math.log1p(math.exp(pre2)) + 1e-3)
  out_tm1 = _mog_out([[0.]], [[0.5]], [[pre1]])
  out_t = _mog_out([[0.]], [[2.]], [[pre2]])
  args = (out_tm1, _f32([1.]), _f32([0.5]), out_t, jax.random.key(3))
  loss, priority = head.loss(*args)
  want = math.log(s1 / s2) + (s2**2 + 1.5**2) / (2 * s1**2) - 0.5
  np.testing.assert_allclose(priority, [want], rtol=0.02)
  np.testing.assert_array_equal(loss, MixtureOfGaussiansHead(1, 20_000).loss(*args)[0])


def test_mog_kl_priority_terminal_and_agreement():
  """discount 0: the target is the point r, and the priority is exactly
  -log p_tm1(r) - log(min_scale sqrt(2 pi)) >= 0. An online critic that already predicts
  the target (out_tm1 = out_t, r = 0, discount 1) has priority ~0, where a shifted one has
  a large one."""
  head = MixtureOfGaussiansHead(num_components=3, num_samples=4_000, priority="kl")
  rng = np.random.default_rng(5)
  o_tm1, o_t = _f32(rng.normal(size=(2, 9))), _f32(rng.normal(size=(2, 9)))
  r, d = _f32([0.7, 0.]), _f32([0., 1.])
  _, priority = jax.jit(head.loss)(o_tm1, r, d, o_t, jax.random.key(1))
  want = (-mog_log_prob(*head.split(o_tm1[:1]), r[:1, None])[0, 0]
          - math.log(1e-3 * math.sqrt(2 * math.pi)))
  np.testing.assert_allclose(priority[0], want, rtol=1e-5)
  assert float(priority[0]) > 0.
  same = head.loss(o_t, _f32([0., 0.]), _f32([1., 1.]), o_t, jax.random.key(2))[1]
  shifted = head.loss(o_t, _f32([3., 3.]), _f32([1., 1.]), o_t, jax.random.key(2))[1]
  np.testing.assert_allclose(same, 0., atol=1e-2)
  assert float(shifted.min()) > 1.
  assert float(jnp.min(priority)) >= 0.


def test_mog_validation():
  with pytest.raises(ValueError, match="num_components"):
    MixtureOfGaussiansHead(num_components=0)
  with pytest.raises(ValueError, match="num_samples"):
    MixtureOfGaussiansHead(num_samples=0)
  with pytest.raises(ValueError, match="min_scale"):
    MixtureOfGaussiansHead(min_scale=0.)
  with pytest.raises(ValueError, match=r"init_range must be \(lo, hi\) with lo < hi"):
    MixtureOfGaussiansHead(init_range=(1., 1.))
  with pytest.raises(ValueError, match="unknown MoG priority 'loss'. Valid: mean_td, kl"):
    MixtureOfGaussiansHead(priority="loss")


def test_mog_support_init_by_hand():
  """M = 4 over [0, 100]: slices of 25, centres 12.5 / 37.5 / 62.5 / 87.5, sigma 25, equal
  weights, so E[Z] = 50 (the zero-logit categorical head's mean on the same support)."""
  head = MixtureOfGaussiansHead(num_components=4, init_range=(0., 100.))
  logits, means, scales = head.split(jnp.asarray([head.output_bias]))
  np.testing.assert_array_equal(logits, [[0., 0., 0., 0.]])
  np.testing.assert_allclose(means, [[12.5, 37.5, 62.5, 87.5]])
  np.testing.assert_allclose(scales, [[25., 25., 25., 25.]], rtol=1e-6)
  np.testing.assert_allclose(head.mean(jnp.asarray([head.output_bias])), [50.])
  assert MixtureOfGaussiansHead().output_bias is None
  assert ScalarHead().output_bias is None and CategoricalHead(5, 0., 1.).output_bias is None


def test_critic_starts_at_the_heads_output_bias():
  """The final layer's weights are at most 1e-3, so the untrained critic outputs its biases
  to within 1e-3 x the width of the layer below and its inputs' scale."""
  from algorithms.common.networks import Critic
  head = make_head("mixture_of_gaussians", v_min=0., v_max=100., num_components=4,
                   mog_init="support")
  net = Critic(head.num_outputs, (8,), output_bias=head.output_bias)
  obs, act = jnp.ones((3, 5)), jnp.zeros((3, 2))
  out = net.apply(net.init(jax.random.PRNGKey(0), obs, act), obs, act)
  np.testing.assert_allclose(out, np.broadcast_to(head.output_bias, out.shape), atol=1e-2)


# ---------------------------------------------------------------- factory


def test_make_head():
  assert HEADS == ("categorical", "mixture_of_gaussians", "scalar")
  kw = dict(num_atoms=21, v_min=-5., v_max=5., num_components=4)
  assert make_head("categorical", **kw) == CategoricalHead(21, -5., 5.)
  assert make_head("mixture_of_gaussians", **kw).num_outputs == 12
  assert make_head("mixture_of_gaussians", **kw).init_range is None
  assert make_head("mixture_of_gaussians", **kw, mog_init="support").init_range == (-5., 5.)
  with pytest.raises(ValueError, match="unknown mog_init 'wide'. Valid: zero, support"):
    make_head("mixture_of_gaussians", **kw, mog_init="wide")
  assert make_head("mixture_of_gaussians", **kw).priority == "mean_td"
  assert make_head("mixture_of_gaussians", **kw, mog_priority="kl").priority == "kl"
  mog = make_head("mixture_of_gaussians", **kw, mog_samples=7, mog_min_scale=0.5)
  assert (mog.num_samples, mog.min_scale) == (7, 0.5)
  assert make_head("scalar", **kw) == ScalarHead()
  with pytest.raises(ValueError) as e:
    make_head("quantile", **kw)
  want = "unknown critic 'quantile'. Valid: categorical, mixture_of_gaussians, scalar"
  assert str(e.value) == want
  with pytest.raises(ValueError, match="num_atoms"):
    make_head("categorical", num_atoms=1, v_min=0., v_max=1., num_components=1)
  with pytest.raises(ValueError, match="v_min"):
    make_head("categorical", num_atoms=5, v_min=2., v_max=1., num_components=1)
