"""Tests for the D4PG replay table: N-step windows, sampleable items, prioritized sampling."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.stats

from algorithms.d4pg import replay

_GAMMA = 0.9


def _f32(x):
  return jnp.asarray(x, jnp.float32)


def _rows(u, k, value=0.0, obs_size=1, action_size=1):
  """U rows of K actors, every field filled with ``value`` (rewards too)."""
  return dict(obs=jnp.full((u, k, obs_size), value), action=jnp.full((u, k, action_size), value),
              reward=jnp.full((u, k), value), termination=jnp.zeros((u, k)),
              truncation=jnp.zeros((u, k)), next_obs=jnp.full((u, k, obs_size), value))


# ---------------------------------------------------------------- a hand-built trajectory

# K = 2 actors, 10 rows written into a table of 12 rows.
#   actor 0: terminates at row 3, hits the time limit at row 7, then runs on;
#   actor 1: hits the time limit at row 1, terminates at row 8.
# obs[t, k] = 10 t + 100 k; next_obs[t, k] = obs[t + 1, k] inside an episode, and at a done
# row the true final observation 1000 + 10 t + 100 k, which differs from obs[t + 1, k]
# (the first observation of the next episode). reward[t, k] = (t + 1) (1 + k).
_T, _K, _ROWS = 12, 2, 10
_TERM = {(3, 0), (8, 1)}
_TRUNC = {(7, 0), (1, 1)}


def _trajectory():
  t = np.arange(_ROWS)[:, None]
  k = np.arange(_K)[None, :]
  obs = (10.0 * t + 100.0 * k).astype(np.float32)
  next_obs = obs + 10.0
  term, trunc = np.zeros((_ROWS, _K), np.float32), np.zeros((_ROWS, _K), np.float32)
  for (i, j) in _TERM:
    term[i, j] = 1.0
  for (i, j) in _TRUNC:
    trunc[i, j] = 1.0
  done = np.maximum(term, trunc) > 0
  next_obs[done] = 1000.0 + obs[done]
  reward = ((t + 1.0) * (1.0 + k)).astype(np.float32)
  action = -obs
  return dict(obs=obs[..., None], action=action[..., None], reward=reward, termination=term,
              truncation=trunc, next_obs=next_obs[..., None])


def _brute_force_n_step(traj, t, k, n_step, gamma):
  """(r_t, discount_t, obs_t) by a plain loop: stop at the first termination or truncation."""
  ret = 0.0
  for j in range(n_step):
    ret += gamma**j * float(traj["reward"][t + j, k])
    if traj["termination"][t + j, k]:
      return ret, 0.0, float(traj["next_obs"][t + j, k, 0])
    if traj["truncation"][t + j, k]:
      return ret, gamma**(j + 1), float(traj["next_obs"][t + j, k, 0])
  return ret, gamma**n_step, float(traj["next_obs"][t + n_step - 1, k, 0])


@pytest.fixture(scope="module")
def filled():
  traj = _trajectory()
  table = replay.insert(replay.init(_T * _K, _K, 1, 1), **{n: _f32(v) for n, v in traj.items()})
  return traj, table


@pytest.mark.parametrize("n_step", [1, 5])
def test_gather_matches_brute_force_on_every_sampleable_item(filled, n_step):
  """Every sampleable item's N-step return, discount and bootstrap obs equal a plain loop's."""
  traj, table = filled
  mask = np.asarray(replay.sampleable(table, n_step))
  # Items t <= 10 - N of both actors, no others.
  want_mask = np.zeros((_T, _K), bool)
  want_mask[:_ROWS - n_step + 1] = True
  np.testing.assert_array_equal(mask, want_mask)
  idx = np.flatnonzero(mask.reshape(-1))
  batch = replay.gather(table, jnp.asarray(idx), n_step, _GAMMA)
  for b, i in enumerate(idx):
    t, k = divmod(int(i), _K)
    ret, disc, obs_t = _brute_force_n_step(traj, t, k, n_step, _GAMMA)
    np.testing.assert_allclose(batch.reward_t[b], ret, rtol=1e-6, err_msg=f"item {(t, k)}")
    np.testing.assert_allclose(batch.discount_t[b], disc, rtol=1e-6, err_msg=f"item {(t, k)}")
    assert float(batch.obs_t[b, 0]) == obs_t, (t, k)
    assert float(batch.obs_tm1[b, 0]) == traj["obs"][t, k, 0], (t, k)
    assert float(batch.action_tm1[b, 0]) == traj["action"][t, k, 0], (t, k)


def test_gather_by_hand_with_gamma_0_9(filled):
  """Four items of N = 5 written out: termination, truncation, plain window, and one-step cut."""
  _, table = filled
  # Actor k's item at row t has flat index 2 t + k.
  idx = jnp.array([2 * 1 + 0, 2 * 4 + 0, 2 * 0 + 1, 2 * 2 + 1])
  batch = replay.gather(table, idx, 5, _GAMMA)
  # (1, 0): rows 1, 2, 3, termination at 3: r = 2 + 0.9 * 3 + 0.81 * 4 = 7.94, no bootstrap;
  #         obs_t = 1000 + 30, the terminal observation (unused, discount 0).
  # (4, 0): rows 4..7, truncation at 7: r = 5 + 0.9 * 6 + 0.81 * 7 + 0.729 * 8 = 21.902, n = 4,
  #         discount 0.9^4 = 0.6561, obs_t = 1070, the true final obs (not obs[8, 0] = 80).
  # (0, 1): rows 0, 1, truncation at 1: r = 2 + 0.9 * 4 = 5.6, discount 0.81, obs_t = 1110.
  # (2, 1): rows 2..6, no done: r = 6 + 0.9 * 8 + 0.81 * 10 + 0.729 * 12 + 0.6561 * 14
  #         = 6 + 7.2 + 8.1 + 8.748 + 9.1854 = 39.2334, discount 0.59049, obs_t = next_obs[6, 1]
  #         = 170.
  np.testing.assert_allclose(batch.reward_t, [7.94, 21.902, 5.6, 39.2334], rtol=1e-6)
  np.testing.assert_allclose(batch.discount_t, [0.0, 0.6561, 0.81, 0.59049], rtol=1e-6)
  np.testing.assert_array_equal(batch.obs_t[:, 0], [1030.0, 1070.0, 1110.0, 170.0])
  np.testing.assert_array_equal(batch.obs_tm1[:, 0], [10.0, 40.0, 100.0, 120.0])


# ---------------------------------------------------------------- insert and sampleable items


def test_insert_shapes_and_wrap_around():
  """U rows land at the insertion point modulo T; counters wrap; a wrong K is rejected."""
  table = replay.init(8, 2, 3, 1)  # T = 4 rows of K = 2
  assert table.obs.shape == (4, 2, 3) and table.action.shape == (4, 2, 1)
  assert table.reward.shape == table.priority.shape == (4, 2)
  for step in range(3):  # three writes of 3 rows: values 1, 2, 3 for steps 0-2, 3-5, 6-8
    table = replay.insert(table, **_rows(3, 2, float(step + 1), obs_size=3))
  # Physical rows hold steps 8, 5, 6, 7 (steps 0-4 were overwritten).
  np.testing.assert_array_equal(table.reward[:, 0], [3.0, 2.0, 3.0, 3.0])
  np.testing.assert_array_equal(table.obs[:, 1, 2], [3.0, 2.0, 3.0, 3.0])
  assert int(table.insert_row) == 9 % 4 and int(table.num_rows) == 4
  with pytest.raises(AssertionError):
    replay.insert(table, **_rows(1, 3, 0.0, obs_size=3))
  with pytest.raises(ValueError, match="smaller than num_envs"):
    replay.init(3, 4, 1, 1)


@pytest.mark.parametrize("n_step", [1, 3])
def test_items_younger_than_n_minus_1_rows_are_not_sampleable(n_step):
  """Before the table is full the first num_rows - (N - 1) rows are sampleable, none if fewer."""
  table = replay.init(6 * 2, 2, 1, 1)
  for rows in range(1, 6):
    table = replay.insert(table, **_rows(1, 2))
    mask = np.asarray(replay.sampleable(table, n_step))
    ready = max(rows - (n_step - 1), 0)
    np.testing.assert_array_equal(mask[:, 0], np.arange(6) < ready)
    np.testing.assert_array_equal(mask[:, 0], mask[:, 1])
    assert int(replay.num_sampleable(table, n_step)) == mask.sum() == 2 * ready


def test_windows_never_cross_the_insertion_point_after_wrap_around():
  """Full table: the N - 1 newest rows are excluded and a window may wrap past the end."""
  n_step = 2
  table = replay.init(4 * 2, 2, 1, 1)  # T = 4
  # Six single-row writes; step s has reward s + 1 for both actors, no dones.
  for s in range(6):
    table = replay.insert(table, **_rows(1, 2, float(s + 1)))
  # Physical rows 0..3 hold steps 4, 5, 2, 3; the next write goes to row 2 (the oldest).
  np.testing.assert_array_equal(table.reward[:, 0], [5.0, 6.0, 3.0, 4.0])
  assert int(table.insert_row) == 2 and int(table.num_rows) == 4
  mask = np.asarray(replay.sampleable(table, n_step))
  # Row 1 (step 5, the newest) would need step 6 (not written; row 2 holds step 2): excluded.
  np.testing.assert_array_equal(mask[:, 0], [True, False, True, True])
  assert int(replay.num_sampleable(table, n_step)) == mask.sum() == 6
  # Row 3 (step 3) wraps to row 0 (step 4): r = 4 + 0.9 * 5 = 8.5; row 0: 5 + 0.9 * 6 = 10.4;
  # row 2 (step 2): 3 + 0.9 * 4 = 6.6. Observations follow the same rows.
  batch = replay.gather(table, jnp.array([2 * 3, 2 * 0 + 1, 2 * 2]), n_step, _GAMMA)
  np.testing.assert_allclose(batch.reward_t, [8.5, 10.4, 6.6], rtol=1e-6)
  np.testing.assert_array_equal(batch.obs_t[:, 0], [5.0, 6.0, 4.0])
  np.testing.assert_allclose(batch.discount_t, [0.81] * 3, rtol=1e-6)
  # Over a longer run with N = 3: no sampleable window steps from the newest row onto the
  # oldest (the insertion row); only a window that starts there may contain it.
  for s in range(6, 11):
    table = replay.insert(table, **_rows(1, 2, float(s + 1)))
    ins = int(table.insert_row)
    starts = np.flatnonzero(np.asarray(replay.sampleable(table, 3))[:, 0])
    assert len(starts) == 4 - 2, s
    for t in starts:
      window = [(int(t) + j) % 4 for j in range(3)]
      assert ins not in window[1:], (s, t, window)


# ---------------------------------------------------------------- prioritized sampling

_DRAWS = 200_000


@pytest.fixture(scope="module")
def draw():
  return jax.jit(replay.sample_indices, static_argnums=(2, 3, 4))  # alpha = 0 is its own path


def _prioritized_table(priorities):
  """T = 8 rows of K = 2 with 6 rows written, every stored item given ``priorities``."""
  table = replay.init(8 * 2, 2, 1, 1)
  table = replay.insert(table, **_rows(6, 2))
  return replay.update_priorities(table, jnp.arange(12), _f32(priorities))


@pytest.mark.parametrize("alpha", [0.6, 0.0])
def test_sampling_frequencies_match_p_to_the_alpha(draw, alpha):
  """200k draws: chi-square agrees with p^alpha / sum p^alpha over sampleable items only."""
  n_step = 3
  # Items 0..7 (rows 0-3) are sampleable; items 8..11 (rows 4, 5) are too young, and get the
  # largest priorities so that any leak would show. Item 3 has priority 0, clamped to 1e-6:
  # still sampleable, and uniform (1e-6)^0 = 1 when alpha = 0 (skipped at alpha = 0.6).
  prio = np.array([0.5, 1.0, 2.0, 0.0 if alpha == 0 else 3.0, 4.0, 0.25, 1.5, 2.5,
                   50.0, 60.0, 70.0, 80.0], np.float32)
  table = _prioritized_table(prio)
  idx, _ = draw(table, jax.random.PRNGKey(3), _DRAWS, n_step, alpha, 1.0)
  counts = np.bincount(np.asarray(idx), minlength=16)
  assert counts[8:].sum() == 0
  want = np.maximum(prio[:8], 1e-6) ** alpha
  want = want / want.sum()
  if alpha == 0:
    np.testing.assert_allclose(want, 1 / 8)
  _, p_value = scipy.stats.chisquare(counts[:8], _DRAWS * want)
  assert p_value > 1e-3, (counts[:8], _DRAWS * want)


def test_uniform_sampling_after_wrap_around_covers_exactly_the_sampleable_items(draw):
  """alpha = 0 draws from the rows it computes, not the mask: they must be the same set."""
  n_step = 3
  table = replay.init(5 * 2, 2, 1, 1)  # T = 5, K = 2
  for _ in range(7):  # full and wrapped: insert_row = 2, the two newest rows are rows 0, 1
    table = replay.insert(table, **_rows(1, 2))
  mask = np.asarray(replay.sampleable(table, n_step)).reshape(-1)
  assert mask.sum() == 6
  idx, w = draw(table, jax.random.PRNGKey(4), 60_000, n_step, 0.0, 1.0)
  counts = np.bincount(np.asarray(idx), minlength=10)
  assert counts[~mask].sum() == 0
  _, p_value = scipy.stats.chisquare(counts[mask])
  assert p_value > 1e-3, counts
  np.testing.assert_array_equal(w, 1.0)


def test_inverse_cdf_by_hand_never_returns_a_zero_weight_item():
  """cdf = 0.5, 0.5, 2.5, 2.5, 2.5: u * 2.5 picks the first cumulative value above it. A
  target at or past the end (u < 1 should never give one; the guard is for rounding) takes
  the last positive weight, 2, not the zero-weight 4, whose zero probability would mean an
  infinite importance weight."""
  w = _f32([0.5, 0.0, 2.0, 0.0, 0.0])
  u = _f32([0.0, 0.19, 0.2, 0.5, 0.999, 1.0, 1.5])
  np.testing.assert_array_equal(replay._inverse_cdf(w, u), [0, 0, 2, 2, 2, 2, 2])
  rows = jnp.stack([w, _f32([0.0, 1.0, 0.0, 1.0, 0.0])])  # per-row weights, as in a block
  np.testing.assert_array_equal(replay._inverse_cdf(rows, _f32([1.0, 0.0])), [2, 1])


def test_first_above_skips_a_zero_weight_item_that_rounding_stepped_over():
  """weights 1, 0, 1 with the cdf a tree scan can give, 1, 1 + ulp, 2: a target of 1 lies
  inside the zero weight's one-ulp step. Counting cdf <= target picked item 1, P = 0, an
  infinite importance weight (the batch-4096 divergence); the search takes item 2."""
  w = _f32([1.0, 0.0, 1.0])
  cdf = _f32([1.0, np.nextafter(np.float32(1.0), np.float32(2.0)), 2.0])
  target = _f32([[0.5], [1.0], [1.5], [2.0]])
  np.testing.assert_array_equal(replay._first_above(w, cdf, target), [0, 2, 2, 2])
  # A scan that rounds down across the zero (1 + ulp, 1, 2): still the first positive above.
  cdf_down = _f32([np.nextafter(np.float32(1.0), np.float32(2.0)), 1.0, 2.0])
  np.testing.assert_array_equal(replay._first_above(w, cdf_down, _f32([[1.0]])), [0])


def test_inverse_cdf_never_draws_a_zero_run_inside_xlas_cumsum():
  """Zero runs inside positive weights, as the too-young rows of a wrapped table: for every
  float32 u whose target lands in a step XLA's jitted cumsum takes across a zero weight,
  the draw has positive weight. (On jax 0.10's CPU, 8 of these 200 tables have such a step;
  the old count drew a zero item from them.)"""
  rng = np.random.default_rng(0)
  cumsum, draw = jax.jit(lambda w: jnp.cumsum(w, axis=-1)), jax.jit(replay._inverse_cdf)
  for _ in range(200):
    w = (rng.uniform(0.3, 1.0, 2048) ** 0.6).astype(np.float32)
    start = int(rng.integers(1, 2040))
    w[start:start + 4] = 0.0
    cdf = np.asarray(cumsum(jnp.asarray(w)))
    u = np.float32(cdf[start - 1] / cdf[-1]) + np.arange(-64, 64) * np.float32(2 ** -24)
    u = u.astype(np.float32)
    idx = np.asarray(draw(jnp.asarray(w), jnp.asarray(u[(u >= 0) & (u < 1)])))
    assert np.all(w[idx] > 0), (start, sorted(set(idx.tolist())))


@pytest.mark.parametrize("levels, sizes", [(1, "50 items, flat"), (2, "7 blocks of 8"),
                                            (3, "4 chunks of 4 blocks of 4"),
                                            (4, "1 chunk of 4 x 4 x 4")])
def test_nested_draw_matches_p_over_groups_of_unequal_mass(draw, levels, sizes):
  """R = 50 items (the last group padded), any number of levels: frequencies are p / sum p."""
  p = np.zeros(50, np.float32)
  p[[0, 7, 8, 30, 49]] = [1.0, 3.0, 0.5, 2.0, 4.5]
  idx, total = jax.jit(replay._nested_draw, static_argnums=(2, 3))(
      jnp.asarray(p), jax.random.PRNGKey(5), _DRAWS, levels)
  assert float(total) == pytest.approx(11.0)
  counts = np.bincount(np.asarray(idx), minlength=50)
  assert counts[p == 0].sum() == 0, sizes
  _, p_value = scipy.stats.chisquare(counts[p > 0], _DRAWS * p[p > 0] / p.sum())
  assert p_value > 1e-3, (sizes, counts[p > 0])


def test_nested_draw_finds_a_lone_item_at_every_level_count():
  """All mass on item 1 000 of R = 5 000: every level's search must land on its group."""
  p = np.zeros(5000, np.float32)
  p[1000] = 2.0
  for levels in (1, 2, 3, 4):
    idx, total = replay._nested_draw(jnp.asarray(p), jax.random.PRNGKey(0), 8, levels)
    assert np.asarray(idx).tolist() == [1000] * 8 and float(total) == 2.0, levels


