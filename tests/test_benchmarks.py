"""Tests of the benchmark tools that need no GPU: the Brax anchor's bookkeeping, bench-sim's
rows, the trace-based split of a program's device time by named scope, bench-learner's
candidates, and bench-ppo-step's two sides (our PPO's loss is Brax's)."""

from __future__ import annotations

import json
import pathlib
import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from benchmarks import (anchor_brax, bench_eval, bench_learner, bench_ppo_rollout,
                        bench_ppo_step, bench_sim, trace_split)
from helpers import ToyState, make_toy_env
from harness import logs
from reports.runs import load_runs


def test_estimate_compile_s_by_hand():
  """First interval 1000 steps in 12 s; later ones run 1000 steps in 2 s and 4 s (median
  3 ms/step): 12 - 1000 * 0.003 = 9 s of compilation."""
  intervals = [(1000, 12.0), (1000, 2.0), (2000, 8.0), (1000, 3.0)]
  # seconds per step of the later intervals: 0.002, 0.004, 0.003 -> median 0.003
  assert anchor_brax.estimate_compile_s(intervals) == pytest.approx(9.0)
  assert anchor_brax.estimate_compile_s([(10, 1.0), (10, 5.0)]) == 0.0  # never negative


def test_updates_per_env_step_by_hand():
  """Playground's CartpoleSwingup configs: SAC does 8 updates per step of 128 envs; PPO 16
  passes of 32 minibatches per 32 x 1024 envs x 30 steps."""
  import ml_collections
  sac = ml_collections.ConfigDict({"grad_updates_per_step": 8, "num_envs": 128,
                                   "action_repeat": 1})
  assert anchor_brax.updates_per_env_step("sac", sac) == 8 / 128
  ppo = ml_collections.ConfigDict({"num_updates_per_batch": 16, "num_minibatches": 32,
                                   "batch_size": 1024, "unroll_length": 30, "action_repeat": 2})
  assert anchor_brax.updates_per_env_step("ppo", ppo) == (16 * 32) / (32 * 1024 * 30 * 2)


def test_eval_interval_by_hand():
  """The grids s50's and s38's anchors logged. cheetah_run's PPO: 60 M steps, 20 evaluations,
  10 resets per evaluation of 1024 x 30 x 32 = 983 040 steps: ceil(60e6 / (19 * 9 830 400))
  = 1 training step a reset, 9 830 400 env steps apart, and no finer at 80 evaluations.
  walker_walk's SAC: 128 envs, 5 M steps after a prefill of 64 x 128 = 8 192:
  ceil(4 991 808 / (19 * 128)) = 2 053 actor steps, 262 784 env steps apart."""
  import ml_collections
  ppo = ml_collections.ConfigDict({"batch_size": 1024, "unroll_length": 30, "num_minibatches": 32,
                                   "num_timesteps": 60_000_000, "num_evals": 20,
                                   "num_resets_per_eval": 10, "action_repeat": 1})
  assert anchor_brax.eval_interval("ppo", ppo) == 9_830_400
  ppo.num_evals = 80
  assert anchor_brax.eval_interval("ppo", ppo) == 9_830_400
  ppo.num_resets_per_eval = 0  # no resets: the epoch's floor is one training step
  assert anchor_brax.eval_interval("ppo", ppo) == 983_040  # ceil(60e6 / (79 * 983 040)) = 1
  sac = ml_collections.ConfigDict({"num_envs": 128, "min_replay_size": 8192,
                                   "num_timesteps": 5_000_000, "num_evals": 20})
  assert anchor_brax.eval_interval("sac", sac) == 262_784


def test_eval_interval_is_the_grid_of_every_committed_anchor_run():
  """Every Brax run under benchmarks/results logged its evaluations ``eval_interval`` apart
  (after its first training epoch, which SAC's prefill lengthens)."""
  import ml_collections
  root = pathlib.Path(__file__).parent.parent / "benchmarks" / "results"
  checked = 0
  for d in sorted(root.glob("**/runs/*-brax_*")):
    config = json.loads((d / logs.CONFIG).read_text())
    steps = [json.loads(line)["actor_steps"] for line in (d / logs.METRICS).open()]
    if len(steps) < 3:
      continue
    algo = config["algo"].removeprefix("brax_")
    interval = anchor_brax.eval_interval(algo, ml_collections.ConfigDict(config["algo_config"]))
    assert set(np.diff(steps[1:])) == {interval}, d
    checked += 1
  assert checked >= 40  # session 50 counted 45


