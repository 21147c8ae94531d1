"""bench-ppo-rollout: one PPO iteration's rollout, ours against Brax PPO's, side by side.

On one H100 (``results/2026-12-25-h100-s59``) our PPO ran 0.89-0.92x Brax PPO's env steps/s
on cheetah_run and 0.96x on acrobot_swingup, with the minibatch step within 1-4 % of Brax's
(``bench_ppo_step``): the rest of the gap is outside the epochs, and the rollout (2 048 envs x
480 steps in Playground's configs) is most of that. Here the rollouts are built in one
process at one shape, on the task's Playground env, with Brax's default network sizes (which
Playground's DM Control configs keep) on every side:

* ``ours``: ``PPO._rollout`` (policy, env step, the transitions, the episode metrics) with the
  env's restart "cond", the harness's default: a ``lax.cond`` in every step;
* ``ours_ahead``: the same with restart "ahead": starts drawn ahead and chosen by a ``where``
  in the step, and one refill ``cond`` per rollout;
* ``ours_first``: the same with restart "first", Brax's way: each env back to its own first
  start by a ``where``, no start drawn after the first (a fresh start is dear: cheetah_run's
  settles for 200 physics steps, paid by "cond" and "ahead" once an episode);
* ``brax``: brax 0.14.2's ``ppo.train.training_step`` rollout: a scan of ``num_unrolls``
  ``acting.generate_unroll`` calls on Playground's ``wrap_for_brax_training`` env, whose
  auto-reset is a ``where`` to the episode's first state.

Each row has the compiled program's account (``bench_ppo_step.cost``: fusions; conditionals
and while loops, each a wait for the device at every execution on a GPU) and the time per
rollout over alternating calls, each side carrying its env state from call to call, so
that episodes end and restart as in training: at Playground's 480 steps a rollout, about every
other call ends the envs' 1 000-step episodes, so the rate is taken from the mean (training's),
and the median and the least are kept beside it. The account is of the program's text, not of
what runs: our restart's branch (a reset, with its own solver loop) counts in full though it
runs once an episode, so the times, not the counts, compare the sides.

  python -m benchmarks.bench_ppo_rollout --task cheetah_run --repeats 10 \
      --out benchmarks/results/ppo_rollout.json
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from typing import Any, Callable

import jax

from algorithms.ppo import ppo as ppo_lib
from algorithms.ppo.variants import defaults
from benchmarks import bench_ppo_step
from benchmarks.anchor_brax import check_playground_task, playground_config
from benchmarks.common import write
from tasks import get_task
from tasks.env import make_env
from tasks.spec import TaskSpec


@dataclasses.dataclass(frozen=True)
class Side:
  """A jitted rollout ``fn(carry, key, params) -> (carry, record)``, its first arguments,
  and the env steps one call takes."""
  fn: Callable
  carry: Any
  params: Any
  env_steps: int


def ppo_config(spec: TaskSpec, num_envs: int | None,
               num_unrolls: int | None) -> ppo_lib.PPOConfig:
  """Playground's PPO settings for ``spec`` (``algorithms.ppo.variants.defaults``), acting
  ``num_unrolls`` unrolls in each of ``num_envs`` envs (None: Playground's)."""
  cfg = defaults("ppo", spec)
  num_envs, num_unrolls = num_envs or cfg.num_envs, num_unrolls or cfg.num_unrolls
  # batch_size x num_minibatches / num_envs is the unrolls per env of an iteration.
  return dataclasses.replace(cfg, num_envs=num_envs, batch_size=num_envs,
                             num_minibatches=num_unrolls)


def ours(spec: TaskSpec, cfg: ppo_lib.PPOConfig, restart: str) -> Side:
  algo = ppo_lib.PPO(make_env(spec, "mjx", restart), cfg)
  state = jax.jit(algo.init)(jax.random.PRNGKey(0))

  def rollout(env_state, key, params):
    # The weights and the normaliser are arguments, as in training: constants would fold.
    ppo_params, obs_stats = params
    env_state, record, metrics = algo._rollout(
        state.replace(env_state=env_state, params=ppo_params, obs_stats=obs_stats), key)
    return env_state, (record, metrics)

  return Side(jax.jit(rollout), state.env_state, (state.params, state.obs_stats),
              cfg.num_envs * cfg.rollout_length)


def brax(spec: TaskSpec, cfg: ppo_lib.PPOConfig) -> Side:
  from brax.training import acting
  from brax.training.agents.ppo import networks
  from mujoco_playground import dm_control_suite, wrapper

  settings = playground_config("ppo", spec.source_name, {})
  env = wrapper.wrap_for_brax_training(
      dm_control_suite.load(spec.source_name, config_overrides={"impl": "jax"}),
      episode_length=settings.episode_length, action_repeat=settings.action_repeat)
  net, params, normalizer = bench_ppo_step.brax_networks(spec)
  make_policy = networks.make_inference_fn(net)
  extra_fields = ("truncation", "episode_metrics", "episode_done")

  def rollout(env_state, key, params):
    policy = make_policy(params)

    def unroll(carry, _):
      env_state, key = carry
      key, next_key = jax.random.split(key)
      env_state, data = acting.generate_unroll(env, env_state, policy, key, cfg.unroll_length,
                                               extra_fields=extra_fields)
      return (env_state, next_key), data

    (env_state, _), data = jax.lax.scan(unroll, (env_state, key), (), length=cfg.num_unrolls)
    return env_state, data

  env_state = jax.jit(env.reset)(jax.random.split(jax.random.PRNGKey(0), cfg.num_envs))
  return Side(jax.jit(rollout), env_state, (normalizer, params.policy, params.value),
              cfg.num_envs * cfg.rollout_length * settings.action_repeat)


SIDES = {"ours": lambda spec, cfg: ours(spec, cfg, "cond"),
         "ours_ahead": lambda spec, cfg: ours(spec, cfg, "ahead"),
         "ours_first": lambda spec, cfg: ours(spec, cfg, "first"),
         "brax": brax}


def rollout_times(sides: dict[str, Side], repeats: int) -> dict[str, list[float]]:
  """Seconds per call of each side, the sides alternating so that drift hits all alike; each
  carries its env state on."""
  carries, keys = {}, jax.random.split(jax.random.PRNGKey(3), repeats + 1)
  for name, side in sides.items():  # a first call outside the clock
    carries[name] = jax.block_until_ready(side.fn(side.carry, keys[0], side.params))[0]
  times = {name: [] for name in sides}
  for key in keys[1:]:
    for name, side in sides.items():
      t = time.perf_counter()
      carries[name] = jax.block_until_ready(side.fn(carries[name], key, side.params))[0]
      times[name].append(time.perf_counter() - t)
  return times


def measure(task: str, cfg: ppo_lib.PPOConfig, names: list[str], repeats: int,
            report: Callable[[str], None]) -> list[dict]:
  spec = get_task(task)
  sides, rows, key = {}, [], jax.random.PRNGKey(0)
  for name in names:
    sides[name] = side = SIDES[name](spec, cfg)
    rows.append({"task": task, "side": name, "num_envs": cfg.num_envs,
                 "rollout_length": cfg.rollout_length, "env_steps": side.env_steps,
                 **bench_ppo_step.cost((side.fn, (side.carry, key, side.params)))})
    report(f"{task}: {name} compiled in {rows[-1]['compile_s']} s")
  if repeats:
    times = rollout_times(sides, repeats)
    for row in rows:
      ts = times[row["side"]]
      mean = statistics.fmean(ts)
      row.update(repeats=repeats, mean_ms=round(mean * 1e3, 3),
                 median_ms=round(statistics.median(ts) * 1e3, 3),
                 min_ms=round(min(ts) * 1e3, 3), env_steps_per_s=round(row["env_steps"] / mean))
      report(f"{task}: {row['side']} {row['mean_ms']} ms a rollout on average, "
             f"{row['env_steps_per_s']:,} env steps/s")
    by_side = {row["side"]: row for row in rows}
    if "brax" in by_side:
      for row in rows:
        if row["side"] != "brax":
          row["mean_vs_brax"] = round(row["mean_ms"] / by_side["brax"]["mean_ms"], 3)
  return rows


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-ppo-rollout", description=__doc__.splitlines()[0])
  p.add_argument("--task", default="cheetah_run")
  p.add_argument("--num-envs", type=int, default=None, help="envs (default: Playground's)")
  p.add_argument("--num-unrolls", type=int, default=None,
                 help="unrolls per env in one rollout (default: Playground's)")
  p.add_argument("--sides", nargs="+", choices=list(SIDES), default=list(SIDES))
  p.add_argument("--repeats", type=int, default=10,
                 help="timed rollouts of each side, alternating (0: the compiled cost only)")
  p.add_argument("--out", default=None, help="JSON file for the results")
  a = p.parse_args(argv)
  spec = get_task(a.task)  # an unknown task fails here, naming the valid ones
  if a.repeats < 0 or any(n is not None and n < 1 for n in (a.num_envs, a.num_unrolls)):
    p.error("--num-envs and --num-unrolls must be >= 1, --repeats >= 0")
  try:
    check_playground_task(spec)
  except ValueError as e:
    p.error(str(e))
  cfg = ppo_config(spec, a.num_envs, a.num_unrolls)
  command = "python -m benchmarks.bench_ppo_rollout " + " ".join(argv or sys.argv[1:])
  report = lambda line: print(line, file=sys.stderr, flush=True)
  rows = measure(a.task, cfg, list(dict.fromkeys(a.sides)), a.repeats, report)
  write(a.out, "bench-ppo-rollout", rows, command)
  return 0


if __name__ == "__main__":
  sys.exit(main())
