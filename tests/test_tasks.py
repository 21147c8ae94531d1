"""Tests for the task registry and the batched environments on every backend (CPU)."""

from __future__ import annotations

import types

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tasks
from harness import cli
from helpers import ToyState, make_toy_env, rollout, warp_env
from tasks.env import RESTARTS, SEED_AXIS, BatchedEnv, state_size
from tasks.registry import REGISTRY, UnknownChoiceError, check_backend
from tasks.spec import TaskSpec

NUM_ENVS = 2

# Tasks whose reset + step program takes 20-45 s to compile on 2 CPU cores (the others take
# 5-18 s). They still run by default; `-m "not slow"` leaves them out.
_SLOW = {"humanoid_stand", "humanoid_walk", "humanoid_run", "cheetah_run", "swimmer_swimmer6",
         "hopper_hop", "hopper_stand", "walker_run", "walker_stand", "parkour_humanoid",
         "cheetah_walk", "manipulator_bring_ball", "swimmer_swimmer15"}


def _params(backend):
  return [pytest.param(t, id=t.name, marks=[pytest.mark.slow] if t.name in _SLOW else [])
          for t in tasks.available_tasks(backend)]


def _physics_state_size(env, physics) -> int:
  """nq + nv of the state the backend actually carries."""
  data = physics.pipeline_state if env.backend == "brax" else physics.data
  return data.qpos.shape[-1] + data.qvel.shape[-1]


def _check_step_outputs(spec, first, last, per_step, num_steps):
  result, obs, _, _ = per_step
  x = spec.observation_size
  assert first.obs.shape == (NUM_ENVS, x)
  assert last.obs.shape == (NUM_ENVS, x)
  assert result.final_obs.shape == (num_steps, NUM_ENVS, x)
  assert obs.shape == (num_steps, NUM_ENVS, x)
  for name in ("reward", "termination", "truncation", "episode_return", "episode_length"):
    assert getattr(result, name).shape == (num_steps, NUM_ENVS), name
  for name, value in [("first obs", first.obs), ("obs", obs), ("final_obs", result.final_obs),
                      ("reward", result.reward)]:
    assert np.all(np.isfinite(np.asarray(value))), f"{spec.name}: non-finite {name}"


# ---------------------------------------------------------------- MJX, every task


@pytest.mark.parametrize("spec", _params("mjx"))
def test_mjx_reset_and_step(spec, fast_compile):
  """Every MJX task resets and steps (jitted, 2 envs, 3 steps) with the spec's |A|, |X| and |S|,
  finite observations and rewards inside the spec's reward range, and no episode end yet."""
  env = tasks.make_env(spec, "mjx")
  key = jax.random.PRNGKey(0)
  run = rollout(env, NUM_ENVS, 3, "uniform")
  first, last, per_step = jax.device_get(fast_compile(run, key)(key))
  _check_step_outputs(spec, first, last, per_step, 3)
  result, _, episode_step, _ = per_step
  np.testing.assert_array_equal(episode_step[-1], [3] * NUM_ENVS)
  assert not result.truncation.any() and not result.termination.any()
  lo, hi = spec.reward_range
  assert np.all((result.reward >= lo - 1e-6) & (result.reward <= hi + 1e-6))
  assert spec.state_size == state_size(spec, "mjx") == _physics_state_size(env, first.physics)


# ---------------------------------------------------------------- other backends


def test_warp_smoke(fast_compile):
  """MuJoCo Warp runs cartpole_swingup on CPU: reset and 2 steps with the spec's shapes,
  finite values (Warp's contact buffers, shared by all worlds, survive the auto-reset)."""
  spec = tasks.get_task("cartpole_swingup")
  env = warp_env(spec)
  key = jax.random.PRNGKey(0)
  run = rollout(env, NUM_ENVS, 2, "uniform")
  first, last, per_step = jax.device_get(fast_compile(run, key)(key))
  _check_step_outputs(spec, first, last, per_step, 2)
  np.testing.assert_array_equal(per_step[2][-1], [2] * NUM_ENVS)
  assert spec.state_size == state_size(spec, "warp")


