"""Brax's own PPO and SAC with MuJoCo Playground's tuned configs: the anchors of a comparison.

  python -m benchmarks.anchor_brax --algo ppo --task cartpole_swingup --backend mjx \
      --minutes 5 --out runs/anchors [--set num_envs=1024 ...]
  python -m benchmarks.anchor_brax sweep sweeps/suite.toml [--out DIR]   # every task of a
      # sweep spec, PPO and SAC, with its budget; finished anchors are skipped

The run is written in this project's log format (config.json, meta.json, metrics.jsonl; algo
``brax_ppo`` / ``brax_sac``), so ``d4pg-bench report`` plots it beside D4PG and our PPO.

Three things Brax does differently are mended here, and nowhere else:

* Brax's trainers evaluate the stochastic policy unless ``deterministic_eval`` is set, and
  Playground's configs leave it unset. Our harness evaluates without exploration noise (the
  paper's protocol), so the anchors do too: ``playground_config`` sets it, and
  ``--set deterministic_eval=False`` gives Brax's default back. Untrained, the two protocols
  differ by more than the spread over seeds: on walker_walk Brax's policy scored 29-35
  stochastic and 16-26 deterministic, 5 init seeds (``benchmarks/results/2026-12-18-cpu-s18``).
* brax 0.14.2's trainers call ``jax.device_put_replicated``, which jax 0.10 removed.
  ``_brax_shims`` puts it back, built from ``jax.sharding`` over Brax's pmap
  axis name, for the duration of the run only. It also starts Brax's evaluator's first
  donated state on the parameters' mesh, so that the evaluator compiles once per run
  (``benchmarks/results/2026-12-20-cpu-s29``).
* Brax's ``training/walltime`` includes compilation of the first epoch (and, for SAC, of the
  replay prefill). Our ``wall_clock_s`` must not: the compile time is estimated as the first
  interval's time minus its env steps at the steady rate of the later intervals, and
  subtracted from every line. So the first line is written once the second interval is known.
  Brax's own figure is kept as ``brax_walltime_s``.

Brax has no wall-clock budget: ``--minutes`` stops the run from ``progress_fn`` once the
compile-corrected training time passes it.
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import functools
import inspect
import pathlib
import signal
import statistics
import sys
import time
from typing import Any, Literal

import jax
import jax.numpy as jnp
import numpy as np

from harness import logs
from harness.meta import meta as make_meta
from tasks import get_task
from tasks.registry import available_tasks, check_backend, choose

_ALGOS = ("ppo", "sac")


@dataclasses.dataclass(frozen=True)
class AnchorConfig:
  """A Brax PPO or SAC run with Playground's tuned config for the task."""

  algo: Literal["ppo", "sac"] = "ppo"
  """Brax trainer: ppo or sac."""
  task: str = "cartpole_swingup"
  """Task name; DM Control tasks that MuJoCo Playground ships (``d4pg-bench tasks``)."""
  backend: Literal["mjx", "warp"] = "mjx"
  """Physics backend (Playground impl jax or warp)."""
  seed: int = 0
  """Seed passed to Brax."""
  minutes: float = 0.0
  """Stop once this much training time (compile excluded) has passed (0: Brax's own budget)."""
  num_evals: int = 0
  """Evaluations over Brax's step budget (0: Playground's count; 20 with --minutes). PPO's
  epoch is at least ``num_resets_per_eval`` training steps (9.8 M env steps on Playground's
  DM Control configs): asking for more does not make its grid finer (``eval_interval``)."""
  out: str = "runs/anchors"
  """Directory that holds the run directory."""
  benchmark: str = ""
  """Benchmark name recorded in config.json (threshold checks match on it)."""
  set: tuple[str, ...] = ()
  """Overrides of Playground's config, KEY=VALUE (e.g. num_envs=1024 num_timesteps=2_000_000)."""


class _BudgetReached(Exception):
  pass


def playground_config(algo: str, source_name: str, overrides: dict[str, Any]):
  """Playground's tuned Brax config for the task, with ``overrides`` applied."""
  from mujoco_playground.config import dm_control_suite_params as params
  make = params.brax_ppo_config if algo == "ppo" else params.brax_sac_config
  config = make(source_name)
  config["deterministic_eval"] = True  # the harness's protocol (module docstring)
  valid = set(config.keys()) | set(inspect.signature(_train_module(algo).train).parameters)
  for key, value in overrides.items():
    choose(f"brax {algo} setting", key, valid - {"environment", "eval_env", "progress_fn"})
    config[key] = value
  return config