def test_importance_weights_by_hand(draw):
  """w = (R P(i))^-beta / max over the batch, with R = 4 sampleable items."""
  table = replay.init(4 * 1, 1, 1, 1)
  table = replay.insert(table, **_rows(4, 1))  # N = 1: all 4 items sampleable
  table = replay.update_priorities(table, jnp.arange(4), _f32([1.0, 4.0, 9.0, 16.0]))
  # alpha = 0.5: p^alpha = 1, 2, 3, 4; P = 0.1, 0.2, 0.3, 0.4; R P = 0.4, 0.8, 1.2, 1.6.
  # beta = 1: w = 2.5, 1.25, 0.8333, 0.625, divided by 2.5 when item 0 is in the batch.
  # beta = 0.5: w = 1.5811, 1.1180, 0.9129, 0.7906 -> / 1.5811 = 1, 0.7071, 0.5774, 0.5.
  for beta, want in [(1.0, [1.0, 0.5, 1 / 3, 0.25]),
                     (0.5, [1.0, 0.5**0.5, (1 / 3)**0.5, 0.5])]:
    idx, w = draw(table, jax.random.PRNGKey(0), 256, 1, 0.5, beta)
    idx = np.asarray(idx)
    assert set(idx.tolist()) == {0, 1, 2, 3}
    np.testing.assert_allclose(w, np.array(want)[idx], rtol=1e-5)
  # Without item 0 in the batch the max is item 1's weight: 1.25 / 1.25 = 1, 0.8333 / 1.25.
  table = replay.update_priorities(table, jnp.array([0]), _f32([0.0]))  # P(0) ~ 1e-4
  idx, w = draw(table, jax.random.PRNGKey(1), 64, 1, 0.5, 1.0)
  idx = np.asarray(idx)
  assert 0 not in idx and 1 in idx
  p = np.array([1e-3, 2.0, 3.0, 4.0]) / (9.0 + 1e-3)
  np.testing.assert_allclose(w, (p[idx] / p[1]) ** -1.0, rtol=1e-4)


