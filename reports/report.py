"""``report RUNS... -o OUT``: tables, figures and an HTML page from run logs.

Reads run directories only (never writes into them) and writes into OUT:
``index.html`` (showing the figures beside it, no network), ``summary.md``, every figure
as PNG and SVG, and ``evaluations.csv``: every evaluation of every run, one per row, for
plots and statistics of one's own. The page links its PNGs rather than embedding them: a
report is committed with its results, and embedded copies made a third of the tracked tree,
which travels to the GPU with every call (session 52).
"""

from __future__ import annotations

import argparse
import collections
import csv
import html
import math
import os
import pathlib
import sys
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from harness.logs import LogFormatError
from reports import figures, stats
from reports.runs import (WALL_CLOCK_SLACK, Run, final_returns, group_by, late_falls,
                          load_runs, mean_curve, mean_rate, return_at_budget)

# Returns to reach, from the paper's control-suite curves (about where D4PG plateaus).
DEFAULT_THRESHOLDS: dict[str, float] = {
    "cartpole_swingup": 800.0,
    "walker_walk": 900.0,
    "cheetah_run": 600.0,
}
BASELINE_VARIANT = "d4pg"
ANCHOR_PREFIX = "brax_"
"""The variant names of Brax's anchors (``benchmarks/anchor_brax.py``)."""
TARGET_RATIO = 0.5
"""Issue 7's target: D4PG reaches each threshold in at most this share of an anchor's
wall-clock on the same card."""

Table = tuple[list[str], list[list[str]]]


# --- formatting ------------------------------------------------------------------------------

def _num(x, digits: int = 1) -> str:
  if x is None or (isinstance(x, float) and not math.isfinite(x)):
    return "–"
  x = float(x)
  if digits > 0 and abs(x) >= 1e5:
    return f"{x:.3g}"  # throughput-like values: the fractional digits are noise
  return f"{x:.{digits}f}"


def _ci(point, lo, hi, digits: int = 1) -> str:
  if not math.isfinite(point):
    return "–"
  return f"{_num(point, digits)} [{_num(lo, digits)}, {_num(hi, digits)}]"


def _mean_of(values) -> float:
  v = np.asarray([x for x in values if x is not None], float)
  v = v[np.isfinite(v)]
  return float(v.mean()) if v.size else float("nan")


def _bound(x: float) -> str:
  return "inf" if x == math.inf else _num(x, 2)


def _distinct(values) -> str:
  return ", ".join(sorted({str(v) for v in values}))


def _seeds_cell(sizes: Mapping[pathlib.Path, int | None], runs: Sequence[Run]) -> str:
  """The seeds per program of a cell's runs (``program_seeds``), "?" where a log says none."""
  return _distinct("?" if sizes[r.path] is None else sizes[r.path] for r in runs)


# --- tables ----------------------------------------------------------------------------------

def runs_table(runs: Sequence[Run]) -> Table:
  header = ["task", "variant", "seed", "status", "evals", "actor steps", "wall-clock s", "run"]
  rows = [[r.task, r.variant, str(r.seed), r.status, str(r.evals()[0].size),
           _num(r.last("actor_steps"), 0), _num(r.last("wall_clock_s")), r.path.name]
          for r in runs]
  return header, rows


LATE_EVALS = 3
"""Evaluations averaged per run in the final-return table's second estimate."""