def test_recorder_takes_compilation_out(tmp_path):
  """Brax's walltime includes the first interval's compile; the lines written do not, and the
  first line waits until the second interval shows the steady rate."""
  path = tmp_path / logs.METRICS
  rec = anchor_brax._Recorder(path, minutes=0.0)
  rec(0, {"eval/episode_reward": 10.0, "eval/episode_reward_std": 1.0, "eval/walltime": 2.0})
  assert len(logs.read_metrics(path)) == 1  # step 0: nothing to correct
  rec(100, {"training/walltime": 21.0, "training/sps": 100.0, "eval/walltime": 4.0,
            "eval/episode_reward": 20.0})
  assert len(logs.read_metrics(path)) == 1  # held back
  rec(200, {"training/walltime": 22.0, "training/sps": 100.0, "eval/walltime": 6.0,
            "eval/episode_reward": 30.0})
  rows = logs.read_metrics(path)
  assert [r["actor_steps"] for r in rows] == [0, 100, 200]
  # 21 s for the first 100 steps, 1 s per 100 steps after: 20 s of compilation.
  assert [r["compile_s"] for r in rows[1:]] == [pytest.approx(20.0)] * 2
  assert [r["compile_step_s"] for r in rows[1:]] == [pytest.approx(20.0)] * 2  # all it knows
  assert [r["wall_clock_s"] for r in rows] == [0.0, pytest.approx(1.0), pytest.approx(2.0)]
  assert [r["eval_s"] for r in rows] == [2.0, 4.0, 6.0]  # Brax's eval walltime is cumulative
  assert rows[2]["eval_return_mean"] == 30.0 and rows[2]["brax_walltime_s"] == 22.0
  # Rates from the intervals (compile out of the first), not Brax's training/sps.
  assert [r["env_steps_per_s"] for r in rows[1:]] == [pytest.approx(100.0)] * 2
  assert rows[2]["brax_sps"] == 100.0


def test_recorder_cut_off_after_one_interval_says_its_compile_is_unknown(tmp_path):
  """Killed in its second epoch, a run has no steady rate to estimate compilation from: its
  lines carry Brax's walltime as it is and a null compile time, not a made-up zero."""
  path = tmp_path / logs.METRICS
  rec = anchor_brax._Recorder(path, minutes=0.0)
  rec(0, {"eval/episode_reward": 10.0})
  rec(100, {"training/walltime": 12.0, "eval/episode_reward": 20.0})
  rec.finish()
  rows = logs.read_metrics(path)
  assert [r["actor_steps"] for r in rows] == [0, 100]
  assert rows[1]["compile_s"] is None and rows[1]["compile_step_s"] is None
  assert rows[1]["wall_clock_s"] == 12.0 and rows[1]["env_steps_per_s"] == pytest.approx(100 / 12)


def test_recorder_stops_at_the_budget(tmp_path):
  rec = anchor_brax._Recorder(tmp_path / logs.METRICS, minutes=0.5)
  rec(100, {"training/walltime": 20.0})
  rec(200, {"training/walltime": 30.0})  # compile 10 s: 20 s of training
  with pytest.raises(anchor_brax._BudgetReached):
    rec(300, {"training/walltime": 40.0})  # 30 s of training: the half minute is up


def test_shim_device_put_replicated():
  """One copy per device, stacked on a leading axis and sharded over the devices; jax is
  left as it was afterwards."""
  had = hasattr(jax, "device_put_replicated")
  with anchor_brax._brax_shims():
    tree = {"w": jnp.arange(3.0), "b": jnp.float32(2.0)}
    out = jax.device_put_replicated(tree, jax.local_devices())
  n = len(jax.local_devices())
  np.testing.assert_array_equal(out["w"], np.tile(np.arange(3.0), (n, 1)))
  assert out["b"].shape == (n,)
  assert hasattr(jax, "device_put_replicated") == had


def test_shim_shards_over_braxs_pmap_axis():
  """The shim's mesh axis is the one Brax's trainers pmap over, so that Brax's evaluator does
  not compile again at every evaluation (results/2026-12-20-cpu-s28)."""
  from brax.training.agents.ppo import train as ppo_train
  from brax.training.agents.sac import train as sac_train
  assert anchor_brax.BRAX_PMAP_AXIS == ppo_train._PMAP_AXIS_NAME == sac_train._PMAP_AXIS_NAME
  if hasattr(jax, "device_put_replicated"):
    pytest.skip("this jax has its own device_put_replicated: no shim")
  with anchor_brax._brax_shims():
    out = jax.device_put_replicated(jnp.arange(3.0), jax.local_devices())
  assert out.sharding.mesh.axis_names == (anchor_brax.BRAX_PMAP_AXIS,)


