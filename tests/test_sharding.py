"""Data parallelism: D4PG and PPO split over 4 simulated CPU devices agree with one device.

JAX fixes its device count when it starts, so the 4-device half runs in one subprocess: this
file run as a script (``python tests/test_sharding.py OUT``) with
``--xla_force_host_platform_device_count=4``, which trains, steps and records into OUT while
this process computes the same things on its single device; the tests compare the two.

The model is a toy env (deterministic resets, so that the device count cannot change what an
env does): a bandit in disguise, reward 1 - 2 (a - 0.5)^2 whatever the observation, 10-step
episodes. Its return is 5 for the untrained policy (a ~ 0) and 10 at a = 0.5.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import pickle
import shutil
import subprocess
import sys

import flax.serialization
import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.stats

from algorithms.common.sharding import AXIS
from algorithms.d4pg import replay
from algorithms.d4pg.variants import build as build_d4pg
from algorithms.ppo.ppo import Batch as PPOBatch, PPOConfig, Unrolls, build as build_ppo
from harness import checkpoint, cli, devices, logs
from harness import train as train_lib
from harness.config import RunConfig
from helpers import ToyState, make_toy_env
from tasks.env import BatchedEnv

REPO = pathlib.Path(__file__).resolve().parents[1]
D = 4
TASK = "pendulum_swingup"  # the toy env borrows its spec: |A| = 1, |X| = 3
EPISODE = 10
SEEDS = 2
# 8 envs x 2 steps per iteration; learning starts once (2 i - 4) x 8 >= 160, at iteration
# 12; then 8 updates of 16 (4 per device) per iteration. Support [-1, 2] holds every return
# at discount 0.5.
TOY_D4PG = dict(num_envs=8, unroll_length=2, replay_size=512, min_replay_size=160,
                batch_size=16, replay_ratio=8.0, actor_layers=(16, 16), critic_layers=(16, 16),
                discount=0.5, v_min=-1.0, v_max=2.0, num_atoms=21, actor_lr=3e-4,
                critic_lr=1e-3)
ACTING, LEARNING = 10 * 16, 200 * 16  # actor steps: acting only, then learning
# 8 envs, rollouts of 2 unrolls of 5 steps, minibatches of 4 unrolls = 20 transitions.
# No entropy bonus: its one-sample estimate draws other noise on each device.
TOY_PPO = PPOConfig(num_envs=8, unroll_length=5, batch_size=4, num_minibatches=4,
                    num_updates_per_batch=2, entropy_cost=0.0, policy_layer_sizes=(16, 16),
                    value_layer_sizes=(16, 16), gae_per_minibatch=False)
TOY_PPO_GAE = dataclasses.replace(TOY_PPO, gae_per_minibatch=True)
PPO_ITERATION = TOY_PPO.num_envs * TOY_PPO.rollout_length  # actor steps


def toy_make_env(spec, backend: str, restart: str) -> BatchedEnv:
  """The harness's ``make_env``, patched: the toy env, whatever the task and backend."""
  del spec, backend
  return toy_env().replace(restart=restart)


@flax.struct.dataclass
class _ToyPhysics(ToyState):
  """The toy's state, with a leaf of size 0 as MJX's and MuJoCo Warp's data have (``act`` of
  a model without actuator activations): on several devices a program's zero-size outputs
  come back replicated unless their sharding is asked for, and the next call refuses them."""
  act: jax.Array


def toy_env() -> BatchedEnv:
  def reset(key):
    del key  # every episode starts alike, whichever key a device resets with
    return _ToyPhysics(obs=jnp.array([1.0, 0.0, 1.0]), reward=jnp.float32(0),
                       done=jnp.float32(0), t=jnp.float32(0), act=jnp.zeros((0,)))

  def step(s, action):
    t = s.t + 1
    obs = jnp.stack([jnp.cos(t), jnp.sin(t), jnp.ones(())])
    return s.replace(obs=obs, reward=1.0 - 2.0 * jnp.square(action[0] - 0.5), t=t)

  return make_toy_env(TASK, EPISODE, reset, step)


