"""bench-eval: what one evaluation costs per task, alone, in a batch, and under a vmap of one.

The harness evaluates between training intervals, outside the training clock but inside a
run's wall time: on one H200 each of finger_turn_hard's evaluations (10 episodes of 1 000
steps) took ~2.7 s and walker_walk's ~6.5 s, about as long as the 300 k env steps of training
between two or longer (``results/2026-12-24-h200-s51``), so the evaluation grid is a cost a
campaign pays. Each row times one seed's evaluation (``harness.evaluation.evaluate`` of a
freshly initialised D4PG's deterministic policy, ``--envs`` envs, one episode each) in three
programs compiled in one process and run alternately: the harness's (``harness.train.
eval_program``) on one policy (``per_seed`` in the rows, as in session 50's), the same on
``--batch`` policies in one call (``batch``: the harness at ``eval_batch``), and a vmap of one
seed named ``SEED_AXIS`` (``vmap_of_one``: as the harness ran until session 50). All
must return the same episode returns; the row says whether they did. ``batch_ratio`` is the
batch's time over ``--batch`` evaluations one at a time: what ``eval_batch`` saves.

  python -m benchmarks.bench_eval --tasks cartpole_swingup finger_turn_hard --repeats 7 \
      --batch 5 --out benchmarks/results/eval.json
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.registry import get_algorithm
from benchmarks.common import write
from harness import train
from harness.evaluation import evaluate
from tasks.registry import check_backend, get_task
from tasks.env import SEED_AXIS, make_env


def _quiet(_: str) -> None:
  """The default ``log``: says nothing."""


def programs(task: str, backend: str, envs: int, batch: int, log=_quiet):
  """({name: arguments}, {name: (compiled program, compile seconds)}) of one seed's
  evaluation of ``task``; ``log`` hears of each compile as it ends."""
  spec = get_task(task)
  env = make_env(spec, backend)
  entry = get_algorithm("d4pg")
  # A small table: an evaluation reads only the policy's parameters.
  config = dataclasses.replace(entry.defaults(spec), num_envs=16, replay_size=10_000,
                               min_replay_size=1_000)
  algo = entry.build(env, config)
  keys = jnp.stack([jax.random.PRNGKey(0)])
  params = jax.vmap(algo.policy_params)(jax.vmap(algo.init)(keys))
  harness = train.eval_program(env, algo, envs)
  one = jax.jit(jax.vmap(lambda p, k: evaluate(env, algo.policy, p, k, envs),
                         axis_name=SEED_AXIS))
  batched = (jax.tree.map(lambda x: jnp.stack([x] * batch), params), jnp.stack([keys] * batch))
  args = {"per_seed": (jax.tree.map(lambda x: x[None], params), keys[None]),
          "batch": batched, "vmap_of_one": (params, keys)}
  compiled = {}
  for name, fn in (("per_seed", harness), ("batch", harness), ("vmap_of_one", one)):
    t = time.perf_counter()
    compiled[name] = (fn.lower(*args[name]).compile(), time.perf_counter() - t)
    log(f"{task}: {name} compiled in {compiled[name][1]:.1f} s")
  return args, compiled


def _returns(name: str, result) -> np.ndarray:
  """[seeds = 1, envs] of one evaluation; a batch's are its first policy's (all alike)."""
  r = np.asarray(result.returns)
  return r if name == "vmap_of_one" else r[0]


def measure(task: str, backend: str, envs: int, repeats: int, batch: int, log=_quiet) -> dict:
  """One row: the three programs' median times over ``repeats`` alternating calls. ``log``
  hears of each compile and each round of calls as it ends, so that a run cut short (a GPU
  call's limit) still leaves its times in the log."""
  args, compiled = programs(task, backend, envs, batch, log)
  results = {name: jax.block_until_ready(c(*args[name]))  # first call apart
             for name, (c, _) in compiled.items()}
  returns = {name: _returns(name, r) for name, r in results.items()}
  batch_alike = np.asarray(results["batch"].returns)
  times = {name: [] for name in compiled}
  for i in range(repeats):
    for name, (c, _) in compiled.items():
      t = time.perf_counter()
      jax.block_until_ready(c(*args[name]))
      times[name].append(time.perf_counter() - t)
    log(f"{task}: round {i + 1}/{repeats}: "
        + ", ".join(f"{name} {t[-1] * 1e3:.1f} ms" for name, t in times.items()))
  med = {name: statistics.median(t) for name, t in times.items()}
  # Float rounding, which differs between the programs, grows over 1 000 steps of physics: on
  # a CPU walker_walk's episodes of 10-23 came out up to 0.016 apart (session 51).
  def close(a, b):
    return np.allclose(a, b, rtol=1e-3, atol=0.05)
  equal = (all(close(returns[name], returns["per_seed"]) for name in returns)
           and close(batch_alike, batch_alike[:1]))
  return {"task": task, "backend": backend, "envs": envs, "repeats": repeats,
          "steps": get_task(task).episode_length, "batch": batch,
          **{f"{name}_s": med[name] for name in compiled},
          **{f"{name}_compile_s": s for name, (_, s) in compiled.items()},
          "ratio_vmap_of_one": med["vmap_of_one"] / med["per_seed"],
          "batch_ratio": med["batch"] / (batch * med["per_seed"]),
          "returns_equal": bool(equal),
          "return_mean": float(returns["per_seed"].mean())}


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-eval", description=__doc__.splitlines()[0])
  p.add_argument("--tasks", nargs="+", default=["cartpole_swingup", "finger_turn_hard"])
  p.add_argument("--backend", default="mjx", choices=["mjx", "warp", "brax"])
  p.add_argument("--envs", type=int, default=10, help="eval envs (the harness's eval_envs)")
  p.add_argument("--repeats", type=int, default=7, help="timed calls of each, alternating")
  p.add_argument("--batch", type=int, default=5,
                 help="policies evaluated in one call (the harness's eval_batch)")
  p.add_argument("--out", default=None, help="JSON file for the results")
  a = p.parse_args(argv)
  try:
    for task in a.tasks:
      check_backend(get_task(task), a.backend)  # fails here, naming the valid choices
  except ValueError as e:
    p.error(str(e))
  if a.envs < 1 or a.repeats < 1 or a.batch < 2:
    p.error("--envs and --repeats must be >= 1, --batch >= 2")
  rows = []
  command = "python -m benchmarks.bench_eval " + " ".join(argv or sys.argv[1:])
  for task in a.tasks:
    rows.append(measure(task, a.backend, a.envs, a.repeats, a.batch,
                        log=lambda m: print(m, file=sys.stderr, flush=True)))
    write(a.out, "bench-eval", rows, command, echo=False)
    r = rows[-1]
    print(f"{task}: per_seed {r['per_seed_s'] * 1e3:.1f} ms, {a.batch} in one call "
          f"{r['batch_s'] * 1e3:.1f} ms ({r['batch_ratio']:.2f}x of one at a time), vmap of "
          f"one {r['vmap_of_one_s'] * 1e3:.1f} ms ({r['ratio_vmap_of_one']:.2f}x); returns "
          f"{'equal' if r['returns_equal'] else 'DIFFER'}", file=sys.stderr, flush=True)
  write(a.out, "bench-eval", rows, command)
  return 0


if __name__ == "__main__":
  sys.exit(main())