def test_brax_evaluator_compiles_once_under_the_shim():
  """Parameters through the shim (weak-typed leaves made strong, as Brax's pmap returns them)
  and the evaluator's first donated state put on their mesh: Brax's evaluator compiles at its
  first call only, where it compiled again at its second (results/2026-12-20-cpu-s29)."""
  if hasattr(jax, "device_put_replicated"):
    pytest.skip("this jax has its own device_put_replicated: no shim")
  from brax.training import acting
  from mujoco_playground import dm_control_suite, wrapper
  env = wrapper.wrap_for_brax_training(
      dm_control_suite.load("CartpoleBalance", config_overrides={"impl": "jax"}),
      episode_length=3, action_repeat=1)
  policy_fn = lambda params: lambda obs, key: (
      jnp.zeros(obs.shape[:-1] + (1,)) * params["eps"], {})
  run_evaluation = acting.Evaluator.run_evaluation
  with anchor_brax._brax_shims():
    evaluator = acting.Evaluator(env, policy_fn, num_eval_envs=2, episode_length=3,
                                 action_repeat=1, key=jax.random.PRNGKey(0))
    first = jax.tree.map(lambda x: x[0], jax.device_put_replicated(
        {"eps": jnp.asarray(1e-2)}, jax.local_devices()))  # std_eps-like: weak-typed
    assert not first["eps"].weak_type
    later = jax.jit(lambda p: jax.tree.map(lambda x: 2.0 * x, p))(first)  # an epoch's output
    for params in (first, later, later):
      evaluator.run_evaluation(params, {})
  assert evaluator._generate_eval_unroll._cache_size() == 1
  assert acting.Evaluator.run_evaluation is run_evaluation  # restored


def test_the_evaluators_first_donated_state_is_strongly_typed(monkeypatch):
  """cheetah_run's reset leaves data.time weak-typed, and the evaluator's state comes back
  from its first call strongly typed: started weak, the evaluator compiled twice, 52 s more a
  Brax PPO run on an H100 (s50; reproduced on the CPU in session 58). The shim starts it as it
  comes back: here a reset's output with one weak leaf, evaluated by a stand-in."""
  if hasattr(jax, "device_put_replicated"):
    pytest.skip("this jax has its own device_put_replicated: no shim")
  from brax.training import acting
  seen = []
  monkeypatch.setattr(acting.Evaluator, "run_evaluation",
                      lambda self, params, *a, **k: seen.append(self._eval_state_to_donate))
  reset = jax.jit(lambda: {"time": jax.lax.broadcast(jnp.asarray(0.0), (2,)),
                           "pos": jnp.zeros(2)})
  evaluator = types.SimpleNamespace(_eval_state_to_donate=reset())
  assert evaluator._eval_state_to_donate["time"].weak_type
  with anchor_brax._brax_shims():
    params = jax.tree.map(lambda x: x[0], jax.device_put_replicated(
        {"w": jnp.ones(3)}, jax.local_devices()))  # unpmapped, as Brax evaluates them
    acting.Evaluator.run_evaluation(evaluator, params)
  ((state,),) = [seen]
  assert not any(leaf.weak_type for leaf in jax.tree.leaves(state))
  assert state["time"].dtype == jnp.float32 and state["time"].tolist() == [0.0, 0.0]
  assert state["pos"].sharding == jax.tree.leaves(params)[0].sharding


def test_overrides_and_bad_settings():
  assert anchor_brax.parse_overrides(("num_envs=1024", "learning_rate=3e-4", "x=abc")) == {
      "num_envs": 1024, "learning_rate": 3e-4, "x": "abc"}
  with pytest.raises(ValueError, match="KEY=VALUE"):
    anchor_brax.parse_overrides(("num_envs",))
  config = anchor_brax.playground_config("ppo", "CartpoleSwingup", {"num_envs": 64})
  assert config.num_envs == 64 and config.num_minibatches == 32  # Playground's value kept
  for algo in ("ppo", "sac"):  # evaluated as the harness does: no exploration noise
    default = anchor_brax.playground_config(algo, "CartpoleSwingup", {})
    assert default.deterministic_eval
    assert "deterministic_eval" in anchor_brax._trainer(algo, default)[0].keywords
  stochastic = anchor_brax.playground_config("ppo", "CartpoleSwingup",
                                             {"deterministic_eval": False})
  assert stochastic.deterministic_eval is False  # Brax's default, on request
  with pytest.raises(ValueError, match="Did you mean 'num_envs'") as e:
    anchor_brax.playground_config("ppo", "CartpoleSwingup", {"num_env": 64})
  assert "\n" not in str(e.value)


def test_bad_task_is_one_line(capsys):
  assert anchor_brax.main(["--task", "hopper", "--backend", "mjx"]) == 2
  assert "Valid: brax" in capsys.readouterr().err


def test_sweep_configs_follow_the_spec():
  configs = anchor_brax.sweep_configs("sweeps/suite.toml", out="/tmp/x")
  assert len(configs) == 6 * 2
  assert {(c.algo, c.minutes, c.benchmark, c.out) for c in configs} == {
      ("ppo", 10.0, "suite", "/tmp/x"), ("sac", 10.0, "suite", "/tmp/x")}
  # The anchors run each task on the backend that the sweep's own runs use.
  from harness.sweep import build_grid, load_spec
  cells = build_grid(load_spec(pathlib.Path("sweeps/suite.toml")), "sweeps/suite.toml")
  assert {(c.task, c.backend) for c in configs} == {(c.exp.run.task, c.exp.run.backend)
                                                    for c in cells}


