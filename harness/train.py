"""The experiment loop: compile (timed apart), iterate, evaluate, log, checkpoint, resume.

All seeds of a run share one compiled program (``vmap`` over a leading seed axis) unless
``vmap_seeds`` is off; a program of one seed runs unvmapped (``Layout.over_seeds``). Each
seed still gets its own run directory, log and checkpoint, so reports and resume see
independent runs. With several devices the program is split over them (``harness.devices``:
seeds vmapped inside each device's shard); with several hosts, process 0 evaluates, logs and
writes.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import json
import math
import pathlib
import signal
import sys
import time
from typing import Any, Callable, Iterator, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental.compilation_cache import compilation_cache

from algorithms.registry import get_algorithm
from harness import checkpoint, devices, logs, tensorboard
from harness.config import RunConfig
from harness.evaluation import evaluate
from harness.meta import meta as make_meta
from harness.progress import Progress
from tasks import get_task, make_env
from tasks.env import SNAPSHOT_AXIS
from tasks.registry import check_backend

ProgressFn = Callable[[int, dict[str, Any]], None]
"""Called with (seed, metrics line) each time a line is logged (Brax's progress_fn)."""


class Interrupted(RuntimeError):
  """SIGINT or SIGTERM stopped the run at an iteration boundary, after a checkpoint."""


class NonFiniteError(RuntimeError):
  """A loss or parameter stopped being finite; the last good checkpoint is kept."""


@dataclasses.dataclass(frozen=True)
class Experiment:
  """A resolved experiment: the run settings and the algorithm config, both immutable."""
  run: RunConfig
  algo_config: Any

  def config_json(self, seed: int) -> dict[str, Any]:
    run = {k: v for k, v in dataclasses.asdict(self.run).items() if k not in ("seed", "seeds")}
    return {"schema_version": logs.SCHEMA_VERSION, "algo": self.run.algo,
            "variant": self.run.variant, "task": self.run.task, "backend": self.run.backend,
            "seed": seed, "benchmark": self.run.benchmark,
            "algo_config": dataclasses.asdict(self.algo_config), "run": run}


_IDENTITY = ("algo", "variant", "task", "backend", "seed", "algo_config")
"""Config keys that must match for a run directory to be resumed (budgets may change)."""


def resolve(run: RunConfig, overrides: dict[str, Any] | None = None) -> Experiment:
  """Applies the task's defaults for the algorithm, then the user's overrides, once."""
  entry = get_algorithm(run.algo)
  spec = get_task(run.task)
  check_backend(spec, run.backend)
  config = dataclasses.replace(entry.defaults(spec), **(overrides or {}))
  return Experiment(run=run, algo_config=config)


def train(exp: Experiment, *, resume: bool = False,
          progress_fn: ProgressFn | None = None) -> list[pathlib.Path]:
  """Runs ``exp`` for every seed; returns the run directories written."""
  run = exp.run
  if run.tensorboard:
    tensorboard.check_available()
  _use_compile_cache(run)
  if run.distributed:
    devices.initialize_distributed()
  dirs = []
  for program in run.programs():
    dirs += _train_group(exp, list(program.seed_range), resume, progress_fn)
  return dirs


_COMPILE_CACHE_MAX_BYTES = 4 * 2**30
"""Least-recently-used entries are evicted beyond this (a D4PG program is 1-20 MB)."""


def _use_compile_cache(run: RunConfig) -> None:
  """Points JAX's persistent compilation cache at ``run.compile_cache``.

  Leaves a cache already chosen (JAX_COMPILATION_CACHE_DIR, or by the caller) alone. Skips
  warp: its kernels are XLA FFI targets that Warp registers by name at run time, and a
  program loaded in another process would call them by a name Warp does not promise to
  keep.
  """
  if not run.compile_cache or run.backend == "warp" or jax.config.jax_compilation_cache_dir:
    return
  path = pathlib.Path(run.compile_cache).expanduser()
  try:
    path.mkdir(parents=True, exist_ok=True)
  except OSError as e:  # a read-only home: compile as without a cache
    print(f"d4pg-bench: compilation cache off ({e})", file=sys.stderr)
    return
  jax.config.update("jax_compilation_cache_dir", str(path))
  # JAX keeps a size limit only with filelock (a dependency); without it, every cache read
  # would fail with a warning, so an environment that lacks it gets no limit instead.
  if importlib.util.find_spec("filelock") is not None:
    jax.config.update("jax_compilation_cache_max_size", _COMPILE_CACHE_MAX_BYTES)
  compilation_cache.reset_cache()  # JAX decides on its cache once, at the first compile


def eval_program(env, algo, eval_envs: int):
  """The evaluation as the harness jits it: policy params stacked [snapshots, seeds, ...] and
  keys [snapshots, seeds, 2] in, ``EvalResult`` [snapshots, seeds, eval_envs] out. One
  snapshot (``eval_batch`` 1) or one seed runs without a vmap of one. The vmap over snapshots
  is named, so that the env's restart stays a ``cond`` (``tasks.env.INDEPENDENT_AXES``)."""
  return jax.jit(devices.over_leading(devices.per_seed(
      lambda p, k: evaluate(env, algo.policy, p, k, eval_envs)), SNAPSHOT_AXIS))


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
  """``fn()`` and the seconds it took."""
  t0 = time.perf_counter()
  return fn(), time.perf_counter() - t0


def _train_group(exp: Experiment, seeds: list[int], resume: bool,
                 progress_fn: ProgressFn | None) -> list[pathlib.Path]:
  run = exp.run
  out = pathlib.Path(run.out)
  dirs = [out / run.run_name(s) for s in seeds]
  configs = [exp.config_json(s) for s in seeds]
  for d, config in zip(dirs, configs):
    _check_dir(d, config, resume)

  env = make_env(get_task(run.task), run.backend, run.restart)
  layout = devices.Layout.choose(run.devices, get_algorithm(run.algo).build(env, exp.algo_config))
  algo, main = layout.algo, devices.is_main()
  devices.barrier("run directories checked")  # before process 0 writes into them
  if main:
    for d, config in zip(dirs, configs):
      _write_dir(d, config)
  keys = jnp.stack([jax.random.PRNGKey(s) for s in seeds])
  init, step = layout.init_program(), layout.step_program()
  eval_fn = eval_program(env, algo, run.eval_envs)

  # Compile time is counted apart from training and evaluation: the init program (compiled
  # and run once), the training iteration and the evaluation. The iteration's alone is
  # logged too, as Brax's progress reports let the anchors measure only that one.
  state, init_s = _timed(lambda: jax.block_until_ready(init(keys)))
  start_iteration = 0
  if resume and all((d / checkpoint.FILE).is_file() for d in dirs):
    host, start_iteration = _load_group(dirs, layout.to_host(state), layout)
    state = layout.place(host)
  compiled, compile_step_s = _timed(lambda: layout.dispatch(step.lower(state).compile()))
  snapshots = [layout.local(jax.vmap(algo.policy_params)(state))] * run.eval_batch
  eval_compiled, compile_eval_s = _timed(lambda: eval_fn.lower(
      _stack(snapshots), jnp.stack([keys] * run.eval_batch)).compile())
  compile_s = init_s + compile_step_s + compile_eval_s

  for d in dirs if main else ():
    status = logs.read_json(d / logs.META) if resume and (d / logs.META).exists() else None
    # program_seeds: the report's per-device throughput (seeds share the devices' time).
    meta = {**make_meta(run.backend), "devices": layout.count, "program_seeds": len(seeds)}
    if status:  # keep the original start, add this resumption
      meta["start_time"] = status.get("start_time", meta["start_time"])
      meta["resumed"] = status.get("resumed", 0) + 1
    logs.write_json_atomic(d / logs.META, meta)

  sink = tensorboard.TensorBoardSink(dirs, seeds) if run.tensorboard and main else None
  loop = _Loop(exp, algo, layout, main, dirs, seeds, compiled, eval_compiled, compile_s,
               compile_step_s, _fan_out(progress_fn, sink) if main else None)
  try:
    with _stop_on_signals() as stop:
      loop.run(state, start_iteration, stop)
  except BaseException as e:
    status = "interrupted" if isinstance(e, (Interrupted, KeyboardInterrupt)) else "failed"
    for d in dirs if main else ():
      _set_status(d, status, error=str(e))
    raise
  finally:
    if sink:
      sink.close()
  for d in dirs if main else ():
    _set_status(d, "finished")
  return dirs


def _fan_out(*fns: ProgressFn | None) -> ProgressFn | None:
  fns = [f for f in fns if f]
  if not fns:
    return None
  def call(seed: int, line: dict[str, Any]) -> None:
    for f in fns:
      f(seed, line)
  return call


@dataclasses.dataclass
class _Held:
  """A log point whose lines wait for their evaluation (``RunConfig.eval_batch``)."""
  iteration: int
  learner_steps: np.ndarray
  """[seeds] at the log point."""
  wall_clock_s: float
  train_metrics: dict[str, np.ndarray]
  rates: dict[str, float]
  snapshot: Any = None
  """The policy to evaluate, copied on the device (the next iteration donates the state);
  None for a line without evaluation (and on processes other than 0)."""
  evaluated: bool = False
  """Whether the line has an evaluation, on every process (``snapshot`` is process 0's)."""


@dataclasses.dataclass
class _Loop:
  exp: Experiment
  algo: Any
  layout: devices.Layout
  main: bool
  """Whether this process evaluates, logs and writes checkpoints (process 0)."""
  dirs: list[pathlib.Path]
  seeds: list[int]
  step: Any
  eval_fn: Any
  compile_s: float
  """Init, training iteration and evaluation, compiled (the init program also run once)."""
  compile_step_s: float
  """The training iteration's part of ``compile_s``."""
  progress_fn: ProgressFn | None
  wall_clock_s: float = 0.0
  eval_s: float = 0.0
  held: list[_Held] = dataclasses.field(default_factory=list)
  checkpoint_due: bool = False
  """A checkpoint came due while lines were held: it is written once they are."""

  def run(self, state, iteration: int, stop) -> None:
    run, per_iter = self.exp.run, self.algo.steps_per_iteration
    total_iters = math.ceil(run.env_steps / per_iter)
    self._restore_clock(iteration)
    progress = Progress(run.progress if self.main else "none", total_iters * per_iter,
                        f"{run.variant} {run.task} seeds {self.seeds[0]}..{self.seeds[-1]}")
    progress.message(f"compiled in {self.compile_s:.1f} s; {per_iter} actor steps/iteration"
                     + (f" on {self.layout.count} devices" if self.layout.count > 1 else ""))
    pending: list[dict] = []
    if iteration == 0:  # the untrained policy: every curve starts from its own floor
      self._hold(state, 0, {}, {}, evaluate=True)
      if self._batch_full():
        self._flush(state, 0, progress)
    last_log = (iteration, self.wall_clock_s, _learner_steps(state))
    try:
      tic = time.perf_counter()
      def out_of_time() -> bool:
        # Host-side decisions are process 0's, so every process runs the same iterations.
        return bool(run.minutes) and devices.agreed(
            self.wall_clock_s + time.perf_counter() - tic >= run.minutes * 60)

      if out_of_time():  # resumed after the budget was spent: its last line is written
        return
      while iteration < total_iters:
        state, metrics = self.step(state)
        pending.append(metrics)
        iteration += 1
        steps = iteration * per_iter
        # The wall-clock budget ends a run like the step budget: timed, checked, evaluated.
        done = iteration == total_iters or out_of_time()
        stopping = devices.agreed(stop())  # read once: the signal may come at any time
        if stopping or done or self._due(iteration, per_iter):
          jax.block_until_ready(state)
          self.wall_clock_s += time.perf_counter() - tic
          stacked = _stack_metrics(pending)
          pending = []
          self._check_finite(stacked, state, steps, per_iter)
          train_metrics = _nanmean(stacked)
          evaluate_now = done or stopping or _crossed(iteration, per_iter, run.eval_every)
          d_iter, d_wall = iteration - last_log[0], self.wall_clock_s - last_log[1]
          rates = {"env_steps_per_s": d_iter * per_iter / max(d_wall, 1e-9),
                   "updates_per_s": _learner_rate(state, last_log[2], d_wall)}
          last_log = (iteration, self.wall_clock_s, _learner_steps(state))
          self._hold(state, iteration, train_metrics, rates, evaluate=evaluate_now)
          self.checkpoint_due |= evaluate_now or _crossed(iteration, per_iter,
                                                          run.checkpoint_every)
          if done or stopping or self._batch_full():
            self._flush(state, iteration, progress)
          if stopping:
            raise Interrupted(
                f"interrupted at {steps} actor steps; resume with: d4pg-bench train --resume "
                f"{self.dirs[0]}")
          if done:
            break
          tic = time.perf_counter()
        else:
          progress.update(steps, "")
    except Exception:
      # A failure keeps what was measured before it: the held lines, evaluated if the device
      # still can (their checkpoint is not written: the state may be what failed, as with
      # non-finite parameters). A failure inside _flush has emptied self.held.
      if self.held:
        with contextlib.suppress(Exception):
          self._flush(None, iteration, progress)
      raise
    finally:
      progress.close()

  def _due(self, iteration: int, per_iter: int) -> bool:
    run = self.exp.run
    return any(_crossed(iteration, per_iter, every)
               for every in (run.eval_every, run.log_every, run.checkpoint_every))

  def _restore_clock(self, iteration: int) -> None:
    """On resume, continue the cumulative clocks from the last logged line."""
    if iteration == 0 or not self.main:
      return
    last = logs.read_metrics(self.dirs[0] / logs.METRICS)
    last = [r for r in last if r["actor_steps"] <= iteration * self.algo.steps_per_iteration]
    if last:
      self.wall_clock_s = last[-1]["wall_clock_s"]
      self.eval_s = last[-1].get("eval_s", 0.0)
    for d in self.dirs:  # drop lines written after the checkpoint, so the log has no repeats
      rows = [r for r in logs.read_metrics(d / logs.METRICS)
              if r["actor_steps"] <= iteration * self.algo.steps_per_iteration]
      tmp = d / (logs.METRICS + ".tmp")
      tmp.write_text("".join(logs.json_line(r) + "\n" for r in rows))
      tmp.replace(d / logs.METRICS)

  def _hold(self, state, iteration: int, train_metrics, rates, evaluate: bool) -> None:
    snapshot = None
    if evaluate and self.main:
      snapshot = jax.tree.map(jnp.copy, self.layout.local(
          jax.vmap(self.algo.policy_params)(state)))
    self.held.append(_Held(iteration, np.asarray(jax.device_get(state.learner_steps)),
                           self.wall_clock_s, train_metrics, rates, snapshot,
                           evaluated=evaluate))

  def _batch_full(self) -> bool:
    """Whether the held lines are written now: ``eval_batch`` evaluations wait, or none does
    (a line of training metrics alone waits for nothing). Every process decides alike."""
    waiting = sum(h.evaluated for h in self.held)
    return waiting == 0 or waiting >= self.exp.run.eval_batch

  def _flush(self, state, iteration: int, progress: Progress) -> None:
    """Evaluates the held policies in one program, writes the held lines in order, then the
    checkpoint that came due meanwhile (none without ``state``): a resumed run's log then
    has every line up to its checkpoint."""
    held, self.held = self.held, []
    results, seconds = self._evaluate([h for h in held if h.snapshot is not None])
    share = seconds / max(len(results), 1)  # each line's part of the batch's evaluation time
    for h in held:
      result = results.pop(0) if h.snapshot is not None else None
      self.eval_s += share if result is not None else 0.0
      lines = self._write_lines(h, result)
      if lines and h.rates:
        progress.update(lines[0]["actor_steps"], _info(lines, h.rates), line=True)
    if state is not None and self.checkpoint_due:
      self._checkpoint(state, iteration)
      self.checkpoint_due = False

  def _evaluate(self, held: list[_Held]) -> tuple[list[np.ndarray], float]:
    """Each held policy's [seeds, eval_envs] returns, from one call of the compiled
    evaluation (padded with the last policy to its ``eval_batch``), and the seconds it took."""
    if not held:
      return [], 0.0
    t = time.perf_counter()
    padded = held + held[-1:] * (self.exp.run.eval_batch - len(held))
    keys = jnp.stack([_eval_keys(self.seeds, h.iteration) for h in padded])
    returns = np.asarray(jax.device_get(
        self.eval_fn(_stack([h.snapshot for h in padded]), keys).returns))
    return list(returns[:len(held)]), time.perf_counter() - t

  def _write_lines(self, held: _Held, returns: np.ndarray | None) -> list[dict]:
    if not self.main:
      return []
    lines = []
    for i, d in enumerate(self.dirs):
      line = {"actor_steps": held.iteration * self.algo.steps_per_iteration,
              "learner_steps": int(held.learner_steps[i]),
              "wall_clock_s": held.wall_clock_s, "compile_s": self.compile_s,
              "compile_step_s": self.compile_step_s,
              "eval_s": self.eval_s,
              # null where no interval was timed (the initial evaluation line)
              "env_steps_per_s": held.rates.get("env_steps_per_s"),
              "updates_per_s": held.rates.get("updates_per_s"),
              **{f"train/{k}": _finite_or_none(v[i]) for k, v in held.train_metrics.items()}}
      if returns is not None:
        r = returns[i]
        line.update(eval_return_mean=float(r.mean()), eval_return_std=float(r.std()),
                    eval_return_count=int(r.size))
      logs.append_jsonl(d / logs.METRICS, line)
      if self.progress_fn:
        self.progress_fn(self.seeds[i], line)
      lines.append(line)
    return lines

  def _checkpoint(self, state, iteration: int) -> None:
    host = self.layout.to_host(state)
    for i, d in enumerate(self.dirs if self.main else ()):
      checkpoint.save(d, self.layout.seed_part(host, i), iteration=iteration,
                      with_replay=self.exp.run.checkpoint_replay)

  def _check_finite(self, stacked, state, steps: int, per_iter: int) -> None:
    """Losses of every iteration since the last line, and the policy, must be finite.

    A non-finite loss writes that window's metrics, per iteration, to each seed's
    ``divergence.json`` before it stops the run: the evaluation lines alone would hide where
    it began.
    """
    bad = {k: ~np.isfinite(v) for k, v in stacked.items() if k.endswith("loss")}
    bad = {k: b for k, b in bad.items() if b.any()}
    if bad:
      either = np.any(list(bad.values()), axis=0)  # [iterations, seeds]
      actor_steps = steps - per_iter * np.arange(len(either))[::-1]
      first = int(actor_steps[np.argmax(either.any(axis=1))])
      seeds = ", ".join(str(self.seeds[i]) for i in np.flatnonzero(either.any(axis=0)))
      for i, d in enumerate(self.dirs if self.main else ()):
        _write_divergence(d, stacked, i, actor_steps)
      raise NonFiniteError(
          f"non-finite {', '.join('train/' + k for k in bad)} at actor step {steps} (first at "
          f"step {first}, seeds {seeds}; the window's metrics are in each run's {DIVERGENCE}); "
          f"{self._kept()}")
    params = self.layout.local(jax.vmap(self.algo.policy_params)(state))
    if not all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree.leaves(params)):
      raise NonFiniteError(f"non-finite policy parameters at actor step {steps}; "
                           f"{self._kept()}")

  def _kept(self) -> str:
    path = self.dirs[0] / checkpoint.FILE
    if path.is_file():
      return f"the last good checkpoint is kept in {path}"
    return f"no checkpoint was written before it (none in {path.parent})"


