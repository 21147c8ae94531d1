"""Provenance recorded in each run's meta.json."""

from __future__ import annotations

import datetime
import importlib.metadata
import pathlib
import platform
import socket
import subprocess

import jax

_PACKAGES = ("d4pg-bench", "jax", "jaxlib", "mujoco", "mujoco-mjx", "playground", "brax",
             "warp-lang", "mujoco-warp", "flax", "optax")


def versions() -> dict[str, str]:
  out = {"python": platform.python_version()}
  for name in _PACKAGES:
    try:
      out[name] = importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
      out[name] = "not installed"
  return out


def git_commit() -> str:
  try:
    # The commit of the code that runs, wherever the command was started from.
    return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                          timeout=5, check=True, cwd=pathlib.Path(__file__).parent
                          ).stdout.strip()
  except (OSError, subprocess.SubprocessError):
    return "unknown"


def device_info() -> dict[str, object]:
  d = jax.devices()[0]
  return {"device": "cpu" if d.platform == "cpu" else d.device_kind,
          "device_platform": d.platform, "device_count": jax.device_count()}


def meta(backend: str) -> dict[str, object]:
  return {"status": "running", "backend": backend, "versions": versions(),
          "git_commit": git_commit(), "host": socket.gethostname(),
          "start_time": datetime.datetime.now(datetime.timezone.utc).isoformat(),
          **device_info()}
