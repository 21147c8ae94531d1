"""Replay table shared by K parallel actors, with N-step windows and prioritized sampling.

Storage is time-major, one row per env step of all K actors: ``[T, K, ...]`` with
``T = replay_size // K``. An item is the window that starts at row ``t`` of actor ``k``;
its N-step target is assembled at sample time from rows ``t .. t+N-1``, so windows never span
two episodes (the window stops at the first done) and every transition of an episode,
including its last N-1, becomes an item. Items younger than N-1 rows are not sampled yet.

Prioritized sampling (Schaul et al. 2016, as used by D4PG): item i is drawn with probability
P(i) = p_i^alpha / sum_j p_j^alpha and its loss weighted by w_i = (R P(i))^-beta / max_j w_j,
R the number of sampleable items; alpha = 0 is uniform replay, through the same code.
New items enter with the largest priority seen so far.

On D devices (``algorithms.common.sharding``) each device holds the columns of its K / D
actors, ``[T, K / D]``, and these functions run on that shard: sampling is stratified by
shard (each device draws B / D items from its own columns), priorities are written back where
their items live, and only two scalars cross devices, the max priority and the max weight.
"""

from __future__ import annotations

import math

import chex
import flax.struct
import jax
import jax.numpy as jnp
from jax.sharding import PartitionSpec as P

DRAW_LEVELS = 3
"""Levels of the prioritized draw (``_nested_draw``). On an H200 three took 0.63x two levels'
time at batch 4096 on a table of 1e6 (44 against 70 µs of a 693 µs step) and 0.82x at batch
256; four gain 4 µs more at 4096 and lose 5 µs at 256, where each level's kernels cost more
than its search (benchmarks/results/2026-12-23-h200-s44/)."""

MIN_PRIORITY = 1e-6
"""The default least priority (``D4PGConfig.priority_floor``): keeps an item whose TD error
is 0 sampleable."""


@flax.struct.dataclass
class Replay:
  obs: jax.Array            # [T, K, X] observation acted on
  action: jax.Array         # [T, K, A]
  reward: jax.Array         # [T, K]
  termination: jax.Array    # [T, K]
  truncation: jax.Array     # [T, K]
  next_obs: jax.Array       # [T, K, X] true next observation (before any auto-reset)
  priority: jax.Array       # [T, K] priority of the item starting at that row
  max_priority: jax.Array   # scalar
  insert_row: jax.Array     # int32: the row the next write starts at
  num_rows: jax.Array       # int32: rows written so far, at most T

  @property
  def capacity_rows(self) -> int:
    return self.reward.shape[0]

  @property
  def num_actors(self) -> int:
    return self.reward.shape[1]


@flax.struct.dataclass
class Batch:
  """N-step transitions: (x_tm1, a_tm1) -> return r_t, discount_t = gamma^n (1 - term), x_t."""
  obs_tm1: jax.Array
  action_tm1: jax.Array
  reward_t: jax.Array
  discount_t: jax.Array
  obs_t: jax.Array


def init(capacity: int, num_actors: int, obs_size: int, action_size: int) -> Replay:
  if capacity < num_actors:
    raise ValueError(f"replay_size {capacity} is smaller than num_envs {num_actors}")
  rows = capacity // num_actors
  z = lambda *s: jnp.zeros((rows, num_actors) + s, jnp.float32)
  return Replay(obs=z(obs_size), action=z(action_size), reward=z(), termination=z(),
                truncation=z(), next_obs=z(obs_size), priority=z(),
                max_priority=jnp.float32(1.0), insert_row=jnp.int32(0), num_rows=jnp.int32(0))


def partition_specs(axis: str) -> Replay:
  """Each device keeps the [T, K / D] columns of its own actors; the write position, the fill
  level and the max priority, equal on every shard, are replicated."""
  columns = P(None, axis)
  return Replay(obs=columns, action=columns, reward=columns, termination=columns,
                truncation=columns, next_obs=columns, priority=columns, max_priority=P(),
                insert_row=P(), num_rows=P())


