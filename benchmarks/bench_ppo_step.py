"""bench-ppo-step: one PPO minibatch step, ours against Brax PPO's, compiled side by side.

Issue 4's speed target compares whole training runs, and those compare across processes (on
a GPU often across machines): the spread between them (~20 % on the CI's CPU,
``results/2026-12-20-cpu-s29``) is larger than the gap they were meant to explain. Here both
steps are built in one process on identical data: a minibatch of ``batch_size`` unrolls of
the task's PPO ``unroll_length`` steps, GAE computed inside the loss, one Adam step, Brax's
networks and Playground's settings on both sides. Each row gives what XLA will run (its cost
analysis: floating-point operations and bytes accessed; the fusions of the optimised HLO,
each a kernel launch on a GPU) and the median time over alternating calls.

  python -m benchmarks.bench_ppo_step --task walker_walk --batch-sizes 1024 --repeats 50 \
      --out benchmarks/results/ppo_step.json

Ours is ``PPO._sgd_step`` on ``Unrolls``. Brax's is the body of brax 0.14.2's
``ppo.train.minibatch_step``: ``gradients.loss_and_pgrad`` of ``ppo_losses.compute_ppo_loss``
then Adam, with Brax's observation normaliser applied inside the loss (ours normalises once
per rollout, before the epochs). The data are random, the same for both.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import re
import statistics
import sys
import time
from typing import Any, Callable

import jax
import jax.numpy as jnp

from algorithms.ppo import ppo as ppo_lib
from algorithms.ppo.variants import defaults
from benchmarks.common import write
from tasks import get_task
from tasks.env import make_env
from tasks.spec import TaskSpec

Step = tuple[Callable, tuple[Any, ...]]
"""A jitted step and the arguments it is compiled and timed with."""


def unrolls(key: jax.Array, batch_size: int, length: int, spec: TaskSpec) -> ppo_lib.Unrolls:
  """A minibatch of random time-major [L, B, ...] unrolls, with a time-limit cut in ~0.1 %
  of the steps (the rate of 1000-step episodes)."""
  ks = jax.random.split(key, 5)
  obs = jax.random.normal(ks[0], (length + 1, batch_size, spec.observation_size))
  shape = (length, batch_size)
  return ppo_lib.Unrolls(
      obs=obs[:-1], next_obs=obs[1:],
      raw_action=jax.random.normal(ks[1], shape + (spec.action_size,)),
      log_prob=jax.random.normal(ks[2], shape), reward=jax.random.uniform(ks[3], shape),
      termination=jnp.zeros(shape),
      truncation=(jax.random.uniform(ks[4], shape) < 1e-3).astype(jnp.float32))


def our_ppo(spec: TaskSpec, mb: ppo_lib.Unrolls) -> tuple[ppo_lib.PPO, ppo_lib.PPOParams]:
  """Our PPO with Playground's settings for ``spec``, one minibatch the size of ``mb``, and
  its initial weights."""
  batch_size = mb.log_prob.shape[1]
  cfg = dataclasses.replace(defaults("ppo", spec), num_envs=batch_size, batch_size=batch_size,
                            num_minibatches=1)
  algo = ppo_lib.PPO(make_env(spec, "mjx"), cfg)
  params = ppo_lib.PPOParams(policy=algo._policy_net.init(jax.random.PRNGKey(0), mb.obs[0]),
                             value=algo._value_net.init(jax.random.PRNGKey(1), mb.obs[0]))
  return algo, params


def ours(spec: TaskSpec, mb: ppo_lib.Unrolls) -> Step:
  algo, params = our_ppo(spec, mb)
  step = jax.jit(lambda carry, mb, key: algo._sgd_step(carry, (mb, key)))
  return step, ((params, algo._optimizer.init(params)), mb, jax.random.PRNGKey(2))


def brax_networks(spec: TaskSpec):
  """Brax PPO's networks for ``spec`` (Playground's DM Control configs keep Brax's default
  sizes), their initial weights and an initial observation normaliser: (net, params,
  normaliser)."""
  from brax.training.acme import running_statistics
  from brax.training.agents.ppo import losses, networks

  net = networks.make_ppo_networks(spec.observation_size, spec.action_size,
                                   preprocess_observations_fn=running_statistics.normalize)
  params = losses.PPONetworkParams(policy=net.policy_network.init(jax.random.PRNGKey(0)),
                                   value=net.value_network.init(jax.random.PRNGKey(1)))
  normalizer = running_statistics.init_state(
      jax.ShapeDtypeStruct((spec.observation_size,), jnp.float32))
  return net, params, normalizer


def brax_loss(spec: TaskSpec):
  """Brax PPO's loss with Playground's settings for ``spec``: (loss_fn, params, normaliser),
  loss_fn(params, normaliser, transition, key) -> (loss, metrics)."""
  from brax.training.agents.ppo import losses

  cfg = defaults("ppo", spec)
  net, params, normalizer = brax_networks(spec)
  loss_fn = functools.partial(
      losses.compute_ppo_loss, ppo_network=net, entropy_cost=cfg.entropy_cost,
      discounting=cfg.discount, reward_scaling=cfg.reward_scaling, gae_lambda=cfg.gae_lambda,
      clipping_epsilon=cfg.clipping_epsilon, normalize_advantage=cfg.normalize_advantage,
      vf_coefficient=cfg.value_loss_coefficient)
  return loss_fn, params, normalizer


def brax_transition(mb: ppo_lib.Unrolls):
  """Our time-major unrolls as the batch-major [B, L, ...] ``Transition`` Brax's loss takes."""
  from brax.training import types

  batch_major = lambda x: jnp.swapaxes(x, 0, 1)
  return types.Transition(
      observation=batch_major(mb.obs), action=jnp.tanh(batch_major(mb.raw_action)),
      reward=batch_major(mb.reward), discount=batch_major(1.0 - mb.termination),
      next_observation=batch_major(mb.next_obs),
      extras={"policy_extras": {"raw_action": batch_major(mb.raw_action),
                                "log_prob": batch_major(mb.log_prob),
                                # pi_old's (mu, rho): Brax's loss reports KL(pi || pi_old)
                                "distribution_params": jnp.concatenate(
                                    [batch_major(mb.raw_action)] * 2, axis=-1)},
              "state_extras": {"truncation": batch_major(mb.truncation)}})