def test_anchor_sweep_checks_the_spec_first(tmp_path, capsys):
  """A spec that ``d4pg-bench sweep`` refuses starts no anchor: one line, exit 2."""
  spec = tmp_path / "spec.toml"
  spec.write_text(pathlib.Path("sweeps/suite.toml").read_text().replace(
      'task_backends = {humanoid_run = ["warp"]}', 'task_backends = {humanoid_run = ["wrap"]}'))
  assert anchor_brax.main(["sweep", str(spec), "--out", str(tmp_path / "runs")]) == 2
  err = capsys.readouterr().err
  assert "Did you mean 'warp'?" in err and err.count("\n") == 1
  assert not (tmp_path / "runs").exists()


def test_anchor_logs_are_readable_runs(tmp_path):
  """What an anchor writes loads in the reports like any run."""
  d = tmp_path / "cartpole_swingup-mjx-brax_ppo-seed0"
  d.mkdir()
  logs.write_json_atomic(d / logs.CONFIG, {
      "schema_version": logs.SCHEMA_VERSION, "algo": "brax_ppo", "variant": "brax_ppo",
      "task": "cartpole_swingup", "backend": "mjx", "seed": 0, "benchmark": "suite",
      "algo_config": {}, "run": {}})
  logs.write_json_atomic(d / logs.META, {"status": "finished", "device": "cpu"})
  rec = anchor_brax._Recorder(d / logs.METRICS, minutes=0.0, updates_per_env_step=0.5)
  for step, wall, ret in [(0, 0.0, 5.0), (100, 11.0, 50.0), (200, 12.0, 90.0)]:
    rec(step, {"training/walltime": wall, "eval/episode_reward": ret})
  rec.finish()
  (run,) = load_runs([tmp_path])
  assert run.variant == "brax_ppo" and run.task == "cartpole_swingup"
  # Compile 11 - 100 * 0.01 = 10 s: both intervals run 100 steps/s, so 50 updates/s.
  np.testing.assert_allclose(run.series("env_steps_per_s"), [100.0, 100.0])
  np.testing.assert_allclose(run.series("updates_per_s"), [50.0, 50.0])


@pytest.mark.usefixtures("lowered_compiles_fast")
def test_bench_sim_writes_a_row_per_measurement(tmp_path):
  """A row for restart "cond" and one per refill interval of restart "ahead" (0: once per
  scan, here of 3 steps); run_s is rounded to 1e-6 s and the rate to 1 step/s, so the rate
  is bounded by both roundings."""
  out = tmp_path / "sim.json"
  assert bench_sim.main(["--tasks", "cartpole_swingup", "--batch-sizes", "4", "--steps", "3",
                         "--restarts", "cond", "ahead", "--refill-every", "0", "1",
                         "--out", str(out)]) == 0
  rows = json.loads(out.read_text())["rows"]
  assert [(r["batch"], r["steps"], r["restart"], r["refill_every"]) for r in rows] == [
      (4, 3, "cond", None), (4, 3, "ahead", 3), (4, 3, "ahead", 1)]
  for row in rows:
    slowest, fastest = 4 * 3 / (row["run_s"] + 5e-7), 4 * 3 / (row["run_s"] - 5e-7)
    assert slowest - 0.5 <= row["env_steps_per_s"] <= fastest + 0.5
    assert min(row["setup_s"], row["compile_s"], row["run_s"]) > 0


@pytest.mark.parametrize("every", ["2", "-1"])
def test_bench_sim_refuses_a_refill_interval_that_does_not_divide_the_steps(every, capsys):
  with pytest.raises(SystemExit) as e:
    bench_sim.main(["--steps", "3", "--refill-every", every])
  assert e.value.code == 2
  assert "--refill-every must be 0 or a divisor of --steps (3)" in capsys.readouterr().err