def final_return_table(runs: Sequence[Run], seed: int = 0) -> Table:
  """Final evaluation return per task x variant, each run's mean over its last
  ``LATE_EVALS`` evaluations, and how far it fell back between evaluations over the second
  half of its run (``late_falls``, on the run's own grid: 0 for one that held or climbed):
  mean over seeds and its 95 % bootstrap CI for each."""
  header = ["task", "variant", "seeds", "final return mean", "95 % CI",
            f"last {LATE_EVALS} evals mean", "95 % CI", "late fall", "95 % CI"]
  rows = []
  for (task, variant), rs in group_by(runs, "task", "variant").items():
    row, finals = [], final_returns(rs)
    for values in (finals, final_returns(rs, LATE_EVALS), late_falls(rs)):
      point, lo, hi = stats.bootstrap_ci(values, seed=seed)
      row += [_num(point), f"[{_num(lo)}, {_num(hi)}]" if math.isfinite(point) else "–"]
    # An unfinished run contributes its latest evaluations; say so beside the count.
    unfinished = sum(not r.finished for r in rs if r.evals()[1].size)
    seeds = f"{finals.size} ({unfinished} unfinished)" if unfinished else str(finals.size)
    rows.append([task, variant, seeds, *row])
  return header, rows


_TIME_POINTS_MIN = (1, 2, 5, 10, 20, 30, 60)


def return_at_time_table(runs: Sequence[Run], seed: int = 0) -> Table:
  """Return at fixed minutes of training (the last evaluation at or before each, within
  ``WALL_CLOCK_SLACK``), mean over seeds with its 95 % bootstrap CI: the comparison a fixed GPU
  budget asks for.

  The points are the standard minutes up to the longest run; a variant that stopped short of
  a point shows "–" there rather than an earlier value.
  """
  longest = max((r.last("wall_clock_s") or 0.0) for r in runs)
  points = [m for m in _TIME_POINTS_MIN if m * 60 <= longest * WALL_CLOCK_SLACK]
  points = points or [_TIME_POINTS_MIN[0]]
  header = ["task", "variant"] + [f"{m} min" for m in points]
  rows = []
  for (task, variant), rs in group_by(runs, "task", "variant").items():
    row = [task, variant]
    for m in points:
      values = np.array([return_at_budget(r, "wall_clock_s", m * 60) for r in rs])
      values = values[np.isfinite(values)]
      if values.size < len(rs) or not values.size:
        row.append("–")
        continue
      point, lo, hi = stats.bootstrap_ci(values, seed=seed)
      row.append(_ci(point, lo, hi))
    rows.append(row)
  return header, rows


def threshold_table(runs: Sequence[Run], thresholds: Mapping[str, float]) -> Table:
  """Wall-clock and actor steps until the mean-over-seeds curve first reaches the threshold.

  "eval before s" is the curve's evaluation before that one: the curve crossed in between,
  so a ratio of two times is only as sharp as their grids. "held from s" is the evaluation
  from which the curve stayed at or above the threshold through its last (``stats.held_from``;
  "–" where it ended below): where it sits well after the first crossing, the seeds reached
  the threshold and fell back. "seeds reached" counts the runs that reached it on their own,
  and "per seed" gives each run's first crossing and held-from in seconds, in seed order, to
  show the spread the mean hides (a mean curve that crosses late can hide one slow seed).
  """
  header = ["task", "variant", "threshold", "wall-clock s", "eval before s", "held from s",
            "actor steps", "seeds reached", "per seed: first / held s"]
  rows = []
  for (task, variant), rs in group_by(runs, "task", "variant").items():
    if task not in thresholds:
      continue
    thr = float(thresholds[task])
    wall = mean_curve(rs, "wall_clock_s")
    t, before = stats.first_crossing(*wall, thr), stats.point_before_crossing(*wall, thr)
    s = stats.first_crossing(*mean_curve(rs, "actor_steps"), thr)
    per_seed = [(stats.first_crossing(x, y, thr), stats.held_from(x, y, thr))
                for x, y in (r.evals("wall_clock_s") for r in sorted(rs, key=lambda r: r.seed))]
    reached = sum(math.isfinite(first) for first, _ in per_seed)
    rows.append([task, variant, _num(thr, 0), _num(t), _num(before),
                 _num(stats.held_from(*wall, thr)), _num(s, 0), f"{reached}/{len(rs)}",
                 ", ".join(f"{_num(first)} / {_num(held)}" for first, held in per_seed)])
  return header, rows


