"""``d4pg-bench``: list tasks, train, sweep, report and check.

``train`` builds its flags from the typed config dataclasses (tyro): the harness's
``RunConfig`` and the chosen algorithm's config, whose defaults are first resolved for the
chosen task, so ``--help`` shows the values that will actually run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys
from typing import Sequence

_USAGE = """usage: d4pg-bench COMMAND [ARGS]

commands:
  tasks    list the registered tasks, their backends, dimensions, support and group
  train    train an algorithm on a task (d4pg-bench train --help)
  sweep    run a grid of experiments from a TOML spec, resuming where it stopped
  report   turn run directories into figures, tables and an HTML page
  check    check run directories against regression thresholds
"""


def main(argv: Sequence[str] | None = None) -> int:
  argv = list(sys.argv[1:] if argv is None else argv)
  if not argv or argv[0] in ("-h", "--help"):
    print(_USAGE)
    return 0
  command, rest = argv[0], argv[1:]
  commands = {"tasks": tasks_main, "train": train_main, "sweep": _sweep, "report": _report,
              "check": _check}
  if command not in commands:
    from tasks.registry import choose
    return _fail(lambda: choose("command", command, commands))
  return commands[command](rest)


def _fail(fn) -> int:
  try:
    fn()
  except (ValueError, FileExistsError, RuntimeError, OSError) as e:
    print(f"d4pg-bench: error: {e}", file=sys.stderr)
    return 2
  return 0


def tasks_main(argv: Sequence[str]) -> int:
  from tasks.registry import REGISTRY
  rows = [("task", "backends", "|A|", "|S|", "|X|", "support", "group", "atoms", "")]
  for t in REGISTRY.values():
    backends = ",".join(t.backends) if t.available else "-"
    note = f"not available yet: {t.unavailable_reason}" if not t.available else ""
    rows.append((t.name, backends, str(t.action_size), str(t.state_size),
                 str(t.observation_size), f"[{t.support[0]:g}, {t.support[1]:g}]", t.group,
                 str(t.num_atoms), note))
  widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
  for r in rows:
    print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
  return 0


def _pop(argv: Sequence[str], flag: str) -> tuple[list[str], str]:
  """argv without ``--flag X`` / ``--flag=X``, and X ("" if absent; the last if repeated, as
  the full parse takes it)."""
  rest, value, i = [], "", 0
  while i < len(argv):
    a = argv[i]
    if a == flag and i + 1 < len(argv):
      value, i = argv[i + 1], i + 1
    elif a.startswith(flag + "="):
      value = a.split("=", 1)[1]
    else:
      rest.append(a)
    i += 1
  return rest, value


def _peek(argv: Sequence[str], flag: str, default: str) -> str:
  """The value of ``--flag X`` or ``--flag=X`` in argv, before the full parse."""
  return _pop(argv, flag)[1] or default


_TRAIN_DESCRIPTION = """Train an algorithm on a task. Algorithm defaults are resolved for the
chosen task before these flags apply. --variant SPEC.toml:NAME starts instead from a sweep
variant's settings (e.g. --variant sweeps/quick.toml:d4pg), which these flags then override."""


def train_main(argv: Sequence[str]) -> int:
  resume = _peek(argv, "--resume", "")
  if resume:
    return _fail(lambda: _resume(resume, _resume_overrides(argv)))
  try:
    exp = parse_train(argv)
  except ValueError as e:  # unknown choice, a bad spec, a config's own check
    print(f"d4pg-bench: error: {e}", file=sys.stderr)
    return 2
  return _fail(lambda: _train(exp.run, exp.algo_config))


def parse_train(argv: Sequence[str]):
  """The experiment ``d4pg-bench train ARGV`` runs (a ``harness.train.Experiment``).

  Defaults come from ``--variant`` when given, else from ``RunConfig`` and the algorithm's
  defaults for the task; the other flags override them.
  """
  import tyro

  from algorithms.registry import get_algorithm
  from harness.config import RunConfig
  from harness.train import Experiment
  from tasks import get_task

  argv, variant = _pop(argv, "--variant")
  algo, task = _peek(argv, "--algo", ""), _peek(argv, "--task", "")
  if variant:
    from harness.sweep import variant_experiment
    base = variant_experiment(variant, task or None, _peek(argv, "--backend", "") or None)
    if algo and algo != base.run.algo:
      raise ValueError(f"--algo {algo} contradicts --variant {variant}, whose algorithm is "
                       f"{base.run.algo}; drop one of them")
    run, algo_config = base.run, base.algo_config
  else:
    run = RunConfig()
    run = dataclasses.replace(run, algo=algo or run.algo, task=task or run.task)
    algo_config = get_algorithm(run.algo).defaults(get_task(run.task))
  entry = get_algorithm(run.algo)

  # Built at run time: the algorithm's config class depends on --algo.
  TrainArgs = dataclasses.make_dataclass(
      "TrainArgs", [("run", RunConfig), ("algo_config", entry.config_cls)], frozen=True)
  with _one_line_config_errors():
    args = tyro.cli(TrainArgs, args=list(argv), prog="d4pg-bench train",
                    description=_TRAIN_DESCRIPTION,
                    default=TrainArgs(run=run, algo_config=algo_config),
                    config=(tyro.conf.OmitArgPrefixes,))
  return Experiment(run=args.run, algo_config=args.algo_config)