def _ppo_sides(batch_size=8):
  """Our PPO and Brax's loss on walker_walk, with one set of weights (ours, copied into
  Brax's layout: both are Brax's MLPs, layer for layer) and one minibatch with a
  termination and no time-limit cut (Brax masks a cut step, ours bootstraps it)."""
  from tasks import get_task
  spec = get_task("walker_walk")
  mb = bench_ppo_step.unrolls(jax.random.PRNGKey(0), batch_size, 30, spec)
  mb = mb.replace(truncation=jnp.zeros_like(mb.truncation),
                  termination=mb.termination.at[5, 3].set(1.0))
  algo, params = bench_ppo_step.our_ppo(spec, mb)
  brax_loss, brax_params, normalizer = bench_ppo_step.brax_loss(spec)

  def copy_into(theirs, ours):
    leaves, treedef = jax.tree.flatten(theirs)
    assert [x.shape for x in jax.tree.leaves(ours)] == [x.shape for x in leaves]
    return jax.tree.unflatten(treedef, jax.tree.leaves(ours))

  brax_params = brax_params.replace(policy=copy_into(brax_params.policy, params.policy),
                                    value=copy_into(brax_params.value, params.value))
  ours = lambda p, key: algo._loss(p, mb, key)
  theirs = lambda p, key: brax_loss(p, normalizer, bench_ppo_step.brax_transition(mb), key)
  return (ours, params), (theirs, brax_params)


def test_our_ppo_loss_is_braxs_on_the_same_weights_and_data():
  (ours, params), (theirs, brax_params) = _ppo_sides()
  key = jax.random.PRNGKey(5)
  (total, m), (brax_total, bm) = ours(params, key), theirs(brax_params, key)
  # Brax halves the squared error and then weights it by c_V; ours reports it before c_V.
  np.testing.assert_allclose(0.5 * m["value_loss"], bm["v_loss"], rtol=1e-5)
  np.testing.assert_allclose(-1e-2 * m["entropy"], bm["entropy_loss"], rtol=1e-5)
  # Brax's advantage is r + gamma G_lambda(t+1) - V(x_t), GAE's r + gamma V(x_t+1) - V(x_t) +
  # gamma lambda A(t+1): they differ by gamma (1 - lambda) A(t+1), which normalising the
  # advantages keeps small.
  np.testing.assert_allclose(m["policy_loss"], bm["policy_loss"], atol=1e-3)
  np.testing.assert_allclose(total, brax_total, rtol=1e-4)
  grads = jax.grad(lambda p: ours(p, key)[0])(params)
  brax_grads = jax.grad(lambda p: theirs(p, key)[0])(brax_params)
  for g, bg in zip(jax.tree.leaves(grads), jax.tree.leaves(brax_grads)):
    np.testing.assert_allclose(g, bg, atol=1e-4, rtol=1e-3)


def test_bench_ppo_step_writes_both_sides(tmp_path):
  out = tmp_path / "step.json"
  assert bench_ppo_step.main(["--batch-sizes", "4", "--repeats", "2", "--out", str(out)]) == 0
  ours, brax = json.loads(out.read_text())["rows"]
  assert (ours["side"], brax["side"]) == ("ours", "brax")
  for row in (ours, brax):
    assert row["gflop"] > 0 and row["fusions"] > 0 and row["median_ms"] > 0
  assert ours["median_vs_brax"] == pytest.approx(ours["median_ms"] / brax["median_ms"],
                                                  rel=1e-2)


def test_bench_ppo_rollout_times_both_sides_at_one_shape(tmp_path, capsys):
  """4 envs x 2 unrolls of cartpole_swingup's 30 steps: 240 env steps a rollout on each side.
  Brax's auto-reset is a ``where`` (no conditional, no wait for a GPU); our restart "cond"
  is one."""
  out = tmp_path / "rollout.json"
  assert bench_ppo_rollout.main(["--task", "cartpole_swingup", "--num-envs", "4",
                                 "--num-unrolls", "2", "--sides", "ours", "brax",
                                 "--repeats", "2", "--out", str(out)]) == 0
  ours, brax = json.loads(out.read_text())["rows"]
  assert (ours["side"], brax["side"]) == ("ours", "brax")
  for row in (ours, brax):
    assert (row["num_envs"], row["rollout_length"], row["env_steps"]) == (4, 60, 240)
    assert row["fusions"] > 0 and row["whiles"] >= 2
    assert 0 < row["min_ms"] <= row["median_ms"] and row["min_ms"] <= row["mean_ms"]
    assert row["env_steps_per_s"] == pytest.approx(240 / (row["mean_ms"] / 1e3), rel=1e-2)
  assert (ours["conditionals"], brax["conditionals"]) == (1, 0)
  assert ours["mean_vs_brax"] == pytest.approx(ours["mean_ms"] / brax["mean_ms"], rel=1e-2)
  assert "mean_vs_brax" not in brax
  # Each compile is told as it ends: a call cut mid-row keeps what it had in its log.
  assert "cartpole_swingup: ours compiled in " in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--num-envs", "0"], "--num-envs and --num-unrolls must be >= 1"),
    (["--task", "ant"], "'ant' is not one (valid: acrobot_swingup, "),
    (["--task", "cheetah_walk"], "'cheetah_walk' is not one"),
])
def test_bench_ppo_rollout_refuses_what_it_cannot_run(args, message, capsys):
  with pytest.raises(SystemExit) as e:
    bench_ppo_rollout.main(args)
  assert e.value.code == 2 and message in capsys.readouterr().err


