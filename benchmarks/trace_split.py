"""Where a compiled program's device time goes, by named scope, from one profiler trace.

Timing the parts of a fused program as programs of their own measures something else: apart,
they pay launches and copies that fusion shares (on an H100 the acting and learning parts of
a D4PG iteration took 1.06-1.30x the whole). A trace of the whole program does not have that
problem. Each device event names its HLO instruction (``hlo_op``). The compiled module's
metadata names the ``jax.named_scope`` path each instruction came from. Summing event time by
the outermost scope of interest splits the one program as it ran.

  split = trace_split(step, state, scopes=("sim", "update"), repeats=3)
  split["fractions"]  # {"sim": 0.08, "update": 0.85, "": 0.05, "xla": 0.02}
  split["kernels"]    # {"sim": 41.0, "update": 97.0, ...}: device events per call

``busy_fraction`` is device time over wall time. Below 1, the device waited for the host
(launches, syncs). On a CPU, thunks run on several threads, so it can exceed 1.
"""

from __future__ import annotations

import collections
import gzip
import json
import pathlib
import re
import tempfile
import time
from typing import Any, Callable, Sequence

import jax

UNNAMED = "xla"
"""The scope of instructions that carry no op_name: what XLA inserted itself."""

_NO_GRAPHS = {"xla_gpu_enable_command_buffer": ""}
"""XLA on a GPU replays runs of kernels as CUDA graphs ("command buffers"), and a traced
kernel of a graph names the graph (``hlo_op`` "command_buffer_1"), not its instruction (seen on
an H100 with jax 0.11.2). Compiled without graphs, each kernel names its instruction. Kernel
times are the same either way; launches are not, so ``busy_fraction`` is this compile's."""

_INSTRUCTION = re.compile(r'^\s*(?:ROOT )?%(\S+) = [^\n]*?op_name="([^"]*)"', re.M)


def op_scopes(hlo_text: str, scopes: Sequence[str]) -> tuple[str, dict[str, str]]:
  """(module name, {instruction name: the outermost of ``scopes`` in its op_name path}).

  An instruction whose path has none of ``scopes`` maps to "".
  """
  module = re.match(r"HloModule ([^\s,]+)", hlo_text)
  if module is None:
    raise ValueError("not an HLO module's text (no 'HloModule' header)")
  wanted = set(scopes)
  out = {}
  for name, op_name in _INSTRUCTION.findall(hlo_text):
    out[name] = next((part for part in op_name.split("/") if part in wanted), "")
  return module.group(1), out


def _module_events(events: list[dict], module: str) -> list[dict]:
  """The timed events of ``module``'s instructions: only those on a device's own timeline
  when the trace has one (a GPU's kernels), otherwise (a CPU) every one that names one."""
  devices = {e["pid"] for e in events if e.get("ph") == "M" and e.get("name") == "process_name"
             and "/device:" in str(e.get("args", {}).get("name", ""))}
  timed = [e for e in events if e.get("ph") == "X" and "dur" in e
           and (e.get("args") or {}).get("hlo_module") == module
           and "hlo_op" in (e.get("args") or {})]
  return [e for e in timed if e["pid"] in devices] or timed


def device_time_by_scope(events: list[dict], module: str,
                         scope_of: dict[str, str]) -> dict[str, float]:
  """Seconds of trace ``events`` (Chrome/Perfetto JSON) of ``module`` per scope.

  An instruction with no op_name (XLA's own copies and layout changes) counts under
  ``UNNAMED``.
  """
  seconds = collections.Counter()
  for e in _module_events(events, module):
    seconds[scope_of.get(e["args"]["hlo_op"], UNNAMED)] += e["dur"] * 1e-6
  return dict(seconds)


def kernels_by_scope(events: list[dict], module: str, scope_of: dict[str, str]) -> dict[str, int]:
  """How many device events (on a GPU: kernel launches) of ``module`` each scope had. At
  small batches a step's time is this count times a launch's few microseconds."""
  return dict(collections.Counter(scope_of.get(e["args"]["hlo_op"], UNNAMED)
                                  for e in _module_events(events, module)))


def _trace_events(directory: pathlib.Path) -> list[dict]:
  (path,) = directory.glob("**/perfetto_trace.json.gz")
  data = json.loads(gzip.decompress(path.read_bytes()))
  return data["traceEvents"] if isinstance(data, dict) else data


def _describe(events: list[dict]) -> str:
  """What a trace holds instead, for the error that says it held nothing usable."""
  timed = [e for e in events if e.get("ph") == "X"]
  keys = collections.Counter(k for e in timed for k in (e.get("args") or {}))
  return (f"{len(timed)} timed events; their most common args: "
          f"{', '.join(k for k, _ in keys.most_common(8)) or 'none'}")


def trace_split(fn: Callable[[Any], Any], state: Any, scopes: Sequence[str],
                repeats: int = 3) -> dict[str, Any]:
  """Compiles ``state -> fn(state)`` (same structure) with the state donated, as the harness
  runs its step; runs it ``repeats`` times under the profiler, each on the last one's output;
  and splits its device time by ``scopes``.

  Fractions are of the device time: "" is every other scope, ``UNNAMED`` what XLA added
  with no scope (copies, layout changes). ``kernels`` are device events per call by scope.
  """
  lowered = jax.jit(fn, donate_argnums=0).lower(state)
  compiled = lowered.compile(_NO_GRAPHS if jax.default_backend() == "gpu" else None)
  module, scope_of = op_scopes(compiled.as_text(), scopes)
  state = jax.block_until_ready(compiled(state))  # warm-up, outside the trace
  with tempfile.TemporaryDirectory() as d:
    jax.profiler.start_trace(d, create_perfetto_trace=True)
    try:
      t = time.perf_counter()
      for _ in range(repeats):
        state = compiled(state)
      jax.block_until_ready(state)
      wall_s = (time.perf_counter() - t) / repeats
    finally:
      jax.profiler.stop_trace()
    events = _trace_events(pathlib.Path(d))
  seconds = device_time_by_scope(events, module, scope_of)
  kernels = kernels_by_scope(events, module, scope_of)
  device_s = sum(seconds.values()) / repeats
  if device_s <= 0:
    raise RuntimeError(f"the trace has no device events of {module}; {_describe(events)}")
  return {"wall_s": wall_s, "device_s": device_s, "busy_fraction": device_s / wall_s,
          "fractions": {k: v / repeats / device_s for k, v in sorted(seconds.items())},
          "kernels": {k: v / repeats for k, v in sorted(kernels.items())}}