REAL_MAKE_ENV = train_lib.make_env  # before the worker patches in the toy


def real_ppo(out) -> train_lib.Experiment:
  """PPO at TOY_PPO's sizes on a real MJX task split 4 ways: 2 iterations, each followed by
  an evaluation of full episodes."""
  run = RunConfig(algo="ppo", task=TASK, backend="mjx", env_steps=2 * PPO_ITERATION,
                  eval_every=PPO_ITERATION, eval_envs=2, out=str(out), progress="none", devices=D)
  return train_lib.resolve(run, dataclasses.asdict(TOY_PPO))


def toy_d4pg():
  return build_d4pg(toy_env(), train_lib.resolve(RunConfig(task=TASK), TOY_D4PG).algo_config)


def experiment(out, env_steps: int, num_devices: int) -> train_lib.Experiment:
  run = RunConfig(algo="d4pg", task=TASK, backend="mjx", seeds=SEEDS, env_steps=env_steps,
                  eval_every=1600, eval_envs=4, out=str(out), progress="none",
                  devices=num_devices)
  return train_lib.resolve(run, TOY_D4PG)


def update_inputs(algo):
  """A state and a minibatch of 16 made-up transitions, the same in every process."""
  k_state, k_obs, k_act, k_rew, k_w, k_next = jax.random.split(jax.random.PRNGKey(5), 6)
  b = TOY_D4PG["batch_size"]
  batch = replay.Batch(obs_tm1=jax.random.normal(k_obs, (b, 3)),
                       action_tm1=jax.random.uniform(k_act, (b, 1), minval=-1, maxval=1),
                       reward_t=jax.random.uniform(k_rew, (b,)),
                       discount_t=jnp.full((b,), 0.5**5), obs_t=jax.random.normal(k_next, (b, 3)))
  return algo.init(k_state), batch, jax.random.uniform(k_w, (b,), minval=0.2, maxval=1.0)


def ppo_inputs(algo):
  """Parameters, optimiser state and a minibatch of 20 made-up transitions."""
  k_state, *k = jax.random.split(jax.random.PRNGKey(6), 7)
  n = TOY_PPO.minibatch_size
  state = algo.init(k_state)
  mb = PPOBatch(obs=jax.random.normal(k[0], (n, 3)), raw_action=jax.random.normal(k[1], (n, 1)),
                log_prob=-jax.random.uniform(k[2], (n,), minval=0.5, maxval=1.5),
                advantage=jax.random.normal(k[3], (n,)) + 0.3,
                returns=jax.random.normal(k[4], (n,)), value=jax.random.normal(k[5], (n,)))
  return (state.params, state.opt_state), mb


def ppo_unroll_inputs(algo):
  """Parameters, optimiser state and a minibatch of 4 made-up unrolls of 5 steps, with a
  truncation and a termination in them."""
  k_state, *k = jax.random.split(jax.random.PRNGKey(7), 6)
  steps, n = TOY_PPO_GAE.unroll_length, TOY_PPO_GAE.batch_size
  state = algo.init(k_state)
  none = jnp.zeros((steps, n))
  mb = Unrolls(obs=jax.random.normal(k[0], (steps, n, 3)),
               next_obs=jax.random.normal(k[1], (steps, n, 3)),
               raw_action=jax.random.normal(k[2], (steps, n, 1)),
               log_prob=-jax.random.uniform(k[3], (steps, n), minval=0.5, maxval=1.5),
               reward=jax.random.uniform(k[4], (steps, n)), termination=none.at[3, 2].set(1.0),
               truncation=none.at[2, 1].set(1.0))
  return (state.params, state.opt_state), mb


# ---------------------------------------------------------------- the 4-device half