def brax(spec: TaskSpec, mb: ppo_lib.Unrolls) -> Step:
  import optax
  from brax.training import gradients

  loss_fn, params, normalizer = brax_loss(spec)
  grad_fn = gradients.loss_and_pgrad(loss_fn, pmap_axis_name=None, has_aux=True)
  optimizer = optax.adam(defaults("ppo", spec).learning_rate)

  def minibatch_step(carry, data, normalizer_params, key):
    optimizer_state, params = carry
    (_, metrics), grads = grad_fn(params, normalizer_params, data, key)
    updates, optimizer_state = optimizer.update(grads, optimizer_state)
    return (optimizer_state, optax.apply_updates(params, updates)), metrics

  return jax.jit(minibatch_step), ((optimizer.init(params), params), brax_transition(mb),
                                   normalizer, jax.random.PRNGKey(2))


SIDES = {"ours": ours, "brax": brax}


def cost(step: Step) -> dict[str, float]:
  """Compile time and XLA's account of the compiled step."""
  fn, args = step
  t = time.perf_counter()
  compiled = fn.lower(*args).compile()
  compile_s = time.perf_counter() - t
  analysis = compiled.cost_analysis()
  analysis = (analysis[0] if isinstance(analysis, list) else analysis) or {}
  hlo = compiled.as_text()
  count = lambda op: len(re.findall(rf"^\s*\S+ = .*?\b{op}\(", hlo, re.M))
  # A conditional or while loop copies its predicate to the host at every execution and
  # waits for the device there (XLA GPU's thunks): the waits a program can have per step.
  return {"compile_s": round(compile_s, 2),
          "gflop": round(analysis.get("flops", 0.0) / 1e9, 4),
          "gbytes_accessed": round(analysis.get("bytes accessed", 0.0) / 1e9, 4),
          "fusions": len(re.findall(r"^\s*\S+ = \S+ fusion\(", hlo, re.M)),
          "instructions": len(re.findall(r"^\s*\S+ = ", hlo, re.M)),
          "conditionals": count("conditional"), "whiles": count("while")}


def step_times(steps: dict[str, Step], repeats: int) -> dict[str, list[float]]:
  """Seconds per call of each step, the sides alternating so drift hits both alike."""
  for fn, args in steps.values():
    jax.block_until_ready(fn(*args))
  times = {name: [] for name in steps}
  for _ in range(repeats):
    for name, (fn, args) in steps.items():
      t = time.perf_counter()
      jax.block_until_ready(fn(*args))
      times[name].append(time.perf_counter() - t)
  return times


def measure(task: str, batch_size: int, repeats: int) -> list[dict]:
  spec = get_task(task)
  length = defaults("ppo", spec).unroll_length
  mb = unrolls(jax.random.PRNGKey(7), batch_size, length, spec)
  steps = {name: build(spec, mb) for name, build in SIDES.items()}
  rows = [{"task": task, "side": name, "batch_size": batch_size, "unroll_length": length,
           **cost(step)} for name, step in steps.items()]
  if repeats:
    times = step_times(steps, repeats)
    for row in rows:
      ts = times[row["side"]]
      row.update(repeats=repeats, median_ms=round(statistics.median(ts) * 1e3, 3),
                 min_ms=round(min(ts) * 1e3, 3))
    rows[0]["median_vs_brax"] = round(rows[0]["median_ms"] / rows[1]["median_ms"], 3)
  return rows


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-ppo-step", description=__doc__.splitlines()[0])
  p.add_argument("--task", default="walker_walk")
  p.add_argument("--batch-sizes", nargs="+", type=int, default=[1024],
                 help="unrolls per minibatch (Playground: 1024)")
  p.add_argument("--repeats", type=int, default=50,
                 help="timed calls of each side, alternating (0: the compiled cost only)")
  p.add_argument("--out", default=None, help="JSON file for the results")
  a = p.parse_args(argv)
  get_task(a.task)  # an unknown task fails here, naming the valid ones
  if min(a.batch_sizes) < 1 or a.repeats < 0:
    p.error("--batch-sizes must be >= 1 and --repeats >= 0")
  rows = []
  command = "python -m benchmarks.bench_ppo_step " + " ".join(argv or sys.argv[1:])
  for batch_size in a.batch_sizes:
    rows += measure(a.task, batch_size, a.repeats)
    write(a.out, "bench-ppo-step", rows, command, echo=False)
    print(*rows[-2:], sep="\n", file=sys.stderr, flush=True)
  write(a.out, "bench-ppo-step", rows, command)
  return 0


if __name__ == "__main__":
  sys.exit(main())
