"""One batched, pure environment interface over MJX, MuJoCo Warp and Brax.

``make_env(spec, backend)`` returns a ``BatchedEnv`` whose ``reset(key, num_envs)`` and
``step(state, action)`` are pure JAX functions (jit / vmap / scan friendly). Time limits are
handled here, not by the backend, so every backend reports the same two signals:

* ``termination``: the MDP reached a terminal state (a Brax walker fell); do not bootstrap.
* ``truncation``: the episode hit ``spec.episode_length``; bootstrap from ``final_obs``.

A step whose physics went non-finite (a simulator blow-up) is a termination with its
observation zeroed and its reward 0, and is counted in ``nonfinite``: a NaN stored in replay
would reach the target network, where discount 0 times NaN is still NaN, and poison every
update after it. An observation past ``MAX_OBS`` counts as blown up too: a blow-up passes
through huge finite values on its way to inf, and those turn a layer norm NaN (``MAX_OBS``).

Done envs restart automatically inside ``step``, in one of three ways (``RESTARTS``):

* ``"cond"`` (the default): fresh starts are computed on the steps where some env is done,
  under a ``lax.cond`` over the batch (for DM Control, once per 1000 steps).
* ``"ahead"``: each env restarts from a start drawn ahead of time (``EnvState.next_start``),
  chosen with a ``where`` as Brax's auto-reset does, and ``refill`` draws the used starts
  again under one ``cond``. ``step`` then has no ``cond``: on a GPU, XLA runs each executed
  ``cond`` by copying its predicate to the host and waiting for the device
  (``ConditionalThunk``), so ``"cond"`` waits at every step. The ``where`` copies the whole
  physics state at every step instead. Which costs less depends on the card and the task
  (``benchmarks/bench_sim.py --restarts cond ahead``). An env that ends twice between two
  refills restarts from the same start twice: a valid start each time (Brax's auto-reset
  restarts each env from one cached start for the whole run).
* ``"first"``: each env restarts from its own first start, for the whole run, chosen by the
  same ``where``; no start is drawn after ``reset``. This is the training auto-reset of Brax
  and MuJoCo Playground (``wrap_for_brax_training``, ``full_reset=False``), which Playground
  keeps because a fresh start costs wall-clock: cheetah_run's settles the body for 200
  physics steps, on a CPU the time of 120-160 env steps of 128 envs
  (``benchmarks/results/2026-12-25-cpu-s59``), paid by "cond" and "ahead" once an episode
  (every 1 000 steps). The run's episodes then start from the K envs' first starts only.

The algorithms call ``refill`` once per unroll, after their scan of steps (with ``"cond"`` and
``"first"`` it does nothing). Under ``jax.vmap`` a batched predicate would turn either
``cond`` into a ``select`` that computes starts every time; a vmap over seeds named
``SEED_AXIS``, or over policy snapshots named ``SNAPSHOT_AXIS``, keeps it a ``cond``
(decided over all of them, each one's own envs and RNG untouched unless they need starts).
Under any vmap, mjx and brax reset and step all the seeds' envs as one batch of S K
(``_vmap_envs``).
"""

from __future__ import annotations

import contextlib
import functools
import importlib
from typing import Any, Callable

import flax.struct
import jax
import jax.numpy as jnp

from tasks.registry import check_backend, choose
from tasks.spec import TaskSpec


MAX_OBS = 1e10
"""MuJoCo's ``mjMAXVAL``: ``mj_checkVel`` and ``mj_checkAcc`` take a state past it for diverged
and reset it. Its square is still finite in float32 (< 3.4e38); a D4PG update on observations
of 1e10 is finite, one on 1e22 NaN: a layer norm's variance E[x^2] - E[x]^2 becomes inf - inf
(tests/test_d4pg.py)."""

RESTARTS = ("cond", "ahead", "first")
"""How done envs restart (the module docstring); ``make_env``'s ``restart``."""

SEED_AXIS = "seeds"
"""Name that callers give a ``jax.vmap`` over independent seeds (see the module docstring)."""

SNAPSHOT_AXIS = "snapshots"
"""Name that callers give a ``jax.vmap`` over policy snapshots evaluated in one program
(``harness.train.eval_program``): independent episodes, as seeds are."""

INDEPENDENT_AXES = (SEED_AXIS, SNAPSHOT_AXIS)
"""The named vmaps whose members run their envs independently: the restart decides over them."""


def _any_over_independent(flag: jax.Array) -> jax.Array:
  """``flag`` OR-ed over each bound axis of ``INDEPENDENT_AXES``, so the predicate is unbatched.

  Under an unnamed vmap the restart's ``select`` would compute fresh starts at every step:
  cheetah_run's start settles the body for 200 physics steps, so five snapshots evaluated so
  took 189 s on an H100, a single one 1.4 s (benchmarks/results/2026-12-25-h100-s55/).
  """
  flag = flag.astype(jnp.int32)
  for axis in INDEPENDENT_AXES:
    try:
      flag = jax.lax.pmax(flag, axis)
    except NameError:  # not under that vmap
      pass
  return flag > 0


