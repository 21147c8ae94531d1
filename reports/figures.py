"""Figures laid out like the D4PG paper's: one panel per task, one line per variant.

A *layout* is a small function ``runs -> list[(name, Figure)]``; ``LAYOUTS`` lists those the
report draws. Manipulation and parkour layouts will be further entries there.
"""

from __future__ import annotations

import math
import os
import pathlib
from typing import Callable, Sequence

import matplotlib

matplotlib.use("Agg")  # reports run headless (CI, device machines)
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

from reports import stats  # noqa: E402
from reports.runs import X_LABELS, Run, group_by  # noqa: E402

GRID_POINTS = 200
_PURPLES = {True: "#4b0082", False: "#a57fd0"}   # prioritized: dark, uniform: light
_ORANGES = {True: "#c75000", False: "#f5a05a"}   # D3PG (non-distributional critic)
_BLUES = {True: "#1f77b4", False: "#8fbce0"}     # D4PG with the mixture-of-Gaussians critic
_OTHER = plt.get_cmap("tab10").colors
_FIXED = {
    "ddpg": dict(color="black", linestyle=":", linewidth=1.5),
    "ppo": dict(color="#2a7f62", linestyle="-.", linewidth=1.5),
    "brax_ppo": dict(color="#7f7f7f", linestyle="-.", linewidth=1.2),
    # Darker than Brax PPO's grey: the two anchors share a panel, and their dashes alone
    # were hard to tell apart at a figure's size.
    "brax_sac": dict(color="#3f3f3f", linestyle=(0, (5, 1, 1, 1)), linewidth=1.2),
    "random": dict(color="#bbbbbb", linestyle=":", linewidth=1.0),
}


def variant_style(run: Run, fallback_index: int = 0) -> dict:
  """Line style of a run's variant: the paper's conventions, a tab10 cycle otherwise.

  D4PG purple (blue with the mixture-of-Gaussians critic), D3PG orange; N=5 solid, N=1
  dashed; prioritized dark, uniform light; the headline ``d4pg`` variant bold. DDPG dotted
  black.
  """
  if run.algo in _FIXED:
    return dict(_FIXED[run.algo])
  if run.algo in ("d4pg", "d3pg"):
    cfg = run.algo_config
    shades = _PURPLES if run.algo == "d4pg" else _ORANGES
    if cfg.get("critic") == "mixture_of_gaussians":
      shades = _BLUES
    style = dict(color=shades[bool(cfg.get("prioritized", True))],
                 linestyle="--" if int(cfg.get("n_step") or 5) == 1 else "-",
                 linewidth=1.5)
    if run.algo == "d4pg" and run.variant == "d4pg":
      style["linewidth"] = 2.8
    return style
  return dict(color=_OTHER[fallback_index % len(_OTHER)], linestyle="-", linewidth=1.5)


def _status_suffix(runs: Sequence[Run]) -> str:
  unfinished = sorted({r.status for r in runs if not r.finished})
  if not unfinished:
    return ""
  return " (running)" if "running" in unfinished else f" ({', '.join(unfinished)})"


def _line(ax, x, y, **style):
  """``ax.plot``, for a line that may have no finite point (the faint stretch when every seed
  ran to the end): matplotlib raises at draw time on such a line with a fractional
  ``markevery``, and with no point there is nothing to mark."""
  if not np.isfinite(y).any():
    style.pop("markevery", None)
  ax.plot(x, y, **style)


