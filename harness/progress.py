"""Progress display: a rich bar on a terminal, plain lines in CI logs."""

from __future__ import annotations

import sys
import time


class Progress:
  def __init__(self, mode: str, total: int, label: str):
    if mode == "auto":
      mode = "bar" if sys.stderr.isatty() else "plain"
    self.mode, self.total, self.label = mode, total, label
    self._bar = None
    if mode == "bar":
      from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress,
                                 TextColumn, TimeRemainingColumn)
      self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(),
                               MofNCompleteColumn(), TextColumn("{task.fields[info]}"),
                               TimeRemainingColumn(), transient=False)
      self._task = self._bar.add_task(label, total=total, info="compiling")
      self._bar.start()
    self._t0 = time.monotonic()

  def update(self, steps: int, info: str, line: bool = False) -> None:
    if self._bar is not None:
      self._bar.update(self._task, completed=min(steps, self.total), info=info)
    elif self.mode == "plain" and line:
      print(f"[{self.label}] {steps}/{self.total} steps  {info}", file=sys.stderr, flush=True)

  def message(self, text: str) -> None:
    if self.mode != "none":
      (self._bar.console.print if self._bar else
       (lambda t: print(t, file=sys.stderr, flush=True)))(f"[{self.label}] {text}")

  def close(self) -> None:
    if self._bar is not None:
      self._bar.stop()
