"""Loading run directories into plain records for the reports (read-only; never writes)."""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
from typing import Any, Iterable

import numpy as np

from harness.logs import (CONFIG, META, METRICS, LogFormatError, find_run_dirs, read_json,
                          read_metrics)
from reports.stats import interpolate, mean_fall

X_KEYS = ("wall_clock_s", "actor_steps")
X_LABELS = {"wall_clock_s": "wall-clock time (s)", "actor_steps": "actor steps"}
WALL_CLOCK_SLACK = 1.01
"""An evaluation up to 1 % past a wall-clock budget counts at it (``return_at_budget``, so the
report's fixed-minute table and ``check``'s ``budget_wall_clock_s`` alike). Our
runs stop at the first iteration past their budget, so a one-minute run's final evaluation
lands a fraction of a second after 60 s (60.0x s in session 36) and would otherwise drop out,
leaving an evaluation up to a whole eval interval earlier. Brax's anchors stop at their first
evaluation past the budget, seconds after it, and keep their earlier value."""


@dataclasses.dataclass(frozen=True)
class Run:
  """One run directory: its resolved config, meta and metrics lines."""
  path: pathlib.Path
  config: dict[str, Any]
  meta: dict[str, Any]
  metrics: list[dict[str, Any]]

  @property
  def task(self) -> str:
    return str(self.config.get("task", "?"))

  @property
  def variant(self) -> str:
    return str(self.config.get("variant") or self.config.get("algo", "?"))

  @property
  def algo(self) -> str:
    return str(self.config.get("algo", "?"))

  @property
  def algo_config(self) -> dict[str, Any]:
    return self.config.get("algo_config") or {}

  @property
  def seed(self):
    return self.config.get("seed")

  @property
  def status(self) -> str:
    return str(self.meta.get("status", "unknown"))

  @property
  def finished(self) -> bool:
    return self.status == "finished"

  @property
  def device(self) -> str:
    return str(self.meta.get("device", "?"))

  @property
  def hardware(self) -> str:
    """The device, and for a CPU the host's model, cores and widest vector ISA where meta.json
    names them (``harness.meta.cpu_info``): speeds, and bit-identical reruns, differ
    between CPU hosts that meta's ``device`` alone calls "cpu"."""
    isa = self.meta.get("cpu_isa")
    if self.device != "cpu" or isa is None:
      return self.device
    model, cores = self.meta.get("cpu_model", "?"), self.meta.get("cpu_count", "?")
    return f"cpu ({model}, {cores} cores{f', {isa[-1]}' if isa else ''})"

  @property
  def machine(self) -> str | None:
    """The GPUs this run ran on, by UUID (``harness.meta.gpu_uuids``): one machine against
    another of the same card. None for a CPU run, or a log from before session 40."""
    uuids = self.meta.get("device_uuids")
    return ",".join(sorted(uuids)) if uuids else None

  @property
  def backend(self) -> str:
    return str(self.meta.get("backend") or self.config.get("backend", "?"))

  @property
  def benchmark(self) -> str | None:
    b = self.config.get("benchmark")
    return None if b is None else str(b)

  @property
  def eval_lines(self) -> list[dict[str, Any]]:
    """The metrics lines that carry an evaluation, in log order."""
    return [m for m in self.metrics if m.get("eval_return_mean") is not None]

  def evals(self, x_key: str = "wall_clock_s") -> tuple[np.ndarray, np.ndarray]:
    """(x, eval_return_mean) of the evaluation lines, in log order."""
    rows = [(m[x_key], m["eval_return_mean"]) for m in self.eval_lines
            if m.get(x_key) is not None]
    if not rows:
      return np.zeros(0), np.zeros(0)
    x, y = np.array(rows, float).T
    return x, y

  def last(self, key: str):
    """The last logged non-null value of ``key``, or None."""
    for m in reversed(self.metrics):
      if m.get(key) is not None:
        return m[key]
    return None

  def series(self, key: str) -> np.ndarray:
    return np.array([m[key] for m in self.metrics if m.get(key) is not None], float)


def load_run(path: os.PathLike) -> Run:
  """Reads one run directory; a missing meta.json (a run just starting) reads as unknown."""
  path = pathlib.Path(path)
  meta = read_json(path / META) if (path / META).exists() else {}
  return Run(path=path, config=read_json(path / CONFIG), meta=meta,
             metrics=read_metrics(path / METRICS))


def load_runs(roots: Iterable[os.PathLike]) -> list[Run]:
  """Every run at or below ``roots``; raises LogFormatError on empty input, no runs, or one
  task x backend x variant x seed found twice (a rerun, or two settings under one variant
  name: either would count one seed twice and narrow every interval)."""
  roots = list(roots)
  if not roots:
    raise LogFormatError("no run directories given")
  runs = [load_run(p) for p in find_run_dirs(roots)]
  seen: dict[tuple, pathlib.Path] = {}
  for r in runs:
    key = (r.task, r.backend, r.variant, r.seed)
    if key in seen:
      raise LogFormatError(
          f"{r.path} and {seen[key]} are both {r.task} / {r.backend} / {r.variant} / seed "
          f"{r.seed}; a seed counts once: pass one of them (or name the variants apart)")
    seen[key] = r.path
  return runs


