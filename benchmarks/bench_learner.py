"""bench-learner: D4PG learner updates/s, and where the full loop's time goes.

1. Learner updates/s at each batch size with prioritized replay on and off, on a full
   replay table (R = 1e6, 51 atoms, default networks): U updates in one jitted scan.
   ``--trace`` adds the scan's device time by scope (sample, gather, update, priorities) and
   how busy the device was: an update launch-bound on small kernels leaves it idle between
   them.
2. One learner step split into its parts at each batch size (``--breakdown``): prioritized
   sampling, the N-step gather, the network update, the whole step; the sampler with the
   search it had before session 36 (``sample_count_search``), for what
   ``replay._first_above`` costs; the draw alone in 2, 3 and 4 levels (``draw_levels_n``,
   ``replay.DRAW_LEVELS``). (The single-cumsum ``searchsorted`` draws of session 6, rolled and
   unrolled, are gone: s38 and s44 measured them at 0.28-0.36 and 0.03-0.06 ms.)
3. The full training iteration at K parallel envs, split into acting (``_act``: simulation,
   the policy, noise, replay insertion), learning (``_learn``: sampling, updates, priority
   writes) and the rest (full - act - learn), at each K and loop batch size. The parts are
   timed as programs of their own, so the rest can come out negative (they cost more apart
   than fused): a bound on the split's resolution, not a share of time. ``--trace`` adds
   the split that has no such bias: the fused iteration's device time by named scope (sim,
   policy, insert, sample, gather, update, priorities, other) from one profiler trace.

``--seeds 1 3`` times the learner rows (the learner as it is) and the loop split for each
number of seeds vmapped in one program, as ``harness.train`` runs a run's seeds: what the
seeds of one program cost one another on a card (rates are per seed, as the harness logs
them; ``samples_per_s`` and ``env_steps_per_s_device`` are the program's, all seeds).

  python -m benchmarks.bench_learner --task cartpole_swingup --backend mjx \
      --batch-sizes 256 512 --num-envs 1024 4096 --out benchmarks/results/learner.json
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import Any, Callable

import jax
import jax.numpy as jnp
import optax

from algorithms.d4pg import replay as replay_lib
from algorithms.d4pg.learner import CriticOutputs, D4PG
from algorithms.d4pg.variants import defaults
from benchmarks.common import timed, write
from benchmarks.trace_split import trace_split
from harness.devices import SEED_AXIS
from tasks import get_task, make_env


def _filled(algo, key):
  """A state whose replay table is full of random transitions, so every item is sampleable."""
  state = jax.jit(algo.init)(key)  # eagerly, the env reset alone takes minutes on a GPU
  r = state.replay
  t, k = r.reward.shape
  ks = jax.random.split(key, 4)
  full = r.replace(
      obs=jax.random.normal(ks[0], r.obs.shape), next_obs=jax.random.normal(ks[1], r.obs.shape),
      action=jax.random.uniform(ks[2], r.action.shape, minval=-1, maxval=1),
      reward=jax.random.uniform(ks[3], r.reward.shape),
      priority=jnp.ones_like(r.priority), num_rows=jnp.int32(t), insert_row=jnp.int32(0))
  return state.replace(replay=full)


def _filled_agent(env, agent=D4PG, **overrides):
  """(agent, its config, a state with a full table): D4PG's defaults for ``env``'s task with
  ``overrides``, built as ``agent`` (the learner or a candidate's subclass) on ``env``."""
  cfg = dataclasses.replace(defaults("d4pg", env.spec), **overrides)
  algo = agent(env, cfg)
  return algo, cfg, _filled(algo, jax.random.PRNGKey(0))


def _env(task, backend):
  return make_env(get_task(task), backend)


def _stacked(state, seeds: int, key):
  """``seeds`` copies of ``state`` on a leading seed axis, each with its own key; 1:
  ``state``. One table for every seed: the draws differ by key, the work per seed does not."""
  if seeds == 1:
    return state
  stacked = jax.tree.map(lambda x: jnp.stack([x] * seeds), state)
  return stacked.replace(key=jax.random.split(key, seeds))


def _seeded(fn, seeds: int):
  """``fn`` over a leading seed axis in one program, as ``harness.devices`` runs a run's
  seeds on one device; 1: ``fn``."""
  return fn if seeds == 1 else jax.vmap(fn, axis_name=SEED_AXIS)


@dataclasses.dataclass(frozen=True)
class _FlatAdam(D4PG):
  """Each network's clip and Adam over its parameters raveled into one vector
  (``optax.flatten``): the same maths in fewer kernels, at the price of a concatenation and
  a split per step."""

  def _optimizers(self):
    return tuple(optax.flatten(o) for o in super()._optimizers())


@dataclasses.dataclass(frozen=True)
class _PerLeafClip(D4PG):
  """The learner before session 6's cuts: optax's clip, a norm reduction per array."""

  def _optimizers(self):
    c = self.config
    return tuple(optax.chain(optax.clip_by_global_norm(c.max_grad_norm), optax.adam(lr))
                 for lr in (c.actor_lr, c.critic_lr))


@dataclasses.dataclass(frozen=True)
class _BehaviourCopy(D4PG):
  """The learner before session 6's cuts: at t_actors = 1 the actors' parameters were a copy
  of the online actor carried beside it, one copy kernel per array per step."""

  def init(self, key):
    state = super().init(key)
    return state.replace(behaviour=state.params.actor)


@dataclasses.dataclass(frozen=True)
class _StackedForward(D4PG):
  """The same losses with each network's forward passes batched into one, a vmap over
  stacked parameters: the actor at (theta, x_tm1) and (theta', x_t); the critic at
  (w, x_tm1, a_tm1), (w', x_t, pi'(x_t)) and (sg w, x_tm1, pi(x_tm1)). A batched matmul per
  layer instead of two or three, at the price of stacking parameters and inputs every step."""

  def _forward(self, params, target, batch):
    sg = jax.lax.stop_gradient
    u = jax.vmap(self.actor_preactivations.apply)(_stack(params.actor, sg(target.actor)),
                                                  jnp.stack([batch.obs_tm1, batch.obs_t]))
    a = jnp.tanh(u)
    out = jax.vmap(self.critic_net.apply)(
        _stack(params.critic, sg(target.critic), sg(params.critic)),
        jnp.stack([batch.obs_tm1, batch.obs_t, batch.obs_tm1]),
        jnp.stack([batch.action_tm1, sg(a[1]), a[0]]))
    return CriticOutputs(*out, u_pi=u[0])  # the stack's three rows


@dataclasses.dataclass(frozen=True)
class _StackedFlat(_StackedForward, _FlatAdam):
  """``stacked_forward`` and ``flat_adam`` together."""


def _stack(*trees):
  return jax.tree.map(lambda *leaves: jnp.stack(leaves), *trees)


@dataclasses.dataclass(frozen=True)
class Candidate:
  """A way to run the learner: the agent class, its config overrides, and XLA options for
  its compile (``jax.stages.Lowered.compile``; the CPU ignores the GPU ones)."""
  agent: type[D4PG] = D4PG
  overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
  compiler_options: dict[str, str] | None = None
  same_maths: bool = True
  """Whether it computes the learner's maths (``tests/test_benchmarks.py`` checks those that
  claim to); False: a bound or a trade, whose learning a training run must show."""


GRAPH_WHILE = {"xla_gpu_enable_command_buffer":
               "FUSION,CUBLAS,CUBLASLT,CUSTOM_CALL,CUDNN,DYNAMIC_SLICE_FUSION,WHILE,CONDITIONAL"}
"""XLA's default command-buffer kinds (``debug_options_flags.cc``) plus WHILE and CONDITIONAL.
By default XLA replays each run of kernels inside the scan's body as a CUDA graph, but the
loop itself stays on the host: one graph launch (or more, split at whatever a graph cannot
hold) per update. With WHILE the whole scan can become one graph whose loop runs on the
device (CUDA conditional nodes), if everything in the body can be captured."""


CANDIDATES = {
    "default": Candidate(),
    "bf16": Candidate(overrides={"compute_dtype": "bfloat16"}, same_maths=False),
    "graph_while": Candidate(compiler_options=GRAPH_WHILE),
    "stacked_forward": Candidate(_StackedForward),
    "stacked_flat": Candidate(_StackedFlat),
    "per_leaf_clip": Candidate(_PerLeafClip),
    "behaviour_copy": Candidate(_BehaviourCopy),
    "flat_adam": Candidate(_FlatAdam),
    "no_clip": Candidate(overrides={"max_grad_norm": None}, same_maths=False),
}
"""Ways to launch fewer kernels (or launch them faster, or make them cheaper) per update,
timed against the learner as it is (issue 3), the newest first, so that a call cut short has
measured them. ``bf16`` computes the networks' layers in bfloat16 (``compute_dtype``): less
memory traffic and the tensor cores' bf16 rate, at bf16's rounding. ``no_clip`` changes the
maths: it bounds what any clip could save. ``per_leaf_clip`` and
``behaviour_copy`` are the learner before the cuts that session 6's H100 trace suggested, to
measure them. Session 6 also timed a periodic target copy against copying every step: the
periodic select is fused into the update, the copy is not (``results/2026-12-14-h100-s6``).
All but ``bf16`` and ``no_clip`` compute the learner's maths (``same_maths``). A candidate
with compiler options gets no trace row: ``trace_split`` compiles without graphs, so its
trace would be the default's."""


LEARNER_SCOPES = ("sample", "gather", "update", "priorities")
"""The named scopes of a learner step (algorithms/d4pg/learner.py)."""


def learner_rate(task, backend, batch, prioritized, updates, replay_size, num_envs,
                 trace=False, candidate="default", seeds=1) -> list[dict]:
  """The learner's updates/s (per seed, ``seeds`` of them vmapped in one program); with
  ``trace``, also a row of its device time and kernels by scope and ``busy_fraction`` (under
  1: the device waits between kernels, i.e. launch-bound). ``candidate`` is one of
  ``CANDIDATES``."""
  c = CANDIDATES[candidate]
  algo, cfg, state = _filled_agent(
      _env(task, backend), c.agent, **{"batch_size": batch, "prioritized": prioritized,
                                       "replay_size": replay_size, "num_envs": num_envs,
                                       **c.overrides})
  state = _stacked(state, seeds, jax.random.PRNGKey(4))
  step = _seeded(algo._learner_step, seeds)
  keys = lambda key: jax.random.split(key, (updates, seeds) if seeds > 1 else updates)

  def learn(state, key):
    return jax.lax.scan(step, state, keys(key))[0]

  compile_s, run_s, _ = timed(learn, state, jax.random.PRNGKey(1),
                              compiler_options=c.compiler_options)
  row = {"part": "learner", "candidate": candidate, "task": task, "batch": batch,
         "prioritized": prioritized, "replay_size": replay_size, "num_envs": num_envs,
         "num_atoms": cfg.num_atoms, "updates": updates, "seeds": seeds}
  rows = [{**row, "compile_s": round(compile_s, 2), "updates_per_s": round(updates / run_s, 1),
           "samples_per_s": round(updates * batch * seeds / run_s)}]
  if trace and c.compiler_options is None:
    key = jax.random.PRNGKey(2)
    rows.append(_traced({**row, "part": "learner_trace"},
                         lambda s: learn(s, key), state, LEARNER_SCOPES,
                         lambda wall_s: {"updates_per_s": round(updates / wall_s, 1)},
                         per=updates))
  return rows


def _count_search(weights, cdf, target):
  """The inverse-CDF search before session 36: the count of cdf <= target, clamped to the last
  positive weight. It can return a zero-weight item where the scan's rounding steps across
  one (``replay._first_above``), so it lives here only, as the baseline of its cost."""
  return jnp.minimum(jnp.sum(cdf <= target, axis=-1), replay_lib._last_positive(weights))


def _with_search(search, draw):
  """``draw`` traced with ``search`` as the replay's inverse-CDF search: the module global is
  swapped only while the jitted caller traces, so the compiled program keeps it."""
  def traced(*args):
    library = replay_lib._first_above
    replay_lib._first_above = search
    try:
      return draw(*args)
    finally:
      replay_lib._first_above = library
  return traced


def breakdown(task, backend, batch, updates, replay_size, num_envs) -> dict:
  """Milliseconds per learner step spent in each part; each part is U calls in one scan."""
  algo, cfg, state = _filled_agent(_env(task, backend), batch_size=batch,
                                   replay_size=replay_size, num_envs=num_envs)
  r, keys = state.replay, jax.random.split(jax.random.PRNGKey(1), updates)
  alpha, beta = cfg.priority_exponent, cfg.importance_exponent
  idx0, w0 = replay_lib.sample_indices(r, keys[0], batch, cfg.n_step, alpha, beta)
  batch0 = replay_lib.gather(r, idx0, cfg.n_step, cfg.discount)

  def over_keys(draw):
    """U draws in a scan, each followed by a priority write as in the learner, so that
    nothing that reads the priorities can be hoisted out of the loop."""
    def run(replay, keys):
      def body(replay, key):
        idx = draw(replay, key)
        return replay_lib.update_priorities(replay, idx, jnp.ones(idx.shape)), None
      return jax.lax.scan(body, replay, keys)[0]
    return run

  def nested(levels):
    def draw(replay, key):
      return replay_lib._nested_draw(replay.priority.reshape(-1) ** alpha, key, batch, levels)[0]
    return draw

  sample = lambda rp, k: replay_lib.sample_indices(rp, k, batch, cfg.n_step, alpha, beta)[0]
  parts = {
      "sample": sample,
      **{f"draw_levels_{n}": nested(n) for n in (2, 3, 4)},
      "sample_count_search": _with_search(_count_search, sample),
      "sample_uniform": lambda rp, k: replay_lib.sample_indices(
          rp, k, batch, cfg.n_step, 0.0, 0.0)[0],
      "priority_write_only": lambda rp, k: jax.random.randint(k, (batch,), 0, replay_size),
  }
  row = {"part": "breakdown", "task": task, "batch": batch, "replay_size": replay_size,
         "updates": updates}
  for name, part in parts.items():
    _, run_s, _ = timed(over_keys(part), r, keys)
    row[f"{name}_ms"] = round(1e3 * run_s / updates, 4)

  def gather(carry, key):
    b = replay_lib.gather(r, jax.random.randint(key, (batch,), 0, replay_size), cfg.n_step,
                          cfg.discount)
    return carry + b.reward_t.sum() + b.obs_t.sum(), None

  _, run_s, _ = timed(lambda ks: jax.lax.scan(gather, 0.0, ks)[0], keys)
  row["gather_ms"] = round(1e3 * run_s / updates, 4)

  def update(state, key):
    return algo._update(state, batch0, w0, key)[0], None

  def step(state, key):
    return algo._learner_step(state, key)[0], None

  for name, fn in (("update", update), ("step", step)):
    _, run_s, _ = timed(lambda s, ks: jax.lax.scan(fn, s, ks)[0], state, keys)
    row[f"{name}_ms"] = round(1e3 * run_s / updates, 4)
  hlo = jax.jit(algo._learner_step).lower(state, keys[0]).compile().as_text()
  row["step_kernels"] = sum(hlo.count(op) for op in (" fusion(", " custom-call(", " while("))
  return row


LOOP_SCOPES = ("sim", "policy", "insert", "sample", "gather", "update", "priorities")
"""The named scopes of a D4PG iteration (tasks/env.py, algorithms/d4pg/learner.py)."""


def loop_agent(task, backend, num_envs, replay_size, batch=None, candidate="default"):
  """(agent, config, full-table state) of the loop measurements, built as ``candidate``;
  batch None: the task's."""
  c = CANDIDATES[candidate]
  overrides = {} if batch is None else {"batch_size": batch}
  return _filled_agent(_env(task, backend), c.agent, num_envs=num_envs,
                       replay_size=replay_size, **overrides, **c.overrides)


def seeded_agent(agent, seeds: int):
  """``loop_agent``'s triple with its state stacked for ``seeds`` seeds (1: ``agent``)."""
  algo, cfg, state = agent
  return algo, cfg, _stacked(state, seeds, jax.random.PRNGKey(5))


def _repeat(fn, iterations):
  """``state -> state`` after ``iterations`` calls of ``fn(state) -> (state, metrics)``."""
  return lambda s: jax.lax.fori_loop(0, iterations, lambda i, s: fn(s)[0], s)


def _traced(row, fn, state, scopes, rate, per) -> dict:
  """``row`` with ``rate(wall_s)``, ``busy_fraction``, and each scope's share of the device
  time of ``fn(state)`` and its kernels per ``per``-th of a call (trace_split), or with the
  error of a trace that failed: a device whose profiler gives no usable trace must not cost
  the measurements still to come."""
  try:
    split = trace_split(fn, state, scopes)
  except Exception as e:  # noqa: BLE001 - recorded in the row
    return {**row, "error": f"{type(e).__name__}: {e}"}
  name = lambda scope: scope or "unscoped"
  kernels = split["kernels"]
  return {**row, **rate(split["wall_s"]), "busy_fraction": round(split["busy_fraction"], 3),
          **{f"{name(k)}_fraction": round(v, 4) for k, v in split["fractions"].items()},
          "kernels": round(sum(kernels.values()) / per, 1),
          **{f"{name(k)}_kernels": round(v / per, 1) for k, v in kernels.items()}}


def loop_trace(task, backend, agent, iterations) -> dict:
  """The fused iteration's device time by scope, from one profiler trace (trace_split)."""
  algo, cfg, state = agent
  row = {"part": "loop_trace", "task": task, "backend": backend, "num_envs": cfg.num_envs,
         "batch": cfg.batch_size, "replay_ratio": cfg.effective_replay_ratio}
  steps = iterations * algo.steps_per_iteration
  return _traced(row, _repeat(algo.train_iteration, iterations), state, LOOP_SCOPES,
                 lambda wall_s: {"env_steps_per_s": round(steps / wall_s)}, per=iterations)


def loop_split(task, backend, agent, iterations, seeds=1) -> dict:
  """The iteration's env steps/s and its split into acting and learning, for ``agent``'s
  state of ``seeds`` seeds (``seeded_agent``) vmapped in one program."""
  algo, cfg, state = agent
  parts = {"full": algo.train_iteration, "act": algo._act, "learn": algo._learn}
  times, compiles = {}, {}
  for name, fn in parts.items():
    compiles[name], times[name], _ = timed(_repeat(_seeded(fn, seeds), iterations), state,
                                           repeats=2)
  steps = iterations * algo.steps_per_iteration
  # Not clamped: on an H100 the two parts timed apart took 1.06-1.30x the fused iteration,
  # and a negative share says this split cannot see the rest, where a 0 would hide it.
  other = times["full"] - times["act"] - times["learn"]
  return {"part": "loop", "task": task, "backend": backend, "num_envs": cfg.num_envs,
          "updates_per_iteration": cfg.updates_per_iteration,
          "replay_ratio": cfg.effective_replay_ratio, "batch": cfg.batch_size, "seeds": seeds,
          "env_steps_per_s": round(steps / times["full"]),
          "env_steps_per_s_device": round(seeds * steps / times["full"]),
          "act_fraction": round(times["act"] / times["full"], 3),
          "learn_fraction": round(times["learn"] / times["full"], 3),
          "other_fraction": round(other / times["full"], 3),
          "compile_s": round(sum(compiles.values()), 1)}


def loop_candidate(task, backend, agent, iterations, candidate) -> dict:
  """The fused iteration's env steps/s built and compiled as ``candidate``, to set beside
  the loop row that ``agent`` (the cell's) measured just before it in the same call."""
  c = CANDIDATES[candidate]
  algo, cfg, state = agent
  if c.agent is not D4PG or c.overrides:  # another learner: its own full table, same cell
    algo, cfg, state = loop_agent(task, backend, cfg.num_envs, cfg.replay_size,
                                  cfg.batch_size, candidate)
  compile_s, run_s, _ = timed(_repeat(algo.train_iteration, iterations), state, repeats=2,
                              compiler_options=c.compiler_options)
  return {"part": "loop_candidate", "candidate": candidate, "task": task, "backend": backend,
          "num_envs": cfg.num_envs, "batch": cfg.batch_size,
          "env_steps_per_s": round(iterations * algo.steps_per_iteration / run_s),
          "compile_s": round(compile_s, 1)}


def _or_error(row: dict, measure: Callable[[], list[dict]]) -> list[dict]:
  """``measure()``'s rows, or ``row`` with the error it raised: a candidate that the compiler
  rejects, or that fails on the device, must not cost the measurements still to come."""
  try:
    return measure()
  except Exception as e:  # noqa: BLE001 - recorded in the row
    return [{**row, "error": f"{type(e).__name__}: {e}"}]


def main(argv=None) -> int:
  p = argparse.ArgumentParser(prog="bench-learner", description=__doc__.splitlines()[0])
  p.add_argument("--task", default="cartpole_swingup")
  p.add_argument("--backend", default="mjx")
  p.add_argument("--batch-sizes", nargs="*", type=int, default=[256, 512],
                 help="learner batch sizes to time (none: only the loop split)")
  p.add_argument("--num-envs", nargs="+", type=int, default=[1024, 4096],
                 help="parallel envs K of each loop split")
  p.add_argument("--learner-num-envs", type=int, default=1024,
                 help="K of the table the learner rows sample from (it sets the table's "
                      "layout, R / K steps per env, not the learner's work)")
  p.add_argument("--replay-size", type=int, default=1_000_000)
  p.add_argument("--updates", type=int, default=500)
  p.add_argument("--iterations", type=int, default=10)
  p.add_argument("--loop-batch-sizes", nargs="+", type=int, default=[None],
                 help="learner batch sizes of the loop split (default: the task's)")
  p.add_argument("--seeds", nargs="+", type=int, default=[1],
                 help="seeds vmapped in one program, for the learner's rows (the learner as "
                      "it is) and each loop split; candidates, breakdown and traces at 1")
  p.add_argument("--skip-loop", action="store_true")
  p.add_argument("--trace", action="store_true",
                 help="also split each learner and loop measurement by named scope, from a "
                      "profiler trace")
  p.add_argument("--candidates", nargs="*", default=None, choices=list(CANDIDATES)[1:],
                 metavar="CANDIDATE",
                 help="also time these CANDIDATES (none named: all), prioritized, at each "
                      "batch size, after the learner as it is")
  p.add_argument("--loop-candidates", nargs="*", default=[], choices=list(CANDIDATES)[1:],
                 metavar="CANDIDATE",
                 help="also time the loop's fused iteration as each of these CANDIDATES, "
                      "after each loop split")
  p.add_argument("--breakdown", action="store_true",
                 help="also split one learner step into its parts at each batch size")
  p.add_argument("--out", default=None)
  a = p.parse_args(argv)
  if min(a.seeds) < 1:
    p.error(f"--seeds must be >= 1, got {min(a.seeds)}")
  rows = []
  command = "python -m benchmarks.bench_learner " + " ".join(argv or sys.argv[1:])
  save = lambda echo=True: write(a.out, "bench-learner", rows, command, echo)

  def record(*new):
    """Rows are written as they come, so a call cut short keeps what it measured."""
    for row in new:
      rows.append(row)
      print(row, file=sys.stderr, flush=True)
    save(echo=False)

  # The learner as it is, then (the prioritized default row is their baseline) the candidates.
  cells = [(p, "default") for p in (True, False)]
  named = (a.candidates or list(CANDIDATES)[1:]) if a.candidates is not None else []
  cells += [(True, c) for c in named]
  for batch in a.batch_sizes:
    for prioritized, candidate in cells:
      measure = lambda seeds=1: learner_rate(a.task, a.backend, batch, prioritized, a.updates,
                                             a.replay_size, a.learner_num_envs,
                                             trace=a.trace and seeds == 1,
                                             candidate=candidate, seeds=seeds)
      if candidate == "default":  # every other row's baseline: its failure ends the run
        for seeds in a.seeds:
          record(*measure(seeds))
      else:
        record(*_or_error({"part": "learner", "candidate": candidate, "task": a.task,
                           "batch": batch}, measure))
  if a.breakdown:
    for batch in a.batch_sizes:
      record(breakdown(a.task, a.backend, batch, a.updates, a.replay_size,
                       a.learner_num_envs))
  if not a.skip_loop:
    for batch in a.loop_batch_sizes:
      for k in a.num_envs:
        # One full table for every part of this cell; the trace, last, donates it.
        agent = loop_agent(a.task, a.backend, k, a.replay_size, batch)
        for seeds in a.seeds:
          record(loop_split(a.task, a.backend, seeded_agent(agent, seeds), a.iterations, seeds))
        for candidate in a.loop_candidates:
          record(*_or_error(
              {"part": "loop_candidate", "candidate": candidate, "task": a.task, "num_envs": k},
              lambda: [loop_candidate(a.task, a.backend, agent, a.iterations, candidate)]))
        if a.trace:  # last: it donates the table
          record(loop_trace(a.task, a.backend, agent, a.iterations))
  save()
  return 0


if __name__ == "__main__":
  sys.exit(main())