def insert(replay: Replay, obs, action, reward, termination, truncation, next_obs) -> Replay:
  """Writes U rows (leading axis U, then K) at the insertion point, wrapping around."""
  u = reward.shape[0]
  chex.assert_shape(reward, (u, replay.num_actors))
  rows = (replay.insert_row + jnp.arange(u)) % replay.capacity_rows
  put = lambda buf, x: buf.at[rows].set(x.astype(buf.dtype))
  return replay.replace(
      obs=put(replay.obs, obs), action=put(replay.action, action),
      reward=put(replay.reward, reward), termination=put(replay.termination, termination),
      truncation=put(replay.truncation, truncation), next_obs=put(replay.next_obs, next_obs),
      priority=replay.priority.at[rows].set(replay.max_priority),
      insert_row=(replay.insert_row + u) % replay.capacity_rows,
      num_rows=jnp.minimum(replay.num_rows + u, replay.capacity_rows))


def sampleable(replay: Replay, n_step: int) -> jax.Array:
  """[T, K] mask of items whose N-step window has been written."""
  t = jnp.arange(replay.capacity_rows)
  age = (replay.insert_row - 1 - t) % replay.capacity_rows
  ok = (t < replay.num_rows) & (age >= n_step - 1)
  return jnp.broadcast_to(ok[:, None], replay.priority.shape)


def num_sampleable(replay: Replay, n_step: int) -> jax.Array:
  return jnp.maximum(replay.num_rows - (n_step - 1), 0) * replay.num_actors


def sample_indices(replay: Replay, key: jax.Array, batch_size: int, n_step: int,
                   alpha: float, beta: float | jax.Array,
                   axis_name: str | None = None) -> tuple[jax.Array, jax.Array]:
  """Draws flat item indices with P(i) = p_i^alpha / sum p^alpha; returns (indices, weights).

  Inverse-CDF sampling in ``DRAW_LEVELS`` levels (``_nested_draw``): a chunk of the table
  with probability proportional to its mass, then a block inside it, then an item inside
  that, each level ~R^(1/3) wide. A draw of the whole batch is one O(R) pass for the chunk and
  block sums plus O(B R^(1/3)), with no loop: on an accelerator it costs less than a sum
  tree's log R dependent gathers. One float32 cumulative sum over all R items would round
  each item's share to a step of ~6e-8 of the total, so the rate of an item below that step
  would be off by up to half a step; nesting keeps every sum to ~R^(1/3) terms. (The search
  is one pass of comparisons over each level (``_first_above``), not ``jnp.searchsorted``,
  whose default is a device loop of log2 R launches.) alpha = 0 (uniform replay) skips all of
  it: every weight is 1 and the sampleable items are a contiguous run of rows
  (``_sample_uniform``).

  With ``axis_name`` the table is shard d of D equal shards and ``batch_size`` is this
  shard's B / D: sampling is stratified. Item i of shard d is drawn with P_d(i) = p_i^alpha /
  sum_{j in d} p_j^alpha, so a draw of the whole batch picks it with probability P_d(i) / D,
  and the weight that makes the batch an unbiased estimate of the uniform mean over all
  R = D R_d items is (R P_d(i) / D)^-beta = (R_d P_d(i))^-beta: the same formula on the
  shard's own R_d and P_d. The weights are divided by their max over the whole batch (all
  shards), as on one device. What differs from one global draw: each shard gets exactly B / D
  of the batch instead of a share proportional to its priority mass. A shard's actors are an
  arbitrary K / D of K identical ones, so those masses are equal in expectation, and the IS
  weights keep the estimate unbiased either way (``algorithms/d4pg/README.md``).
  """
  if alpha == 0:
    return _sample_uniform(replay, key, batch_size, n_step)
  mask = sampleable(replay, n_step).reshape(-1)
  p = jnp.where(mask, replay.priority.reshape(-1) ** alpha, 0.0)
  idx, total = _nested_draw(p, key, batch_size)
  prob = p[idx] / total
  w = (num_sampleable(replay, n_step) * prob) ** (-beta)
  w_max = jnp.max(w)
  if axis_name is not None:
    w_max = jax.lax.pmax(w_max, axis_name)
  return idx, w / w_max


