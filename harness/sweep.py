"""``d4pg-bench sweep``: run a grid of experiments described by a TOML spec, resumably.

The grid is tasks x backends x variants; the seeds of a cell run inside one experiment
(``RunConfig.seeds``), vmapped in one program or, with ``vmap_seeds`` off, one program per
seed (``RunConfig.programs``). Rerunning the same command skips finished programs, resumes
those that hold a checkpoint and starts the rest. The whole spec is validated before anything
runs.

A spec holds ``[sweep]`` (name, tasks, backends, seeds, budget), ``[sweep.task_backends]``
(a task's own backends in place of ``backends``: issue 7 runs each task on the faster one of
the card), ``[sweep.run]`` (any other ``RunConfig`` field), ``[sweep.config]`` (algorithm
fields shared by every variant) and one ``[[variant]]`` per column (name, algo, env_steps,
its own ``[variant.config]``, which wins over ``[sweep.config]``, and its own
``[variant.run]``, which wins over ``[sweep.run]``: ``vmap_seeds = false`` runs each of its
seeds alone on the card, as the Brax anchors do; ``base = "NAME"``: start from an earlier
variant, ``resolve_bases``); each algorithm field not set there is the task's default.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import tomllib
from typing import Any, Sequence

from harness import checkpoint, logs
from harness.config import RunConfig, lists_to_tuples

_SWEEP_KEYS = {"name", "out", "tasks", "backends", "task_backends", "seeds", "env_steps",
               "eval_every", "run", "config"}
_REQUIRED_SWEEP_KEYS = ("name", "tasks", "backends")
_VARIANT_KEYS = {"name", "base", "algo", "config", "run", "env_steps"}
_GRID_FIELDS = {"algo", "task", "backend", "seeds", "out", "name", "benchmark", "env_steps",
                "eval_every"}
"""RunConfig fields the grid sets; ``[sweep.run]`` and ``[variant.run]`` may set any other."""
_RUN_FIELDS = {f.name for f in dataclasses.fields(RunConfig)} - _GRID_FIELDS


class SpecError(ValueError):
  """An invalid sweep spec; the message names the spec file and the entry."""


@dataclasses.dataclass(frozen=True)
class Cell:
  """One grid cell: a resolved experiment and where it stands."""
  index: int
  total: int
  exp: Any  # harness.train.Experiment

  @property
  def label(self) -> str:
    run = self.exp.run
    return f"[{self.index}/{self.total}] {run.task} {run.backend} {run.variant}"


def load_spec(path: pathlib.Path) -> dict[str, Any]:
  """Reads the TOML spec; a missing or malformed file is a SpecError."""
  try:
    with open(path, "rb") as f:
      return tomllib.load(f)
  except OSError as e:
    raise SpecError(f"{path}: cannot read ({e.strerror})") from None
  except tomllib.TOMLDecodeError as e:
    raise SpecError(f"{path}: not valid TOML ({e})") from None


def _check_keys(where: str, table: Any, allowed: set[str]) -> None:
  if not isinstance(table, dict):
    raise SpecError(f"{where}: must be a table")
  unknown = sorted(set(table) - allowed)
  if unknown:
    raise SpecError(f"{where}: unknown key '{unknown[0]}' (allowed: {', '.join(sorted(allowed))})")


def task_backends(sweep: dict[str, Any], task: str) -> list[str]:
  """The backends ``task`` runs on in a sweep: its ``[sweep.task_backends]`` entry, or else
  the sweep's ``backends``.

  Example: ``backends = ["mjx"]`` with ``task_backends = {humanoid_run = ["warp"]}`` runs
  humanoid_run on warp alone and every other task on mjx.
  """
  return list(sweep.get("task_backends", {}).get(task, sweep["backends"]))


def _check_task_backends(where: str, sweep: dict[str, Any]) -> None:
  table = sweep.get("task_backends", {})
  _check_keys(f"{where}: [sweep.task_backends]", table, set(sweep["tasks"]))
  for task, backends in table.items():
    if not (isinstance(backends, list) and backends and all(isinstance(b, str) for b in backends)):
      raise SpecError(f"{where}: [sweep.task_backends]: {task} must be a non-empty list of "
                      f"backend names, got {backends!r}")


def _algo_config(where: str, algo: str, task: str, shared: Any, own: Any) -> Any:
  """The variant's config for ``task``: the task's defaults, then ``[sweep.config]``, then
  the variant's own ``[variant.config]``."""
  from algorithms.registry import get_algorithm
  from tasks import get_task
  entry = get_algorithm(algo)
  defaults = entry.defaults(get_task(task))
  fields = {f.name for f in dataclasses.fields(defaults)}
  _check_keys(f"{where}: [sweep.config]", shared, fields)  # shared, yet not this algorithm's
  _check_keys(f"{where}.config", own, fields)
  return dataclasses.replace(defaults, **lists_to_tuples({**shared, **own}))