def test_bench_eval_times_the_three_programs_on_the_same_returns(tmp_path, capsys):
  out = tmp_path / "eval.json"
  assert bench_eval.main(["--tasks", "cartpole_swingup", "--envs", "2", "--repeats", "1",
                          "--batch", "3", "--out", str(out)]) == 0
  # Each compile and round is told as it ends (session 53's GPU call was cut mid-row and
  # left nothing): a cut run keeps its times in the log.
  err = capsys.readouterr().err.splitlines()
  assert [line.split(" compiled")[0] for line in err if " compiled in " in line] == [
      f"cartpole_swingup: {name}" for name in ("per_seed", "batch", "vmap_of_one")]
  assert any(line.startswith("cartpole_swingup: round 1/1: per_seed ") for line in err)
  (row,) = json.loads(out.read_text())["rows"]
  assert row["returns_equal"] and row["steps"] == 1000 and row["batch"] == 3
  assert row["per_seed_s"] > 0 and row["vmap_of_one_s"] > 0 and row["batch_s"] > 0
  assert row["ratio_vmap_of_one"] == pytest.approx(row["vmap_of_one_s"] / row["per_seed_s"])
  assert row["batch_ratio"] == pytest.approx(row["batch_s"] / (3 * row["per_seed_s"]))


def test_bench_eval_needs_a_batch_of_two(capsys):
  with pytest.raises(SystemExit) as e:
    bench_eval.main(["--tasks", "cartpole_swingup", "--batch", "1"])
  assert e.value.code == 2 and "--batch >= 2" in capsys.readouterr().err


@pytest.mark.parametrize("task,valid", [("no_such_task", "cartpole_swingup"), ("hopper", "brax")])
def test_bench_eval_names_the_valid_choices(task, valid, capsys):
  """An unknown task, or one its backend cannot run, stops before any compile."""
  with pytest.raises(SystemExit) as e:
    bench_eval.main(["--tasks", task])
  assert e.value.code == 2 and valid in capsys.readouterr().err


_HLO = """HloModule jit_step, entry_computation_layout={(f32[4]{0})->f32[4]{0}}

%body (p: f32[4]) -> f32[4] {
  %sin.1 = f32[4]{0} sine(%p), metadata={op_name="jit(step)/while/body/sim/physics/sin"}
  ROOT %mul.2 = f32[4]{0} multiply(%sin.1, %sin.1), metadata={op_name="jit(step)/update/mul"}
}

ENTRY %main (x: f32[4]) -> f32[4] {
  %copy.3 = f32[4]{0} copy(%x)
  %add.4 = f32[4]{0} add(%copy.3, %copy.3), metadata={op_name="jit(step)/add"}
  ROOT %fusion.5 = f32[4]{0} fusion(%add.4), kind=kLoop, metadata={op_name="jit(step)/sim/update/x"}
}
"""


def test_op_scopes_take_the_outermost_scope_asked_for():
  module, scopes = trace_split.op_scopes(_HLO, ("sim", "update"))
  assert module == "jit_step"
  # copy.3 has no op_name (XLA's own), so it is absent and counts as UNNAMED.
  assert scopes == {"sin.1": "sim", "mul.2": "update", "add.4": "", "fusion.5": "sim"}
  with pytest.raises(ValueError, match="HloModule"):
    trace_split.op_scopes("not hlo", ("sim",))


def test_device_time_prefers_the_device_timeline():
  _, scopes = trace_split.op_scopes(_HLO, ("sim", "update"))
  ev = lambda pid, op, dur, module="jit_step": {
      "ph": "X", "pid": pid, "dur": dur, "args": {"hlo_module": module, "hlo_op": op}}
  host = [ev(1, "sin.1", 50.0), ev(1, "mul.2", 50.0)]
  device = [ev(2, "sin.1", 3.0), ev(2, "mul.2", 5.0), ev(2, "copy.3", 2.0),
            ev(2, "add.4", 1.0), ev(2, "sin.1", 7.0, module="jit_other")]
  named = {"ph": "M", "pid": 2, "name": "process_name", "args": {"name": "/device:GPU:0"}}
  by_scope = trace_split.device_time_by_scope(host + device + [named], "jit_step", scopes)
  assert by_scope == pytest.approx({"sim": 3e-6, "update": 5e-6, trace_split.UNNAMED: 2e-6,
                                    "": 1e-6})
  # No device timeline (a CPU trace): the host's events are the ones that ran the ops.
  assert trace_split.device_time_by_scope(host, "jit_step", scopes) == pytest.approx(
      {"sim": 50e-6, "update": 50e-6})
  # Kernels are counted on the same events: the other module's sin.1 is not one of them.
  assert trace_split.kernels_by_scope(host + device + [named], "jit_step", scopes) == {
      "sim": 1, "update": 1, trace_split.UNNAMED: 1, "": 1}