def test_importance_exponent_anneals_linearly_to_one():
  """beta_t = beta_0 + (1 - beta_0) min(1, t / T): with beta_0 = 0.4, T = 100, 0.4 at t = 0,
  0.4 + 0.6 / 4 = 0.55 at t = 25, 1 from t = 100 on; T = 0 keeps beta_0, as a float."""
  t = jnp.array([0, 25, 50, 100, 250], jnp.int32)
  np.testing.assert_allclose(replay.annealed_exponent(0.4, 100, t),
                             [0.4, 0.55, 0.7, 1.0, 1.0], rtol=1e-6)
  assert replay.annealed_exponent(0.4, 0, t) == 0.4


def test_effective_sample_fraction_by_hand():
  """(sum w)^2 / (B sum w^2): equal weights 1; one weight of four nonzero 1/4; w = (1, 0.5):
  2.25 / (2 x 1.25) = 0.9."""
  def frac(w):
    w = jnp.asarray(w, jnp.float32)
    return float(replay.effective_sample_fraction(w.sum(), jnp.square(w).sum(), w.size))
  np.testing.assert_allclose(frac([0.3] * 4), 1.0, rtol=1e-6)
  np.testing.assert_allclose(frac([1., 0., 0., 0.]), 0.25, rtol=1e-6)
  np.testing.assert_allclose(frac([1., 0.5]), 0.9, rtol=1e-6)