def _run_config(sweep: dict, variant: dict, task: str, backend: str, out: str) -> RunConfig:
  return RunConfig(
      algo=variant["algo"], task=task, backend=backend, name=variant.get("name", ""),
      benchmark=sweep["name"], out=out, seeds=sweep.get("seeds", 1),
      env_steps=variant.get("env_steps", sweep.get("env_steps", RunConfig.env_steps)),
      eval_every=sweep.get("eval_every", RunConfig.eval_every),
      **{**sweep.get("run", {}), **variant.get("run", {})})


def build_grid(spec: dict[str, Any], source: str, out: str | None = None) -> list[Cell]:
  """Validates the whole spec and returns its cells; any problem is one SpecError."""
  _check_keys(source, spec, {"sweep", "variant"})
  sweep = spec.get("sweep")
  _check_keys(f"{source}: [sweep]", sweep, _SWEEP_KEYS)
  for key in _REQUIRED_SWEEP_KEYS:
    if key not in sweep:
      raise SpecError(f"{source}: [sweep]: missing key '{key}'")
  _check_keys(f"{source}: [sweep.run]", sweep.get("run", {}), _RUN_FIELDS)
  variants = spec.get("variant", [])
  if not isinstance(variants, list) or not variants:
    raise SpecError(f"{source}: needs at least one [[variant]]")
  variants = resolve_bases(source, variants)
  _check_task_backends(source, sweep)
  out = out or _default_out(sweep)

  combos = [(t, b, v) for t in sweep["tasks"] for b in task_backends(sweep, t) for v in variants]
  cells, seen = [], set()
  for i, (task, backend, variant) in enumerate(combos, start=1):
    exp = _experiment(source, sweep, variant, task, backend, out)
    if exp.run.run_name(exp.run.seed) in seen:
      raise SpecError(f"{_where(source, variant)}: variant name used twice")
    seen.add(exp.run.run_name(exp.run.seed))
    cells.append(Cell(index=i, total=len(combos), exp=exp))
  return cells


def _variant_name(variant: dict) -> str:
  return variant.get("name") or variant.get("algo", "?")


def resolve_bases(source: str, variants: list) -> list[dict]:
  """The variants with each ``base = "NAME"`` replaced by what it names: an earlier variant's
  algo, budget, ``config`` and ``run``, under the variant's own keys (its tables merged key
  by key, its own winning).

  Example: ``base = "d4pg_b4096_lr1e-3"`` with ``config = {actor_preactivation_penalty =
  1e-2}`` is that variant with the penalty, and its three other config keys said once.
  """
  resolved: dict[str, dict] = {}
  out = []
  for variant in variants:
    if isinstance(variant, dict) and "base" in variant:
      base = variant["base"]
      if "name" not in variant:  # else it would take its base's, and run under it
        raise SpecError(f"{source}: a [[variant]] with base '{base}' needs its own name")
      if base not in resolved:
        raise SpecError(f"{_where(source, variant)}: base '{base}' must name an earlier "
                        f"variant (earlier: {', '.join(resolved) or 'none'})")
      parent, own = resolved[base], {k: v for k, v in variant.items() if k != "base"}
      variant = {**parent, **own, **{k: {**parent.get(k, {}), **own[k]}
                                     for k in ("config", "run")
                                     if k in own and isinstance(own[k], dict)}}
    if isinstance(variant, dict):
      resolved[_variant_name(variant)] = variant
    out.append(variant)
  return out


