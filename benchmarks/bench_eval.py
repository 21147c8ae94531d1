"""bench-eval: what one evaluation costs per task, the harness's program beside a vmap of one.

The harness evaluates between training intervals, outside the training clock but inside a
run's wall time: on one H100 each of finger_turn_hard's evaluations (10 episodes of 1 000
steps) took ~3 s, as long as the 300 k env steps of training between two
(``results/2026-12-24-h100-s50``), so the evaluation grid is a cost a campaign pays. Each row
times one seed's evaluation (``harness.evaluation.evaluate`` of a freshly initialised D4PG's
deterministic policy, ``--envs`` envs, one episode each) in two programs compiled in one
process and run alternately: ``harness.devices.per_seed`` (the call itself on the seed, as
the harness runs it) and a vmap of one seed named ``SEED_AXIS`` (as it ran until session 50).
Both must return the same episode returns; the row says whether they did.

  python -m benchmarks.bench_eval --tasks cartpole_swingup finger_turn_hard --repeats 7 \\
      --out benchmarks/results/eval.json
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
from harness import devices
from harness.evaluation import evaluate
from tasks.registry import check_backend, get_task
from tasks.env import SEED_AXIS, make_env


def programs(task: str, backend: str, envs: int):
  """(arguments, {name: compiled program}) of one seed's evaluation of ``task``."""
  spec = get_task(task)
  env = make_env(spec, backend)
  entry = get_algorithm("d4pg")
  # A small table: an evaluation reads only the policy's parameters.
  config = dataclasses.replace(entry.defaults(spec), num_envs=16, replay_size=10_000,
                               min_replay_size=1_000)
  algo = entry.build(env, config)
  keys = jnp.stack([jax.random.PRNGKey(0)])
  params = jax.vmap(algo.policy_params)(jax.vmap(algo.init)(keys))

  def one(p, k):
    return evaluate(env, algo.policy, p, k, envs)
  compiled = {}
  for name, fn in (("per_seed", devices.per_seed(one)),
                   ("vmap_of_one", jax.vmap(one, axis_name=SEED_AXIS))):
    t = time.perf_counter()
    compiled[name] = (jax.jit(fn).lower(params, keys).compile(), time.perf_counter() - t)
  return (params, keys), compiled


def measure(task: str, backend: str, envs: int, repeats: int) -> dict:
  args, compiled = programs(task, backend, envs)
  returns = {name: np.asarray(jax.block_until_ready(c(*args)).returns)  # first call apart
             for name, (c, _) in compiled.items()}
  times = {name: [] for name in compiled}
  for _ in range(repeats):
    for name, (c, _) in compiled.items():
      t = time.perf_counter()
      jax.block_until_ready(c(*args))
      times[name].append(time.perf_counter() - t)
  med = {name: statistics.median(t) for name, t in times.items()}
  return {"task": task, "backend": backend, "envs": envs, "repeats": repeats,
          "steps": get_task(task).episode_length,
          **{f"{name}_s": med[name] for name in compiled},
          **{f"{name}_compile_s": s for name, (_, s) in compiled.items()},
          "ratio_vmap_of_one": med["vmap_of_one"] / med["per_seed"],
          "returns_equal": bool(np.allclose(returns["vmap_of_one"], returns["per_seed"],
                                            rtol=1e-4, atol=1e-3)),
          "return_mean": float(returns["per_seed"].mean())}


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-eval", description=__doc__.splitlines()[0])
  p.add_argument("--tasks", nargs="+", default=["cartpole_swingup", "finger_turn_hard"])
  p.add_argument("--backend", default="mjx", choices=["mjx", "warp", "brax"])
  p.add_argument("--envs", type=int, default=10, help="eval envs (the harness's eval_envs)")
  p.add_argument("--repeats", type=int, default=7, help="timed calls of each, alternating")
  p.add_argument("--out", default=None, help="JSON file for the results")
  a = p.parse_args(argv)
  try:
    for task in a.tasks:
      check_backend(get_task(task), a.backend)  # fails here, naming the valid choices
  except ValueError as e:
    p.error(str(e))
  if a.envs < 1 or a.repeats < 1:
    p.error("--envs and --repeats must be >= 1")
  rows = []
  command = "python -m benchmarks.bench_eval " + " ".join(argv or sys.argv[1:])
  for task in a.tasks:
    rows.append(measure(task, a.backend, a.envs, a.repeats))
    write(a.out, "bench-eval", rows, command, echo=False)
    r = rows[-1]
    print(f"{task}: per_seed {r['per_seed_s'] * 1e3:.1f} ms, vmap of one "
          f"{r['vmap_of_one_s'] * 1e3:.1f} ms ({r['ratio_vmap_of_one']:.2f}x); returns "
          f"{'equal' if r['returns_equal'] else 'DIFFER'}", file=sys.stderr, flush=True)
  write(a.out, "bench-eval", rows, command)
  return 0


if __name__ == "__main__":
  sys.exit(main())