def annealed_exponent(beta_0: float, anneal_steps: int,
                      learner_steps: jax.Array) -> float | jax.Array:
  """beta_t = beta_0 + (1 - beta_0) min(1, t / T) after t learner steps, T = ``anneal_steps``.

  Schaul et al. (2016, Section 3.4) anneal the importance exponent to 1: the bias that
  prioritized sampling puts in the updates matters most near convergence, at the end of
  training, where beta = 1 corrects it fully. T = 0 keeps beta_0 throughout (the paper's
  D4PG: beta = 1), as a Python float, so the compiled step is unchanged.

  >>> float(annealed_exponent(0.5, 100, jnp.int32(25)))  # 0.5 + 0.5 * 0.25
  0.625
  """
  if anneal_steps == 0:
    return beta_0
  return beta_0 + (1.0 - beta_0) * jnp.minimum(learner_steps / anneal_steps, 1.0)


def effective_sample_fraction(weight_sum: jax.Array, weight_sq_sum: jax.Array,
                              batch_size: int) -> jax.Array:
  """Kish's effective sample size of an importance-weighted batch, over its size:

    ESS / B = (sum_i w_i)^2 / (B sum_i w_i^2),   in [1 / B, 1].

  1 when every weight is equal (uniform replay), 1 / B when one item carries the whole
  batch: how much of a prioritized batch the weights leave the gradient. It takes the two
  sums, so that sharded learners sum them over devices first. Below, w = (1, 0.5).

  >>> round(float(effective_sample_fraction(jnp.float32(1.5), jnp.float32(1.25), 2)), 6)
  0.9
  """
  return jnp.square(weight_sum) / (batch_size * weight_sq_sum)


