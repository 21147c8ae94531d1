"""bench-sim: raw simulator throughput, the ceiling of every training loop.

Env steps/s with uniform random actions inside one jitted ``lax.scan`` (automatic restarts
included), per task, backend, batch size and way of restarting (``tasks.env.RESTARTS``);
compile time and set-up (building the env and its jitted reset) are reported apart. With
restart "ahead" the env draws new starts (``BatchedEnv.refill``, one ``lax.cond``) every
``--refill-every`` steps, as an algorithm does once per unroll: 1 is a ``cond`` at every
step, as D4PG's default ``unroll_length`` of 1 has; 0, once per scan. Restart "cond" has a
``cond`` in every step, which on a GPU waits for the device each time.

  python -m benchmarks.bench_sim --tasks cartpole_swingup cheetah_run --backends mjx warp \
      --batch-sizes 1024 4096 8192 --steps 200 --restarts cond ahead --refill-every 0 1 \
      --out benchmarks/results/sim.json
"""

from __future__ import annotations

import argparse
import sys
import time

import jax

from benchmarks.common import timed, write
from tasks import get_task, make_env
from tasks.env import RESTARTS


def rollout_fn(env, batch: int, steps: int, refill_every: int | None = None):
  every = refill_every or steps

  def run(state, key):
    def step(state, key):
      action = jax.random.uniform(key, (batch, env.spec.action_size), minval=-1, maxval=1)
      state, result = env.step(state, action)
      return state, result.reward.mean()

    def unroll(state, keys):
      state, rewards = jax.lax.scan(step, state, keys)
      return env.refill(state), rewards

    keys = jax.random.split(key, steps)
    return jax.lax.scan(unroll, state, keys.reshape((steps // every, every) + keys.shape[1:]))
  return run


def measure(task: str, backend: str, batch: int, steps: int, restart: str = "cond",
            refill_every: int | None = None) -> dict:
  """One row; ``refill_every`` env steps between refills (None: once per scan)."""
  t = time.perf_counter()
  env = make_env(get_task(task), backend, restart)
  # Jitted: run eagerly, a reset dispatches and compiles each of the physics' thousands of
  # primitives on its own, again for every batch size: 35 s per size on 2 CPU cores, and on
  # an H100 cartpole at 8192 had not finished after 140 s.
  reset = jax.jit(env.reset, static_argnums=1)
  state = jax.block_until_ready(reset(jax.random.PRNGKey(0), batch))
  setup_s = time.perf_counter() - t
  compile_s, run_s, _ = timed(rollout_fn(env, batch, steps, refill_every), state,
                              jax.random.PRNGKey(1))
  return {"task": task, "backend": backend, "batch": batch, "steps": steps,
          "restart": restart, "refill_every": refill_every,
          "setup_s": round(setup_s, 2), "compile_s": round(compile_s, 2),
          "run_s": round(run_s, 6),  # tiny CPU smoke runs take under 1 ms
          "env_steps_per_s": round(batch * steps / run_s)}


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-sim", description=__doc__.splitlines()[0])
  p.add_argument("--tasks", nargs="+", default=["cartpole_swingup"])
  p.add_argument("--backends", nargs="+", default=["mjx"])
  p.add_argument("--batch-sizes", nargs="+", type=int, default=[1024, 4096, 8192])
  p.add_argument("--steps", type=int, default=100, help="env steps per env in the scan")
  p.add_argument("--restarts", nargs="+", choices=RESTARTS, default=["cond"],
                 help="ways of restarting done envs (tasks/env.py)")
  p.add_argument("--refill-every", nargs="+", type=int, default=[0],
                 help="with restart ahead: env steps between refills of the starts, each a "
                      "divisor of --steps (1: a cond at every step; 0: once per scan)")
  p.add_argument("--out", default=None, help="JSON file for the results")
  a = p.parse_args(argv)
  if a.steps < 1:
    p.error(f"--steps must be >= 1, got {a.steps}")
  bad = [r for r in a.refill_every if r < 0 or (r and a.steps % r)]
  if bad:
    p.error(f"--refill-every must be 0 or a divisor of --steps ({a.steps}), got {bad}")
  # "cond" never refills (every step restarts in its own cond), so it has one cell.
  ahead = [e or a.steps for e in a.refill_every]
  cells = [(r, every) for r in a.restarts for every in (ahead if r == "ahead" else [None])]
  rows = []
  command = "python -m benchmarks.bench_sim " + " ".join(argv or sys.argv[1:])
  save = lambda echo=True: write(a.out, "bench-sim", rows, command, echo)
  for task in a.tasks:
    for backend in a.backends:
      for batch in a.batch_sizes:
        for restart, every in cells:
          try:
            row = measure(task, backend, batch, a.steps, restart, every)
          except Exception as e:  # keep measuring the rest; the failure is part of the table
            row = {"task": task, "backend": backend, "batch": batch, "restart": restart,
                   "refill_every": every, "error": str(e)[:300]}
          print(row, file=sys.stderr, flush=True)
          rows.append(row)
          save(echo=False)
  save()
  return 0


if __name__ == "__main__":
  sys.exit(main())