def group_by(runs: Iterable[Run], *keys: str) -> dict[tuple, list[Run]]:
  """Runs grouped by attribute names (e.g. ``"task", "variant"``), keys in sorted order."""
  groups: dict[tuple, list[Run]] = {}
  for r in runs:
    groups.setdefault(tuple(getattr(r, k) for k in keys), []).append(r)
  return dict(sorted(groups.items(), key=lambda kv: tuple(map(str, kv[0]))))


def late_falls(runs: Iterable[Run]) -> np.ndarray:
  """Each run's ``stats.mean_fall`` over its evaluations in the second half of its actor
  steps (from half its last evaluation's on), where a learner that has found the task should
  hold it; runs with fewer than two evaluations there are left out."""
  out = []
  for r in runs:
    x, y = r.evals("actor_steps")
    late = y[x >= x[-1] / 2] if x.size else y
    if late.size > 1:
      out.append(mean_fall(late))
  return np.array(out, float)


def final_returns(runs: Iterable[Run], last: int = 1) -> np.ndarray:
  """Each run's mean over its ``last`` evaluations after step 0 (all it has, if fewer; the
  step-0 one only when there is no other); runs with no evaluation are left out. ``last`` = 1
  is the final evaluation; a few more smooth over the dips one evaluation long that an
  unconverged policy shows (cartpole_swingup: 845 -> 660)."""
  if last < 1:
    raise ValueError(f"last must be >= 1, got {last}")
  out = []
  for r in runs:
    x, y = r.evals("actor_steps")
    trained = y[x > 0] if np.any(x > 0) else y
    if trained.size:
      out.append(trained[-last:].mean())
  return np.array(out, float)


def return_at_budget(run: Run, x_key: str, budget: float, last: int = 1) -> float:
  """The last eval return at or before ``budget`` (a wall-clock one within
  ``WALL_CLOCK_SLACK``; step budgets are exact), or the mean of the ``last`` evaluations up
  to it (fewer if the run has fewer); NaN if none or the run stopped short.

  A run still going (or killed) before the budget would otherwise report an early value as
  if it were the value at the budget; a finished run counts even if its last logged step
  falls just short of the budget, since batched actors step in fixed chunks. ``last`` > 1
  reads a plateau rather than one evaluation: on a small budget a seed's evaluations swing by
  hundreds between neighbours (cartpole_swingup at 160 k steps: 764, 512, 183).
  """
  if last < 1:
    raise ValueError(f"last must be >= 1, got {last}")
  x, y = run.evals(x_key)
  reached = run.finished or (run.last(x_key) or 0) >= budget
  ok = x <= budget * (WALL_CLOCK_SLACK if x_key == "wall_clock_s" else 1.0)
  return float(y[ok][-last:].mean()) if reached and ok.any() else float("nan")


def mean_rate(run: Run, key: str = "env_steps_per_s") -> float:
  """A logged rate (``env_steps_per_s``, ``updates_per_s``) over the run's training time: each
  logging interval's rate weighted by its wall-clock seconds, so that env steps/s is the
  steps over the seconds. Intervals count training only (no compilation or evaluation), so
  this is the loop's steady rate. NaN if no rate was logged; the plain mean of the rates where
  the log has no wall-clock to weigh them by.

  Unweighted, the last interval of a wall-clock budget (one iteration past the last
  evaluation, and synced) counted as much as a full one: session 40's walker_walk read 35.3 k
  env steps/s for a loop that ran 36.6 k in every full interval.

  >>> rows = [(0.0, None), (10.0, 100.0), (20.0, 100.0), (20.5, 20.0)]  # (wall_clock_s, rate)
  >>> run = Run(path=pathlib.Path("r"), config={}, meta={},
  ...           metrics=[{"wall_clock_s": t, "env_steps_per_s": v} for t, v in rows])
  >>> round(mean_rate(run), 2)  # (10 * 100 + 10 * 100 + 0.5 * 20) / 20.5, not 73.33
  98.05
  """
  rates, weights, t_prev = [], [], 0.0
  for m in run.metrics:
    t, v = m.get("wall_clock_s"), m.get(key)
    if v is not None and math.isfinite(v):
      rates.append(v)
      weights.append(max(t - t_prev, 0.0) if t is not None else 0.0)
    if t is not None:
      t_prev = t
  if not rates:
    return float("nan")
  return float(np.average(rates, weights=weights if sum(weights) > 0 else None))


def mean_curve(runs: list[Run], x_key: str) -> tuple[np.ndarray, np.ndarray]:
  """The mean-over-seeds eval curve on the union of the runs' eval points, where all cover."""
  pts = [r.evals(x_key) for r in runs]
  pts = [(x, y) for x, y in pts if x.size]
  if not pts:
    return np.zeros(0), np.zeros(0)
  grid = np.unique(np.concatenate([x for x, _ in pts]))
  ys = np.stack([interpolate(x, y, grid) for x, y in pts])
  ok = ~np.isnan(ys).any(axis=0)
  return grid[ok], ys[:, ok].mean(axis=0)