DIVERGENCE = "divergence.json"


def _write_divergence(d: pathlib.Path, stacked: dict[str, np.ndarray], seed_index: int,
                      actor_steps: np.ndarray) -> None:
  """Seed ``seed_index``'s metrics of every iteration since the last line, non-finite as null."""
  logs.write_json_atomic(d / DIVERGENCE, {
      "actor_steps": actor_steps.tolist(),
      "metrics": {k: [_finite_or_none(x) for x in v[:, seed_index]] for k, v in stacked.items()}})


def _load_group(dirs, template, layout: devices.Layout):
  """The seeds' checkpoints, stacked on the host as ``template`` (a host state) is."""
  states, iterations = [], set()
  for i, d in enumerate(dirs):
    s, it = checkpoint.load(d, jax.tree.map(np.asarray, layout.seed_part(template, i)))
    states.append(s)
    iterations.add(it)
  if len(iterations) != 1:
    raise checkpoint.CheckpointError(f"seeds of {dirs[0].parent} stopped at different "
                                     f"iterations {sorted(iterations)}: resume them one by one")
  return layout.stack_seeds(states, template), iterations.pop()


def _check_dir(d: pathlib.Path, config: dict, resume: bool) -> None:
  """Raises if ``d`` holds a run that this one must not overwrite or resume."""
  if (d / logs.CONFIG).exists():
    old = logs.read_json(d / logs.CONFIG)
    if not resume:
      raise FileExistsError(f"{d} already holds a run; pass --resume to continue it or "
                            "choose another --out")
    # Compare as JSON: the saved file has lists where the config has tuples (layer sizes).
    diff = _identity_diff(old, json.loads(json.dumps(config, default=logs._jsonable)))
    if diff:
      raise ValueError(f"{d} belongs to another config ({'; '.join(diff)}); resume it with "
                       "its own settings or choose another --out")


