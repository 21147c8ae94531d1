"""Statistics for reports: rliable's method (Agarwal et al., NeurIPS 2021) reimplemented in numpy.

rliable is archived, so the few estimators the reports need live here. Conventions:

* ``scores`` for one variant is a dict ``task -> 1-D array of per-seed scores``;
* every resampling function takes ``seed`` and builds its own ``np.random.default_rng(seed)``
  so a report is byte-for-byte reproducible;
* confidence intervals are percentile bootstrap intervals, 95 % unless told otherwise;
* aggregates are *stratified*: seeds are resampled within each task, never across tasks, so
  each bootstrap sample keeps every task's weight (rliable's ``StratifiedBootstrap``).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

N_BOOT = 2000
CI = 0.95

# DM Control rewards are in [0, 1] per step over 1000 steps, so returns are in [0, 1000].
DMC_MAX_RETURN = 1000.0
_DMC_DOMAINS = ("acrobot", "ball_in_cup", "cartpole", "cheetah", "finger", "fish", "hopper",
                "humanoid", "manipulator", "pendulum", "point_mass", "reacher", "swimmer",
                "walker")
# Brax returns have no fixed maximum; add a task here (with the source of its number) to put
# it into normalised aggregates. Until then such tasks are reported unnormalised and left out
# of the aggregates, which would otherwise mix scales.
EXTRA_MAX_RETURN: dict[str, float] = {}


def is_dm_control(task: str) -> bool:
  """DM Control names are ``<domain>_<task>``; Brax's bare ``hopper`` / ``humanoid`` are not."""
  return any(task.startswith(d + "_") for d in _DMC_DOMAINS)


def max_return(task: str, extra: Mapping[str, float] | None = None) -> float | None:
  """The return that normalises ``task`` to [0, 1], or None when none is documented."""
  extra = {**EXTRA_MAX_RETURN, **(extra or {})}
  if task in extra:
    return float(extra[task])
  return DMC_MAX_RETURN if is_dm_control(task) else None