def _train_module(algo: str):
  if algo == "ppo":
    from brax.training.agents.ppo import train
  else:
    from brax.training.agents.sac import train
  return train


def parse_overrides(pairs: tuple[str, ...]) -> dict[str, Any]:
  out = {}
  for pair in pairs:
    key, sep, text = pair.partition("=")
    if not sep:
      raise ValueError(f"--set takes KEY=VALUE, got '{pair}'")
    try:
      out[key] = ast.literal_eval(text)
    except (ValueError, SyntaxError):
      out[key] = text
  return out


BRAX_PMAP_AXIS = "i"
"""The axis name brax 0.14.2's PPO and SAC pmap over (their ``_PMAP_AXIS_NAME``)."""


def _strong(a: jax.Array) -> jax.Array:
  """``a`` without a weak type (itself where it has none): what a jitted program returns."""
  return jnp.asarray(a, jnp.result_type(a))


@contextlib.contextmanager
def _brax_shims():
  """What brax 0.14.2 needs on a jax without ``device_put_replicated``, for the run only:
  ``jax.device_put_replicated(x, devices)`` (x stacked once per device, sharded over them) and
  ``acting.Evaluator.run_evaluation`` with its donated state on the parameters' mesh."""
  if hasattr(jax, "device_put_replicated"):
    yield
    return

  def device_put_replicated(x, devices):
    # Over the axis name of Brax's own pmap, so that the first epoch's inputs carry the
    # sharding its outputs will: on another name Brax's evaluator, whose donated state comes
    # back with the mesh of the parameters, compiled again at every evaluation
    # (results/2026-12-20-cpu-s28).
    mesh = jax.sharding.Mesh(np.array(devices), (BRAX_PMAP_AXIS,))
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec(BRAX_PMAP_AXIS))
    # Not weak-typed, as Brax's pmap returns them: a weak-typed first input (the
    # normaliser's std_eps) made the evaluator compile again at its second call.
    stack = lambda a: jnp.broadcast_to(_strong(a), (len(devices),) + jnp.shape(a))
    return jax.tree.map(lambda a: jax.device_put(stack(a), sharding), x)

  from brax.training import acting
  run_evaluation = acting.Evaluator.run_evaluation

  def run_evaluation_on_params_mesh(self, policy_params, *args, **kwargs):
    # The evaluator's first donated state comes from a plain jit, unsharded and, on
    # cheetah_run, with weak-typed times (its reset's data.time), and every later one back
    # from the evaluator on the parameters' mesh and strongly typed, so its second call
    # compiled it again (52 s on an H100, s50): start the state as it comes back.
    sharding = jax.tree.leaves(policy_params)[0].sharding
    self._eval_state_to_donate = jax.device_put(
        jax.tree.map(_strong, self._eval_state_to_donate), sharding)
    return run_evaluation(self, policy_params, *args, **kwargs)

  jax.device_put_replicated = device_put_replicated
  acting.Evaluator.run_evaluation = run_evaluation_on_params_mesh
  try:
    yield
  finally:
    del jax.device_put_replicated
    acting.Evaluator.run_evaluation = run_evaluation


def _is_playground_task(spec) -> bool:
  return not spec.factory and bool(spec.source_name) and "brax" not in spec.backends


def check_playground_task(spec) -> None:
  """Brax's trainers here run MuJoCo Playground's DM Control Suite: ``spec`` must be one."""
  if not _is_playground_task(spec):
    valid = ", ".join(s.name for s in available_tasks() if _is_playground_task(s))
    raise ValueError(f"Brax anchors run Playground's DM Control tasks; '{spec.name}' is not "
                     f"one (valid: {valid})")