def _default_out(sweep: dict) -> str:
  return sweep.get("out", f"runs/{sweep['name']}")


def _where(source: str, variant: Any) -> str:
  name = variant.get("name", "?") if isinstance(variant, dict) else "?"
  return f"{source}: [[variant]] '{name}'"


def _experiment(source: str, sweep: dict, variant: Any, task: str, backend: str, out: str):
  """One variant on one task and backend: the experiment its grid cell runs."""
  from harness.train import Experiment
  from tasks import get_task
  from tasks.registry import check_backend
  where = _where(source, variant)
  try:
    _check_keys(where, variant, _VARIANT_KEYS)
    _check_keys(f"{where}.run", variant.get("run", {}), _RUN_FIELDS)
    if "algo" not in variant:
      raise SpecError(f"{where}: missing key 'algo'")
    check_backend(get_task(task), backend)
    config = _algo_config(where, variant["algo"], task, sweep.get("config", {}),
                          variant.get("config", {}))
    run = _run_config(sweep, variant, task, backend, out)
  except SpecError:
    raise
  except (ValueError, TypeError) as e:
    raise SpecError(f"{where} on {task} {backend}: {e}") from None
  return Experiment(run=run, algo_config=config)


def variant_experiment(ref: str, task: str | None = None, backend: str | None = None):
  """The experiment of one sweep variant, ``SPEC.toml:NAME``, for ``d4pg-bench train --variant``.

  It is the variant's grid cell (the spec's ``[sweep.run]``, seeds, budget, out and benchmark,
  then the variant's own algorithm, budget and config over the task's defaults) on ``task``
  and ``backend``, which default to the spec's first task and that task's first backend, and
  need not be in its grid. ``:NAME`` may be left out when the spec has one variant.
  """
  source, sep, name = ref.rpartition(":")
  if not sep or not source.endswith(".toml"):  # no ':NAME', or a ':' inside the path
    source, name = ref, ""
  spec = load_spec(pathlib.Path(source))
  build_grid(spec, source)  # for its checks: the variant must also run in its sweep
  sweep, variants = spec["sweep"], resolve_bases(source, spec["variant"])
  names = [_variant_name(v) for v in variants]
  if not name:
    if len(names) > 1:
      raise SpecError(f"{source} has {len(names)} variants; name one as {source}:NAME "
                      f"(valid: {', '.join(names)})")
    name = names[0]
  from tasks.registry import choose
  choose(f"variant of {source}", name, names)
  task = task or sweep["tasks"][0]
  return _experiment(source, sweep, variants[names.index(name)], task,
                     backend or task_backends(sweep, task)[0], _default_out(sweep))


def _run_dirs(run: RunConfig) -> list[pathlib.Path]:
  return [pathlib.Path(run.out) / run.run_name(s) for s in run.seed_range]


def _finished(d: pathlib.Path, run: RunConfig) -> bool:
  """Whether ``d`` holds a finished run whose last metrics line reached a budget (its env
  steps, or its minutes of training)."""
  try:
    if logs.read_json(d / logs.META).get("status") != "finished":
      return False
    rows = logs.read_metrics(d / logs.METRICS)
  except (logs.LogFormatError, OSError):
    return False
  if not rows:
    return False
  last = rows[-1]
  return last["actor_steps"] >= run.env_steps or bool(
      run.minutes and last["wall_clock_s"] >= run.minutes * 60)


def cell_action(run: RunConfig) -> str:
  """What one program (``RunConfig.programs``) does: skip (every seed finished), resume
  (checkpoints), restart (dirs, no checkpoint) or start."""
  dirs = _run_dirs(run)
  if all(_finished(d, run) for d in dirs):
    return "skip"
  if all((d / checkpoint.FILE).is_file() for d in dirs):
    return "resume"
  if any((d / logs.CONFIG).is_file() for d in dirs):
    return "restart"
  return "start"