def test_warp_overflow_prints_are_off():
  """Playground caps the solver's iterations; Warp must not print from every world that
  reaches the cap. MJX's own (jax) option has no such switch and is left as it is."""
  warp_env(tasks.get_task("cartpole_swingup"))  # skips where Warp cannot run
  spec = tasks.get_task("cheetah_run")
  assert tasks.env._playground(spec, "warp")._mjx_model.opt._impl.warn_overflow == 0
  assert not hasattr(tasks.env._playground(spec, "jax")._mjx_model.opt._impl, "warn_overflow")


@pytest.fixture(scope="module")
def hopper_rollout(fast_compile):
  """Brax hopper, zero actions, 300 steps: it falls (terminates) well before that."""
  spec = tasks.get_task("hopper")
  env = tasks.make_env(spec, "brax")
  key = jax.random.PRNGKey(0)
  return env, jax.device_get(fast_compile(rollout(env, NUM_ENVS, 300), key)(key))


@pytest.mark.xdist_group("hopper_rollout")  # one worker builds the module fixture
def test_brax_smoke(hopper_rollout):
  """Brax hopper resets and steps with the spec's |A|, |X|, |S| and finite values."""
  env, (first, last, per_step) = hopper_rollout
  _check_step_outputs(env.spec, first, last, per_step, 300)
  assert env.spec.state_size == state_size(env.spec, "brax")
  assert env.spec.state_size == _physics_state_size(env, first.physics)


@pytest.mark.xdist_group("hopper_rollout")
def test_brax_termination(hopper_rollout):
  """A falling hopper reports termination=1, truncation=0 on the step it falls, its final_obs
  is the pre-reset observation, and the env resets (episode_step 0, return 0) right after."""
  env, (_, _, (result, obs, episode_step, episode_return)) = hopper_rollout
  assert result.termination.any(axis=0).all(), "every hopper should fall within 300 steps"
  assert not result.truncation.any()
  for k in range(NUM_ENVS):
    t = int(np.argmax(result.termination[:, k]))  # first fall of env k
    assert 0 < t < 299
    assert result.truncation[t, k] == 0
    assert episode_step[t, k] == 0 and episode_return[t, k] == 0
    assert result.episode_length[t, k] == t + 1
    np.testing.assert_allclose(result.episode_return[t, k], result.reward[:t + 1, k].sum(),
                               rtol=1e-5)
    assert not np.array_equal(result.final_obs[t, k], obs[t, k])  # obs was reset
    np.testing.assert_array_equal(result.final_obs[:t, k], obs[:t, k])  # no reset before


# ---------------------------------------------------------------- time limit


def test_dm_control_truncates_at_episode_length(fast_compile):
  """pendulum_swingup over 1000 steps in one scan: no termination, truncation exactly at step
  1000, final_obs is the pre-reset observation, and the env auto-resets (episode_step 0)."""
  spec = tasks.get_task("pendulum_swingup")
  assert spec.episode_length == 1000
  env = tasks.make_env(spec, "mjx")
  key = jax.random.PRNGKey(1)
  first, last, (result, obs, episode_step, episode_return) = jax.device_get(
      fast_compile(rollout(env, NUM_ENVS, 1000, "uniform"), key)(key))
  assert not result.termination.any()
  np.testing.assert_array_equal(result.truncation[:-1], 0)
  np.testing.assert_array_equal(result.truncation[-1], 1)
  np.testing.assert_array_equal(result.done[-1], 1)
  # Before the limit the next obs is the true one; at the limit the state holds a fresh reset.
  np.testing.assert_array_equal(result.final_obs[:-1], obs[:-1])
  assert not np.allclose(result.final_obs[-1], obs[-1])
  np.testing.assert_array_equal(episode_step[-2], [999] * NUM_ENVS)
  np.testing.assert_array_equal(episode_step[-1], [0] * NUM_ENVS)
  np.testing.assert_array_equal(episode_return[-1], 0)
  np.testing.assert_array_equal(result.episode_length[-1], [1000] * NUM_ENVS)
  np.testing.assert_allclose(result.episode_return[-1], result.reward.sum(axis=0), rtol=1e-5)
  assert last.episode_step.tolist() == [0] * NUM_ENVS
  assert np.all(np.isfinite(result.final_obs))


# ---------------------------------------------------------------- bad input


def _one_line(e) -> str:
  msg = str(e.value)
  assert "\n" not in msg
  return msg