def _nested_draw(p: jax.Array, key: jax.Array, batch_size: int,
                 levels: int = DRAW_LEVELS) -> tuple[jax.Array, jax.Array]:
  """B indices i with probability p_i / sum p, and sum p, for p >= 0 with some p_i > 0.

  p (zero-padded) is viewed as an array [C, L, ..., L] of ``levels`` axes, L the power of two
  at or above R^(1/levels): each index of an axis names a group of items, of mass the sum
  below it. Level by level, a group is drawn with probability its mass over its parent's,
  each from an independent uniform; the product telescopes to p_i / sum p. A level's search
  spans C or L groups, so a batch costs O(B (C + (levels - 1) L)) besides the sums' O(R),
  and every cumulative sum has few enough terms that float32 rounding stays negligible.

  >>> p = jnp.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # all mass on item 1
  >>> idx, total = _nested_draw(p, jax.random.PRNGKey(0), 4)
  >>> idx.tolist(), float(total)
  ([1, 1, 1, 1], 1.0)
  """
  n = p.shape[0]
  size = 1 << max(0, math.ceil(math.log2(max(n, 1)) / levels))
  leading = -(-n // size ** (levels - 1))
  mass = jnp.pad(p, (0, leading * size ** (levels - 1) - n))
  sums = [mass.reshape((leading,) + (size,) * (levels - 1))]  # sums[l]: [C] + [L] * l
  for _ in range(levels - 1):
    sums.insert(0, sums[0].sum(-1))
  path = ()
  for level_sums, k in zip(sums, jax.random.split(key, levels)):
    path += (_inverse_cdf(level_sums[path], jax.random.uniform(k, (batch_size,))),)
  flat = path[0]
  for i in path[1:]:
    flat = flat * size + i
  return flat, sums[0].sum()


def _inverse_cdf(weights: jax.Array, u: jax.Array) -> jax.Array:
  """For [L] or [B, L] weights >= 0 and u in [0, 1) of shape [B]: per draw, the first
  positive-weight index whose cumulative weight exceeds u times the total."""
  cdf = jnp.cumsum(weights, axis=-1)
  return _first_above(weights, cdf, u[:, None] * cdf[..., -1:])


def _first_above(weights: jax.Array, cdf: jax.Array, target: jax.Array) -> jax.Array:
  """The first index i with weight_i > 0 and cdf_i > target; the last positive weight's index
  where no cdf_i exceeds the target (u < 1 should never give that; rounding might).

  The weight test is what makes this safe. XLA's cumulative sum is a tree of partial sums,
  on CPU as on GPU, so its rounding can step cdf up by an ulp across a zero weight. Counting
  cdf <= target, as this search once did, then picks that zero-weight item for a target
  inside the step. A table has a zero run inside it once it has wrapped (the too-young
  rows); on the suite's table 1.5e-9 of draws did so on CPU. Its P(i) = 0 makes w_i = inf
  and the batch's w / max w NaN: that was the batch-4096 divergence, at 1.8-3.7 M env steps,
  after the first wrap at 1 M (benchmarks/results/2026-12-22-cpu-s36/).
  """
  hit = (cdf > target) & (weights > 0)
  return jnp.where(hit.any(axis=-1), jnp.argmax(hit, axis=-1), _last_positive(weights))


def _last_positive(weights: jax.Array) -> jax.Array:
  """The index of the last positive weight along the last axis."""
  return weights.shape[-1] - 1 - jnp.argmax(weights[..., ::-1] > 0, axis=-1)


def _sample_uniform(replay: Replay, key: jax.Array, batch_size: int,
                    n_step: int) -> tuple[jax.Array, jax.Array]:
  """Uniform over the sampleable items in O(B): the rows ``oldest + j`` (mod T) for
  j < num_rows - (N - 1), every actor's column; the same set ``sampleable`` masks."""
  k_row, k_col = jax.random.split(key)
  rows = jnp.maximum(replay.num_rows - (n_step - 1), 1)
  oldest = (replay.insert_row - replay.num_rows) % replay.capacity_rows
  t = (oldest + jax.random.randint(k_row, (batch_size,), 0, rows)) % replay.capacity_rows
  k = jax.random.randint(k_col, (batch_size,), 0, replay.num_actors)
  return t * replay.num_actors + k, jnp.ones((batch_size,), jnp.float32)


def gather(replay: Replay, idx: jax.Array, n_step: int, discount: float) -> Batch:
  """Assembles N-step transitions for flat item indices.

  r_t = sum_{j<n} gamma^j r_{t+j}; discount_t = gamma^n (1 - term_{t+n-1}), where n <= N stops
  at the first termination or truncation inside the window. At a truncation the bootstrap
  observation is the true final one, so time limits are bootstrapped and terminations not.
  """
  t, k = jnp.divmod(idx, replay.num_actors)
  rows = (t[:, None] + jnp.arange(n_step)[None, :]) % replay.capacity_rows  # [B, N]
  kk = k[:, None]
  reward, term = replay.reward[rows, kk], replay.termination[rows, kk]
  done = jnp.maximum(term, replay.truncation[rows, kk])
  # alive[j] = 1 while no done occurred strictly before step j of the window.
  alive = jnp.cumprod(jnp.concatenate([jnp.ones_like(done[:, :1]), 1.0 - done[:, :-1]], 1), 1)
  gammas = discount ** jnp.arange(n_step, dtype=jnp.float32)
  n = alive.sum(1).astype(jnp.int32)
  last = n - 1
  b = jnp.arange(idx.shape[0])
  return Batch(
      obs_tm1=replay.obs[t, k], action_tm1=replay.action[t, k],
      reward_t=(alive * gammas * reward).sum(1),
      discount_t=discount ** n.astype(jnp.float32) * (1.0 - term[b, last]),
      obs_t=replay.next_obs[rows[b, last], k])


def update_priorities(replay: Replay, idx: jax.Array, priority: jax.Array,
                      axis_name: str | None = None, floor: float = MIN_PRIORITY) -> Replay:
  """Writes max(priority, floor) for the sampled items; with ``axis_name``, of this shard's.

  The max priority, which new items of every shard enter with, is the max over all shards.
  The floor bounds how much rarer than the others an item can become, p_max^alpha /
  floor^alpha, and so the importance weight it carries when drawn.
  """
  priority = jnp.maximum(jax.lax.stop_gradient(priority), floor)
  flat = replay.priority.reshape(-1).at[idx].set(priority)
  new_max = priority.max()
  if axis_name is not None:
    new_max = jax.lax.pmax(new_max, axis_name)
  return replay.replace(priority=flat.reshape(replay.priority.shape),
                        max_priority=jnp.maximum(replay.max_priority, new_max))