def _trainer(algo: str, config):
  """(Brax's train function with Playground's settings bound, as Playground's training script
  does; the settings this brax version's trainer does not take)."""
  kwargs = config.to_dict()
  factory_kwargs = kwargs.pop("network_factory", None)
  accepted = inspect.signature(_train_module(algo).train).parameters
  # Playground 0.2.0's SAC config has num_resets_per_eval, which brax 0.14.2's SAC lacks.
  ignored = sorted(k for k in kwargs if k not in accepted)
  kwargs = {k: v for k, v in kwargs.items() if k in accepted}
  if algo == "ppo":
    from brax.training.agents.ppo import networks
    make_networks = networks.make_ppo_networks
  else:
    from brax.training.agents.sac import networks
    make_networks = networks.make_sac_networks
  if factory_kwargs:
    kwargs["network_factory"] = functools.partial(make_networks, **factory_kwargs)
  return functools.partial(_train_module(algo).train, **kwargs), ignored


@dataclasses.dataclass
class _Recorder:
  """Turns Brax's progress_fn calls into metrics lines with compilation taken out."""

  path: pathlib.Path
  minutes: float
  pending: list[dict] = dataclasses.field(default_factory=list)
  compile_s: float | None = None
  last: tuple[int, float] = (0, 0.0)  # (env steps, Brax walltime) of the previous call
  intervals: list[tuple[int, float]] = dataclasses.field(default_factory=list)
  eval_s: float = 0.0
  compile_unknown: bool = False
  """Set when the run ended before a second interval showed the steady rate."""
  label: str = ""
  """Prints a progress line per call to stderr under this name ("": silent)."""
  updates_per_env_step: float | None = None
  """Gradient steps per env step of the config (``updates_per_env_step``), for updates/s."""

  def __call__(self, step: int, metrics: dict[str, Any]) -> None:
    walltime = float(metrics.get("training/walltime", 0.0))
    self.eval_s = float(metrics.get("eval/walltime", self.eval_s))  # Brax's is cumulative
    # Brax's own training/sps times one epoch but counts num_resets_per_eval epochs of steps
    # (brax 0.14.2), 10x too high with Playground's PPO config: the rate is taken from the
    # interval instead, and Brax's figure kept beside it.
    interval = (step - self.last[0], walltime - self.last[1])
    line = {"actor_steps": int(step), "brax_walltime_s": walltime, "eval_s": self.eval_s,
            "env_steps_per_s": interval[0] / interval[1] if interval[1] > 0 else None,
            "brax_sps": _finite(metrics.get("training/sps"))}
    if "eval/episode_reward" in metrics:
      line.update(eval_return_mean=float(metrics["eval/episode_reward"]),
                  eval_return_std=float(metrics.get("eval/episode_reward_std", 0.0)))
    if interval[0] > 0:
      self.intervals.append(interval)
      self.last = (step, walltime)
    self.pending.append(line)
    if self.label:
      ret = line.get("eval_return_mean")
      print(f"[{self.label}] {step} steps  Brax walltime {walltime:.1f} s"
            + ("" if ret is None else f"  eval {ret:.1f}"), file=sys.stderr, flush=True)
    if len(self.intervals) >= 2 or step == 0:
      self.flush()
    if self.minutes and self.compile_s is not None and \
        walltime - self.compile_s >= self.minutes * 60:
      raise _BudgetReached

  def flush(self) -> None:
    if self.compile_s is None and len(self.intervals) >= 2:
      self.compile_s = estimate_compile_s(self.intervals)
    if self.compile_s is None and any(l["actor_steps"] > 0 for l in self.pending):
      return  # the first interval is not known to be compile-free yet
    for line in self.pending:
      compile_s = self.compile_s or 0.0
      if line is self.pending[0] and self.intervals and line["actor_steps"] == self.intervals[0][0]:
        steps, seconds = self.intervals[0]  # the first interval's rate, compile taken out
        line["env_steps_per_s"] = steps / max(seconds - compile_s, 1e-9)
      rate, per_step = line["env_steps_per_s"], self.updates_per_env_step
      logs.append_jsonl(self.path, {
          "actor_steps": line["actor_steps"], "learner_steps": None,
          "wall_clock_s": max(0.0, line["brax_walltime_s"] - compile_s),
          # Brax's progress reports let only the first epoch's compile be measured, so the
          # anchor's compile_s is that alone: its reset's and evaluator's are not in it.
          "compile_s": None if self.compile_unknown else compile_s,
          "compile_step_s": None if self.compile_unknown else compile_s,
          **{k: v for k, v in line.items() if k != "actor_steps"},
          "updates_per_s": None if rate is None or per_step is None else rate * per_step})
    self.pending.clear()

  def finish(self) -> None:
    """Writes what is still held back. A run cut off after one interval has no compile
    estimate: its lines say so (``compile_s`` null), and their wall-clock includes it."""
    if self.pending and self.compile_s is None:
      self.compile_unknown, self.compile_s = True, 0.0
    self.flush()


