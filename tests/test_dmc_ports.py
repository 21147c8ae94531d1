"""Tests for the ports of DM Control tasks that MuJoCo Playground lacks (tasks/dmc_ports).

The fidelity tests run DM Control's own task (``dm_control.suite.load``, C MuJoCo on the CPU)
for 100 steps of seeded uniform actions and put each of its states into the port (qpos, qvel,
the solver's warm start and the task's target), then compare:

* the port's observation and reward *at* DM Control's states: the task's definition. Both
  are functions of the state, so they must agree to float32 precision.
* the port's observation and reward one agent step *after* each state, with the same action:
  the physics. Playground tunes its models for speed (timesteps, solver iterations; see each
  port's docstring) and reads poses and sensors of the state its last physics step started
  from, so these differ from DM Control by the bounds below, measured. Comparing from each of
  DM Control's states, not along one free-running trajectory, keeps the contact dynamics'
  chaos out of the comparison: the bounds are per step, not grown over a trajectory.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Callable

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx
import numpy as np
import pytest

import tasks
from harness import cli
from helpers import rollout, warp_env
from mujoco_playground._src import mjx_env
from tasks.dmc_ports import cheetah as cheetah_port
from tasks.dmc_ports import manipulator
from tasks.dmc_ports import specs
from tasks.dmc_ports import swimmer as swimmer_port
from tasks.registry import REGISTRY, UnknownChoiceError

PORTS = tuple(t.name for t in specs.TASKS)
NUM_STEPS = 100


@pytest.fixture(scope="module")
def dm_suite():
  """DM Control's suite, imported without a renderer (these tests only simulate)."""
  with pytest.MonkeyPatch.context() as mp:
    mp.setenv("MUJOCO_GL", "disable")
    from dm_control import suite
  return suite


# ---------------------------------------------------------------- registration


def test_paper_control_suite_tasks_are_available(dm_suite):
  """Every DM Control benchmarking task the registry names, the ports among them, and
  cheetah_walk (the paper's own) are available on mjx and warp."""
  benchmarking = {f"{domain}_{task}" for domain, task in dm_suite.BENCHMARKING}
  paper = (benchmarking & set(REGISTRY)) | {"cheetah_walk"}
  assert set(PORTS) <= paper
  for name in paper:
    assert tasks.get_task(name).available, name
    assert set(tasks.get_task(name).backends) == {"mjx", "warp"}, name


def test_tasks_command_rows(capsys):
  """The ports' rows of `d4pg-bench tasks`: both backends, |A| |S| |X|, support and group."""
  assert cli.main(["tasks"]) == 0
  rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[1:]}
  expected = {"cheetah_walk": ["6", "18", "17"], "fish_upright": ["5", "27", "21"],
              "manipulator_bring_ball": ["5", "22", "44"],
              "swimmer_swimmer15": ["14", "34", "61"]}
  for name, dims in expected.items():
    assert rows[name][1] == "mjx,warp" and rows[name][2:5] == dims, rows[name]
  assert "hard" in rows["manipulator_bring_ball"] and "simple" in rows["fish_upright"]


def test_bad_impl_names_the_valid_ones():
  """A factory given an unknown impl raises a one-line error naming 'jax' and 'warp'."""
  with pytest.raises(UnknownChoiceError) as e:
    cheetah_port.walk("jaxx")
  msg = str(e.value)
  assert "\n" not in msg and "Did you mean 'jax'?" in msg and "jax, warp" in msg


def test_walk_reward_is_linear_up_to_walk_speed():
  """cheetah_walk's reward is clip(v / 2 m/s, 0, 1) (DM Control's run reward at 2 m/s)."""
  speeds = jnp.array([-1.0, 0.0, 0.5, 1.0, 2.0, 7.0])
  r = jax.vmap(cheetah_port.walk_reward)(speeds)
  np.testing.assert_allclose(r, [0.0, 0.0, 0.25, 0.5, 1.0, 1.0], atol=1e-6)