def test_new_rows_enter_with_the_max_priority_and_priorities_are_clamped():
  """update_priorities raises max_priority (never lowers it) and clamps at 1e-6."""
  table = replay.init(4 * 2, 2, 1, 1)
  table = replay.insert(table, **_rows(2, 2))
  np.testing.assert_array_equal(table.priority[:2], 1.0)  # the initial max priority
  table = replay.update_priorities(table, jnp.array([0, 1, 2]), _f32([5.0, 0.0, -3.0]))
  np.testing.assert_allclose(table.priority[:2], [[5.0, 1e-6], [1e-6, 1.0]])
  assert float(table.max_priority) == 5.0
  table = replay.update_priorities(table, jnp.array([3]), _f32([0.5]))
  assert float(table.max_priority) == 5.0
  table = replay.insert(table, **_rows(1, 2))
  np.testing.assert_array_equal(table.priority[2], [5.0, 5.0])
  np.testing.assert_allclose(table.priority[:2], [[5.0, 1e-6], [1e-6, 0.5]])


def test_a_priority_floor_clamps_every_written_priority():
  """``floor`` replaces 1e-6: the zero, negative and small priorities all become 0.25."""
  table = replay.insert(replay.init(4 * 2, 2, 1, 1), **_rows(2, 2))
  table = replay.update_priorities(table, jnp.arange(4), _f32([0.0, -1.0, 0.1, 2.0]),
                                   floor=0.25)
  np.testing.assert_allclose(table.priority[:2], [[0.25, 0.25], [0.25, 2.0]])