def anchor_ratio_table(runs: Sequence[Run], thresholds: Mapping[str, float],
                       target: float = TARGET_RATIO) -> Table:
  """Each variant's wall-clock to the threshold over each Brax anchor's on the same task and
  device, with the range that the two evaluation grids leave the ratio (``stats.ratio_range``
  of their mean curves' ``crossing_interval``; a curve that never got there crossed after its
  last evaluation, if at all). The last column is "met" where the whole range is at most
  ``target``, "missed" where it is all at or above, and "open" where the grids allow both: a
  ratio of times is claimed only as far as the evaluations bound it. Across devices a ratio
  says little (machines differ by 10-30 %), so only runs on one device are paired, and
  "machines" counts the GPUs' machines the pair's runs span (``Run.machine``; "?" where a run
  does not record one): 1 is a ratio measured on one machine. "seeds / program" gives the
  variant's and the anchor's (``program_seeds``): seeds vmapped in one program share its card,
  while an anchor's one seed has it alone, so "1; 1" is the like-for-like pair and "3; 1" puts
  three seeds' wall-clock against one's. A pair that bounds nothing (0 to inf) is left out.
  Where seeds' grids differ (Brax's, one process per seed), the mean curve interpolates
  between their evaluations (``mean_curve``), and so do these bounds.
  """
  header = ["task", "variant", "anchor", "device", "machines", "seeds / program",
            "wall-clock s", "anchor s", "ratio", "range", f"<= {target:g}x"]
  sizes = program_seeds(runs)
  cells = {(task, variant): _AnchorCell(_distinct(r.hardware for r in rs),
                                        [r.machine for r in rs], _seeds_cell(sizes, rs),
                                        stats.crossing_interval(*mean_curve(rs, "wall_clock_s"),
                                                                float(thresholds[task])))
           for (task, variant), rs in group_by(runs, "task", "variant").items()
           if task in thresholds}  # each mean curve computed once
  rows = []
  for (task, variant), ours in cells.items():
    if variant.startswith(ANCHOR_PREFIX):
      continue
    for (anchor_task, anchor), theirs in cells.items():
      if anchor_task != task or not anchor.startswith(ANCHOR_PREFIX) or \
          theirs.device != ours.device:
        continue
      lo, hi = stats.ratio_range(ours.crossing, theirs.crossing)
      if lo == 0 and hi == math.inf:
        continue  # neither bounds the other (an anchor cut off before it trained, say)
      verdict = "met" if hi <= target else "missed" if lo >= target else "open"
      t, anchor_t = ours.crossing[1], theirs.crossing[1]
      both = math.isfinite(t) and math.isfinite(anchor_t)
      pair = ours.machines + theirs.machines
      rows.append([task, variant, anchor, ours.device,
                   "?" if None in pair else str(len(set(pair))),
                   f"{ours.seeds}; {theirs.seeds}", _num(t), _num(anchor_t),
                   _num(t / anchor_t if both else math.nan, 2),
                   f"{_bound(lo)}-{_bound(hi)}", verdict])
  return header, rows


class _AnchorCell(NamedTuple):
  """What ``anchor_ratio_table`` pairs of a (task, variant): its device(s), its runs'
  machines, its seeds per program and its mean curve's ``crossing_interval``."""
  device: str
  machines: list[str | None]
  seeds: str
  crossing: tuple[float, float]


def program_seeds(runs: Sequence[Run]) -> dict[pathlib.Path, int | None]:
  """How many seeds shared each run's compiled program, and so its devices' time.

  meta.json's ``program_seeds`` where written (from session 41 on). Older logs: a Brax anchor
  ran one seed per process; a run of ``harness.train`` with ``vmap_seeds`` off one, and with
  it on as many as its siblings, the runs of its task and variant in its folder (the campaign
  and sweeps start one program per such cell). None where a log says neither.
  """
  cell = lambda r: (r.path.parent, r.task, r.variant)  # noqa: E731
  siblings = collections.Counter(cell(r) for r in runs)
  def one(r: Run) -> int | None:
    if r.meta.get("program_seeds") is not None:
      return int(r.meta["program_seeds"])
    if r.variant.startswith(ANCHOR_PREFIX):
      return 1
    vmap = (r.config.get("run") or {}).get("vmap_seeds")
    return None if vmap is None else siblings[cell(r)] if vmap else 1
  return {r.path: one(r) for r in runs}