def test_swimmer15_keeps_exact_matmuls_to_itself():
  """Building swimmer15 leaves the process's matmul precision alone (Playground's builder sets
  it to 'highest' for everything), while every matmul of its step is traced at HIGHEST."""
  before = jax.config.jax_default_matmul_precision
  env = swimmer_port.swimmer15("jax")
  assert jax.config.jax_default_matmul_precision == before
  state = jax.eval_shape(env.reset, jax.random.PRNGKey(0))
  hlo = jax.jit(env.step).lower(state, jnp.zeros(env.action_size)).as_text()
  dots = hlo.count("stablehlo.dot_general")
  assert dots > 0 and hlo.count("precision = [HIGHEST, HIGHEST]") == dots
  assert "HIGHEST" not in jax.jit(jnp.matmul).lower(jnp.ones((2, 2)), jnp.ones((2, 2))).as_text()


# ---------------------------------------------------------------- fidelity to DM Control


@dataclasses.dataclass(frozen=True)
class Case:
  """One port, the DM Control task it reproduces and the port's measured physics bounds."""
  domain: str
  task: str
  target: Callable | None
  """DM Control physics -> the port's (mocap_pos, mocap_quat) for the task's target."""
  obs_max: float
  obs_mean: float
  reward_max: float
  """Bounds on |port - DM Control| one agent step after DM Control's states: about 1.5 times
  the largest of seeds 0-4 (the manipulator: its episodes below)."""
  seeds: tuple[int, ...] = (0,)
  """DM Control episodes, NUM_STEPS agent steps over all of them."""
  state_obs: np.ndarray | None = None
  """Observation entries that are functions of the state alone (None: all)."""


def _body_target(name):
  def target(physics):
    m = physics.named.model
    return m.body_pos[name][None], m.body_quat[name][None]
  return target


def _geom_target(name):
  def target(physics):
    return physics.named.model.geom_pos[name][None], np.array([[1.0, 0.0, 0.0, 0.0]])
  return target


# manipulator's log(1 + touch) reads contact forces of the last physics step, not the state.
_TOUCH = np.arange(24, 29)

CASES = {
    # One step from DM Control's states (seeds 0-4), the largest differences: obs 2.3 (a shin
    # velocity; mean 0.17), reward 0.09 (Playground's step rewards the state it started from).
    "cheetah_walk": Case("cheetah", "run", None, obs_max=3.5, obs_mean=0.25, reward_max=0.15),
    # obs 1.2 (tail velocity; mean 0.06), reward 0.007: Playground's fish (see fish.py).
    "fish_upright": Case("fish", "upright", _geom_target("target"), obs_max=1.75,
                         obs_mean=0.1, reward_max=0.01),
    # Episodes that start with the ball at the target (rewards near 1) and in the hand
    # (contacts, touch): obs 0.07 (the held ball's spin; mean 3e-4), reward 1.4e-6.
    "manipulator_bring_ball": Case("manipulator", "bring_ball", _body_target("target_ball"),
                                   obs_max=0.15, obs_mean=1e-3, reward_max=1e-4, seeds=(9, 16),
                                   state_obs=np.setdiff1d(np.arange(44), _TOUCH)),
    # obs 0.21 (body velocities; mean 0.01), reward 3.6e-4: Playground's swimmer timestep.
    "swimmer_swimmer15": Case("swimmer", "swimmer15", _geom_target("target"), obs_max=0.3,
                              obs_mean=0.015, reward_max=1e-3),
}


def _flat(observation) -> np.ndarray:
  return np.concatenate([np.ravel(v) for v in observation.values()])


def _dm_episode(env, actions):
  """DM Control along ``actions``: its n + 1 states (qpos, qvel, solver warm start, target),
  observations, and n rewards."""
  step = env.reset()
  p = env.physics
  states, obs, rewards = [], [_flat(step.observation)], []
  for a in actions:
    states.append((p.data.qpos.copy(), p.data.qvel.copy(), p.data.qacc_warmstart.copy()))
    step = env.step(a)
    obs.append(_flat(step.observation))
    rewards.append(step.reward)
  states.append((p.data.qpos.copy(), p.data.qvel.copy(), p.data.qacc_warmstart.copy()))
  return [np.stack(x) for x in zip(*states)], np.stack(obs), np.array(rewards)