def _four_device_worker(out: pathlib.Path) -> None:
  """Everything the tests compare, computed on 4 devices, pickled into OUT/results.pkl."""
  from jax.sharding import PartitionSpec as P
  assert jax.device_count() == D, jax.devices()
  train_lib.make_env = toy_make_env
  results = {}

  # The harness: N steps of acting, resumed to N+M with learning, against N+M in one go.
  train_lib.train(experiment(out / "a", ACTING, D))
  shutil.copytree(out / "a", out / "acting")
  train_lib.train(experiment(out / "a", LEARNING, D), resume=True)
  train_lib.train(experiment(out / "b", LEARNING, D))

  # The layout the harness used: which arrays are split, and replicas that stay equal.
  algo = toy_d4pg()
  layout = devices.Layout.choose(D, algo)
  state = layout.init_program()(jnp.stack([jax.random.PRNGKey(s) for s in range(SEEDS)]))
  step = layout.dispatch(layout.step_program())
  before = None
  for i in range(1, 13):  # iteration 12 is the first to learn
    before = np.asarray(state.replay.priority) if i == 12 else before
    state, _ = step(state)
  leaves = {"replay.priority": state.replay.priority, "replay.obs": state.replay.obs,
            "replay.max_priority": state.replay.max_priority, "noise": state.noise,
            "env_state.obs": state.env_state.obs, "env_state.key": state.env_state.key,
            "params.critic": jax.tree.leaves(state.params.critic)[0], "key": state.key}
  results["specs"] = {k: tuple(x.sharding.spec) for k, x in leaves.items()}
  results["priority_shard_shapes"] = [s.data.shape for s in
                                      state.replay.priority.addressable_shards]
  results["priority_before"], results["priority_after"] = before, np.asarray(
      state.replay.priority)
  results["replicas_equal"] = _replicas_equal(state, layout.specs)

  # One update on a given minibatch, split 4 ways.
  sharded = layout.algo
  st, batch, weights = update_inputs(algo)
  specs = sharded.state_specs(st)
  update = jax.jit(jax.shard_map(
      lambda s, b, w: sharded._update(s, b, w, jax.random.PRNGKey(0)), mesh=layout.mesh,
      in_specs=(specs, P(AXIS), P(AXIS)), out_specs=(specs, P(AXIS), P()), check_vma=False))
  new_state, priority, metrics = jax.device_get(update(st, batch, weights))
  # Only the parts of the state that the test compares.
  results["update"] = ((new_state.params, new_state.actor_opt, new_state.critic_opt),
                       priority, metrics)

  # PPO: one minibatch step split 4 ways, then two iterations on the toy env.
  ppo = devices.Layout.choose(D, build_ppo(toy_env(), TOY_PPO))
  carry, mb = ppo_inputs(ppo.algo)
  sgd = jax.jit(jax.shard_map(
      lambda c, m: ppo.algo._sgd_step(c, (m, jax.random.PRNGKey(0))), mesh=ppo.mesh,
      in_specs=(P(), P(AXIS)), out_specs=P(), check_vma=False))
  results["ppo_sgd"] = jax.device_get(sgd(carry, mb))
  # The same with GAE per minibatch: each device holds one of the minibatch's 4 unrolls.
  ppo_gae = devices.Layout.choose(D, build_ppo(toy_env(), TOY_PPO_GAE))
  carry, mb = ppo_unroll_inputs(ppo_gae.algo)
  sgd = jax.jit(jax.shard_map(
      lambda c, m: ppo_gae.algo._sgd_step(c, (m, jax.random.PRNGKey(0))), mesh=ppo_gae.mesh,
      in_specs=(P(), P(None, AXIS)), out_specs=P(), check_vma=False))
  results["ppo_sgd_unrolls"] = jax.device_get(sgd(carry, mb))
  state = ppo.init_program()(jnp.stack([jax.random.PRNGKey(s) for s in range(SEEDS)]))
  ppo_step = ppo.dispatch(ppo.step_program())
  for _ in range(2):
    state, metrics = ppo_step(state)
  results["ppo_metrics"] = jax.device_get(metrics)
  results["ppo_obs_count"] = np.asarray(state.obs_stats.count)
  results["ppo_env_spec"] = tuple(state.env_state.obs.sharding.spec)
  results["ppo_replicas_equal"] = _replicas_equal(state, ppo.specs)

  # A real task, as the toy env cannot stand for every leaf of MJX's data.
  train_lib.make_env = REAL_MAKE_ENV
  train_lib.train(real_ppo(out / "real"))

  errors = {}
  for n in (3, 8):
    try:
      devices.Layout.choose(n, algo)
    except ValueError as e:
      errors[n] = str(e)
  results["errors"] = errors
  (out / "results.pkl").write_bytes(pickle.dumps(results))