def _one_line_config_errors():
  """Makes a config's own check (a ValueError in ``__post_init__``) reach us as a ValueError.

  tyro catches it and draws a multi-line box; its parse-error hook lets it be re-raised so
  that the error is the usual one line. Argument-level failures (a flag that does not parse)
  keep tyro's box, which names the flag.
  """
  try:
    from tyro._errors import InstantiationFailure, on_parse_error
  except ImportError:  # a tyro without the hook: its box stays
    return contextlib.nullcontext()

  def hook(event) -> None:
    if isinstance(event, InstantiationFailure) and event.argument is None:
      raise ValueError(event.message)

  return on_parse_error(hook)


def _train(run, algo_config) -> None:
  from harness.train import Experiment, resolve, train
  resolve(run)  # validates task, backend and algorithm before any work
  dirs = train(Experiment(run=run, algo_config=algo_config))
  for d in dirs:
    print(d)


_RESUME_OVERRIDES = {"env_steps": int, "minutes": float, "progress": str, "devices": int,
                     "eval_batch": int}
"""RunConfig fields that may be given beside --resume: the budget, the display, the device
count (checkpoints hold whole arrays, whatever the devices that wrote them) and how many
evaluations run together (the lines are the same)."""


def _resume_overrides(argv: Sequence[str]) -> dict:
  """The --env-steps / --minutes / --progress / --devices beside --resume; any other flag errs."""
  overrides, i = {}, 0
  while i < len(argv):
    flag, value = argv[i], None
    if "=" in flag:
      flag, value = flag.split("=", 1)
    elif i + 1 < len(argv):
      value, i = argv[i + 1], i + 1
    i += 1
    name = flag.lstrip("-").replace("-", "_")
    if name == "resume":
      continue
    allowed = ", ".join("--" + n.replace("_", "-") for n in _RESUME_OVERRIDES)
    if not flag.startswith("--") or name not in _RESUME_OVERRIDES or value is None:
      raise ValueError(f"'{flag}' cannot be given with --resume, which reuses the run's saved "
                       f"config; only {allowed} may change")
    try:
      overrides[name] = _RESUME_OVERRIDES[name](value)
    except ValueError:
      raise ValueError(f"{flag} expects a number, got '{value}'") from None
  return overrides


def _resume(run_dir: str, overrides: dict | None = None) -> None:
  import pathlib

  from algorithms.registry import get_algorithm
  from harness import logs
  from harness.config import RunConfig, lists_to_tuples
  from harness.train import Experiment, train

  d = pathlib.Path(run_dir)
  config = logs.read_json(d / logs.CONFIG)
  fields = {f.name for f in dataclasses.fields(RunConfig)}
  saved = {k: v for k, v in config["run"].items() if k in fields}
  # The directory the run is in now wins over the out it was first written to.
  run = RunConfig(**{**saved, **(overrides or {}), "seed": config["seed"], "seeds": 1,
                     "out": str(d.parent)})
  if run.run_name(run.seed) != d.name:  # train() would start a fresh run beside it
    raise ValueError(f"{d}: its config names the run '{run.run_name(run.seed)}'; resume it "
                     "under that directory name")
  cls = get_algorithm(config["algo"]).config_cls
  algo_config = cls(**lists_to_tuples(config["algo_config"]))
  for path in train(Experiment(run=run, algo_config=algo_config), resume=True):
    print(path)


def _sweep(argv: Sequence[str]) -> int:
  from harness.sweep import sweep_main
  return sweep_main(list(argv))


def _report(argv: Sequence[str]) -> int:
  from reports.report import report_main
  return report_main(list(argv))


def _check(argv: Sequence[str]) -> int:
  from reports.check import check_main
  return check_main(list(argv))


if __name__ == "__main__":
  sys.exit(main())