def test_unknown_task_names_choices_and_closest():
  """An unknown task name is an UnknownChoiceError (a ValueError) on one line, naming the
  closest task and the valid ones."""
  with pytest.raises(UnknownChoiceError) as e:
    tasks.get_task("cartpole_swingupp")
  msg = _one_line(e)
  assert isinstance(e.value, ValueError)
  assert "Did you mean 'cartpole_swingup'?" in msg
  assert all(name in msg for name in REGISTRY)


def test_unknown_restart_names_choices_and_closest():
  with pytest.raises(UnknownChoiceError) as e:
    tasks.make_env(tasks.get_task("cartpole_swingup"), "mjx", "ahaed")
  assert "Did you mean 'ahead'?" in _one_line(e) and "Valid: ahead, cond, first" in _one_line(e)


def test_unknown_backend_names_choices_and_closest():
  """An unknown backend is a one-line UnknownChoiceError naming the closest and valid backends,
  raised before any environment is built."""
  spec = tasks.get_task("cartpole_swingup")
  with pytest.raises(UnknownChoiceError) as e:
    tasks.make_env(spec, "mjz")
  msg = _one_line(e)
  assert "Did you mean 'mjx'?" in msg
  assert all(b in msg for b in tasks.BACKENDS)


def test_backend_the_task_does_not_run_on():
  """A Brax-only task on mjx, or a DM Control task on brax, names the backends it runs on."""
  with pytest.raises(UnknownChoiceError) as e:
    tasks.make_env(tasks.get_task("ant"), "mjx")
  assert "Valid: brax" in _one_line(e)
  with pytest.raises(UnknownChoiceError) as e:
    check_backend(tasks.get_task("cartpole_swingup"), "brax")
  assert "Valid: mjx, warp" in _one_line(e)


def test_unavailable_task():
  """A task with no port says why, names the closest available task and the available ones,
  on one line."""
  spec = TaskSpec("cheetah_crawl", (), 6, 18, 17, unavailable_reason="no port of this task yet")
  assert not spec.available
  with pytest.raises(UnknownChoiceError) as e:
    check_backend(spec, "mjx")
  msg = _one_line(e)
  assert spec.unavailable_reason in msg
  assert "Did you mean 'cheetah_walk'?" in msg
  assert all(t.name in msg for t in tasks.available_tasks("mjx"))


def test_registry_backends_are_consistent():
  """Available tasks name known backends; unavailable ones name none and give a reason."""
  for t in REGISTRY.values():
    assert set(t.backends) <= set(tasks.BACKENDS), t.name
    assert bool(t.backends) == t.available, t.name
  playground = {t.name for t in REGISTRY.values() if t.source_name and not t.factory
                and "mjx" in t.backends}
  assert len(playground) == 25
  assert playground <= {t.name for t in tasks.available_tasks("warp")}
  assert {t.name for t in tasks.available_tasks("brax")} == {
      "ant", "halfcheetah", "hopper", "humanoid", "walker2d", "inverted_pendulum"}


# ---------------------------------------------------------------- CLI


def test_tasks_command_lists_every_task(capsys):
  """`d4pg-bench tasks` prints one row per registered task with its backends, dimensions,
  support and group, and marks the unavailable ones."""
  assert cli.main(["tasks"]) == 0
  lines = capsys.readouterr().out.splitlines()
  assert lines[0].split()[:5] == ["task", "backends", "|A|", "|S|", "|X|"]
  rows = {line.split()[0]: line for line in lines[1:]}
  assert set(rows) == set(REGISTRY)
  for t in REGISTRY.values():
    cells = rows[t.name].split()
    assert cells[1] == (",".join(t.backends) if t.available else "-")
    assert cells[2:5] == [str(t.action_size), str(t.state_size), str(t.observation_size)]
    assert f"[{t.support[0]:g}, {t.support[1]:g}]" in rows[t.name]
    assert t.group in cells
    assert ("not available yet" in rows[t.name]) == (not t.available)


# ---------------------------------------------------------------- seeds under vmap


@flax.struct.dataclass
class _Toy(ToyState):
  horizon: jax.Array