def throughput_table(runs: Sequence[Run]) -> Table:
  """Throughput averaged over each run's logging intervals, then over seeds.

  Env steps/s and updates/s are per seed. Seeds vmapped in one program share its devices,
  while a Brax anchor runs one seed per process, alone on its card: "env steps/s per device"
  is each run's rate times the seeds of its program (``program_seeds``) over its devices, what
  a card simulated per second for the cell, the figure to set beside an anchor's.
  Compile time comes twice: all of a run's (init, training iteration, evaluation), and the
  training iteration's alone, the one figure a Brax anchor has (both of its columns are
  that); logs older than ``compile_step_s`` show "–" there. The device column lists every
  host a cell's seeds ran on: more than one, and its speeds are a mean over machines.
  """
  header = ["task", "variant", "env steps/s", "updates/s", "seeds / program",
            "env steps/s per device", "compile s", "step compile s", "device", "backend"]
  sizes = program_seeds(runs)
  rows = []
  for (task, variant), rs in group_by(runs, "task", "variant").items():
    rates = [mean_rate(r, "env_steps_per_s") for r in rs]
    env = _mean_of(rates)
    upd = _mean_of(mean_rate(r, "updates_per_s") for r in rs)
    per_device = [None if sizes[r.path] is None else x * sizes[r.path] / r.meta.get("devices", 1)
                  for r, x in zip(rs, rates)]
    comp = _mean_of(r.last("compile_s") for r in rs)
    step = _mean_of(r.last("compile_step_s") for r in rs)
    rows.append([task, variant, _num(env, 0), _num(upd, 1),
                 _seeds_cell(sizes, rs),
                 "–" if None in per_device else _num(_mean_of(per_device), 0),
                 _num(comp, 1), _num(step, 1),
                 _distinct(r.hardware for r in rs), _distinct(r.backend for r in rs)])
  return header, rows


def normalised_scores(runs: Sequence[Run], last: int = 1
                      ) -> tuple[dict[str, dict[str, np.ndarray]], list[str]]:
  """``variant -> task -> normalised returns`` (each run's mean over its ``last`` evaluations,
  as ``final_returns``) and the tasks left out (no max known)."""
  out: dict[str, dict[str, np.ndarray]] = {}
  skipped = set()
  for (variant, task), rs in group_by(runs, "variant", "task").items():
    if stats.max_return(task) is None:
      skipped.add(task)
      continue
    scores = final_returns(rs, last)
    if scores.size:
      out.setdefault(variant, {})[task] = scores / stats.max_return(task)
  return out, sorted(skipped)


def aggregate_table(scores: Mapping[str, Mapping[str, np.ndarray]], seed: int = 0) -> Table:
  """IQM and mean of normalised scores, and P(variant > d4pg), stratified bootstrap."""
  header = ["variant", "tasks", "runs", "IQM [95 % CI]", "mean [95 % CI]",
            f"P(variant > {BASELINE_VARIANT}) [95 % CI]"]
  rows = []
  base = scores.get(BASELINE_VARIANT)
  for variant, by_task in sorted(scores.items()):
    poi = "–"
    if base is not None and variant != BASELINE_VARIANT:
      poi = _ci(*stats.probability_of_improvement(by_task, base, seed=seed), digits=2)
    rows.append([variant, str(len(by_task)), str(sum(len(v) for v in by_task.values())),
                 _ci(*stats.aggregate_ci(by_task, stats.iqm, seed=seed), digits=3),
                 _ci(*stats.aggregate_ci(by_task, stats.mean, seed=seed), digits=3), poi])
  return header, rows