def _panel(ax, groups: dict[str, list[Run]], x_key: str, style_of: Callable,
           legend_of: Callable[[str], str], seed: int = 0):
  """Draws one task: mean over seeds, a 95 % band, and a marker where unfinished runs stop;
  ``legend_of`` names each group's line in the legend."""
  xs = [r.evals(x_key)[0] for rs in groups.values() for r in rs]
  x_max = max((x.max() for x in xs if x.size), default=0.0)
  lo = min((x.min() for x in xs if x.size), default=0.0)
  # The evaluation points themselves join the grid so that a run evaluated once still shows.
  grid = np.unique(np.concatenate([np.linspace(min(lo, 0.0), x_max, GRID_POINTS), *xs]))
  for i, (label, runs) in enumerate(groups.items()):
    style = style_of(runs[0], i)
    curves = [r.evals(x_key) for r in runs]
    ys = np.stack([stats.interpolate(x, y, grid) for x, y in curves])
    mean, band_lo, band_hi, count = stats.curve_band(ys, seed=seed)
    # Where some seeds have stopped, the mean is over fewer of them and can jump; draw that
    # stretch faint rather than hide it (it is where unfinished runs are still going).
    full = np.where(count == len(runs), mean, np.nan)
    _line(ax, grid, full, label=legend_of(label), **style)
    partial = np.where((count > 0) & (count < len(runs)), mean, np.nan)
    edge = np.flatnonzero(count == len(runs))
    if edge.size and edge[-1] + 1 < grid.size:
      partial[edge[-1]] = mean[edge[-1]]  # join the faint stretch onto the solid one
    _line(ax, grid, partial, alpha=0.4, **style)
    ax.fill_between(grid, band_lo, band_hi, color=style["color"], alpha=0.18, linewidth=0)
    for r, (x, y) in zip(runs, curves):
      if not r.finished and x.size:
        ax.plot(x[-1], y[-1], marker="o", markersize=5, color=style["color"],
                markeredgecolor="white", linestyle="none")
  ax.set_xlabel(X_LABELS.get(x_key, x_key))
  if x_key == "actor_steps":
    ax.xaxis.set_major_formatter(matplotlib.ticker.EngFormatter(sep=""))  # 100k, not 100000
  ax.grid(alpha=0.3)


_LOOKALIKE_MARKERS = ("^", "s", "D", "v", "P")
"""Markers for a line whose style another label already has ("o" marks where runs stopped)."""


def _styles(runs: Sequence[Run], label_of: Callable, style_of: Callable) -> dict[str, dict]:
  """One style per label, the same in every panel. Labels that ``style_of`` draws alike (two
  D4PG variants that differ only in batch size or step size, say) keep the first one's line,
  and each later one adds a marker of its own, so that no two lines of a figure look alike."""
  first = {}
  for r in sorted(runs, key=lambda r: (label_of(r), str(r.seed))):
    first.setdefault(label_of(r), r)
  styles, taken = {}, []
  for i, (label, r) in enumerate(first.items()):
    style = style_of(r, i)
    alike = taken.count(style)
    taken.append(style)
    if alike:
      style = {**style, "marker": _LOOKALIKE_MARKERS[(alike - 1) % len(_LOOKALIKE_MARKERS)],
               "markevery": 0.1, "markersize": 5}
    styles[label] = style
  return styles


def return_grid(runs: Sequence[Run], x_key: str, title: str, group_key: str = "variant",
                style_of: Callable | None = None, label_of: Callable | None = None,
                seed: int = 0):
  """One panel per task, one line per group (variant by default), eval return vs ``x_key``."""
  by_task = group_by(runs, "task")
  n = max(len(by_task), 1)
  cols = min(n, 4)
  rows = math.ceil(n / cols)
  fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.2 * rows + 0.8), squeeze=False)
  label_of = label_of or (lambda r: str(getattr(r, group_key)))
  styles = _styles(runs, label_of, style_of or variant_style)
  # The legend is the figure's: a label's status is over all its runs (the dots mark which
  # stopped), so that one stopped in one panel and finished in another is one entry, not two.
  by_label = {label: [r for r in runs if label_of(r) == label] for label in styles}
  legend = {label: label + _status_suffix(rs) for label, rs in by_label.items()}
  handles = {}
  for ax, ((task,), task_runs) in zip(axes.flat, by_task.items()):
    groups: dict[str, list[Run]] = {}
    for r in sorted(task_runs, key=lambda r: (label_of(r), str(r.seed))):
      groups.setdefault(label_of(r), []).append(r)
    _panel(ax, groups, x_key, lambda r, i: styles[label_of(r)], legend.get, seed=seed)
    ax.set_title(task)
    for h, lab in zip(*ax.get_legend_handles_labels()):
      handles.setdefault(lab, h)
  for ax in list(axes.flat)[len(by_task):]:
    ax.set_visible(False)
  axes[0, 0].set_ylabel("evaluation return")
  legend_rows = 0
  if handles:
    ncol = _legend_columns(list(handles), fig.get_figwidth())
    legend_rows = math.ceil(len(handles) / ncol)
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center",
               ncol=ncol, frameon=False, fontsize=8)
  fig.suptitle(title)
  fig.tight_layout(rect=(0, (0.15 + 0.17 * legend_rows) / fig.get_figheight(), 1, 1))
  return fig