def _toy_env(restart: str = "cond") -> BatchedEnv:
  """Episodes that terminate after a random 2..9 steps, so seeds end episodes at different
  steps; obs carries the horizon drawn at reset, so the RNG stream shows in it."""
  def reset(key):
    horizon = jax.random.randint(key, (), 2, 10)
    return _Toy(obs=jnp.stack([0.0, horizon]), reward=jnp.float32(0), done=jnp.float32(0),
                t=jnp.int32(0), horizon=horizon)

  def step(s, action):
    t = s.t + 1
    return s.replace(obs=jnp.stack([t, s.horizon]).astype(jnp.float32), reward=jnp.float32(1),
                     done=(t >= s.horizon).astype(jnp.float32), t=t)

  return make_toy_env("pendulum_swingup", 1000, reset, step).replace(restart=restart)


def _toy_unrolls(env: BatchedEnv, num_envs: int, unrolls: int, length: int):
  """``run(key)``: reset, then ``unrolls`` scans of ``length`` steps, each followed by a
  refill, as the algorithms act; per step (obs, termination), [unrolls * length, B, ...]."""
  def run(key):
    def unroll(state, _):
      def body(state, _):
        state, result = env.step(state, jnp.zeros((num_envs, 1)))
        return state, (state.obs, result.termination)
      state, out = jax.lax.scan(body, state, None, length=length)
      return env.refill(state), out
    out = jax.lax.scan(unroll, env.reset(key, num_envs), None, length=unrolls)[1]
    return jax.tree.map(lambda x: x.reshape((unrolls * length,) + x.shape[2:]), out)
  return run


def _steps(env: BatchedEnv, state, n: int):
  for _ in range(n):
    state, result = env.step(state, jnp.zeros((state.obs.shape[0], 1)))
  return state, np.asarray(result.done) > 0


def test_restart_cond_draws_fresh_starts_in_the_step():
  """Restart "cond": a done env restarts at once from a fresh start, drawn in the step's
  ``cond``; ``refill`` does nothing."""
  env = _toy_env("cond")
  first = env.reset(jax.random.PRNGKey(0), 3)
  assert first.next_start is None and first.start_used is None
  state, done = _steps(env, first, int(np.asarray(first.physics.horizon).min()))
  assert done.any() and not done.all()
  fresh = env.reset(first.key, 3)  # the step splits the key as reset does
  np.testing.assert_array_equal(state.obs[done], fresh.obs[done])
  assert "cond[" in str(jax.make_jaxpr(env.step)(state, jnp.zeros((3, 1))))
  assert env.refill(state) is state


def test_restart_ahead_takes_the_drawn_start_and_refill_draws_the_used_ones():
  """Restart "ahead": a done env restarts from ``next_start``, with no ``cond`` in ``step``
  (on a GPU each executed ``cond`` waits for the device): before any refill, from its own
  first start. ``refill`` draws the used starts only, under one ``cond``, and leaves the
  others, the episodes under way and (when nothing was used) the key alone."""
  env = _toy_env("ahead")
  first = env.reset(jax.random.PRNGKey(0), 3)
  horizon = np.asarray(first.physics.horizon)
  shortest = int(horizon.min())
  state, done = _steps(env, first, shortest)  # the shortest episode ends, the others run on
  assert done.any() and not done.all()
  np.testing.assert_array_equal(state.obs[done], first.obs[done])
  np.testing.assert_array_equal(state.episode_step, np.where(done, 0, shortest))
  assert "cond[" not in str(jax.make_jaxpr(env.step)(state, jnp.zeros((3, 1))))
  assert "cond[" in str(jax.make_jaxpr(env.refill)(state))

  np.testing.assert_array_equal(first.start_used, 1)  # so the first refill draws them all
  drawn = env.refill(first)
  # refill splits the key as reset does, so reset(key) shows the starts that it draws.
  for a, b in zip(jax.tree.leaves(drawn.next_start),
                  jax.tree.leaves(env.reset(first.key, 3).physics)):
    np.testing.assert_array_equal(a, b)
  for a, b in zip(jax.tree.leaves(drawn.physics), jax.tree.leaves(first.physics)):
    np.testing.assert_array_equal(a, b)  # the episodes under way are untouched
  np.testing.assert_array_equal(drawn.start_used, 0)

  state, done = _steps(env, drawn, shortest)
  np.testing.assert_array_equal(state.start_used, done)
  np.testing.assert_array_equal(state.obs[done], drawn.next_start.obs[done])
  again = env.refill(state)
  for a, b, f in zip(jax.tree.leaves(again.next_start), jax.tree.leaves(state.next_start),
                     jax.tree.leaves(env.reset(state.key, 3).physics)):
    np.testing.assert_array_equal(a[~done], b[~done])
    np.testing.assert_array_equal(a[done], np.asarray(f)[done])
  assert not np.array_equal(again.key, state.key)
  np.testing.assert_array_equal(env.refill(again).key, again.key)  # nothing used: no draw


