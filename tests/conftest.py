"""Shared fixtures for the task and harness tests.

Compiling MJX programs dominates these tests on CPU, so two things keep it down:

* ``fast_compile`` compiles a function with XLA's cheapest CPU settings (smoke tests need
  correct results, not fast code): about half the compile time of the defaults.
* ``compile_cache`` is a persistent XLA cache shared by every harness run of the session,
  in this process and in the ``d4pg-bench`` subprocesses, so each training program is
  compiled once however many runs (resume, interruption, ...) use it.
"""

from __future__ import annotations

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

_CACHE_FLAGS = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
                "jax_persistent_cache_min_entry_size_bytes")


@pytest.fixture(scope="session")
def fast_compile():
  """``fast_compile(fn, *args)``: ``fn`` jitted and compiled for ``args`` with FAST_COMPILE."""
  def compile_(fn, *args):
    return jax.jit(fn).lower(*args).compile(compiler_options=FAST_COMPILE)
  return compile_


@pytest.fixture(scope="session")
def compile_cache(tmp_path_factory):
  """Turns on a persistent compilation cache for the session; yields its directory."""
  from jax.experimental.compilation_cache import compilation_cache as cc
  path = tmp_path_factory.mktemp("xla-cache")
  old = {name: getattr(jax.config, name) for name in _CACHE_FLAGS}
  for name, value in zip(_CACHE_FLAGS, (str(path), 0.0, 0)):
    jax.config.update(name, value)
  cc.reset_cache()
  yield path
  for name, value in old.items():
    jax.config.update(name, value)
  cc.reset_cache()


@pytest.fixture(scope="session")
def cli(compile_cache):
  """``cli(*args, **popen_kw)``: runs ``d4pg-bench ARGS`` in a subprocess (CompletedProcess).

  The subprocess shares the session's compilation cache; with ``popen=True`` it returns the
  running ``Popen`` instead of waiting.
  """
  env = {**os.environ, "JAX_PLATFORMS": "cpu", "JAX_COMPILATION_CACHE_DIR": str(compile_cache),
         "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0",
         "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "0"}

  def run(*args, popen=False, timeout=600):
    cmd = [sys.executable, "-m", "harness.cli", *map(str, args)]
    if popen:
      return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)
  return run
