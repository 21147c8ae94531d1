"""Provenance recorded in each run's meta.json."""

from __future__ import annotations

import datetime
import functools
import importlib.metadata
import os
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


_CODE = pathlib.Path(__file__).parent  # the code that runs, wherever the command started


def _git(*args: str, cwd: pathlib.Path) -> str | None:
  try:
    return subprocess.run(["git", *args], capture_output=True, text=True, timeout=5,
                          check=True, cwd=cwd).stdout.strip()
  except (OSError, subprocess.SubprocessError):
    return None


def git_commit(cwd: pathlib.Path = _CODE) -> str:
  return _git("rev-parse", "HEAD", cwd=cwd) or "unknown"


def git_modified(cwd: pathlib.Path = _CODE) -> list[str] | None:
  """The Python files of the whole repository whose working copy differs from ``git_commit``
  (staged or not): a run made with uncommitted code names it. None when git cannot say."""
  # ":(top)": a plain "*.py" is relative to cwd, this package, and missed every other one.
  out = _git("diff", "--name-only", "HEAD", "--", ":(top)*.py", cwd=cwd)
  return None if out is None else out.splitlines()


# Read once, when the harness is imported with the code it runs: a sweep's later cells run
# the modules its start imported, whatever commits land meanwhile (session 23's sweep named
# commits whose code it never ran).
_RUNNING = {"git_commit": git_commit(), "git_modified": git_modified()}


def running_code() -> dict[str, object]:
  """``git_commit`` and ``git_modified`` of the code this process imported."""
  return dict(_RUNNING)


_VECTOR_ISA = ("fma", "avx", "avx2", "avx512f", "avx512_bf16", "avx512_fp16", "amx_bf16",
               "amx_tile")
"""The vector instruction sets a host may offer, narrowest first: ``reports`` names a host
by the last it has. Which of them matter to a trajectory is not known: capping XLA at AVX2
left one as it was (benchmarks/results/2026-12-19-cpu-s23/, "Reruns")."""


def usable_cores() -> int | None:
  """The cores this process may run on (its affinity mask), not the machine's: under
  ``taskset -c 0`` one, and one core instead of two changed a CPU trajectory."""
  try:
    return len(os.sched_getaffinity(0))
  except AttributeError:  # not Linux
    return os.cpu_count()


def cpu_info(cpuinfo: str) -> dict[str, object]:
  r"""The host CPU's model and which of ``_VECTOR_ISA`` it has, from the text of
  /proc/cpuinfo. Two CPU runs are bit-identical only on hosts that agree here and in
  ``usable_cores`` (session 24: one program's returns differed between hosts of one model
  name, and between one and two cores of one host).

  >>> cpu_info("model name\t: Xeon\nflags\t\t: fpu avx avx2 fma\n")["cpu_isa"]
  ['fma', 'avx', 'avx2']
  """
  fields = dict(line.split(":", 1) for line in cpuinfo.splitlines() if ":" in line)
  fields = {k.strip(): v.strip() for k, v in fields.items()}
  flags = set(fields.get("flags", "").split())
  return {"cpu_model": fields.get("model name") or platform.processor() or "unknown",
          "cpu_isa": [f for f in _VECTOR_ISA if f in flags]}


@functools.cache  # the host does not change under a process; benchmarks ask once per row
def _host_cpu() -> dict[str, object]:
  try:
    text = pathlib.Path("/proc/cpuinfo").read_text()
  except OSError:  # not Linux: no flags to read
    text = ""
  return {**cpu_info(text), "cpu_count": usable_cores()}


def parse_gpu_uuids(text: str) -> list[str]:
  r"""The UUIDs in ``nvidia-smi --query-gpu=uuid --format=csv,noheader``'s output.

  >>> parse_gpu_uuids("GPU-5a1c-01\nGPU-77e0-02\n")
  ['GPU-5a1c-01', 'GPU-77e0-02']
  """
  return [line.strip() for line in text.splitlines() if line.strip().startswith("GPU-")]


@functools.cache  # a tuple: the cached value is shared
def gpu_uuids() -> tuple[str, ...] | None:
  """The visible GPUs' UUIDs (``CUDA_VISIBLE_DEVICES``'s, where set), which tell one machine
  from another of the same card: a report pairs runs by card, and two machines of one card
  differ by 10-30 % (benchmarks/README.md). None where nvidia-smi cannot say."""
  cmd = ["nvidia-smi", "--query-gpu=uuid", "--format=csv,noheader"]
  if os.environ.get("CUDA_VISIBLE_DEVICES"):
    cmd += ["-i", os.environ["CUDA_VISIBLE_DEVICES"]]
  try:
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=10, check=True).stdout
  except (OSError, subprocess.SubprocessError):
    return None
  return tuple(parse_gpu_uuids(out)) or None


def device_info() -> dict[str, object]:
  d = jax.devices()[0]
  return {"device": "cpu" if d.platform == "cpu" else d.device_kind,
          "device_platform": d.platform, "device_count": jax.device_count(),
          "device_uuids": None if d.platform == "cpu" else gpu_uuids(), **_host_cpu()}


def meta(backend: str) -> dict[str, object]:
  return {"status": "running", "backend": backend, "versions": versions(),
          **running_code(), "host": socket.gethostname(),
          "start_time": datetime.datetime.now(datetime.timezone.utc).isoformat(),
          **device_info()}