def test_an_unusable_trace_says_what_it_holds():
  events = [{"ph": "X", "dur": 1.0, "args": {"name": "k", "correlation_id": 3}},
            {"ph": "X", "dur": 2.0, "args": {"name": "m"}}, {"ph": "M", "args": {"x": 1}}]
  assert trace_split._describe(events) == (
      "2 timed events; their most common args: name, correlation_id")
  assert trace_split._describe([]) == "0 timed events; their most common args: none"


def test_trace_split_of_a_real_program():
  def step(x):
    with jax.named_scope("sim"):
      x = jnp.sin(x) @ x
    with jax.named_scope("update"):
      for _ in range(3):
        x = jnp.tanh(x) @ x.T
    return x
  split = trace_split.trace_split(step, jnp.eye(128), ("sim", "update"), repeats=2)
  assert {"sim", "update"} <= set(split["fractions"])
  assert sum(split["fractions"].values()) == pytest.approx(1.0)
  assert split["device_s"] > 0 and split["wall_s"] > 0
  assert split["kernels"]["update"] >= 3  # per call: the trace's two calls are averaged


SAME_MATHS = [name for name, c in bench_learner.CANDIDATES.items()
              if c.same_maths and name != "default"]


def _toy_env():
  """A toy env of cartpole_swingup's shapes: the learner's maths without a simulator."""
  def reset(key):
    del key
    return ToyState(obs=jnp.zeros(5), reward=jnp.float32(0), done=jnp.float32(0),
                    t=jnp.float32(0))

  def step(s, action):
    return s.replace(reward=-jnp.sum(jnp.square(action)), t=s.t + 1)

  return make_toy_env("cartpole_swingup", 1000, reset, step)


def _filled_toy(agent, **overrides):
  """``agent`` on the toy env with a full table of random transitions."""
  algo, _, state = bench_learner._filled_agent(
      _toy_env(), agent, num_envs=4, replay_size=256, min_replay_size=16, batch_size=16,
      **overrides)
  return algo, state


KEY = jax.random.PRNGKey(3)


@pytest.fixture(scope="module")
def learner_step():
  """(state after one learner step, its metrics) of the learner itself, from KEY."""
  algo, state = _filled_toy(bench_learner.D4PG)
  return jax.jit(algo._learner_step)(state, KEY)


@pytest.mark.parametrize("candidate", SAME_MATHS)
def test_candidates_compute_the_learners_maths(candidate, learner_step):
  """A learner step of each candidate that claims the learner's maths gives the learner's
  parameters, priorities and losses, from the same initial state and key (up to float
  rounding; the optimiser states' layouts may differ)."""
  c = bench_learner.CANDIDATES[candidate]
  algo, state = _filled_toy(c.agent, **c.overrides)
  want, want_metrics = learner_step
  # Compiled as bench-learner compiles it: an option XLA cannot parse fails here, on any
  # backend (the CPU ignores GPU options, but still parses them).
  step = jax.jit(algo._learner_step).lower(state, KEY).compile(c.compiler_options)
  got, got_metrics = step(state, KEY)
  close = lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-6)
  jax.tree.map(close, got.params, want.params)
  close(got.replay.priority, want.replay.priority)
  close(got_metrics["critic_loss"], want_metrics["critic_loss"])
  close(got_metrics["actor_loss"], want_metrics["actor_loss"])


def _toy_bench_learner(tmp_path, monkeypatch, *flags) -> list[dict]:
  """The rows of bench-learner on the toy env, at toy sizes, with ``flags``."""
  monkeypatch.setattr(bench_learner, "_env", lambda task, backend: _toy_env())
  out = tmp_path / "learner.json"
  assert bench_learner.main(["--batch-sizes", "16", "--learner-num-envs", "8", "--replay-size",
                             "16384", "--updates", "2", *flags, "--out", str(out)]) == 0
  return json.loads(out.read_text())["rows"]