def _identity_diff(old: dict, new: dict) -> list[str]:
  """What differs between a saved and a new config in ``_IDENTITY``, field by field within
  ``algo_config``. A field the saved config lacks was added to the algorithm after the run was
  written: its default now need not be what the run ran with, so it is named, not assumed."""
  diff = [f"{k}: {old.get(k)!r} saved, {new.get(k)!r} now" for k in _IDENTITY
          if k != "algo_config" and old.get(k) != new.get(k)]
  saved, now = old.get("algo_config") or {}, new.get("algo_config") or {}
  for k in sorted(saved.keys() | now.keys()):
    if k not in saved:
      diff.append(f"algo_config.{k} is not in the saved config, a field added since: add "
                  "the value the run used to its config.json")
    elif k not in now:
      diff.append(f"algo_config.{k} is no longer a field")
    elif saved[k] != now[k]:
      diff.append(f"algo_config.{k}: {saved[k]!r} saved, {now[k]!r} now")
  return diff


def _write_dir(d: pathlib.Path, config: dict) -> None:
  d.mkdir(parents=True, exist_ok=True)
  logs.write_json_atomic(d / logs.CONFIG, config)
  (d / logs.METRICS).touch()


def _set_status(d: pathlib.Path, status: str, error: str = "") -> None:
  meta = logs.read_json(d / logs.META)
  meta["status"] = status
  if error:
    meta["error"] = error
  logs.write_json_atomic(d / logs.META, meta)


