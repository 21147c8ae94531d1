"""Regression bounds: run directories checked against a thresholds file's entries.

  check RUNS... --thresholds thresholds.toml [--section cpu|gpu] [--benchmark NAME]
        [--skip-missing]

``thresholds.toml`` has sections ``[[cpu]]`` and ``[[gpu]]``, each a list of entries::

  benchmark = "quick"        # matches config["benchmark"]; runs that record none match any
  task = "cartpole_swingup"
  variant = "d4pg"
  metric = "eval_return_at"  # or "time_to_return", "env_steps_per_s"
  budget_actor_steps = 100000  # eval_return_at: or budget_wall_clock_s (1 % slack past it)
  last_evals = 3               # eval_return_at, optional: each seed's mean of its last 3
                               #   evaluations up to the budget (default 1: the last one)
  return_threshold = 800       # time_to_return
  bound = 150
  direction = "min"          # min: value >= bound; max: value <= bound

A section matches runs by device: ``cpu`` runs whose meta device is "cpu", ``gpu`` the rest,
since one bound cannot hold on both. The runs an entry matches must agree on their
``algo_config`` (one variant, one config), else the entry has no value. Exit status: 1 a bound
failed; else 2 a threshold had no value (no run matched it, none reached its budget, or they
disagreed) or the input was bad; else 0.
``--skip-missing`` leaves out the thresholds that no run matches at all, for a folder that
holds part of a benchmark (one GPU call's runs, say); it exits 2 if that leaves none.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import sys
import tomllib
from typing import Any, Sequence

import numpy as np

from harness.logs import LogFormatError
from reports import stats
from reports.runs import Run, load_runs, mean_curve, mean_rate, return_at_budget

SECTIONS = ("cpu", "gpu")
METRICS = ("eval_return_at", "time_to_return", "env_steps_per_s")
_BUDGETS = {"budget_actor_steps": "actor_steps", "budget_wall_clock_s": "wall_clock_s"}


class ThresholdError(ValueError):
  """A thresholds file entry that is missing a field or has an unknown value."""


@dataclasses.dataclass(frozen=True)
class Outcome:
  section: str
  entry: dict[str, Any]
  value: float | None  # None: no runs matched or none reached the budget
  seeds: str
  passed: bool
  message: str = ""
  runs: int = 0  # how many runs matched the entry

  @property
  def failed(self) -> bool:
    """A value was measured and it broke the bound (not merely missing)."""
    return self.value is not None and not self.passed


def load_thresholds(path) -> dict[str, list[dict[str, Any]]]:
  """Parses and validates the file; raises ThresholdError naming the bad entry."""
  path = pathlib.Path(path)
  try:
    data = tomllib.loads(path.read_text())
  except (OSError, tomllib.TOMLDecodeError) as e:
    raise ThresholdError(f"{path}: {e}") from None
  unknown = set(data) - set(SECTIONS)
  if unknown:
    raise ThresholdError(f"{path}: unknown section(s) {', '.join(sorted(unknown))}; "
                         f"valid: {', '.join(SECTIONS)}")
  for section in SECTIONS:
    for i, entry in enumerate(data.get(section, []), start=1):
      _validate(entry, f"{path}: [[{section}]] entry {i}")
  return {s: list(data.get(s, [])) for s in SECTIONS}


def _validate(e: dict[str, Any], where: str) -> None:
  for key in ("benchmark", "task", "variant", "metric", "bound", "direction"):
    if key not in e:
      raise ThresholdError(f"{where}: missing '{key}'")
  if e["metric"] not in METRICS:
    raise ThresholdError(f"{where}: metric '{e['metric']}'; valid: {', '.join(METRICS)}")
  if e["direction"] not in ("min", "max"):
    raise ThresholdError(f"{where}: direction '{e['direction']}'; valid: min, max")
  if e["metric"] == "eval_return_at" and sum(k in e for k in _BUDGETS) != 1:
    raise ThresholdError(f"{where}: eval_return_at needs exactly one of {', '.join(_BUDGETS)}")
  if "last_evals" in e and (e["metric"] != "eval_return_at" or type(e["last_evals"]) is not int
                            or e["last_evals"] < 1):
    raise ThresholdError(f"{where}: last_evals must be a whole number >= 1, and only for "
                         f"eval_return_at; got {e['last_evals']!r} for {e['metric']}")
  if e["metric"] == "time_to_return" and "return_threshold" not in e:
    raise ThresholdError(f"{where}: time_to_return needs 'return_threshold'")


def device_section(run: Run) -> str:
  return "cpu" if run.device.lower() == "cpu" else "gpu"


def matching_runs(runs: Sequence[Run], section: str, entry: dict[str, Any]) -> list[Run]:
  return [r for r in runs if device_section(r) == section and r.task == entry["task"]
          and r.variant == entry["variant"]
          and (r.benchmark is None or r.benchmark == entry["benchmark"])]


_GRID_KEYS = frozenset({"num_evals"})
"""Config keys that set only where a run is evaluated: a Brax anchor's seeds may differ there
(``anchor_brax --num-evals``, s39b's finer grid) and still be one program."""


def config_conflict(runs: Sequence[Run]) -> str:
  """Names the first ``algo_config`` key on which ``runs`` disagree, or "" if they agree.

  A bound keys its runs by variant name, so seeds trained under one name with different
  settings (a flag given to some seeds only) would pool into one value that no config earned.
  A key absent from a run is no disagreement: its config predates the key, which then had its
  default."""
  for key in sorted({k for r in runs for k in r.config.get("algo_config", {})} - _GRID_KEYS):
    having = [r for r in runs if key in r.config.get("algo_config", {})]
    first = having[0].config["algo_config"][key]
    other = next((r for r in having if r.config["algo_config"][key] != first), None)
    if other is not None:
      return (f"runs of one variant disagree on {key}: {first!r} in {having[0].path.name}, "
              f"{other.config['algo_config'][key]!r} in {other.path.name} (name them apart)")
  return ""


def metric_value(runs: Sequence[Run], entry: dict[str, Any]) -> tuple[float, str]:
  """(value, "k/n seeds") of the entry's metric over ``runs``.

  eval_return_at and env_steps_per_s are means over the seeds that have a value;
  time_to_return reads the mean-over-seeds curve."""
  if entry["metric"] in ("eval_return_at", "env_steps_per_s"):
    if entry["metric"] == "env_steps_per_s":  # per seed: 3 seeds in one program share a card
      vals = np.array([mean_rate(r, "env_steps_per_s") for r in runs])
    else:
      key = next(k for k in _BUDGETS if k in entry)
      last = entry.get("last_evals", 1)
      vals = np.array([return_at_budget(r, _BUDGETS[key], float(entry[key]), last)
                       for r in runs])
    ok = np.isfinite(vals)
    return (float(vals[ok].mean()) if ok.any() else float("nan")), f"{ok.sum()}/{len(runs)}"
  t = stats.first_crossing(*mean_curve(list(runs), "wall_clock_s"),
                           float(entry["return_threshold"]))
  return (t if math.isfinite(t) else math.inf), f"{len(runs)}/{len(runs)}"


def evaluate(runs: Sequence[Run], section: str, entry: dict[str, Any]) -> Outcome:
  matched = matching_runs(runs, section, entry)
  if not matched:
    return Outcome(section, entry, None, "0/0", False,
                   f"no matching runs ({section} device, benchmark {entry['benchmark']}, "
                   f"task {entry['task']}, variant {entry['variant']})")
  conflict = config_conflict(matched)
  if conflict:
    return Outcome(section, entry, None, f"0/{len(matched)}", False, conflict, runs=len(matched))
  value, seeds = metric_value(matched, entry)
  if math.isnan(value):
    why = ("no matching run logged a rate" if entry["metric"] == "env_steps_per_s" else
           "no matching run reached the budget (unfinished, or no evaluation before it)")
    return Outcome(section, entry, None, seeds, False, why, runs=len(matched))
  bound = float(entry["bound"])
  passed = value >= bound if entry["direction"] == "min" else value <= bound
  return Outcome(section, entry, value, seeds, passed, runs=len(matched))


def _describe(entry: dict[str, Any]) -> str:
  if entry["metric"] == "env_steps_per_s":
    return "env_steps_per_s"
  if entry["metric"] == "time_to_return":
    return f"time_to_return({entry['return_threshold']})"
  key = next(k for k in _BUDGETS if k in entry)
  last = f", last {entry['last_evals']}" if entry.get("last_evals", 1) > 1 else ""
  return f"eval_return_at({key.removeprefix('budget_')}={entry[key]}{last})"


def format_table(outcomes: Sequence[Outcome]) -> str:
  header = ["section", "benchmark", "task", "variant", "metric", "value", "bound", "seeds",
            "result"]
  rows = []
  for o in outcomes:
    e = o.entry
    op = ">=" if e["direction"] == "min" else "<="
    value = "–" if o.value is None else f"{o.value:.1f}"
    result = "PASS" if o.passed else ("FAIL" if o.value is not None else "MISSING")
    rows.append([o.section, str(e["benchmark"]), e["task"], e["variant"], _describe(e), value,
                 f"{op} {e['bound']}", o.seeds, result + (f": {o.message}" if o.message else "")])
  widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
  fmt = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()
  return "\n".join([fmt(header), fmt(["-" * w for w in widths]), *map(fmt, rows)])


def run_checks(runs: Sequence[Run], thresholds: dict[str, list[dict]],
               section: str | None = None, benchmark: str | None = None,
               skip_missing: bool = False) -> tuple[list[Outcome], list[str]]:
  """Outcomes, and notes on what was skipped.

  With no ``section``, a section is checked only if some run was on its kind of device, so
  one thresholds file serves both CPU CI and GPU machines. With ``benchmark``, only that
  benchmark's entries are checked (a benchmark session checks its own bounds). With
  ``skip_missing``, entries that no run matches are left out and named in one note.
  """
  if benchmark is not None:
    thresholds = {s: [e for e in entries if e["benchmark"] == benchmark]
                  for s, entries in thresholds.items()}
  notes = []
  if section is not None:
    sections = [section]
  else:
    present = {device_section(r) for r in runs}
    sections = [s for s in SECTIONS if s in present]
    notes += [f"section {s}: skipped (no {s} runs)" for s in SECTIONS
              if s not in present and thresholds.get(s)]
  outcomes = [evaluate(runs, s, e) for s in sections for e in thresholds.get(s, [])]
  if not skip_missing:
    return outcomes, notes
  skipped = [o for o in outcomes if o.runs == 0]
  if skipped:
    names = [f"{o.entry['task']}/{o.entry['variant']} {_describe(o.entry)}" for o in skipped]
    notes.append(f"skipped {len(skipped)} threshold(s) that no run matches: {', '.join(names)}")
  return [o for o in outcomes if o.runs > 0], notes


def check_main(argv: list[str] | None = None) -> int:
  """Prints a pass/fail table; 1 a bound failed, else 2 a value missing or bad input, else 0."""
  p = argparse.ArgumentParser(prog="check", description=__doc__.splitlines()[0])
  p.add_argument("runs", nargs="+", help="run directories or folders holding them")
  p.add_argument("--thresholds", required=True, help="thresholds.toml")
  p.add_argument("--section", choices=SECTIONS, help="check only this section")
  p.add_argument("--benchmark", help="check only the entries of this benchmark")
  p.add_argument("--skip-missing", action="store_true",
                 help="leave out thresholds that no run matches (a folder with part of a "
                      "benchmark's runs); exit 2 if none is left")
  args = p.parse_args(argv)
  try:
    thresholds = load_thresholds(args.thresholds)
    runs = load_runs(args.runs)
  except (ThresholdError, LogFormatError) as e:
    print(f"check: {e}", file=sys.stderr)
    return 2
  outcomes, notes = run_checks(runs, thresholds, args.section, args.benchmark,
                               args.skip_missing)
  for n in notes:
    print(n)
  if not outcomes:
    print(f"check: no thresholds to check in {args.thresholds}"
          + (f" section {args.section}" if args.section else "")
          + (f" benchmark {args.benchmark}" if args.benchmark else "")
          + (" that any run matches" if args.skip_missing else ""), file=sys.stderr)
    return 2
  print(format_table(outcomes))
  missing = [o for o in outcomes if o.value is None]
  for o in missing:
    print(f"check: {o.entry['task']}/{o.entry['variant']}: {o.message}", file=sys.stderr)
  # A broken bound is the regression the check exists for: it outranks a missing value.
  if any(o.failed for o in outcomes):
    return 1
  return 2 if missing else 0


main = check_main

if __name__ == "__main__":
  sys.exit(check_main())