def normalize_scores(scores: Mapping[str, np.ndarray],
                     extra: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
  """Divides each task's scores by its max return; drops tasks with no documented max."""
  out = {}
  for task, x in scores.items():
    m = max_return(task, extra)
    if m is not None:
      out[task] = np.asarray(x, float) / m
  return out


# --- point estimates -------------------------------------------------------------------------

def iqm(x) -> float:
  """Interquartile mean: the mean of the middle 50 % (scipy.stats.trim_mean(x, 0.25))."""
  x = np.sort(np.asarray(x, float).ravel())
  if x.size == 0:
    return float("nan")
  cut = int(0.25 * x.size)
  return float(x[cut:x.size - cut].mean())


def mean(x) -> float:
  x = np.asarray(x, float).ravel()
  return float(x.mean()) if x.size else float("nan")


def _percentiles(samples: np.ndarray, ci: float) -> tuple[float, float]:
  alpha = (1.0 - ci) / 2.0
  lo, hi = np.percentile(samples, [100 * alpha, 100 * (1 - alpha)])
  return float(lo), float(hi)


# --- one set of seeds ------------------------------------------------------------------------

def bootstrap_ci(x, statistic: Callable = np.mean, n_boot: int = N_BOOT, ci: float = CI,
                 seed: int = 0) -> tuple[float, float, float]:
  """(point, lo, hi): percentile bootstrap CI of ``statistic`` over the seeds in ``x``.

  With one seed the interval collapses to the point: there is no spread to resample.
  """
  x = np.asarray(x, float).ravel()
  if x.size == 0:
    return (float("nan"),) * 3
  point = float(statistic(x))
  if x.size == 1:
    return point, point, point
  rng = np.random.default_rng(seed)
  idx = rng.integers(0, x.size, size=(n_boot, x.size))
  samples = np.apply_along_axis(statistic, 1, x[idx]) if statistic is not np.mean \
      else x[idx].mean(axis=1)
  return (point, *_percentiles(samples, ci))


# --- stratified aggregates over tasks --------------------------------------------------------

def _stratified_resample(scores: Mapping[str, np.ndarray], rng) -> dict[str, np.ndarray]:
  return {t: x[rng.integers(0, x.size, size=x.size)] for t, x in scores.items()}


def _as_arrays(scores: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
  out = {t: np.asarray(x, float).ravel() for t, x in scores.items()}
  return {t: x for t, x in out.items() if x.size}


def aggregate_ci(scores: Mapping[str, np.ndarray], aggregate: Callable = iqm,
                 n_boot: int = N_BOOT, ci: float = CI,
                 seed: int = 0) -> tuple[float, float, float]:
  """(point, lo, hi) of ``aggregate`` over all runs of all tasks, stratified bootstrap CI."""
  scores = _as_arrays(scores)
  if not scores:
    return (float("nan"),) * 3
  flat = lambda s: np.concatenate(list(s.values()))
  point = float(aggregate(flat(scores)))
  rng = np.random.default_rng(seed)
  samples = np.array([aggregate(flat(_stratified_resample(scores, rng)))
                      for _ in range(n_boot)])
  return (point, *_percentiles(samples, ci))


def _prob_greater(x: np.ndarray, y: np.ndarray) -> float:
  """P(X > Y) over all seed pairs, ties counted half (the Mann-Whitney U statistic / nm)."""
  diff = x[:, None] - y[None, :]
  return float(((diff > 0) + 0.5 * (diff == 0)).mean())


def probability_of_improvement(x: Mapping[str, np.ndarray], y: Mapping[str, np.ndarray],
                               n_boot: int = N_BOOT, ci: float = CI,
                               seed: int = 0) -> tuple[float, float, float]:
  """(point, lo, hi) of P(X > Y) averaged over the tasks both have; stratified bootstrap CI.

  X and Y are resampled independently within each task, as in rliable.
  """
  x, y = _as_arrays(x), _as_arrays(y)
  tasks = sorted(set(x) & set(y))
  if not tasks:
    return (float("nan"),) * 3
  x, y = {t: x[t] for t in tasks}, {t: y[t] for t in tasks}
  stat = lambda a, b: float(np.mean([_prob_greater(a[t], b[t]) for t in tasks]))
  point = stat(x, y)
  rng = np.random.default_rng(seed)
  samples = np.array([stat(_stratified_resample(x, rng), _stratified_resample(y, rng))
                      for _ in range(n_boot)])
  return (point, *_percentiles(samples, ci))


def _profile(scores: Mapping[str, np.ndarray], taus: np.ndarray) -> np.ndarray:
  # Average the per-task fractions so that a task with more seeds does not weigh more.
  return np.mean([(x[:, None] > taus[None, :]).mean(axis=0) for x in scores.values()], axis=0)


def performance_profile(scores: Mapping[str, np.ndarray], taus, n_boot: int = N_BOOT,
                        ci: float = CI, seed: int = 0):
  """(fraction, lo, hi) arrays over ``taus``: the fraction of runs scoring above each tau."""
  scores, taus = _as_arrays(scores), np.asarray(taus, float)
  if not scores:
    nan = np.full(taus.shape, np.nan)
    return nan, nan, nan
  point = _profile(scores, taus)
  rng = np.random.default_rng(seed)
  samples = np.stack([_profile(_stratified_resample(scores, rng), taus) for _ in range(n_boot)])
  alpha = (1.0 - ci) / 2.0
  lo, hi = np.percentile(samples, [100 * alpha, 100 * (1 - alpha)], axis=0)
  return point, lo, hi


# --- curves ----------------------------------------------------------------------------------

def interpolate(x, y, grid) -> np.ndarray:
  """``y(x)`` linearly interpolated onto ``grid``; NaN outside [x[0], x[-1]].

  Outside a run's logged range we know nothing, so a curve must stop there rather than hold
  its last value (which would make an unfinished run look as if it had plateaued).
  """
  x, y, grid = (np.asarray(a, float) for a in (x, y, grid))
  out = np.full(grid.shape, np.nan)
  if x.size == 0:
    return out
  order = np.argsort(x, kind="stable")
  x, y = x[order], y[order]
  inside = (grid >= x[0]) & (grid <= x[-1])
  out[inside] = np.interp(grid[inside], x, y)
  return out


def curve_band(ys: np.ndarray, n_boot: int = 1000, ci: float = CI, seed: int = 0,
               min_seeds_band: int = 2):
  """Mean over runs (rows) and a bootstrap band, column by column; NaN-aware.

  Returns ``(mean, lo, hi, count)``. ``mean`` is defined wherever one run covers the point,
  the band only where ``min_seeds_band`` runs do. Runs are resampled among those covering
  each point: columns sharing a coverage pattern are bootstrapped together, which keeps this
  vectorised (runs end at different points, so there are few patterns).
  """
  ys = np.atleast_2d(np.asarray(ys, float))
  covered = ~np.isnan(ys)
  count = covered.sum(axis=0)
  mean_ = np.full(ys.shape[1], np.nan)
  lo, hi = mean_.copy(), mean_.copy()
  has = count > 0
  mean_[has] = np.nansum(ys[:, has], axis=0) / count[has]
  rng = np.random.default_rng(seed)
  alpha = (1.0 - ci) / 2.0
  patterns = {}
  for j in np.flatnonzero(count >= min_seeds_band):
    patterns.setdefault(covered[:, j].tobytes(), []).append(j)
  for cols in patterns.values():
    rows = np.flatnonzero(covered[:, cols[0]])
    block = ys[np.ix_(rows, cols)]
    idx = rng.integers(0, rows.size, size=(n_boot, rows.size))
    samples = block[idx].mean(axis=1)
    lo[cols], hi[cols] = np.percentile(samples, [100 * alpha, 100 * (1 - alpha)], axis=0)
  return mean_, lo, hi, count


def first_crossing(x, y, threshold: float) -> float:
  """The first ``x`` at which ``y >= threshold``; NaN if it never gets there."""
  i = _first_hit(y, threshold)
  return float(np.asarray(x, float)[i]) if i is not None else float("nan")


def point_before_crossing(x, y, threshold: float) -> float:
  """The ``x`` of the point before ``first_crossing``: the curve crossed somewhere after it,
  which says how coarse the evaluation grid leaves the crossing. NaN if there is none.

  >>> point_before_crossing([0, 10, 20], [5, 50, 90], 80)
  10.0
  """
  i = _first_hit(y, threshold)
  return float(np.asarray(x, float)[i - 1]) if i else float("nan")


def mean_fall(y) -> float:
  """How far a curve falls back from one point to the next, on average over its neighbouring
  pairs: ``mean max(0, y_tm1 - y_t)``. A learner that holds or improves scores 0 however fast
  it climbs; one whose deterministic snapshots swing about a level scores about half the
  swing (session 26's measure, without the climb). It grows with the spacing of the
  evaluations, so compare it on one grid. NaN for fewer than two points.

  >>> mean_fall([100, 300, 200, 200, 100])  # falls 0, 100, 0, 100
  50.0
  """
  y = np.asarray(y, float)
  return float(np.maximum(y[:-1] - y[1:], 0.0).mean()) if y.size > 1 else float("nan")


def held_from(x, y, threshold: float) -> float:
  """The first ``x`` from which ``y >= threshold`` at every point through the last: where a
  curve that swings about the threshold settled above it. NaN if its last point is below.
  A first crossing alone flatters a learner whose evaluations spike and fall back.

  >>> held_from([0, 10, 20, 30, 40], [5, 90, 50, 85, 95], 80)
  30.0
  """
  below = np.flatnonzero(~(np.asarray(y, float) >= threshold))  # NaN counts as below
  n = np.asarray(x).size
  i = int(below[-1]) + 1 if below.size else 0
  return float(np.asarray(x, float)[i]) if i < n else float("nan")


def crossing_interval(x, y, threshold: float) -> tuple[float, float]:
  """Where a curve sampled at ``x >= 0`` first reached ``threshold``: somewhere in
  ``(lo, hi]``, ``hi`` its first point at or above it and ``lo`` the point before (0 where
  that is the first point); never reached, after its last point, ``(x[-1], inf)``.

  >>> crossing_interval([0, 10, 20], [5, 50, 90], 80)
  (10.0, 20.0)
  """
  x = np.asarray(x, float)
  i = _first_hit(y, threshold)
  if i is None:
    return (float(x[-1]) if x.size else 0.0), math.inf
  return (float(x[i - 1]) if i else 0.0), float(x[i])


def ratio_range(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
  """The range of ``t_a / t_b`` over crossings ``t_a`` in ``a = (lo, hi]`` and ``t_b`` in
  ``b`` (``crossing_interval``'s): ``(a_lo / b_hi, a_hi / b_lo)``, where x / inf is 0 and
  x / 0 is inf. A ratio of two crossing times is only as sharp as this.

  >>> [round(r, 3) for r in ratio_range((18.1, 20.3), (18.5, 36.4))]  # s39: D4PG / SAC seed 1
  [0.497, 1.097]
  """
  def div(p: float, q: float) -> float:
    if q == math.inf:
      return 0.0 if p < math.inf else math.nan
    return p / q if q > 0 else (math.inf if p > 0 else math.nan)
  return div(a[0], b[1]), div(a[1], b[0])


def _first_hit(y, threshold: float) -> int | None:
  """The first index with ``y >= threshold``, or None."""
  hit = np.flatnonzero(np.asarray(y, float) >= threshold)  # NaN never counts as reached
  return int(hit[0]) if hit.size else None