def _legend_columns(labels: Sequence[str], width_in: float, most: int = 5) -> int:
  """As many legend columns (up to ``most``) as the longest label lets fit in the figure's
  width: at fontsize 8 a character is about 0.065 in, the line sample and gaps 0.6 in."""
  entry_in = 0.6 + 0.065 * max(len(label) for label in labels)
  return max(1, min(len(labels), most, int(width_in // entry_in)))


# --- layouts ---------------------------------------------------------------------------------

def control_suite(runs: Sequence[Run]) -> list[tuple[str, object]]:
  """The paper's control-suite figure, against wall-clock time and against actor steps."""
  if not runs:
    return []
  return [(f"returns_vs_{k}", return_grid(runs, k, f"Evaluation return vs {X_LABELS[k]}"))
          for k in ("wall_clock_s", "actor_steps")]


def _critic(r: Run) -> str:
  return str(r.algo_config.get("critic", "categorical"))


def critic_comparison(runs: Sequence[Run]) -> list[tuple[str, object]]:
  """Mixture of Gaussians vs categorical D4PG critic, drawn only when both were run."""
  d4pg = [r for r in runs if r.algo == "d4pg"]
  critics = {_critic(r) for r in d4pg}
  if not {"categorical", "mixture_of_gaussians"} <= critics:
    return []
  colours = {"categorical": _PURPLES[True], "mixture_of_gaussians": _BLUES[True],
             "scalar": _ORANGES[True]}
  # One colour per critic; the variants of one critic (ablations, initialisations) apart by
  # their dashes, in name order, so that the headline variant is solid.
  dashes = ("-", "--", ":", "-.")
  by_critic: dict[str, list[str]] = {}
  for v, c in sorted({(r.variant, _critic(r)) for r in d4pg}):
    by_critic.setdefault(c, []).append(v)
  rank = {v: i for vs in by_critic.values() for i, v in enumerate(vs)}
  style = lambda r, i: dict(color=colours.get(_critic(r), _OTHER[i % 10]),
                            linestyle=dashes[rank[r.variant] % len(dashes)], linewidth=1.8)
  fig = return_grid(d4pg, "actor_steps", "D4PG critic: mixture of Gaussians vs categorical",
                    style_of=style, label_of=lambda r: f"{r.variant} [{_critic(r)}]")
  return [("critic_comparison", fig)]


def performance_profile(scores: dict[str, dict[str, np.ndarray]], seed: int = 0):
  """Fraction of runs above each normalised score tau, one line per variant, with CIs."""
  taus = np.linspace(0.0, 1.0, 101)
  fig, ax = plt.subplots(figsize=(5, 3.6))
  for i, (variant, by_task) in enumerate(sorted(scores.items())):
    frac, lo, hi = stats.performance_profile(by_task, taus, n_boot=500, seed=seed)
    colour = _PURPLES[True] if variant == "d4pg" else _OTHER[i % 10]
    ax.plot(taus, frac, label=variant, color=colour)
    ax.fill_between(taus, lo, hi, color=colour, alpha=0.18, linewidth=0)
  ax.set_xlabel("normalised score tau")
  ax.set_ylabel("fraction of runs with score > tau")
  ax.grid(alpha=0.3)
  ax.legend(fontsize=8, frameon=False)
  fig.tight_layout()
  return fig


LAYOUTS: tuple[Callable[[Sequence[Run]], list], ...] = (control_suite, critic_comparison)


def save_figure(fig, out_dir: os.PathLike, name: str,
                svg: bool = True) -> tuple[pathlib.Path, pathlib.Path | None]:
  """Writes ``name``.png, and ``name``.svg if ``svg``, into ``out_dir`` and closes the figure;
  returns both paths (None for an SVG not written)."""
  out_dir = pathlib.Path(out_dir)
  out_dir.mkdir(parents=True, exist_ok=True)
  png = out_dir / f"{name}.png"
  fig.savefig(png, dpi=110, metadata={"Software": None})
  svg_path = out_dir / f"{name}.svg" if svg else None
  if svg_path:
    # A fixed hash salt and no date keep reruns byte-identical. Text stays text: a paper's
    # editor restyles it in the paper's font, and the file is 17-29 % smaller than with
    # every glyph drawn as a path (the committed reports fill the device's transfer).
    with matplotlib.rc_context({"svg.hashsalt": "d4pg-bench", "svg.fonttype": "none"}):
      fig.savefig(svg_path, metadata={"Date": None})
  plt.close(fig)
  return png, svg_path