def test_restart_first_takes_each_envs_first_start_for_the_whole_run():
  """Restart "first" (Brax's and Playground's training auto-reset): a done env restarts from
  its own first start every time, by a ``where`` with no ``cond``; no start is ever drawn
  (the key stays), ``refill`` does nothing, and the episodes under way are untouched."""
  env = _toy_env("first")
  first = env.reset(jax.random.PRNGKey(0), 3)
  shortest = int(np.asarray(first.physics.horizon).min())
  state = first
  for _ in range(3):  # three restarts of the shortest episode, each from the same start
    state, done = _steps(env, state, shortest)
    assert done.any() and not done.all()
    np.testing.assert_array_equal(state.obs[done], first.obs[done])
    np.testing.assert_array_equal(state.episode_step[done], 0)
    assert not np.array_equal(state.obs[~done], first.obs[~done])
    assert env.refill(state) is state
  np.testing.assert_array_equal(state.key, first.key)
  for a, b in zip(jax.tree.leaves(state.next_start), jax.tree.leaves(first.physics)):
    np.testing.assert_array_equal(a, b)
  jaxpr = str(jax.make_jaxpr(lambda s: env.refill(env.step(s, jnp.zeros((3, 1)))[0]))(state))
  assert "cond[" not in jaxpr
  # Seeds vmapped together run as they do alone (the where is per env).
  run = _toy_unrolls(env, num_envs=3, unrolls=2, length=7)
  keys = jnp.stack([jax.random.PRNGKey(s) for s in range(3)])
  together = jax.jit(jax.vmap(run, axis_name=SEED_AXIS))(keys)
  for s in range(3):
    for a, b in zip(jax.tree.leaves(jax.jit(run)(keys[s])), jax.tree.leaves(together)):
      np.testing.assert_array_equal(a, b[s])


@pytest.mark.parametrize("restart", [r for r in RESTARTS if r != "first"])  # "first": no cond
def test_seeds_vmapped_keep_the_restart_a_cond_and_their_own_streams(restart):
  """Under a vmap named SEED_AXIS the restart's cond (in the step, or in the refill) stays a
  cond, not a select drawing starts every time, and each seed's trajectory equals the one it
  has when run alone."""
  run = _toy_unrolls(_toy_env(restart), num_envs=3, unrolls=6, length=5)
  keys = jnp.stack([jax.random.PRNGKey(s) for s in range(4)])
  together = jax.jit(jax.vmap(run, axis_name=SEED_AXIS))(keys)
  alone = [jax.jit(run)(k) for k in keys]
  for s in range(4):
    for a, b in zip(jax.tree.leaves(alone[s]), jax.tree.leaves(together)):
      np.testing.assert_array_equal(a, b[s])
  assert np.asarray(together[1]).sum() > 10  # several episodes ended, at different steps
  horizons = np.asarray(together[0])[..., 1]  # each episode's horizon, drawn at its start
  assert len(np.unique(horizons)) > 4  # new starts were drawn
  jaxpr = str(jax.make_jaxpr(jax.vmap(run, axis_name=SEED_AXIS))(keys))
  assert "cond[" in jaxpr


def test_snapshots_evaluated_together_keep_the_restart_a_cond():
  """The harness evaluates ``eval_batch`` policy snapshots in one program: under its vmap over
  snapshots the restart's cond stays a cond, not a select that draws fresh starts at every
  step (cheetah_run's start settles the body for 200 physics steps: five snapshots took 189 s
  on an H100 so, one 1.4 s; session 55), and each snapshot's returns are its own alone."""
  from harness.train import eval_program
  env = _toy_env("cond")
  algo = types.SimpleNamespace(policy=lambda params, obs: jnp.zeros(obs.shape[:-1] + (1,)))
  evaluate = eval_program(env, algo, 3)
  params = jnp.zeros((4, 2, 1))  # [snapshots, seeds, ...]
  keys = jax.random.split(jax.random.PRNGKey(0), 8).reshape(4, 2, -1)
  together = evaluate(params, keys)
  for i in range(4):
    alone = evaluate(params[i:i + 1], keys[i:i + 1])
    np.testing.assert_array_equal(alone.lengths[0], together.lengths[i])
  assert len(np.unique(np.asarray(together.lengths))) > 3  # episodes of different lengths
  assert "cond[" in str(jax.make_jaxpr(evaluate)(params, keys))