def _crossed(iteration: int, per_iter: int, every: int) -> bool:
  """Whether this iteration's actor steps crossed a multiple of ``every``."""
  return every > 0 and (iteration * per_iter) // every > ((iteration - 1) * per_iter) // every


def _eval_keys(seeds: Sequence[int], iteration: int) -> jax.Array:
  """[seeds, 2]: each seed's evaluation key at ``iteration``, whatever the batch it runs in."""
  return jnp.stack([jax.random.fold_in(jax.random.PRNGKey(s), 10_000_019 + iteration)
                    for s in seeds])


def _stack(trees: Sequence[Any]) -> Any:
  """The trees stacked leaf by leaf on a new leading axis."""
  return jax.tree.map(lambda *xs: jnp.stack(xs), *trees)


def _stack_metrics(pending: list[dict]) -> dict[str, np.ndarray]:
  """[iterations, seeds] of each metric since the last line, on the host."""
  if not pending:
    return {}
  host = jax.device_get(pending)
  return {k: np.stack([np.asarray(m[k], np.float64) for m in host]) for k in host[0]}


def _nanmean(stacked: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
  """Per-seed mean over iterations; NaN entries (an iteration where no episode ended) skipped.

  Losses are checked for non-finite values on the stacked form first, so skipping NaNs here
  hides nothing.
  """
  with np.errstate(invalid="ignore"), _quiet():
    return {k: np.nanmean(v, axis=0) for k, v in stacked.items()}


@contextlib.contextmanager
def _quiet():
  import warnings
  with warnings.catch_warnings():
    warnings.simplefilter("ignore", RuntimeWarning)
    yield


def _finite_or_none(x) -> float | None:
  x = float(x)
  return x if math.isfinite(x) else None


def _learner_steps(state) -> float:
  """Learner steps per seed, like the env steps of ``env_steps_per_s``: vmapped seeds each
  hold their own counter, and summing them would count the card's updates, not one run's."""
  return float(np.mean(jax.device_get(state.learner_steps)))


def _learner_rate(state, last: float, seconds: float) -> float:
  return (_learner_steps(state) - last) / max(seconds, 1e-9)


def _info(lines: Sequence[dict], rates: dict) -> str:
  """The progress line of one log step: the evaluation's return averaged over the program's
  seeds (their range beside it, as one seed's return is no guide to the others'), then the
  loop's env steps/s per seed.

  >>> _info([{"eval_return_mean": 930.2}, {"eval_return_mean": 459.5}], {"env_steps_per_s": 45105})
  'eval 694.9 (459.5-930.2)  45,105 steps/s'
  """
  returns = [line["eval_return_mean"] for line in lines if "eval_return_mean" in line]
  parts = [f"{rates.get('env_steps_per_s', 0):,.0f} steps/s"]
  if len(returns) == 1:
    parts.insert(0, f"eval {returns[0]:.1f}")
  elif returns:
    parts.insert(0, f"eval {np.mean(returns):.1f} ({min(returns):.1f}-{max(returns):.1f})")
  return "  ".join(parts)


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[Callable[[], bool]]:
  """SIGINT / SIGTERM set a flag that the loop reads at the next iteration boundary."""
  flag = {"stop": False}

  def handler(signum, frame):
    del frame
    if flag["stop"]:  # a second signal: stop at once
      raise KeyboardInterrupt
    flag["stop"] = True

  old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
  try:
    yield lambda: flag["stop"]
  finally:
    for s, h in old.items():
      signal.signal(s, h)