@flax.struct.dataclass
class EnvState:
  """State of ``num_envs`` environments."""
  physics: Any
  """The backend's own per-env state pytree (leading axis: env)."""
  obs: jax.Array
  """[B, |X|] observation the agent acts on (already reset where the last step ended)."""
  episode_step: jax.Array
  """[B] int32 agent steps taken in the current episode."""
  episode_return: jax.Array
  """[B] undiscounted return accumulated in the current episode."""
  key: jax.Array
  """RNG for the starts to come."""
  next_start: Any = None
  """With restart "ahead" or "first": the backend state each env restarts from when its
  episode ends."""
  start_used: jax.Array | None = None
  """With restart "ahead": [B] 1.0 where the env restarted from ``next_start`` since it was
  drawn (``refill``)."""


@flax.struct.dataclass
class StepResult:
  """What one batched step returns, beside the new state. All leading axes: [B]."""
  reward: jax.Array
  termination: jax.Array
  """1.0 where the MDP terminated (no bootstrap)."""
  truncation: jax.Array
  """1.0 where the time limit cut the episode (bootstrap from ``final_obs``)."""
  final_obs: jax.Array
  """[B, |X|] the true observation after this step, before any automatic reset."""
  episode_return: jax.Array
  """Return of the episode that ended here (valid where done)."""
  episode_length: jax.Array
  """Length of the episode that ended here (valid where done)."""
  nonfinite: jax.Array
  """1.0 where the physics produced a non-finite reward, or an observation past ``MAX_OBS``
  or non-finite (then a termination)."""

  @property
  def done(self) -> jax.Array:
    return jnp.maximum(self.termination, self.truncation)


@flax.struct.dataclass
class BatchedEnv:
  """A task on one backend, as pure batched functions."""
  spec: TaskSpec = flax.struct.field(pytree_node=False)
  backend: str = flax.struct.field(pytree_node=False)
  _reset_one: Callable = flax.struct.field(pytree_node=False)
  _step_one: Callable = flax.struct.field(pytree_node=False)
  restart: str = flax.struct.field(pytree_node=False, default="cond")
  """How done envs restart: one of ``RESTARTS`` (the module docstring)."""

  def _over_envs(self, fn: Callable) -> Callable:
    # The one place that decides which backends merge seeds into the env batch (`_vmap_envs`).
    return _vmap_envs(fn, merge_outer=self.backend != "warp")

  def reset(self, key: jax.Array, num_envs: int) -> EnvState:
    """``num_envs`` fresh episodes. With restart "ahead", each env's first restart is from its
    own first start, as none was drawn ahead yet (``start_used`` 1: ``refill`` draws them);
    with "first", every restart is."""
    key, sub = jax.random.split(key)
    physics = self._over_envs(self._reset_one)(jax.random.split(sub, num_envs))
    state = EnvState(physics=physics, obs=physics.obs,
                     episode_step=jnp.zeros(num_envs, jnp.int32),
                     episode_return=jnp.zeros(num_envs, jnp.float32), key=key)
    if self.restart != "cond":
      state = state.replace(next_start=physics)
    if self.restart == "ahead":
      state = state.replace(start_used=jnp.ones(num_envs, jnp.float32))
    return state

  def step(self, state: EnvState, action: jax.Array) -> tuple[EnvState, StepResult]:
    # The scope names this work in profiles (benchmarks/trace_split.py); no numeric effect.
    with jax.named_scope("sim"):
      return self._step(state, action)

  def _step(self, state: EnvState, action: jax.Array) -> tuple[EnvState, StepResult]:
    action = jnp.clip(action, -1.0, 1.0)
    physics = self._over_envs(self._step_one)(state.physics, action)
    reward = physics.reward.astype(jnp.float32)
    # NaN compares false, so the bound catches it too.
    finite = jnp.all(jnp.abs(physics.obs) <= MAX_OBS, axis=-1) & jnp.isfinite(reward)
    obs = jnp.where(finite[:, None], physics.obs, 0.0)
    reward = jnp.where(finite, reward, 0.0)
    termination = ((physics.done > 0) | ~finite).astype(jnp.float32)
    episode_step = state.episode_step + 1
    truncation = (episode_step >= self.spec.episode_length).astype(jnp.float32)
    truncation = truncation * (1.0 - termination)
    episode_return = state.episode_return + reward
    done = jnp.maximum(termination, truncation)
    result = StepResult(reward=reward, termination=termination, truncation=truncation,
                        final_obs=obs, episode_return=episode_return,
                        episode_length=episode_step, nonfinite=(~finite).astype(jnp.float32))
    state = state.replace(physics=physics, obs=obs, episode_step=episode_step,
                          episode_return=episode_return)
    if self.restart != "cond":
      state = _restart(state, done, state.next_start)
      if self.restart == "ahead":  # "first" never draws again: nothing to mark
        state = state.replace(start_used=jnp.maximum(state.start_used, done))
    else:
      state = jax.lax.cond(_any_over_independent(jnp.any(done > 0)), self._reset_done,
                           lambda s, d: s, state, done)
    return state, result

  def _reset_done(self, state: EnvState, done: jax.Array) -> EnvState:
    key, fresh = self._draw(state.key, done)
    return _restart(state, done, fresh).replace(key=key)

  def refill(self, state: EnvState) -> EnvState:
    """With restart "ahead", fresh starts for the envs that used theirs, under one ``cond``
    (one wait for the device on a GPU, for a whole unroll of steps); else ``state``."""
    if self.restart != "ahead":
      return state
    used = state.start_used > 0
    return jax.lax.cond(_any_over_independent(jnp.any(used)), self._draw_starts, lambda s, u: s,
                        state, used)

  def _draw_starts(self, state: EnvState, used: jax.Array) -> EnvState:
    key, fresh = self._draw(state.key, used)
    return state.replace(next_start=_where_per_env(used, fresh, state.next_start),
                         start_used=jnp.zeros_like(state.start_used), key=key)

  def _draw(self, key: jax.Array, needed: jax.Array) -> tuple[jax.Array, Any]:
    """(the key after, a fresh start for every env), for the envs flagged ``needed``."""
    next_key, sub = jax.random.split(key)
    # Another seed's need must not advance this seed's RNG: a seed's stream is its own.
    next_key = jnp.where(jnp.any(needed > 0), next_key, key)
    return next_key, self._over_envs(self._reset_one)(jax.random.split(sub, needed.shape[0]))