def test_seeds_vmapped_step_their_envs_as_one_batch():
  """Under vmaps over seeds the physics resets and steps all S K envs as one batch of S K (two
  batch axes compile slower, ``tasks.env._vmap_envs``) and each env as it does alone: with an
  action that the seeds share (unbatched), and under two nested vmaps."""
  env = _toy_env()
  keys = jnp.stack([jax.random.PRNGKey(s) for s in range(4)])
  reset = jax.vmap(lambda k: env.reset(k, 3))
  state = reset(keys)  # [4 seeds, 3 envs]
  for s in range(4):
    for a, b in zip(jax.tree.leaves(env.reset(keys[s], 3)), jax.tree.leaves(state)):
      np.testing.assert_array_equal(a, b[s])
  assert "f32[12,2]" in str(jax.make_jaxpr(reset)(keys))
  for _ in range(3):  # some envs mid-episode, so every field differs across envs
    state, _ = jax.vmap(env.step, in_axes=(0, None))(state, jnp.zeros((3, 1)))
  action = jnp.array([[-1.0], [0.0], [1.0]])
  step = jax.vmap(env.step, in_axes=(0, None), axis_name=SEED_AXIS)

  together = step(state, action)
  for s in range(4):
    alone = env.step(jax.tree.map(lambda x: x[s], state), action)
    for a, b in zip(jax.tree.leaves(alone), jax.tree.leaves(together)):
      np.testing.assert_array_equal(a, b[s])
  nested = jax.vmap(step, in_axes=(0, None))(
      jax.tree.map(lambda x: x.reshape((2, 2) + x.shape[1:]), state), action)
  for a, b in zip(jax.tree.leaves(together), jax.tree.leaves(nested)):
    np.testing.assert_array_equal(a, b.reshape(a.shape))
  # The toy's observation [t, horizon], stepped for 4 x 3 envs at once:
  assert "f32[12,2]" in str(jax.make_jaxpr(step)(state, action))


@pytest.mark.parametrize("obs_0, reward", [(jnp.nan, jnp.inf), (2e10, 1.0), (-1e30, 1.0)])
def test_a_physics_blow_up_ends_the_episode_with_finite_outputs(obs_0, reward):
  """Env 1 blows up at its third step (a NaN observation and inf reward, or an observation
  past MuJoCo's bound of 1e10): that step is a termination with a zeroed observation and
  reward 0, counted in ``nonfinite``; the env is reset, and the healthy env 0 is untouched."""
  def reset(key):
    return ToyState(obs=jnp.zeros(2), reward=jnp.float32(0), done=jnp.float32(0),
                    t=jnp.int32(0))

  def step(s, action):
    t = s.t + 1
    blow_up = (action[0] > 0) & (t == 3)
    obs = jnp.where(blow_up, jnp.array([obs_0, 1.0]), jnp.stack([t, 1.0]).astype(jnp.float32))
    return s.replace(obs=obs, reward=jnp.where(blow_up, reward, 1.0), done=jnp.float32(0), t=t)

  env = make_toy_env("pendulum_swingup", 1000, reset, step)
  state = env.reset(jax.random.PRNGKey(0), 2)
  results = []
  for _ in range(4):
    state, result = env.step(state, jnp.array([[-1.0], [1.0]]))
    results.append(result)
  third = results[2]
  np.testing.assert_array_equal(third.nonfinite, [0.0, 1.0])
  np.testing.assert_array_equal(third.termination, [0.0, 1.0])
  np.testing.assert_array_equal(third.final_obs, [[3.0, 1.0], [0.0, 0.0]])
  np.testing.assert_array_equal(third.reward, [1.0, 0.0])
  np.testing.assert_array_equal(third.episode_return, [3.0, 2.0])
  # Env 1 restarted: one step into its new episode, env 0 four steps into its first.
  np.testing.assert_array_equal(state.episode_step, [4, 1])
  for r in results:
    assert np.isfinite(np.asarray(r.final_obs)).all() and np.isfinite(np.asarray(r.reward)).all()