def _clear_metrics(run: RunConfig) -> None:
  """Before a restart from scratch, drops lines that no checkpoint backs."""
  for d in _run_dirs(run):
    if (d / logs.METRICS).is_file():
      (d / logs.METRICS).write_text("")


def _describe_actions(run: RunConfig) -> str:
  """The cell's action, or each program's where they differ (``seed 0 skip, seed 1 start``)."""
  actions = [(p.seed, cell_action(p)) for p in run.programs()]
  if len({a for _, a in actions}) == 1:
    return actions[0][1]
  return ", ".join(f"seed {seed} {a}" for seed, a in actions)


def run_cell(exp: Any, action: str) -> None:
  """Runs one program of a cell (``exp.run`` is one of ``RunConfig.programs``) as ``action``
  says: each is skipped, resumed or started on its own, so that a seed already finished keeps
  its log when a later one is restarted."""
  from harness.train import train
  if action == "restart":
    _clear_metrics(exp.run)
  train(exp, resume=action != "start")


def _parse_args(argv: Sequence[str]) -> tuple[str, str | None, bool]:
  spec, out, dry, i = None, None, False, 0
  argv = list(argv)
  while i < len(argv):
    a = argv[i]
    if a == "--dry-run":
      dry = True
    elif a == "--out" and i + 1 < len(argv):
      out, i = argv[i + 1], i + 1
    elif a.startswith("--out="):
      out = a.split("=", 1)[1]
    elif a.startswith("-") or spec is not None:
      raise SpecError(f"unexpected argument '{a}'; usage: d4pg-bench sweep SPEC.toml "
                      "[--out DIR] [--dry-run]")
    else:
      spec = a
    i += 1
  if spec is None:
    raise SpecError("usage: d4pg-bench sweep SPEC.toml [--out DIR] [--dry-run]")
  return spec, out, dry


def sweep_main(argv: Sequence[str]) -> int:
  """Entry point of ``d4pg-bench sweep``; returns the exit status."""
  if argv and argv[0] in ("-h", "--help"):
    print("usage: d4pg-bench sweep SPEC.toml [--out DIR] [--dry-run]")
    return 0
  try:
    source, out, dry = _parse_args(argv)
    cells = build_grid(load_spec(pathlib.Path(source)), source, out)
  except SpecError as e:
    print(f"d4pg-bench: error: {e}", file=sys.stderr)
    return 2
  if dry:
    for c in cells:
      alone = ", one per program" if len(c.exp.run.programs()) > 1 else ""
      print(f"{c.label}: {_describe_actions(c.exp.run)}  ({c.exp.run.seeds} seeds{alone}, "
            f"{c.exp.run.env_steps} steps -> {c.exp.run.out})")
    return 0
  return _run_all(cells, source, out)


def _run_all(cells: list[Cell], source: str, out: str | None) -> int:
  from harness.train import Interrupted
  again = f"d4pg-bench sweep {source}" + (f" --out {out}" if out else "")
  for c in cells:
    try:
      _run_programs(c)
    except (KeyboardInterrupt, Interrupted):
      print(f"d4pg-bench: sweep interrupted at {c.label}; rerun the same command to resume: "
            f"{again}", file=sys.stderr)
      return 130
    except (ValueError, FileExistsError, RuntimeError, OSError) as e:
      print(f"d4pg-bench: error: {c.label}: {e}", file=sys.stderr)
      return 1
  print(f"sweep done: {len(cells)} cells")
  return 0


def _run_programs(cell: Cell) -> None:
  progs = cell.exp.run.programs()
  for run in progs:
    action = cell_action(run)
    label = cell.label + (f" seed {run.seed}" if len(progs) > 1 else "")
    print(f"{label}: {'skip (finished)' if action == 'skip' else action}", flush=True)
    if action != "skip":
      run_cell(dataclasses.replace(cell.exp, run=run), action)
