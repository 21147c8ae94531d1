"""Shared pieces of the benchmarks: timing with compilation apart, result files."""

from __future__ import annotations

import datetime
import json
import pathlib
import sys
import time
from typing import Any, Callable

import jax

from harness.meta import device_info, running_code, versions


def timed(fn: Callable, *args, repeats: int = 3,
          compiler_options: dict[str, str] | None = None) -> tuple[float, float, Any]:
  """(compile_s, best run_s, output) of jitted ``fn``, compiled with ``compiler_options``
  (XLA debug options); compilation is never in run_s."""
  t = time.perf_counter()
  compiled = jax.jit(fn).lower(*args).compile(compiler_options)
  compile_s = time.perf_counter() - t
  out = jax.block_until_ready(compiled(*args))  # warm-up
  best = float("inf")
  for _ in range(repeats):
    t = time.perf_counter()
    out = jax.block_until_ready(compiled(*args))
    best = min(best, time.perf_counter() - t)
  return compile_s, best, out


def header(command: str) -> dict[str, Any]:
  return {"command": command, "date": datetime.date.today().isoformat(),
          **running_code(), "versions": versions(), **device_info()}


def write(path: str | None, name: str, rows: list[dict], command: str,
          echo: bool = True) -> None:
  """Writes ``rows`` with provenance as JSON (and prints them) so a number can be re-run.

  Benchmarks call it after every row with ``echo=False``, so a run cut short by its time
  limit keeps the rows it measured."""
  record = {**header(command), "rows": rows}
  text = json.dumps(record, indent=2)
  if echo:
    print(text)
  if path:
    p = pathlib.Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
  sys.stdout.flush()
