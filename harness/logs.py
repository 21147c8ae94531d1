"""The run-directory format: the one contract between the harness and the reports.

A run directory holds

* ``config.json`` -- the fully resolved config, written once before training starts;
* ``meta.json``   -- versions, device, backend, git commit, host, start time and ``status``
  (``running`` | ``finished`` | ``interrupted`` | ``failed``), rewritten atomically;
* ``metrics.jsonl`` -- one JSON object per line, appended as the run goes (schema below);
* ``checkpoints/`` -- written by the harness, never read by reports.

Every ``metrics.jsonl`` line has ``schema_version``, ``actor_steps``, ``learner_steps``,
``wall_clock_s`` (training time only: compilation and evaluation excluded), ``compile_s``
(init, training iteration and evaluation), ``compile_step_s`` (the training iteration's part;
absent from logs before it; both null for a Brax anchor cut off before its compile could be
estimated, whose ``wall_clock_s`` then includes it), ``eval_s`` (cumulative),
``env_steps_per_s`` and ``updates_per_s`` (per seed, over the last logging interval).
Evaluation lines add ``eval_return_mean``, ``eval_return_std`` and ``eval_return_count``;
training losses and statistics appear as ``train/<name>``.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import tempfile
from typing import Any, Iterator

SCHEMA_VERSION = 2
"""2: ``updates_per_s`` per seed, like ``env_steps_per_s``. 1 summed it over the seeds that one
program vmaps; readers turn a version-1 line into version 2 (``_per_seed_updates``)."""
CONFIG, META, METRICS = "config.json", "meta.json", "metrics.jsonl"
REQUIRED_FIELDS = ("schema_version", "actor_steps", "learner_steps", "wall_clock_s")
STATUSES = ("running", "finished", "interrupted", "failed")


class LogFormatError(ValueError):
  """A run directory or log line that does not follow the format; names the file and line."""


def write_atomic(path: os.PathLike, data: bytes) -> None:
  """Writes ``data`` so that a reader sees the old file or the new one, never half."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
  with os.fdopen(fd, "wb") as f:
    f.write(data)
    f.flush()
    os.fsync(f.fileno())
  os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide results from the other users of a machine
  os.replace(tmp, path)


def write_json_atomic(path: os.PathLike, obj: Any) -> None:
  """Writes ``obj`` as JSON, atomically."""
  write_atomic(path, json.dumps(obj, indent=2, sort_keys=True, default=_jsonable).encode())


def json_line(record: dict[str, Any]) -> str:
  """One metrics line (no newline), stamped with the schema version."""
  return json.dumps({"schema_version": SCHEMA_VERSION, **record}, default=_jsonable)


def append_jsonl(path: os.PathLike, record: dict[str, Any]) -> None:
  """Appends one line; a crash mid-write leaves at most a torn last line, which readers skip."""
  with open(path, "a") as f:
    f.write(json_line(record) + "\n")
    f.flush()


def read_json(path: os.PathLike) -> dict[str, Any]:
  path = pathlib.Path(path)
  try:
    return json.loads(path.read_text())
  except FileNotFoundError:
    raise LogFormatError(f"{path}: missing") from None
  except json.JSONDecodeError as e:
    raise LogFormatError(f"{path}:{e.lineno}: not valid JSON ({e.msg})") from None


def read_metrics(path: os.PathLike) -> list[dict[str, Any]]:
  """Reads ``metrics.jsonl``; tolerates a torn last line, rejects any other malformed line."""
  return list(iter_metrics(path))


def iter_metrics(path: os.PathLike) -> Iterator[dict[str, Any]]:
  path = pathlib.Path(path)
  lines = path.read_text().split("\n")
  torn_tail = not lines[-1] == ""  # a complete file ends with a newline
  prev = None
  for i, line in enumerate(lines, start=1):
    if not line.strip():
      continue
    try:
      record = json.loads(line)
    except json.JSONDecodeError as e:
      if torn_tail and i == len(lines):
        return  # the last write was cut short: keep everything before it
      raise LogFormatError(f"{path}:{i}: not valid JSON ({e.msg})") from None
    if not isinstance(record, dict) or any(k not in record for k in REQUIRED_FIELDS):
      raise LogFormatError(f"{path}:{i}: a metrics line needs the fields {', '.join(REQUIRED_FIELDS)}")
    if record["schema_version"] > SCHEMA_VERSION:
      raise LogFormatError(f"{path}:{i}: schema_version {record['schema_version']} is newer "
                           f"than this reader's {SCHEMA_VERSION}")
    upgraded = _per_seed_updates(record, prev) if record["schema_version"] < 2 else record
    prev = record
    yield upgraded


def _per_seed_updates(record: dict[str, Any], prev: dict[str, Any] | None) -> dict[str, Any]:
  """A version-1 line's ``updates_per_s``, per seed: each seed's line holds its own learner
  steps, and the harness logged the rate over the interval since the previous line. Lines
  without learner steps (the Brax anchors', always one seed) keep theirs."""
  if (record.get("updates_per_s") is None or prev is None or record["learner_steps"] is None
      or prev["learner_steps"] is None):
    return record
  seconds = record["wall_clock_s"] - prev["wall_clock_s"]
  if seconds <= 0:
    return record
  return {**record, "updates_per_s": (record["learner_steps"] - prev["learner_steps"]) / seconds}


def is_run_dir(path: os.PathLike) -> bool:
  path = pathlib.Path(path)
  return (path / CONFIG).is_file() and (path / METRICS).is_file()


def find_run_dirs(roots) -> list[pathlib.Path]:
  """Every run directory at or below each root, sorted; a root with none is an error."""
  found = []
  for root in map(pathlib.Path, roots):
    if not root.exists():
      raise LogFormatError(f"{root}: no such file or directory")
    runs = [root] if is_run_dir(root) else sorted(
        p.parent for p in root.rglob(CONFIG) if is_run_dir(p.parent))
    if not runs:
      raise LogFormatError(f"{root}: no run directories (a run has {CONFIG} and {METRICS})")
    found.extend(runs)
  return sorted(set(found))


def _jsonable(x: Any) -> Any:
  if hasattr(x, "item"):
    x = x.item()
    return None if isinstance(x, float) and not math.isfinite(x) else x
  if hasattr(x, "tolist"):
    return x.tolist()
  if isinstance(x, (set, tuple)):
    return list(x)
  if isinstance(x, pathlib.Path):
    return str(x)
  raise TypeError(f"not JSON serialisable: {type(x).__name__}")