def _restart(state: EnvState, done: jax.Array, start: Any) -> EnvState:
  """``state`` with the done envs at ``start`` (the backend's state), their counters at 0."""
  # The backend's own `done` flag is cleared too: Brax's State carries it.
  physics = _where_per_env(done, start, state.physics)
  keep = 1.0 - done
  return state.replace(physics=physics, obs=physics.obs,  # finite where not done
                       episode_step=(state.episode_step * keep).astype(jnp.int32),
                       episode_return=state.episode_return * keep)


def _where_per_env(mask: jax.Array, new: Any, old: Any) -> Any:
  """``new`` where ``mask`` (a [B] flag per env) is set, else ``old``, leaf by leaf."""
  def where(new, old):
    if old.shape[:1] != mask.shape:  # not per env: MuJoCo Warp's contact buffers are
      return old                     # shared by all worlds and rebuilt every step
    return jnp.where(mask.reshape(mask.shape + (1,) * (old.ndim - 1)) > 0, new, old)
  return jax.tree.map(where, new, old)


def _vmap_envs(fn: Callable, merge_outer: bool) -> Callable:
  """``jax.vmap(fn)`` over the leading (env) axis; with ``merge_outer``, an outer vmap (seeds)
  is merged into that axis, so S seeds of K envs step as S K envs, not as K envs S times.

  Why: XLA compiles the physics with two batch axes into a slower program than with their
  product; one seed of 128 walker_walk envs on MJX stepped 1.4x slower on a CPU under the
  harness's vmap over seeds than without it (``benchmarks/results/2026-12-18-cpu-s17``).
  Envs are independent, so merging them changes nothing but the layout. Not for MuJoCo Warp:
  some of its buffers are shared by all worlds (``_where_per_env``), not per env.
  """
  if not merge_outer:
    return jax.vmap(fn)

  @jax.custom_batching.custom_vmap
  def over_envs(*args):
    return jax.vmap(fn)(*args)

  @over_envs.def_vmap
  def merged(axis_size, in_batched, *args):
    args = jax.tree.map(
        lambda x, batched: x if batched else jnp.broadcast_to(x, (axis_size,) + x.shape),
        args, tuple(in_batched))
    # Explicit sizes: a zero-size leaf (an empty contact buffer) has no -1 to infer.
    flat = jax.tree.map(lambda x: x.reshape((x.shape[0] * x.shape[1],) + x.shape[2:]), args)
    out = over_envs(*flat)  # an outer vmap of its own merges in the same way
    out = jax.tree.map(lambda x: x.reshape((axis_size, x.shape[0] // axis_size) + x.shape[1:]),
                       out)
    return out, jax.tree.map(lambda _: True, out)

  return over_envs


def _playground(spec: TaskSpec, impl: str):
  if spec.factory:
    module, function = spec.factory.split(":")
    env = getattr(importlib.import_module(module), function)(impl=impl)
  else:
    from mujoco_playground import dm_control_suite
    # Playground's default impl is warp: always name it. Its own time limit is not used here.
    env = dm_control_suite.load(spec.source_name, config_overrides={"impl": impl})
  return _without_overflow_prints(env) if impl == "warp" else env


@contextlib.contextmanager
def _models_on_this_process():
  """Inside, ``mjx.put_model`` puts a model on this process's first device unless told one.

  Its default is ``jax.devices()[0]``, which in a run of several processes (``--distributed``)
  is process 0's: any other process then fails to trace its first program, as a jitted
  function may not close over an array it cannot address, nor copy one across hosts.
  Playground's envs, Brax's ``mjcf.load`` and ours all call ``mjx.put_model(m, impl=...)``
  while they are built, so the default is changed here, while they are built, and not in
  each of them. With one process the two devices are one, and nothing is changed.
  """
  if jax.process_count() == 1:
    yield
    return
  from mujoco import mjx
  put_model = mjx.put_model

  def on_this_process(m, device=None, *args, **kwargs):
    return put_model(m, device or jax.local_devices()[0], *args, **kwargs)

  mjx.put_model = on_this_process
  try:
    yield
  finally:
    mjx.put_model = put_model


def _without_overflow_prints(env):
  """Turns off MuJoCo Warp's overflow printfs (``opt.warn_overflow = 0``).

  Playground caps the solver at a few iterations on purpose (cheetah_run: 4), and MuJoCo Warp
  then prints a line from every world at every step that reaches the cap: thousands of lines
  per step on a GPU, which flood the logs and slow the step. The physics is unchanged.
  """
  m = getattr(env, "_mjx_model", None)
  if m is None or not hasattr(m.opt._impl, "warn_overflow"):
    return env
  env._mjx_model = m.replace(opt=m.opt.replace(_impl=m.opt._impl.replace(warn_overflow=0)))
  return env


def _brax_env(spec: TaskSpec):
  from brax import envs
  return envs.get_environment(spec.source_name, backend="mjx")


def _check_import(backend: str) -> None:
  modules = {"mjx": "mujoco_playground", "warp": "mujoco_warp", "brax": "brax"}
  try:
    __import__(modules[backend])
  except ImportError as e:
    raise RuntimeError(f"backend '{backend}' cannot run here: {e}. "
                       "Install the project's dependencies (pip install -e .).") from e


@functools.lru_cache(maxsize=None)
def make_env(spec: TaskSpec, backend: str, restart: str = "cond") -> BatchedEnv:
  """Builds ``spec`` on ``backend`` ('mjx', 'warp' or 'brax'), its done envs restarting as
  ``restart`` says (``RESTARTS``); raises a one-line error if it can't."""
  choose("restart", restart, RESTARTS)
  return _build(spec, backend).replace(restart=restart)


@functools.lru_cache(maxsize=None)
def _build(spec: TaskSpec, backend: str) -> BatchedEnv:
  """The env of ``spec`` on ``backend``, built once whatever the restart."""
  check_backend(spec, backend)
  _check_import(backend)
  with _models_on_this_process():
    if backend == "brax":
      raw = _brax_env(spec)
    else:
      raw = _playground(spec, "jax" if backend == "mjx" else "warp")
  # Jitted once per env: a program that steps the env (training, evaluation, a reset inside
  # a step) then reuses the per-env trace instead of tracing the physics again. Tracing MJX is
  # seconds on a CPU (evaluating PPO on cartpole_swingup: 11 s to trace, 3-4 s with this); the
  # inner jit is inlined when compiled, so the programs run as before.
  reset_one, step_one = jax.jit(raw.reset), jax.jit(raw.step)
  # Abstractly, and through the jitted reset so its trace is the one the programs reuse:
  # Brax's `observation_size` runs a real, unjitted reset (~30 s on CPU).
  observation_size = jax.eval_shape(reset_one, jax.random.PRNGKey(0)).obs.shape[-1]
  if raw.action_size != spec.action_size or observation_size != spec.observation_size:
    raise RuntimeError(
        f"{spec.name} on {backend}: built env has |A|={raw.action_size}, "
        f"|X|={observation_size}; the spec says {spec.action_size}, {spec.observation_size}")
  return BatchedEnv(spec=spec, backend=backend, _reset_one=reset_one, _step_one=step_one)


def state_size(spec: TaskSpec, backend: str) -> int:
  """nq + nv of the model that ``backend`` builds for ``spec`` (for the |S| check)."""
  if backend == "brax":
    m = _brax_env(spec).sys.mj_model
  else:
    m = _playground(spec, "jax").mj_model
  return m.nq + m.nv