def _replicas_equal(state, specs) -> bool:
  """Whether every replicated leaf holds the same values on every device."""
  def equal(x, spec):
    if any(spec):
      return True
    first = np.asarray(x.addressable_shards[0].data)
    return all(np.array_equal(first, np.asarray(s.data)) for s in x.addressable_shards[1:])
  return all(jax.tree.leaves(jax.tree.map(equal, state, specs)))


@pytest.fixture(scope="module", autouse=True)
def four_devices(compile_cache, tmp_path_factory):
  """Starts the 4-device half at once (it runs while this process computes its own half);
  ``four_devices()`` waits for it and returns (its results, its output directory)."""
  from conftest import FAST_COMPILE_FLAGS as flags
  out = tmp_path_factory.mktemp("four-devices")
  path = os.pathsep.join(filter(None, (str(REPO), os.environ.get("PYTHONPATH"))))
  env = {**os.environ, "JAX_PLATFORMS": "cpu", "PYTHONPATH": path,
         "XLA_FLAGS": f"{flags} --xla_force_host_platform_device_count={D}",
         "JAX_COMPILATION_CACHE_DIR": str(compile_cache),
         "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0",
         "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "0"}
  log = (out / "log.txt").open("w")
  proc = subprocess.Popen([sys.executable, __file__, str(out)], cwd=REPO, env=env, stdout=log,
                          stderr=subprocess.STDOUT)
  done = {}

  def wait():
    if not done:
      proc.wait(timeout=600)
      assert proc.returncode == 0, (out / "log.txt").read_text()[-5000:]
      done["results"] = pickle.loads((out / "results.pkl").read_bytes())
    return done["results"], out

  yield wait
  if proc.poll() is None:
    proc.kill()
  log.close()


# ---------------------------------------------------------------- without the 4 devices


def _shards(table: replay.Replay) -> replay.Replay:
  """The [T, K] table as D shards [D, T, K / D] (scalars repeated), for vmap over devices."""
  def split(x):
    if x.ndim < 2:
      return jnp.broadcast_to(x, (D,) + x.shape)
    return jnp.moveaxis(x.reshape(x.shape[:1] + (D, -1) + x.shape[2:]), 1, 0)
  return jax.tree.map(split, table)


def test_stratified_prioritized_sampling():
  """Shards of unequal priority mass, each device's code run under vmap over a named axis:
  every shard draws its own items with P_d(i) = p_i^alpha / sum_d p^alpha (chi-square); the
  weights are (R_d P_d(i))^-1 over the max of the whole batch, so the IS-weighted mean is
  the uniform mean over all items while the plain mean is not; and a new max priority
  reaches every shard while the priorities stay in theirs."""
  alpha, draws, k = 0.6, 20_000, 2 * D  # 4 rows of 2 actors per shard: 8 items each
  # A full table (every item sampleable at N = 1); shard d's priorities are scaled by m_d.
  prio = np.arange(1.0, 4 * k + 1).reshape(4, k) * np.repeat([1.0, 2.0, 5.0, 20.0], 2)
  table = replay.init(4 * k, k, 1, 1).replace(
      priority=jnp.asarray(prio, jnp.float32), num_rows=jnp.int32(4),
      max_priority=jnp.float32(prio.max()))
  shards = _shards(table)
  draw = jax.jit(jax.vmap(
      lambda t, key: replay.sample_indices(t, key, draws, 1, alpha, 1.0, AXIS), axis_name=AXIS))
  idx, w = map(np.asarray, draw(shards, jax.random.split(jax.random.PRNGKey(0), D)))
  local = np.asarray(shards.priority, np.float64).reshape(D, -1)  # [D, 8] by local index
  p = local**alpha / (local**alpha).sum(1, keepdims=True)
  raw = 1.0 / (8 * np.take_along_axis(p, idx, 1))
  np.testing.assert_allclose(w, raw / raw.max(), rtol=1e-5)
  assert w.max() == 1.0 and np.sum(w.max(1) == 1.0) == 1  # one max for the whole batch
  for d in range(D):
    _, p_value = scipy.stats.chisquare(np.bincount(idx[d], minlength=8), draws * p[d])
    assert p_value > 1e-3, d
  f = np.take_along_axis(local, idx, 1)
  np.testing.assert_allclose((w * f).sum() / w.sum(), local.mean(), rtol=0.03)
  assert f.mean() > 1.1 * local.mean()  # what the weights correct

  raise_max = jax.jit(jax.vmap(lambda t, d: replay.update_priorities(
      t, jnp.array([0]), jnp.where(d == 2, 5000.0, 0.5)[None], AXIS), axis_name=AXIS))
  raised = raise_max(shards, jnp.arange(D))
  np.testing.assert_array_equal(raised.max_priority, [5000.0] * D)
  new, old = np.array(raised.priority), np.asarray(shards.priority)
  np.testing.assert_array_equal(new[:, 0, 0], [0.5, 0.5, 5000.0, 0.5])  # each shard's item 0
  new[:, 0, 0] = old[:, 0, 0]
  np.testing.assert_array_equal(new, old)


@pytest.mark.parametrize("requested, sizes, available, processes, expected", [
    (3, dict(num_envs=16, batch_size=16), 4, 1,
     "--devices 3: it does not divide num_envs (16) and batch_size (16); valid: 0, 1, 2, 4"),
    (8, dict(num_envs=16, batch_size=16), 4, 1,
     "--devices 8 exceeds the 4 available devices; valid: 0, 1, 2, 4"),
    (2, dict(num_envs=16, batch_size=16), 4, 2,
     "--devices 2: every process's devices must take part; valid: 0, 4"),
    (0, dict(num_envs=6, batch_size=16), 4, 2,
     "the 4 devices of 2 processes cannot split num_envs (6) and batch_size (16)"),
], ids=["not-dividing", "too-many", "not-every-host", "hosts-cannot-split"])
def test_bad_device_counts(requested, sizes, available, processes, expected):
  """One line that names the valid counts."""
  with pytest.raises(ValueError) as e:
    devices.choose_count(requested, sizes, available, processes)
  assert str(e.value).startswith(expected) and "\n" not in str(e.value)


def test_device_count_by_default(capsys):
  """0 takes every device, or on one host the most that divide the sizes (DDPG's one actor
  runs on one device), saying so."""
  assert devices.choose_count(0, dict(num_envs=1024, batch_size=256), 8) == 8
  assert devices.choose_count(0, dict(num_envs=16, batch_size=16), 8, processes=2) == 8
  assert capsys.readouterr().err == ""
  assert devices.choose_count(0, dict(num_envs=1, batch_size=256), 8) == 1
  assert devices.choose_count(0, dict(num_envs=12, batch_size=36), 8) == 6
  assert "using 6 of 8 devices" in capsys.readouterr().err


@pytest.mark.parametrize("flags, expected", [
    (["--devices", "-1"], "devices must be >= 0 (0: all), got -1"),
    (["--devices", "2"], "--devices 2 exceeds the 1 available devices; valid: 0, 1"),
    (["--algo", "random", "--devices", "2"], "--devices 2: random runs on one device"),
], ids=["negative", "too-many", "not-shardable"])
def test_cli_bad_devices(flags, expected, tmp_path, capsys, monkeypatch):
  """Through the CLI, on this process's one device: exit 2, one line, no run directory."""
  monkeypatch.setattr(train_lib, "make_env", toy_make_env)
  assert jax.device_count() == 1
  argv = ["train", "--task", TASK, *flags, "--out", str(tmp_path / "runs")]
  assert cli.main(argv) == 2
  lines = capsys.readouterr().err.strip().splitlines()
  assert len(lines) == 1 and lines[0].startswith(f"d4pg-bench: error: {expected}"), lines
  assert not (tmp_path / "runs").exists()


# ---------------------------------------------------------------- 4 devices against one


@pytest.fixture(scope="module")
def one_device(compile_cache, tmp_path_factory):
  """The harness on one device: N steps of acting (copied aside), resumed to N+M."""
  out = tmp_path_factory.mktemp("one-device")
  with pytest.MonkeyPatch.context() as mp:
    mp.setattr(train_lib, "make_env", toy_make_env)
    train_lib.train(experiment(out / "a", ACTING, 1))
    shutil.copytree(out / "a", out / "acting")
    train_lib.train(experiment(out / "a", LEARNING, 1), resume=True)
  return out


def _arrays(run_dir: pathlib.Path) -> dict[str, np.ndarray]:
  return flax.serialization.msgpack_restore((run_dir / checkpoint.FILE).read_bytes())["arrays"]


def _evals(run_dir: pathlib.Path) -> dict[int, float]:
  return {r["actor_steps"]: r["eval_return_mean"]
          for r in logs.read_metrics(run_dir / logs.METRICS) if "eval_return_mean" in r}


def _seed_dirs(out: pathlib.Path) -> list[pathlib.Path]:
  run = RunConfig(algo="d4pg", task=TASK, backend="mjx")
  return [out / run.run_name(s) for s in range(SEEDS)]


def test_acting_on_4_devices_is_acting_on_one(one_device, four_devices):
  """Before learning starts, 4 devices write the replay table one device writes, through the
  harness (checkpoints of 2 seeds): parameters, optimiser states, noise, counters and flags
  bitwise; actions, rewards and returns to float rounding (the policy's matmuls run on
  blocks of 2 envs instead of 8); the same evaluations. Only the env's reset key differs,
  by design: each device resets with a key of its own, advanced once per iteration."""
  _, out4 = four_devices()
  for d1, d4 in zip(_seed_dirs(one_device / "acting"), _seed_dirs(out4 / "acting")):
    a1, a4 = _arrays(d1), _arrays(d4)
    assert a1.keys() == a4.keys() and any(k.startswith(".replay") for k in a1)
    assert a1[".actor_steps"] == a4[".actor_steps"] == ACTING
    assert a1[".learner_steps"] == a4[".learner_steps"] == 0
    assert np.any(a1[".replay.truncation"])  # episodes ended and envs were reset
    for k in a1:
      if k.startswith((".replay.action", ".replay.reward", ".env_state.physics.reward",
                       ".env_state.episode_return")):
        np.testing.assert_allclose(a4[k], a1[k], rtol=1e-6, atol=1e-6, err_msg=k)
      elif k != ".env_state.key":
        np.testing.assert_array_equal(a4[k], a1[k], err_msg=k)
    assert _evals(d1) == _evals(d4)
    assert logs.read_json(d4 / logs.META)["devices"] == D
    assert logs.read_json(d4 / logs.META)["program_seeds"] == SEEDS


def test_learning_on_4_devices_matches_one_statistically(one_device, four_devices):
  """Once learning starts the draws differ (each device samples its own shard), so the runs
  part ways; both solve the toy alike: 2 seeds each, from 5 to near 10."""
  _, out4 = four_devices()
  final = {}
  for name, out in (("1 device", one_device / "a"), ("4 devices", out4 / "b")):
    evals = [_evals(d) for d in _seed_dirs(out)]
    assert all(abs(e[0] - 5.0) < 0.5 for e in evals), (name, evals)  # untrained: a ~ 0
    final[name] = np.mean([e[LEARNING] for e in evals])
  print(f"toy bandit eval returns after {LEARNING} steps: {final}")
  assert all(r > 9.0 for r in final.values()), final
  assert abs(final["1 device"] - final["4 devices"]) < 0.8, final


def test_checkpoint_of_4_devices_resumes_on_one(one_device, four_devices, tmp_path):
  """Checkpoints hold whole arrays: a run written on 4 devices continues on one."""
  _, out4 = four_devices()
  shutil.copytree(out4 / "acting", tmp_path / "a")
  with pytest.MonkeyPatch.context() as mp:
    mp.setattr(train_lib, "make_env", toy_make_env)
    train_lib.train(experiment(tmp_path / "a", ACTING + 4 * 16, 1), resume=True)
  for d in _seed_dirs(tmp_path / "a"):
    arrays = _arrays(d)
    assert arrays[".actor_steps"] == ACTING + 4 * 16 and arrays[".learner_steps"] == 3 * 8
    meta = logs.read_json(d / logs.META)
    assert (meta["devices"], meta["resumed"], meta["status"]) == (1, 1, "finished")


def test_4_devices_resume_and_seed_are_deterministic(four_devices):
  """On 4 devices, N steps then a resume to N+M give bitwise the checkpoint and evaluations
  of N+M in one go: same seed, same device count, same numbers (CPU)."""
  _, out4 = four_devices()
  for da, db in zip(_seed_dirs(out4 / "a"), _seed_dirs(out4 / "b")):
    a, b = _arrays(da), _arrays(db)
    assert a.keys() == b.keys() and a[".learner_steps"] == b[".learner_steps"] > 0
    for k in a:
      np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    evals_a, evals_b = _evals(da), _evals(db)
    assert {k: evals_a[k] for k in evals_b} == evals_b and len(evals_b) == 3


def test_first_update_on_4_devices_is_the_one_device_update(four_devices, fast_compile):
  """The same 16 transitions as 4 x 4: gradients averaged over devices are the full-batch
  gradients (Adam's first moments, 0.1 g), and losses, priorities and parameters agree."""
  algo = toy_d4pg()
  state, batch, weights = update_inputs(algo)
  run = fast_compile(lambda s, b, w: algo._update(s, b, w, jax.random.PRNGKey(0)),
                     state, batch, weights)
  want_state, want_priority, want_metrics = jax.device_get(run(state, batch, weights))
  want_state = (want_state.params, want_state.actor_opt, want_state.critic_opt)
  got_state, got_priority, got_metrics = four_devices()[0]["update"]
  tol = dict(rtol=2e-5, atol=1e-7)
  np.testing.assert_allclose(got_priority, want_priority, **tol)
  for k in want_metrics:
    np.testing.assert_allclose(got_metrics[k], want_metrics[k], err_msg=k, **tol)
  jax.tree.map(lambda g, w: np.testing.assert_allclose(g, w, **tol), got_state, want_state)
  assert not np.allclose(want_state[0].actor["params"]["Dense_0"]["kernel"],
                         state.params.actor["params"]["Dense_0"]["kernel"])


@pytest.mark.parametrize("config,inputs,result", [
    (TOY_PPO, ppo_inputs, "ppo_sgd"), (TOY_PPO_GAE, ppo_unroll_inputs, "ppo_sgd_unrolls")])
def test_ppo_minibatch_step_on_4_devices_matches_one(four_devices, fast_compile, config, inputs,
                                                     result):
  """A PPO minibatch of 20 transitions as 4 x 5 (or of 4 unrolls as 4 x 1, each device
  computing its unroll's GAE): the loss terms (advantages normalised over the whole
  minibatch), the averaged gradient's norm and the new parameters and Adam moments agree."""
  algo = build_ppo(toy_env(), config)
  carry, mb = inputs(algo)
  run = fast_compile(lambda c, m: algo._sgd_step(c, (m, jax.random.PRNGKey(0))), carry, mb)
  want_carry, want = jax.device_get(run(carry, mb))
  got_carry, got = four_devices()[0][result]
  tol = dict(rtol=2e-5, atol=1e-7)
  for k in ("total_loss", "policy_loss", "value_loss", "approx_kl", "clip_fraction",
            "grad_norm", "policy_std"):
    np.testing.assert_allclose(got[k], want[k], err_msg=k, **tol)
  jax.tree.map(lambda g, w: np.testing.assert_allclose(g, w, **tol), got_carry, want_carry)


def test_ppo_runs_on_4_devices(four_devices):
  """Two PPO iterations on 4 devices: the envs are split, the replicas stay equal, the
  normaliser counted every device's observations, and the metrics are finite."""
  results, _ = four_devices()
  assert results["ppo_env_spec"] == (None, AXIS)
  assert results["ppo_replicas_equal"]
  np.testing.assert_array_equal(results["ppo_obs_count"], [2 * PPO_ITERATION] * SEEDS)
  for k, v in results["ppo_metrics"].items():
    assert v.shape == (SEEDS,) and np.all(np.isfinite(v)), k


def test_real_task_trains_on_4_devices(four_devices):
  """PPO on pendulum_swingup's MJX physics, split 4 ways, runs its iterations and evaluations
  to the end (until session 33 a real task died at its second iteration: a zero-size leaf
  of MJX's data came back replicated from the sharded step)."""
  _, out = four_devices()
  (d,) = (out / "real").iterdir()
  assert logs.read_json(d / logs.META)["status"] == "finished"
  lines = [json.loads(line) for line in (d / logs.METRICS).read_text().splitlines()]
  assert [line["actor_steps"] for line in lines] == [0, PPO_ITERATION, 2 * PPO_ITERATION]
  assert all(np.isfinite(line["eval_return_mean"]) for line in lines)


def test_replay_and_priorities_are_sharded(four_devices):
  """The replay table [S, T, K] is split along K (each device holds its 2 actors' columns of
  both seeds), as are the env state and the noise; parameters, keys and the max priority are
  replicated and equal on every device after learning; each shard's priorities were
  rewritten by its own draws, at most B / D = 4 per update."""
  results, _ = four_devices()
  specs = results["specs"]
  assert specs["replay.priority"] == specs["replay.obs"] == (None, None, AXIS)
  assert specs["noise"] == specs["env_state.obs"] == (None, AXIS)
  for k in ("replay.max_priority", "env_state.key", "params.critic", "key"):
    assert not any(specs[k]), k
  rows = TOY_D4PG["replay_size"] // TOY_D4PG["num_envs"]
  assert results["priority_shard_shapes"] == [(SEEDS, rows, TOY_D4PG["num_envs"] // D)] * D
  assert results["replicas_equal"]
  # Before iteration 12, the first to learn, every written item had the initial max
  # priority 1; its 8 updates rewrote those they drew (its new rows entered with 1 too).
  before, after = results["priority_before"], results["priority_after"]
  drawn = (after != before) & (before == 1.0)
  per_shard = drawn.reshape(SEEDS, rows, D, -1).sum(axis=(1, 3))  # [seeds, devices]
  assert toy_d4pg().config.updates_per_iteration == 8
  assert np.all(per_shard >= 1) and np.all(per_shard <= 8 * 4), per_shard


def test_bad_devices_on_4_devices(four_devices):
  """The layout's own check, on 4 real devices, names the valid counts."""
  errors = four_devices()[0]["errors"]
  assert errors[3] == ("--devices 3: it does not divide num_envs (8) and batch_size (16); "
                       "valid: 0, 1, 2, 4")
  assert errors[8] == "--devices 8 exceeds the 4 available devices; valid: 0, 1, 2, 4"


if __name__ == "__main__":
  _four_device_worker(pathlib.Path(sys.argv[1]))