# --- rendering -------------------------------------------------------------------------------

EVALUATION_COLUMNS = ("task", "variant", "algo", "seed", "backend", "device", "machine", "run",
                      "actor_steps", "wall_clock_s", "eval_return_mean", "eval_return_std")
"""``evaluations.csv``'s columns: a run's identity, then one evaluation line of its log."""


def write_evaluations(runs: Sequence[Run], path: os.PathLike) -> None:
  """Every evaluation line of every run as a long-format CSV row (``EVALUATION_COLUMNS``), in
  the runs' order and each log's order; a value a log does not have is left empty."""
  with open(path, "w", newline="") as f:
    out = csv.writer(f)
    out.writerow(EVALUATION_COLUMNS)
    for r in runs:
      identity = (r.task, r.variant, r.algo, r.seed, r.backend, r.device, r.machine or "",
                  r.path.name)
      for m in r.eval_lines:
        out.writerow(identity + tuple("" if m.get(k) is None else m[k]
                                      for k in EVALUATION_COLUMNS[len(identity):]))


def table_markdown(table: Table) -> str:
  header, rows = table
  esc = lambda s: str(s).replace("|", "\\|")
  lines = ["| " + " | ".join(map(esc, header)) + " |", "|" + "---|" * len(header)]
  lines += ["| " + " | ".join(map(esc, row)) + " |" for row in rows]
  return "\n".join(lines)


def table_html(table: Table) -> str:
  header, rows = table
  e = lambda s: html.escape(str(s))
  head = "".join(f"<th>{e(h)}</th>" for h in header)
  body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in rows)
  return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_CSS = """body{font-family:system-ui,sans-serif;margin:2em;max-width:1400px;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #ccc;
padding:3px 8px;text-align:left;font-size:0.9em}th{background:#f3f0f8}
img{max-width:100%;border:1px solid #eee}.note{color:#666;font-size:0.9em}"""


def _html_page(sections: list[tuple[str, str]],
               figs: list[tuple[str, pathlib.Path, pathlib.Path | None]]) -> str:
  parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>d4pg-bench report</title>", f"<style>{_CSS}</style></head><body>",
           "<h1>d4pg-bench report</h1>"]
  for name, png, svg in figs:
    n = html.escape(name)
    parts.append(f'<h2>{n}</h2><img alt="{n}" src="{html.escape(png.name)}">')
    if svg:
      parts.append(f'<p class="note">Also as <a href="{html.escape(svg.name)}">SVG</a>.</p>')
  for title, body in sections:
    parts.append(f"<h2>{html.escape(title)}</h2>{body}")
  parts.append("</body></html>")
  return "\n".join(parts)