def _dm_control(suite, case: Case):
  """DM Control's episodes, concatenated: states and observations [N + E], actions and
  rewards [N], the indices of the states the actions start from [N], and the targets."""
  states, obs, actions, rewards, starts, targets = [], [], [], [], [], []
  for seed in case.seeds:
    env = suite.load(case.domain, case.task, task_kwargs={"random": seed})
    a = np.random.RandomState(seed).uniform(
        -1, 1, (NUM_STEPS // len(case.seeds), env.action_spec().shape[0]))
    s, o, r = _dm_episode(env, a)
    starts.append(sum(len(x) for x in obs) + np.arange(len(a)))
    states.append(s), obs.append(o), actions.append(a), rewards.append(r)
    if case.target:
      targets.append([np.repeat(x[None], len(o), 0) for x in case.target(env.physics)])
  cat = lambda xs: np.concatenate(xs).astype(np.float32)
  states = [cat(x) for x in zip(*states)]
  targets = [cat(x) for x in zip(*targets)] if targets else None
  return states, targets, cat(obs), cat(actions), cat(rewards), np.concatenate(starts)


def _port(env, starts):
  """(states, targets, actions) -> the port's observations and rewards at every state, and
  one agent step after the states at ``starts`` under ``actions``."""
  data0 = mjx_env.make_data(env.mj_model, impl="jax")
  info = {"rng": jax.random.PRNGKey(0)}
  no_action = jnp.zeros(env.action_size)

  def at(qpos, qvel, warm, target):
    data = data0.replace(qpos=qpos, qvel=qvel, qacc_warmstart=warm)
    if target is not None:
      data = data.replace(mocap_pos=target[0], mocap_quat=target[1])
    # Positions, velocities and their sensors: all these tasks observe. (The dynamics, which
    # the step computes anyway, would only lengthen the compile.)
    m = env.mjx_model
    data = mjx.sensor_vel(m, mjx.fwd_velocity(m, mjx.sensor_pos(m, mjx.fwd_position(m, data))))
    return mjx_env.State(data, env._get_obs(data, info), jnp.zeros(()), jnp.zeros(()), {},
                         info)

  def observe(*state):
    s = at(*state)
    return s.obs, env._get_reward(s.data, no_action, info, {})

  def step(action, *state):
    s = env.step(at(*state), action)
    return s.obs, s.reward

  def run(states, targets, actions):
    obs, reward = jax.vmap(observe)(*states, targets)
    starting = jax.tree.map(lambda x: x[starts], (states, targets))
    return obs, reward, *jax.vmap(step)(actions, *starting[0], starting[1])

  return run


@pytest.mark.parametrize("name", PORTS)
def test_matches_dm_control(name, dm_suite, fast_compile, monkeypatch):
  """At DM Control's states the port's observations and rewards are DM Control's to float32
  precision; one agent step after them they differ by at most the case's physics bounds."""
  case = CASES[name]
  if name == "cheetah_walk":  # DM Control's cheetah run, at the walk's target speed
    monkeypatch.setattr(dm_suite.cheetah, "_RUN_SPEED", cheetah_port.WALK_SPEED)
  states, targets, dm_obs, actions, dm_reward, starts = _dm_control(dm_suite, case)
  if name == "manipulator_bring_ball":  # the episodes hold what they are chosen for
    assert dm_reward.max() > 0.9 and (dm_obs[:, _TOUCH] > 0).sum() > 50

  module, factory = REGISTRY[name].factory.split(":")
  env = getattr(importlib.import_module(module), factory)("jax")
  args = (states, targets, actions)
  obs, reward, obs_next, reward_next = jax.device_get(
      fast_compile(_port(env, starts), *args)(*args))

  # The task's definition: the same functions of the same states.
  cols = slice(None) if case.state_obs is None else case.state_obs
  np.testing.assert_allclose(obs[:, cols], dm_obs[:, cols], atol=1e-4, rtol=1e-5)
  # DM Control's reward for a step is that of the state the step reached.
  np.testing.assert_allclose(reward[starts + 1], dm_reward, atol=1e-5)

  # The physics: one step from each of DM Control's states.
  obs_err = np.abs(obs_next - dm_obs[starts + 1])
  reward_err = np.abs(reward_next - dm_reward)
  print(f"{name}: at DM Control's states: obs {np.abs(obs - dm_obs)[:, cols].max():.2g}, "
        f"reward {np.abs(reward[starts + 1] - dm_reward).max():.2g}; one step after: obs "
        f"{obs_err.max():.3g} (mean {obs_err.mean():.2g}), reward {reward_err.max():.3g}")
  assert obs_err.max() <= case.obs_max and obs_err.mean() <= case.obs_mean
  assert reward_err.max() <= case.reward_max


# ---------------------------------------------------------------- MuJoCo Warp, initial states


def _dm_initial_state_kind(m: mujoco.MjModel, qpos, qvel, target_pos, target_quat) -> str:
  """Which of DM Control's Bring.initialize_episode draws produced this state, checking the
  rules they all share; raises AssertionError if none did."""
  d = mujoco.MjData(m)
  d.qpos[:], d.qvel[:], d.mocap_pos[:], d.mocap_quat[:] = qpos, qvel, target_pos, target_quat
  mujoco.mj_forward(m, d)
  assert d.ncon == 0, "the initial state has contacts"
  jnt = lambda name: m.jnt_qposadr[m.joint(name).id]
  assert qpos[jnt("finger")] == qpos[jnt("thumb")]
  for name in manipulator._ARM_JOINTS:
    j = m.joint(name).id
    assert not m.jnt_limited[j] or m.jnt_range[j, 0] <= qpos[jnt(name)] <= m.jnt_range[j, 1]
  (tx, _, tz), (qw, qx, qy, qz) = target_pos[0], target_quat[0]
  assert -0.4 <= tx <= 0.4 and 0.1 <= tz <= 0.4 and qx == qz == 0
  np.testing.assert_allclose(qw**2 + qy**2, 1, atol=1e-6)
  ball = qpos[[jnt("ball_x"), jnt("ball_z")]]
  assert not np.any(np.delete(qvel, m.jnt_dofadr[m.joint("ball_x").id]))
  if np.allclose(ball, [tx, tz]):
    return "in_target"
  if np.allclose(ball, d.site_xpos[m.site("grasp").id][[0, 2]], atol=1e-5):
    return "in_hand"
  assert -0.5 <= ball[0] <= 0.5 and 0 <= ball[1] <= 0.7 and abs(qvel[m.jnt_dofadr[
      m.joint("ball_x").id]]) <= 5
  return "uniform"


def test_manipulator_on_warp(fast_compile):
  """manipulator_bring_ball on MuJoCo Warp (its reset's collision check runs in MJX): 8 resets
  and 2 steps with the spec's shapes and finite values, and every initial state is one that
  DM Control's initialize_episode could draw."""
  spec = tasks.get_task("manipulator_bring_ball")
  env = warp_env(spec)
  n = 8
  key = jax.random.PRNGKey(0)
  first, last, _ = jax.device_get(fast_compile(rollout(env, n, 2, "uniform"), key)(key))
  assert first.obs.shape == last.obs.shape == (n, spec.observation_size)
  assert np.isfinite(last.obs).all() and last.episode_step.tolist() == [2] * n
  model = manipulator.BringBall(config_overrides={"impl": "jax"}).mj_model
  d = first.physics.data
  kinds = [_dm_initial_state_kind(model, *(np.asarray(x[i], np.float64) for x in (
      d.qpos, d.qvel, d.mocap_pos, d.mocap_quat))) for i in range(n)]
  assert "uniform" in kinds