def _raise_interrupt(signum, frame):
  raise KeyboardInterrupt(f"signal {signum}")


def updates_per_env_step(algo: str, config) -> float:
  """Brax's gradient steps per env step for a PPO or SAC config (brax 0.14.2's loops).

  SAC: ``grad_updates_per_step`` per step of its ``num_envs`` envs. PPO: per rollout of
  ``batch_size * num_minibatches`` envs for ``unroll_length`` steps, ``num_updates_per_batch``
  passes of ``num_minibatches`` minibatches. Action repeat multiplies the env steps.
  """
  repeat = config.get("action_repeat", 1)
  if algo == "sac":
    return config.grad_updates_per_step / (config.num_envs * repeat)
  return config.num_updates_per_batch / (config.batch_size * config.unroll_length * repeat)


def eval_interval(algo: str, config) -> int:
  """Env steps between two of Brax's evaluations: one training epoch (brax 0.14.2's loops).

  PPO: an epoch is ``ceil(T / (E' R S))`` training steps of ``S = batch_size * unroll_length *
  num_minibatches * action_repeat`` env steps each, ``R = max(num_resets_per_eval, 1)`` times,
  where ``T = num_timesteps`` and ``E' = max(num_evals - 1, 1)``: never under ``R S`` env steps,
  however large ``num_evals`` is (Playground's ``num_resets_per_eval = 10`` makes it 9.8 M on
  DM Control). SAC: ``ceil((T - P) / (E' A))`` actor steps of ``A = num_envs * action_repeat``,
  after a prefill ``P`` of ``ceil(min_replay_size / num_envs)`` actor steps.
  """
  repeat = config.get("action_repeat", 1)
  after_init = max(config.num_evals - 1, 1)
  if algo == "sac":
    per_step = config.num_envs * repeat
    prefill = -(-config.min_replay_size // config.num_envs) * per_step
    return -(-(config.num_timesteps - prefill) // (after_init * per_step)) * per_step
  per_step = config.batch_size * config.unroll_length * config.num_minibatches * repeat
  resets = max(config.get("num_resets_per_eval", 0), 1)
  return -(-config.num_timesteps // (after_init * per_step * resets)) * resets * per_step


def estimate_compile_s(intervals: list[tuple[int, float]]) -> float:
  """Compile time in the first interval: its time minus its steps at the later steady rate.

  ``intervals`` are (env steps, seconds) between successive progress calls; the rate of the
  second and later ones is their median seconds per step.
  """
  steps_1, seconds_1 = intervals[0]
  per_step = statistics.median(s / n for n, s in intervals[1:])
  return max(0.0, seconds_1 - steps_1 * per_step)


def _finite(x) -> float | None:
  return float(x) if x is not None and np.isfinite(x) else None


def run(cfg: AnchorConfig) -> pathlib.Path:
  started = time.perf_counter()
  choose("anchor algorithm", cfg.algo, _ALGOS)
  spec = get_task(cfg.task)
  check_backend(spec, cfg.backend)
  check_playground_task(spec)
  overrides = parse_overrides(cfg.set)
  config = playground_config(cfg.algo, spec.source_name, overrides)
  if cfg.minutes and "num_evals" not in overrides:
    config.num_evals = cfg.num_evals or 20  # Brax's budget is steps: evaluate often
  elif cfg.num_evals:
    config.num_evals = cfg.num_evals

  from mujoco_playground import dm_control_suite, wrapper
  impl = "jax" if cfg.backend == "mjx" else "warp"
  env = dm_control_suite.load(spec.source_name, config_overrides={"impl": impl})
  eval_env = dm_control_suite.load(spec.source_name, config_overrides={"impl": impl})

  train, ignored = _trainer(cfg.algo, config)
  interval = eval_interval(cfg.algo, config)
  variant = f"brax_{cfg.algo}"
  d = _run_dir(cfg)
  if (d / logs.METRICS).exists():
    raise FileExistsError(f"{d} already holds a run; anchors do not resume: remove it or "
                          "choose another --out")
  d.mkdir(parents=True, exist_ok=True)
  logs.write_json_atomic(d / logs.CONFIG, {
      "schema_version": logs.SCHEMA_VERSION, "algo": variant, "variant": variant,
      "task": cfg.task, "backend": cfg.backend, "seed": cfg.seed, "benchmark": cfg.benchmark,
      "algo_config": config.to_dict(), "ignored_settings": ignored,
      "run": dataclasses.asdict(cfg)})
  meta = {**make_meta(cfg.backend), "program_seeds": 1}  # one seed per process
  logs.write_json_atomic(d / logs.META, meta)

  recorder = _Recorder(d / logs.METRICS, cfg.minutes, label=f"{variant} {cfg.task}",
                       updates_per_env_step=updates_per_env_step(cfg.algo, config))
  status, error = "finished", ""
  t = time.perf_counter()
  # Brax compiles inside its first epoch and reports nothing until then: say where time goes.
  print(f"[{variant} {cfg.task}] start-up done {t - started:.1f} s after the call; Brax now "
        f"compiles and runs its first epoch (it evaluates every {interval:,} env steps)",
        file=sys.stderr, flush=True)
  previous = signal.signal(signal.SIGTERM, _raise_interrupt)  # a time limit's kill: keep logs
  try:
    with _brax_shims():
      train(environment=env, eval_env=eval_env, wrap_env_fn=wrapper.wrap_for_brax_training,
            seed=cfg.seed, progress_fn=recorder)
  except _BudgetReached:
    pass
  except BaseException as e:
    status, error = ("interrupted" if isinstance(e, KeyboardInterrupt) else "failed"), str(e)
    raise
  finally:
    signal.signal(signal.SIGTERM, previous)
    recorder.finish()
    logs.write_json_atomic(d / logs.META, {**meta, "status": status, "error": error,
                                           "total_s": time.perf_counter() - t})
  return d


def sweep_configs(spec_path: str, out: str | None = None) -> list[AnchorConfig]:
  """Anchors for a sweep spec: PPO and SAC, one seed, on each task and backend of its grid
  (a sweep's Brax tasks have no Playground config and are left out), with its budget and
  benchmark name. The spec is checked as ``d4pg-bench sweep`` checks it, so a bad spec fails
  here before any anchor starts, and the anchors run where the sweep's own runs do."""
  from harness.sweep import build_grid, load_spec
  runs = [c.exp.run for c in build_grid(load_spec(pathlib.Path(spec_path)), spec_path, out)]
  places = {(r.task, r.backend): r for r in runs if r.backend != "brax"}
  return [AnchorConfig(algo=a, task=t, backend=b, minutes=r.minutes, out=r.out,
                       benchmark=r.benchmark)
          for (t, b), r in places.items() for a in _ALGOS]


def _run_dir(cfg: AnchorConfig) -> pathlib.Path:
  return pathlib.Path(cfg.out) / f"{cfg.task}-{cfg.backend}-brax_{cfg.algo}-seed{cfg.seed}"


def run_sweep(configs: list[AnchorConfig]) -> None:
  """Runs each anchor not yet finished; an unfinished one starts again from scratch."""
  for i, cfg in enumerate(configs, start=1):
    d = _run_dir(cfg)
    meta = d / logs.META
    if meta.exists() and logs.read_json(meta).get("status") == "finished":
      print(f"[{i}/{len(configs)}] {d.name}: skip (finished)", flush=True)
      continue
    if (d / logs.METRICS).exists():
      (d / logs.METRICS).unlink()
    print(f"[{i}/{len(configs)}] {d.name}: start", flush=True)
    run(cfg)


def main(argv: list[str] | None = None) -> int:
  argv = list(sys.argv[1:] if argv is None else argv)
  try:
    if argv[:1] == ["sweep"]:
      if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != "--out"):
        raise ValueError("usage: python -m benchmarks.anchor_brax sweep SPEC.toml [--out DIR]")
      run_sweep(sweep_configs(argv[1], argv[3] if len(argv) == 4 else None))
      return 0
    import tyro
    print(run(tyro.cli(AnchorConfig, args=argv)))
  except (ValueError, FileExistsError) as e:
    print(f"error: {e}", file=sys.stderr)
    return 2
  return 0


if __name__ == "__main__":
  sys.exit(main())