def build_report(run_roots: Sequence[os.PathLike], out: os.PathLike,
                 thresholds: Mapping[str, float] | None = None, seed: int = 0,
                 svg: bool = True) -> pathlib.Path:
  """Writes OUT/index.html, OUT/summary.md, the figures (PNG, and SVG if ``svg``) and
  OUT/evaluations.csv; returns the index.html path.

  ``thresholds`` (task -> return) are added to, and override, ``DEFAULT_THRESHOLDS``.
  Raises ``LogFormatError`` on empty input, a root with no runs or a malformed metrics line.
  """
  runs = load_runs(run_roots)
  out = pathlib.Path(out)
  out.mkdir(parents=True, exist_ok=True)
  thr = {**DEFAULT_THRESHOLDS, **(thresholds or {})}

  fig_list = [f for layout in figures.LAYOUTS for f in layout(runs)]
  scores, skipped = normalised_scores(runs)
  if scores:
    fig_list.append(("performance_profile", figures.performance_profile(scores, seed=seed)))
  saved = [(name, *figures.save_figure(fig, out, name, svg=svg)) for name, fig in fig_list]

  notes = ("Scores are normalised by the task's maximum return (DM Control: 1000). "
           "CIs are 95 % percentile bootstrap intervals, stratified over tasks for aggregates.")
  if skipped:
    notes += f" Left out of aggregates (no documented maximum): {', '.join(skipped)}."
  unfinished = [r for r in runs if not r.finished]
  if unfinished:
    notes += (f" {len(unfinished)} run(s) not finished; their final return is their latest "
              "evaluation (marked with a dot in the figures).")
  tables = [
      (f"Final return, the mean of each run's last {LATE_EVALS} evaluations, and the late fall "
       "(how far a run fell back between neighbouring evaluations, on average over its second "
       "half, on its own grid; mean over seeds, 95 % bootstrap CI)",
       final_return_table(runs, seed)),
      ("Return at fixed wall-clock (mean over seeds, 95 % bootstrap CI)",
       return_at_time_table(runs, seed)),
      ("Time to reach return threshold (mean-over-seeds curve)", threshold_table(runs, thr)),
      (f"Time to threshold over the Brax anchors' (same device; target <= {TARGET_RATIO:g}x)",
       anchor_ratio_table(runs, thr)),
      ("Throughput", throughput_table(runs)),
      ("Aggregates over tasks (normalised final scores)", aggregate_table(scores, seed)),
      # A policy's return can swing by hundreds from one snapshot to the next (benchmarks/
      # results/2026-12-19-cpu-s26/), so the final evaluation alone is a noisy score.
      (f"Aggregates over tasks (normalised mean of each run's last {LATE_EVALS} evaluations)",
       aggregate_table(normalised_scores(runs, LATE_EVALS)[0], seed)),
      ("Runs", runs_table(runs)),
  ]

  md = ["# d4pg-bench report", "", notes, ""]
  for title, table in tables:
    md += [f"## {title}", "", table_markdown(table), ""]
  md += ["## Figures", ""] + [f"- {name}: " + ", ".join(f"`{p.name}`" for p in (png, svg) if p)
                              for name, png, svg in saved]
  md += ["", "Every evaluation of every run: `evaluations.csv`."]
  (out / "summary.md").write_text("\n".join(md) + "\n")
  write_evaluations(runs, out / "evaluations.csv")

  sections = [("Notes", f'<p class="note">{html.escape(notes)}</p>')]
  sections += [(title, table_html(table)) for title, table in tables]
  index = out / "index.html"
  index.write_text(_html_page(sections, saved))
  return index


def _parse_threshold(s: str) -> tuple[str, float]:
  task, sep, value = s.partition("=")
  if not sep:
    raise argparse.ArgumentTypeError(f"expected TASK=RETURN, got '{s}'")
  return task, float(value)


def report_main(argv: list[str] | None = None) -> int:
  """``report RUNS... -o OUT [--threshold TASK=RETURN ...]``; 0 on success, 2 on bad logs."""
  p = argparse.ArgumentParser(prog="report", description=__doc__.splitlines()[0])
  p.add_argument("runs", nargs="+", help="run directories or folders holding them")
  p.add_argument("-o", "--out", required=True, help="output folder")
  p.add_argument("--threshold", action="append", type=_parse_threshold, default=[],
                 metavar="TASK=RETURN", help="return to reach (repeatable; adds to defaults)")
  p.add_argument("--seed", type=int, default=0, help="bootstrap RNG seed")
  p.add_argument("--svg", action=argparse.BooleanOptionalAction, default=True,
                 help="also write each figure as SVG (--no-svg: PNG only, for the reports "
                      "committed under benchmarks/results/)")
  args = p.parse_args(argv)
  try:
    index = build_report(args.runs, args.out, dict(args.threshold), seed=args.seed,
                         svg=args.svg)
  except LogFormatError as e:
    print(f"report: {e}", file=sys.stderr)
    return 2
  print(index)
  return 0


main = report_main

if __name__ == "__main__":
  sys.exit(report_main())