@pytest.mark.usefixtures("lowered_compiles_fast")
def test_bench_learner_runs_every_part_it_records(tmp_path, monkeypatch):
  """bench-learner end to end, traced: every measurement ends as a row and no trace as an
  error row. A mistake that only running finds (session 6 left a name undefined in the
  traced path) then costs CPU seconds here, not a GPU call."""
  rows = _toy_bench_learner(tmp_path, monkeypatch, "--num-envs", "4", "--iterations", "1",
                            "--loop-candidates", "graph_while", "stacked_forward", "--trace",
                            "--breakdown")
  assert [r["part"] for r in rows] == (["learner", "learner_trace"] * 2 + ["breakdown"]
                                       + ["loop", "loop_candidate", "loop_candidate",
                                          "loop_trace"])
  assert not [r for r in rows if "error" in r]
  learner, breakdown, loop = rows[:4], rows[4], rows[5:]
  assert [r["num_envs"] for r in learner + loop] == [8] * 4 + [4] * 4
  # stacked_forward (its own learner class, so its own table) runs at the cell's batch.
  assert [r.get("candidate") for r in loop] == [None, "graph_while", "stacked_forward", None]
  assert len({r["batch"] for r in loop}) == 1
  assert all(r["kernels"] > 0 for r in rows if r["part"].endswith("_trace"))
  assert breakdown["step_kernels"] > 0
  assert all(breakdown[f"{k}_ms"] > 0
             for k in ("sample", "sample_count_search", "draw_levels_2", "draw_levels_3",
                       "draw_levels_4", "gather", "update", "step"))


@pytest.mark.usefixtures("lowered_compiles_fast")
def test_bench_learner_times_each_number_of_seeds(tmp_path, monkeypatch):
  """``--seeds 1 2``: the learner as it is and the loop split at 1 and 2 seeds in one
  program; the program's rates are the seeds' times the per-seed ones."""
  rows = _toy_bench_learner(tmp_path, monkeypatch, "--num-envs", "4", "--iterations", "1",
                            "--seeds", "1", "2")
  assert [(r["part"], r["prioritized"] if r["part"] == "learner" else None, r["seeds"])
          for r in rows] == [("learner", True, 1), ("learner", True, 2), ("learner", False, 1),
                             ("learner", False, 2), ("loop", None, 1), ("loop", None, 2)]
  for r in rows:
    per_seed, program = ((r["updates_per_s"] * r["batch"], r["samples_per_s"])
                         if r["part"] == "learner"
                         else (r["env_steps_per_s"], r["env_steps_per_s_device"]))
    assert program == pytest.approx(r["seeds"] * per_seed, rel=1e-3, abs=1)


def test_a_vmapped_seed_steps_as_it_would_alone():
  """Each seed of a ``_stacked`` state under ``_seeded`` takes the learner step that its
  state and key give it alone: the seed axis adds work, not coupling."""
  algo, state = _filled_toy(bench_learner.D4PG)
  stacked = bench_learner._stacked(state, 2, KEY)
  keys = jax.random.split(KEY, 2)
  both, _ = jax.jit(bench_learner._seeded(algo._learner_step, 2))(stacked, keys)
  alone, _ = jax.jit(algo._learner_step)(state, keys[1])
  close = lambda a, b: np.testing.assert_allclose(a[1], b, rtol=1e-4, atol=1e-6)
  jax.tree.map(close, both.params, alone.params)
  close(both.replay.priority, alone.replay.priority)
  assert both.key.shape == (2, *state.key.shape)


def test_the_breakdown_traces_the_sampler_with_the_search_it_is_given():
  """``sample_count_search`` must time the old search, not the library's: the swap holds
  while the jitted draw traces (every level of the draw calls it) and is undone after."""
  from algorithms.d4pg import replay
  table = replay.init(8, 2, 1, 1)
  table = replay.insert(table, obs=jnp.zeros((4, 2, 1)), action=jnp.zeros((4, 2, 1)),
                        reward=jnp.zeros((4, 2)), termination=jnp.zeros((4, 2)),
                        truncation=jnp.zeros((4, 2)), next_obs=jnp.zeros((4, 2, 1)))
  seen = []

  def spy(weights, cdf, target):
    seen.append(weights.shape)
    return bench_learner._count_search(weights, cdf, target)

  library = replay._first_above
  draw = jax.jit(bench_learner._with_search(
      spy, lambda rp, k: replay.sample_indices(rp, k, 5, 1, 0.6, 1.0)[0]))
  idx = draw(table, jax.random.PRNGKey(0))
  assert len(seen) == replay.DRAW_LEVELS and idx.shape == (5,)
  assert replay._first_above is library


@pytest.mark.usefixtures("lowered_compiles_fast")
def test_bench_learner_records_a_failed_candidate_and_goes_on(tmp_path, monkeypatch):
  """A candidate the compiler rejects becomes an error row; the candidates after it still
  run (on a GPU call, they are what the call was for)."""
  bogus = bench_learner.Candidate(compiler_options={"xla_gpu_enable_command_buffer": "BOGUS"})
  monkeypatch.setattr(bench_learner, "CANDIDATES", {
      "default": bench_learner.Candidate(), "bogus": bogus,
      "no_clip": bench_learner.CANDIDATES["no_clip"]})
  rows = _toy_bench_learner(tmp_path, monkeypatch, "--candidates", "--skip-loop")
  assert [(r["candidate"], "error" in r) for r in rows] == [
      ("default", False), ("default", False), ("bogus", True), ("no_clip", False)]
  assert "BOGUS" in rows[2]["error"]
