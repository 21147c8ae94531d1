"""Shared fixtures for the task and harness tests.

Compiling MJX programs dominates these tests on CPU, so these keep it down:

* ``FAST_COMPILE``, XLA's cheapest CPU settings (these tests need correct results, not fast
  code), about halves compile times; ``fast_compile`` compiles a function with them.
* ``compile_cache`` is a persistent XLA cache shared by every harness run of a test module,
  in this process and in the ``d4pg-bench`` subprocesses, so each training program is
  compiled once however many runs (resume, interruption, ...) use it.
* ``lowered_compiles_fast`` gives one test FAST_COMPILE alone (no cache), for a benchmark
  script run end to end; ``fast_compile`` above compiles one function.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import subprocess
import sys

import jax
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]

FAST_COMPILE = {"xla_backend_optimization_level": 0, "xla_llvm_disable_expensive_passes": True,
                "xla_cpu_use_fusion_emitters": False}
"""XLA options for quick compiles of code that runs for a few steps."""
FAST_COMPILE_FLAGS = " ".join(f"--{k}={str(v).lower()}" for k, v in FAST_COMPILE.items())
"""The same, as ``XLA_FLAGS`` for a subprocess."""

_CACHE_FLAGS = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
                "jax_persistent_cache_min_entry_size_bytes", "jax_compilation_cache_max_size")


# The every-task tests (tests/test_tasks.py) are one compile each and independent: xdist
# spreads them over the workers one by one. Every other module keeps its tests on one worker
# (`--dist loadgroup`), so its module fixtures (a trained run, a compile cache) are built once.
_SPREAD = {"test_tasks.py"}


def pytest_collection_modifyitems(items):
  for item in items:
    if item.path.name not in _SPREAD:
      item.add_marker(pytest.mark.xdist_group(item.path.stem))


@pytest.fixture(scope="session")
def fast_compile():
  """``fast_compile(fn, *args)``: ``fn`` jitted and compiled for ``args`` with FAST_COMPILE."""
  def compile_(fn, *args):
    return jax.jit(fn).lower(*args).compile(compiler_options=FAST_COMPILE)
  return compile_


@contextlib.contextmanager
def _patched_lowered_compile():
  """Every ``lower(...).compile()`` made, meanwhile, with FAST_COMPILE under its own options."""
  compile_ = jax.stages.Lowered.compile

  def fast(self, compiler_options=None, **kw):
    return compile_(self, compiler_options={**FAST_COMPILE, **(compiler_options or {})}, **kw)

  with pytest.MonkeyPatch.context() as mp:
    mp.setattr(jax.stages.Lowered, "compile", fast)
    yield


@pytest.fixture
def lowered_compiles_fast():
  """For the test: ``lower(...).compile()``, through which the harness and the benchmark
  scripts compile, with FAST_COMPILE; no compilation cache."""
  with _patched_lowered_compile():
    yield


@pytest.fixture(scope="module")
def compile_cache(tmp_path_factory):
  """For the module: a persistent compilation cache (yields its directory), and the harness's
  own ``lower(...).compile()`` calls made with FAST_COMPILE."""
  from jax.experimental.compilation_cache import compilation_cache as cc
  path = tmp_path_factory.mktemp("xla-cache")
  old = {name: getattr(jax.config, name) for name in _CACHE_FLAGS}
  # No size limit (-1), as in the subprocesses that share the directory: a limit that an
  # earlier in-process train left set would make this process evict, reading the access-time
  # file of every entry, which entries written by a process without a limit lack.
  for name, value in zip(_CACHE_FLAGS, (str(path), 0.0, 0, -1)):
    jax.config.update(name, value)
  cc.reset_cache()
  with _patched_lowered_compile():
    yield path
  for name, value in old.items():
    jax.config.update(name, value)
  cc.reset_cache()


@pytest.fixture(scope="module")
def cli(compile_cache):
  """``cli(*args, **popen_kw)``: runs ``d4pg-bench ARGS`` in a subprocess (CompletedProcess).

  The subprocess compiles with FAST_COMPILE (as XLA_FLAGS) into the module's compilation
  cache; with ``popen=True`` it returns the running ``Popen`` instead of waiting; ``unset``
  names environment variables to leave out, ``extra_env`` adds some.
  """
  env = {**os.environ, "JAX_PLATFORMS": "cpu", "XLA_FLAGS": FAST_COMPILE_FLAGS,
         "JAX_COMPILATION_CACHE_DIR": str(compile_cache),
         "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0",
         "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "0"}

  def run(*args, popen=False, timeout=600, unset=(), extra_env=None):
    cmd = [sys.executable, "-m", "harness.cli", *map(str, args)]
    env_ = {**{k: v for k, v in env.items() if k not in unset}, **(extra_env or {})}
    if popen:
      return subprocess.Popen(cmd, cwd=REPO, env=env_, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    return subprocess.run(cmd, cwd=REPO, env=env_, capture_output=True, text=True,
                          timeout=timeout)
  return run
