"""Tests for the experiment harness: CLI, run directories, resume, interruption, failures."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import time
import types

import flax.serialization
import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tasks
from harness import checkpoint, cli, devices, logs
from harness import meta as meta_lib
from harness import train as train_lib
from harness.config import RunConfig
from harness.evaluation import evaluate
from tasks.env import BatchedEnv

TASK, BACKEND = "cartpole_swingup", "mjx"

# A D4PG small enough for CPU: 16 actor steps and one learner update per iteration.
TINY_D4PG = dict(num_envs=4, unroll_length=4, replay_size=4000, min_replay_size=64,
                 batch_size=32, replay_ratio=2.0, actor_layers=(32, 32), critic_layers=(32, 32))
EVAL_EVERY, EVAL_ENVS = 320, 2
N, M = 640, 320  # first leg, then the resumed extension (both multiples of EVAL_EVERY)

# The random baseline through the CLI: 256 envs x 16 steps = 4096 actor steps per iteration.
RANDOM_FLAGS = ["train", "--algo", "random", "--task", TASK, "--backend", BACKEND,
                "--eval-every", 8192, "--eval-envs", 4]
RANDOM_RUN = f"{TASK}-{BACKEND}-random-seed0"


def _d4pg(out, env_steps: int) -> train_lib.Experiment:
  run = RunConfig(algo="d4pg", task=TASK, backend=BACKEND, env_steps=env_steps,
                  eval_every=EVAL_EVERY, eval_envs=EVAL_ENVS, out=str(out), progress="none")
  return train_lib.resolve(run, TINY_D4PG)


def _arrays(run_dir: pathlib.Path) -> tuple[int, dict[str, np.ndarray]]:
  payload = flax.serialization.msgpack_restore((run_dir / checkpoint.FILE).read_bytes())
  return payload["iteration"], payload["arrays"]


def _assert_same_checkpoint(a: pathlib.Path, b: pathlib.Path) -> None:
  it_a, arrays_a = _arrays(a)
  it_b, arrays_b = _arrays(b)
  assert it_a == it_b
  assert arrays_a.keys() == arrays_b.keys()
  assert any(k.startswith(".params") for k in arrays_a)
  for k in arrays_a:  # bitwise: params, optimiser, replay, env physics, RNG, counters
    np.testing.assert_array_equal(arrays_a[k], arrays_b[k], err_msg=k)


def _evals(run_dir: pathlib.Path) -> list[tuple]:
  return [(r["actor_steps"], r["learner_steps"], r["eval_return_mean"], r["eval_return_std"])
          for r in logs.read_metrics(run_dir / logs.METRICS) if "eval_return_mean" in r]


def _status(run_dir: pathlib.Path) -> str:
  return logs.read_json(run_dir / logs.META)["status"]


def _snapshot(run_dir: pathlib.Path) -> dict[str, bytes]:
  return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*"))
          if p.is_file()}


def _one_error_line(stderr: str) -> str:
  lines = stderr.strip().splitlines()
  assert len(lines) == 1, stderr
  assert lines[0].startswith("d4pg-bench: error: ")
  return lines[0]


# ---------------------------------------------------------------- random baseline, CLI


@pytest.fixture(scope="module")
def random_run(cli, tmp_path_factory):
  out = tmp_path_factory.mktemp("random")
  # Restart "ahead" here: the other runs of this module take the default, "cond".
  proc = cli(*RANDOM_FLAGS, "--env-steps", 20000, "--out", out, "--tensorboard",
             "--restart", "ahead")
  assert proc.returncode == 0, proc.stderr
  return out, proc


def _tensorboard_scalars(log_dir: pathlib.Path) -> dict[str, list[tuple[int, float]]]:
  """Every scalar in the TFRecord event files of ``log_dir``: tag -> [(step, value)]."""
  from tensorboardX.proto import event_pb2
  scalars = {}
  for path in sorted(log_dir.glob("events.out.tfevents.*")):
    data = path.read_bytes()
    i = 0
    while i < len(data):  # record: u64 length, u32 crc, payload, u32 crc
      n = int.from_bytes(data[i:i + 8], "little")
      event = event_pb2.Event.FromString(data[i + 12:i + 12 + n])
      i += 16 + n
      for v in event.summary.value:
        scalars.setdefault(v.tag, []).append((event.step, v.simple_value))
  return scalars


def test_meta_names_the_uncommitted_python_files(tmp_path):
  """A run from a dirty tree says which code was not the commit's, in every directory, asked
  from a package's own (as ``harness/`` asks); other files do not count."""
  def git(*args):
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path,
                   check=True, capture_output=True)
  package = tmp_path / "harness"
  package.mkdir()
  (tmp_path / "a.py").write_text("x = 1\n")
  (package / "b.py").write_text("y = 1\n")
  (tmp_path / "log.txt").write_text("1\n")
  git("init", "-q")
  git("add", ".")
  git("commit", "-qm", "c")
  assert meta_lib.git_modified(package) == []
  assert len(meta_lib.git_commit(package)) == 40
  (tmp_path / "a.py").write_text("x = 2\n")
  (package / "b.py").write_text("y = 2\n")
  (tmp_path / "log.txt").write_text("2\n")
  assert meta_lib.git_modified(package) == ["a.py", "harness/b.py"]
  assert meta_lib.git_modified(tmp_path) == ["a.py", "harness/b.py"]
  assert meta_lib.git_modified(tmp_path / "nowhere") is None


def test_meta_names_the_host_cpu_and_its_vector_instruction_sets():
  """Two /proc/cpuinfo processors of one host: the model and the vector ISAs XLA may target,
  in _VECTOR_ISA's order; flags outside it are left out."""
  cpuinfo = ("processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Processor\n"
             "flags\t\t: fpu sse4_2 avx512f avx avx2 fma amx_tile\n\n"
             "processor\t: 1\nmodel name\t: Intel(R) Xeon(R) Processor\n"
             "flags\t\t: fpu sse4_2 avx512f avx avx2 fma amx_tile\n")
  info = meta_lib.cpu_info(cpuinfo)
  assert info["cpu_model"] == "Intel(R) Xeon(R) Processor"
  assert info["cpu_isa"] == ["fma", "avx", "avx2", "avx512f", "amx_tile"]
  assert meta_lib.cpu_info("")["cpu_isa"] == []


def test_progress_line_gives_the_mean_over_seeds_and_their_range():
  """Three vmapped seeds at 930.2, 459.5 and 727.2 (session 38's walker_walk at 0.4 M steps,
  whose line showed seed 0's 930.2 alone): the line shows their mean, 705.6, and range."""
  rates = {"env_steps_per_s": 45105.4}
  lines = [{"eval_return_mean": r} for r in (930.2, 459.5, 727.2)]
  assert train_lib._info(lines, rates) == "eval 705.6 (459.5-930.2)  45,105 steps/s"
  assert train_lib._info(lines[:1], rates) == "eval 930.2  45,105 steps/s"
  assert train_lib._info([{}, {}], rates) == "45,105 steps/s"  # a log step with no evaluation


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="Linux affinity masks")
def test_meta_counts_the_cores_the_process_may_use():
  """Pinned to one core, a process records 1 (XLA sizes its thread pool by the mask, and a
  one-core run of a two-core program took another trajectory), not the machine's count."""
  code = ("import os; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))}); "
          "from harness import meta; print(meta.usable_cores())")
  out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       check=True, cwd=pathlib.Path(__file__).parent.parent)
  assert out.stdout.strip() == "1"


def test_random_baseline_end_to_end(random_run):
  """`d4pg-bench train --algo random` writes one run directory: config.json with the resolved
  config, meta.json with status finished, and metrics.jsonl lines in the logs.py schema."""
  out, proc = random_run
  assert [p.name for p in out.iterdir()] == [RANDOM_RUN]
  d = out / RANDOM_RUN
  assert proc.stdout.strip() == str(d)
  config = logs.read_json(d / logs.CONFIG)
  assert (config["algo"], config["task"], config["backend"], config["seed"]) == (
      "random", TASK, BACKEND, 0)
  assert config["schema_version"] == logs.SCHEMA_VERSION
  assert config["run"]["env_steps"] == 20000 and config["algo_config"]["num_envs"] == 256
  assert config["run"]["restart"] == "ahead"
  meta = logs.read_json(d / logs.META)
  assert meta["status"] == "finished" and meta["backend"] == BACKEND
  assert meta["device_platform"] == "cpu" and "jax" in meta["versions"]
  assert meta["device_uuids"] is None  # a CPU has no GPU's machine to name
  assert meta["cpu_count"] >= 1 and isinstance(meta["cpu_isa"], list)
  # The commit of the code the process imported, not of the tree when the run began.
  assert meta["git_commit"] == meta_lib.running_code()["git_commit"]
  assert isinstance(meta["git_modified"], (list, type(None)))
  assert any(".env_state.next_start" in k for k in _arrays(d)[1])  # the starts drawn ahead

  rows = logs.read_metrics(d / logs.METRICS)
  steps = [r["actor_steps"] for r in rows]
  assert steps == [0, 8192, 16384, 20480]  # the untrained policy, every 8192 steps, the end
  for r in rows:
    assert r["schema_version"] == logs.SCHEMA_VERSION
    assert all(k in r for k in logs.REQUIRED_FIELDS)
    assert r["learner_steps"] == 0  # nothing is learned
    assert r["compile_s"] == rows[0]["compile_s"] > 0
    assert 0 < r["compile_step_s"] < r["compile_s"]  # init and evaluation compile too
    assert r["eval_return_count"] == 4
    assert 0.0 <= r["eval_return_mean"] <= 1000.0 and r["eval_return_std"] >= 0
  assert rows[0]["wall_clock_s"] == 0 and rows[0]["env_steps_per_s"] is None
  for r in rows[1:]:
    assert r["env_steps_per_s"] > 0 and r["updates_per_s"] == 0
    assert math.isfinite(r["train/reward_mean"])
  for key in ("wall_clock_s", "eval_s"):
    values = [r[key] for r in rows]
    assert values == sorted(values) and values[-1] > 0, key


def test_tensorboard_mirrors_metrics(random_run):
  """--tensorboard writes each metrics line's numbers as scalars keyed by actor steps."""
  out, _ = random_run
  d = out / RANDOM_RUN
  scalars = _tensorboard_scalars(d / "tensorboard")
  rows = logs.read_metrics(d / logs.METRICS)
  assert [s for s, _ in scalars["eval_return_mean"]] == [r["actor_steps"] for r in rows]
  np.testing.assert_allclose([v for _, v in scalars["eval_return_mean"]],
                             [r["eval_return_mean"] for r in rows], rtol=1e-6)
  assert [s for s, _ in scalars["env_steps_per_s"]] == [r["actor_steps"] for r in rows[1:]]
  assert "actor_steps" not in scalars


def test_minutes_budget_ends_like_a_step_budget(cli, tmp_path):
  """A run stopped by --minutes logs its last line with the whole training time, its rates
  and an evaluation, and is finished; resuming it with the same budget adds nothing."""
  proc = cli(*RANDOM_FLAGS, "--env-steps", 10**9, "--minutes", 0.05, "--out", tmp_path)
  assert proc.returncode == 0, proc.stderr
  d = tmp_path / RANDOM_RUN
  rows = logs.read_metrics(d / logs.METRICS)
  last = rows[-1]
  assert 3.0 <= last["wall_clock_s"] < 60.0
  assert last["env_steps_per_s"] > 0 and "eval_return_mean" in last
  assert last["actor_steps"] > rows[-2]["actor_steps"]
  assert logs.read_json(d / logs.META)["status"] == "finished"
  proc = cli("train", "--resume", d)
  assert proc.returncode == 0, proc.stderr
  assert logs.read_metrics(d / logs.METRICS) == rows


def test_compile_cache_is_filled_then_reused(cli, tmp_path):
  """Without JAX_COMPILATION_CACHE_DIR, --compile-cache receives the run's programs; the same
  run again loads them (JAX logs each hit under JAX_LOG_COMPILES) and logs the same numbers."""
  cache = tmp_path / "xla"

  def run(name):
    proc = cli(*RANDOM_FLAGS, "--env-steps", 2048, "--out", tmp_path / name,
               "--compile-cache", cache, unset=("JAX_COMPILATION_CACHE_DIR",),
               extra_env={"JAX_LOG_COMPILES": "1"})
    assert proc.returncode == 0, proc.stderr
    return proc.stderr, logs.read_metrics(tmp_path / name / RANDOM_RUN / logs.METRICS)

  hit = "Persistent compilation cache hit"
  log, first = run("a")
  assert any(p.name.endswith("-cache") for p in cache.iterdir()) and hit not in log
  log, second = run("b")
  assert hit in log
  keys = ("actor_steps", "eval_return_mean", "train/reward_mean")
  assert [[r.get(k) for k in keys] for r in second] == [[r.get(k) for k in keys] for r in first]


# ---------------------------------------------------------------- bad input


def test_cli_unknown_algorithm_subprocess(cli, tmp_path):
  """An unknown --algo exits with code 2 and one stderr line naming the valid algorithms,
  before anything is written."""
  proc = cli("train", "--algo", "d4pgg", "--out", tmp_path / "runs")
  assert proc.returncode == 2
  line = _one_error_line(proc.stderr)
  assert "unknown algorithm 'd4pgg'" in line and "Did you mean 'd4pg'?" in line
  assert all(a in line for a in ("d3pg", "d4pg", "ddpg", "ppo", "random"))
  assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("flags, expected", [
    (["--task", "cartpole_swingupp"], "Did you mean 'cartpole_swingup'?"),
    (["--backend", "mjz"], "Did you mean 'mjx'? Valid: brax, mjx, warp"),
    (["--task", "ant", "--backend", "mjx"], "does not run on backend 'mjx'. Valid: brax"),
    (["--task", "cheetah_crawl"], "not available yet: no port of this task yet"),
], ids=["task", "backend", "task-backend", "unavailable"])
def test_cli_unknown_choice(flags, expected, tmp_path, capsys, monkeypatch):
  """Unknown or impossible task / backend choices: exit 2, one line naming the valid choices,
  no run directory. (Every paper task is ported, so the unavailable one is made up here.)"""
  from tasks.registry import REGISTRY
  from tasks.spec import TaskSpec
  monkeypatch.setitem(REGISTRY, "cheetah_crawl", TaskSpec(
      "cheetah_crawl", (), 6, 18, 17, unavailable_reason="no port of this task yet"))
  assert cli.main(["train", *flags, "--out", str(tmp_path / "runs")]) == 2
  assert expected in _one_error_line(capsys.readouterr().err)
  assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("flags, expected", [
    (["--num-atoms", "1"], "num_atoms must be >= 2, got 1"),
    (["--v-min", "5", "--v-max", "1"], "v_min (5.0) must be < v_max (1.0)"),
    (["--batch-size", "5000", "--replay-size", "4000"], "batch_size (5000) must be <= "
                                                        "replay_size (4000)"),
    (["--n-step", "0"], "n_step must be >= 1, got 0"),
    (["--env-steps", "0"], "env_steps must be > 0, got 0"),
    (["--eval-batch", "0"], "eval_envs and eval_batch >= 1, got 20000, 10 and 0"),
], ids=["atoms", "support", "batch", "n-step", "env-steps", "eval-batch"])
def test_cli_impossible_hyperparameters(flags, expected, tmp_path, capsys):
  """A config's own check fails as one error line (not tyro's multi-line box), exit 2, and no
  run directory is created."""
  assert cli.main(["train", "--algo", "d4pg", *flags, "--out", str(tmp_path / "runs")]) == 2
  assert expected in _one_error_line(capsys.readouterr().err)
  assert not (tmp_path / "runs").exists()


def test_cli_existing_run_without_resume(random_run, capsys):
  """Training into a directory that holds a run, without --resume, fails with one line that
  names --resume, and leaves every file of the run untouched."""
  out, _ = random_run
  before = _snapshot(out / RANDOM_RUN)
  argv = ["train", *map(str, RANDOM_FLAGS[1:]), "--env-steps", "20000", "--out", str(out)]
  assert cli.main(argv) == 2
  line = _one_error_line(capsys.readouterr().err)
  assert "already holds a run" in line and "--resume" in line
  assert _snapshot(out / RANDOM_RUN) == before


def test_cli_resume_rejects_other_flags(random_run, tmp_path, capsys):
  """Beside --resume only the budget may change: another flag, a bad number or a directory
  with no run fail with one line."""
  d = random_run[0] / RANDOM_RUN
  before = _snapshot(d)
  assert cli.main(["train", "--resume", str(d), "--num-envs", "8"]) == 2
  assert "'--num-envs' cannot be given with --resume" in _one_error_line(capsys.readouterr().err)
  assert cli.main(["train", "--resume", str(d), "--env-steps", "lots"]) == 2
  assert "--env-steps expects a number" in _one_error_line(capsys.readouterr().err)
  assert cli.main(["train", "--resume", str(tmp_path / "nothing")]) == 2
  assert "config.json: missing" in _one_error_line(capsys.readouterr().err)
  assert _snapshot(d) == before


def test_cli_resume_names_the_algo_config_fields_that_differ(random_run, tmp_path, capsys):
  """A run written before a field was added to its algorithm does not resume under the new
  field's default (that default need not be what it ran with): one line names the field, and
  nothing of the run changes. A changed value is named with both values."""
  d = tmp_path / RANDOM_RUN
  shutil.copytree(random_run[0] / RANDOM_RUN, d)
  config = logs.read_json(d / logs.CONFIG)
  del config["algo_config"]["unroll_length"]
  logs.write_json_atomic(d / logs.CONFIG, config)
  before = _snapshot(d)
  assert cli.main(["train", "--resume", str(d), "--env-steps", "40000"]) == 2
  line = _one_error_line(capsys.readouterr().err)
  assert "algo_config.unroll_length is not in the saved config" in line, line
  assert "num_envs" not in line  # only what differs
  assert _snapshot(d) == before
  diff = train_lib._identity_diff(
      {"algo": "ppo", "algo_config": {"lr": 1e-3, "gone": 1}},
      {"algo": "ppo", "algo_config": {"lr": 3e-4}})
  assert diff == ["algo_config.gone is no longer a field",
                   "algo_config.lr: 0.001 saved, 0.0003 now"]


# ---------------------------------------------------------------- resume equivalence


@pytest.fixture(scope="module")
def d4pg_runs(compile_cache, tmp_path_factory):
  """Tiny D4PG on cartpole: A trained N steps then resumed to N+M; B trained N+M in one go;
  C a copy of A after N steps, for the CLI resume."""
  root = tmp_path_factory.mktemp("d4pg")
  (a,) = train_lib.train(_d4pg(root / "a", N))
  assert _status(a) == "finished"
  assert _arrays(a)[0] == N // 16
  c = root / "c" / a.name
  shutil.copytree(a, c)
  assert train_lib.train(_d4pg(root / "a", N + M), resume=True) == [a]
  (b,) = train_lib.train(_d4pg(root / "b", N + M))
  return a, b, c


def test_resume_matches_one_go(d4pg_runs):
  """Training N steps then resuming to N+M gives bitwise the same checkpoint (params,
  optimiser, replay, env, RNG) and the same evaluation returns as N+M in one go."""
  a, b, _ = d4pg_runs
  _assert_same_checkpoint(a, b)
  assert _arrays(b)[0] == (N + M) // 16
  evals = _evals(b)
  assert [e[0] for e in evals] == [0, 320, 640, 960]
  assert evals[-1][1] > 0  # the learner did update
  assert _evals(a) == evals
  meta = logs.read_json(a / logs.META)
  assert meta["status"] == "finished" and meta["resumed"] == 1
  steps = [r["actor_steps"] for r in logs.read_metrics(a / logs.METRICS)]
  assert steps == sorted(set(steps))  # no line repeated by the resumption
  assert logs.read_json(a / logs.CONFIG)["run"]["env_steps"] == N + M


def test_cli_resume_with_new_budget(d4pg_runs, cli):
  """`d4pg-bench train --resume RUN_DIR --env-steps N+M` continues the run to the new budget
  and matches the one-go run bitwise."""
  _, b, c = d4pg_runs
  proc = cli("train", "--resume", c, "--env-steps", N + M, "--progress", "none")
  assert proc.returncode == 0, proc.stderr
  assert proc.stdout.strip() == str(c)
  _assert_same_checkpoint(c, b)
  assert _evals(c) == _evals(b)
  assert _status(c) == "finished"


def test_batched_evaluations_write_the_same_lines(d4pg_runs, tmp_path):
  """eval_batch = 2 to N, resumed at eval_batch = 3 to N + M (a last batch of one policy,
  padded): the same checkpoint, evaluation lines and training clock as the one-go run that
  evaluated each policy on its own; the resumed log repeats no line and its evaluation clock
  only grows."""
  _, b, _ = d4pg_runs
  def exp(env_steps, eval_batch):
    e = _d4pg(tmp_path, env_steps)
    return dataclasses.replace(e, run=dataclasses.replace(e.run, eval_batch=eval_batch))

  (d,) = train_lib.train(exp(N, 2))  # evaluations at 0 and 320 in one call, then 640
  assert _arrays(d)[0] == N // 16
  train_lib.train(exp(N + M, 3), resume=True)  # 960 alone
  _assert_same_checkpoint(d, b)
  got, want = _evals(d), _evals(b)
  assert [e[:2] for e in got] == [e[:2] for e in want]
  assert [e[0] for e in got] == [0, 320, 640, 960]
  # float rounding apart (the batch is a vmap over the policies): returns of 0.01-5 here
  np.testing.assert_allclose([e[2:] for e in got], [e[2:] for e in want], rtol=0, atol=1e-4)
  lines, one_go = logs.read_metrics(d / logs.METRICS), logs.read_metrics(b / logs.METRICS)
  assert [r["actor_steps"] for r in lines] == [r["actor_steps"] for r in one_go]
  assert all(r["wall_clock_s"] > 0 for r in lines[1:])
  eval_s = [r["eval_s"] for r in lines]
  assert eval_s == sorted(eval_s) and eval_s[0] > 0


def test_ppo_batched_evaluations_write_the_same_lines(tmp_path):
  """The suite evaluates five policies per call for every algorithm: PPO's lines at
  eval_batch = 3 (a batch of three, then one padded) are those of one at a time."""
  flags = ["train", "--algo", "ppo", "--task", TASK, "--backend", BACKEND, "--num-envs", "8",
           "--unroll-length", "4", "--batch-size", "4", "--num-minibatches", "2",
           "--num-updates-per-batch", "1", "--env-steps", "384", "--eval-every", "128",
           "--eval-envs", "2", "--progress", "none"]
  for batch in ("1", "3"):
    assert cli.main([*flags, "--eval-batch", batch, "--out", str(tmp_path / batch)]) == 0
  one, three = (np.array(_evals(next((tmp_path / b).iterdir()))) for b in ("1", "3"))
  assert three[:, 0].tolist() == [0, 128, 256, 384]
  np.testing.assert_array_equal(three[:, :2], one[:, :2])  # actor and learner steps
  # Returns up to the float rounding that a vmap over the policies brings and 1 000 steps of
  # physics grow: on the CI machine 126.6405 against 126.6375 (session 53), as bench_eval's.
  np.testing.assert_allclose(three[:, 2:], one[:, 2:], rtol=1e-3, atol=0.05)


# ---------------------------------------------------------------- interruption


def test_sigterm_interrupts_then_resume_finishes(cli, random_run, tmp_path):
  """SIGTERM after the first metrics line: the run checkpoints, exits non-zero with status
  'interrupted' and a stderr line naming how to resume; resuming it then finishes."""
  del random_run  # compiles the same programs first (shared cache)
  d = tmp_path / RANDOM_RUN
  proc = cli(*RANDOM_FLAGS, "--env-steps", 10**9, "--log-every", 4096, "--out", tmp_path,
             "--progress", "plain", popen=True)
  try:
    deadline = time.monotonic() + 300
    while not ((d / logs.METRICS).is_file() and (d / logs.METRICS).read_text().endswith("\n")):
      assert proc.poll() is None, proc.communicate()
      assert time.monotonic() < deadline, "no metrics line within 300 s"
      time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=300)
  finally:
    if proc.poll() is None:
      proc.kill()
  assert proc.returncode == 2
  assert f"resume with: d4pg-bench train --resume {d}" in stderr
  assert _status(d) == "interrupted"
  assert "interrupted at" in logs.read_json(d / logs.META)["error"]
  iteration, _ = _arrays(d)
  stopped = iteration * 4096
  lines = logs.read_metrics(d / logs.METRICS)
  assert lines[-1]["actor_steps"] == stopped
  evaluated = [r["actor_steps"] for r in lines if "eval_return_mean" in r]
  assert evaluated == sorted(set(range(0, stopped + 1, 8192)) | {stopped})

  done = cli("train", "--resume", d, "--env-steps", stopped + 8192, "--progress", "none")
  assert done.returncode == 0, done.stderr
  meta = logs.read_json(d / logs.META)
  assert meta["status"] == "finished" and meta["resumed"] == 1
  steps = [r["actor_steps"] for r in logs.read_metrics(d / logs.METRICS)]
  assert steps[-1] == stopped + 8192 and steps == sorted(set(steps))
  assert _arrays(d)[0] == iteration + 2


def _count_steps(monkeypatch, before_step=None, stop_at=None):
  """Runs each training loop with its steps counted from its start iteration:
  ``before_step(n, state)`` returns the state that step n trains on (or raises), and
  ``stop_at`` n stops the loop as a signal would once step n has run."""
  run_loop = train_lib._Loop.run

  def counted_run(self, state, iteration, stop):
    real_step, calls = self.step, [iteration]

    def step(state):
      calls[0] += 1
      return real_step(state if before_step is None else before_step(calls[0], state))

    self.step = step
    return run_loop(self, state, iteration,
                    stop if stop_at is None else (lambda: calls[0] >= stop_at))

  monkeypatch.setattr(train_lib._Loop, "run", counted_run)


def test_interruption_writes_the_held_evaluations_first(compile_cache, tmp_path, monkeypatch):
  """A stop at iteration 26 (416 steps) with eval_batch = 4: the evaluations of 0 and 320
  steps still wait, so the stop evaluates them with its own in one call (padded to four),
  writes the three lines, then the checkpoint of iteration 26, and raises Interrupted."""
  _count_steps(monkeypatch, stop_at=26)
  exp = _d4pg(tmp_path, N)
  exp = dataclasses.replace(exp, run=dataclasses.replace(exp.run, eval_batch=4))
  with pytest.raises(train_lib.Interrupted, match="interrupted at 416 actor steps"):
    train_lib.train(exp)
  d = tmp_path / exp.run.run_name(0)
  assert _status(d) == "interrupted"
  assert [e[0] for e in _evals(d)] == [0, 320, 416]
  assert _arrays(d)[0] == 26


def test_a_crash_writes_the_held_evaluations_without_their_checkpoint(compile_cache, tmp_path,
                                                                     monkeypatch):
  """A step that raises at iteration 26 with eval_batch = 4: the evaluations of 0 and 320
  steps still wait, with the checkpoint of 320. The crash evaluates and writes them, writes
  no checkpoint (the state may be what failed), and the run is 'failed' with its error."""
  def crash(n, state):
    if n == 26:
      raise RuntimeError("the device fell over")
    return state

  _count_steps(monkeypatch, before_step=crash)
  exp = _d4pg(tmp_path, N)
  exp = dataclasses.replace(exp, run=dataclasses.replace(exp.run, eval_batch=4))
  with pytest.raises(RuntimeError, match="the device fell over"):
    train_lib.train(exp)
  d = tmp_path / exp.run.run_name(0)
  assert _status(d) == "failed"
  assert [e[0] for e in _evals(d)] == [0, 320]
  assert not (d / checkpoint.FILE).exists()


# ---------------------------------------------------------------- failures


@pytest.mark.parametrize("eval_batch", [1, 3])
def test_non_finite_stops_and_keeps_last_good_checkpoint(compile_cache, tmp_path, monkeypatch,
                                                         eval_batch):
  """Parameters that turn NaN after the first checkpoint stop the run with a NonFiniteError
  naming the actor step and the quantity; status 'failed'; the checkpoint before is kept. With
  eval_batch = 3 the evaluations at 0 and 320 steps still wait, and their checkpoint with
  them: the failure writes their lines, and says that no checkpoint was written."""
  def poison(n, state):
    if n == 21:  # first iteration after the checkpoint at 320 steps
      state = state.replace(params=jax.tree.map(lambda x: x * jnp.nan, state.params))
    return state

  _count_steps(monkeypatch, before_step=poison)
  exp = _d4pg(tmp_path, N)
  exp = dataclasses.replace(exp, run=dataclasses.replace(exp.run, eval_batch=eval_batch))
  with pytest.raises(train_lib.NonFiniteError) as e:
    train_lib.train(exp)
  msg = str(e.value)
  assert "\n" not in msg
  kept = "the last good checkpoint" if eval_batch == 1 else "no checkpoint was written"
  assert re.match(r"non-finite train/actor_loss, train/critic_loss at actor step 640 \(first at"
                  r" step 336, seeds 0;"
                  rf" .*\); {kept}", msg)
  d = tmp_path / exp.run.run_name(0)
  assert str(d / checkpoint.FILE if eval_batch == 1 else d / "checkpoints") in msg
  window = logs.read_json(d / train_lib.DIVERGENCE)  # iterations 21 to 40, 16 steps each
  assert window["actor_steps"] == list(range(336, 641, 16))
  losses = window["metrics"]["critic_loss"]
  assert len(losses) == 20 and losses[0] is None
  assert all(x is not None for x in window["metrics"]["reward_mean"])
  meta = logs.read_json(d / logs.META)
  assert meta["status"] == "failed" and meta["error"] == msg
  lines = logs.read_metrics(d / logs.METRICS)
  assert [r["actor_steps"] for r in lines] == [0, 320]
  assert all("eval_return_mean" in r for r in lines)
  if eval_batch > 1:
    assert not (d / checkpoint.FILE).exists()
    return
  iteration, arrays = _arrays(d)
  assert iteration == 20
  assert all(np.all(np.isfinite(v)) for k, v in arrays.items() if k.startswith(".params"))


def test_checkpoint_errors(tmp_path):
  """A missing, corrupt, truncated or foreign checkpoint is a one-line CheckpointError; a
  good one round-trips."""
  state = {"params": {"w": np.arange(6.0, dtype=np.float32).reshape(2, 3)},
           "replay": np.ones(4, np.float32), "steps": np.int32(7)}
  with pytest.raises(checkpoint.CheckpointError, match="no checkpoint to resume from"):
    checkpoint.load(tmp_path, state)
  path = checkpoint.save(tmp_path, state, iteration=3, with_replay=True)
  restored, iteration = checkpoint.load(tmp_path, jax.tree.map(np.zeros_like, state))
  assert iteration == 3
  jax.tree.map(np.testing.assert_array_equal, restored, state)

  good = path.read_bytes()
  for damaged in (b"not a checkpoint", good[: len(good) // 2], b""):
    path.write_bytes(damaged)
    with pytest.raises(checkpoint.CheckpointError) as e:
      checkpoint.load(tmp_path, state)
    assert "corrupt checkpoint" in str(e.value) and "\n" not in str(e.value)

  path.write_bytes(good)
  foreign = {**state, "params": {"w": np.zeros((3, 3), np.float32)}}
  with pytest.raises(checkpoint.CheckpointError, match="has shape .* another config"):
    checkpoint.load(tmp_path, foreign)
  with pytest.raises(checkpoint.CheckpointError, match="no value for .* another config"):
    checkpoint.load(tmp_path, {**state, "extra": np.zeros(1)})


def test_seed_parts_keep_leaves_without_a_seed_axis(tmp_path):
  """vmap leaves MuJoCo Warp's shared buffers without a seed axis (found training on warp
  with 2 seeds: the first checkpoint indexed a (0, 4) contact buffer by seed). Each seed's
  checkpoint holds them whole, and the seeds' checkpoints stack back to the state."""
  init = lambda key: {"obs": jnp.zeros((4, 3)), "contacts": jnp.zeros((0, 4), jnp.int32),
                      "ncontact": jnp.zeros((1,), jnp.int32)}  # one seed's state
  layout = devices.Layout(types.SimpleNamespace(init=init))
  stacked = {"obs": np.arange(24.0, dtype=np.float32).reshape(2, 4, 3),
             "contacts": np.zeros((0, 4), np.int32), "ncontact": np.array([5], np.int32)}
  parts = [layout.seed_part(stacked, i) for i in range(2)]
  np.testing.assert_array_equal(parts[1]["obs"], stacked["obs"][1])
  assert [p["contacts"].shape for p in parts] == [(0, 4), (0, 4)]
  assert [int(p["ncontact"][0]) for p in parts] == [5, 5]
  for i, part in enumerate(parts):
    checkpoint.save(tmp_path / str(i), part, iteration=2, with_replay=True)
  restored, iteration = train_lib._load_group([tmp_path / "0", tmp_path / "1"], stacked,
                                              layout)
  assert iteration == 2
  jax.tree.map(np.testing.assert_array_equal, restored, stacked)


def test_one_seed_runs_unvmapped_and_keeps_its_seed_axis():
  """``over_seeds``: one seed goes through the iteration itself (``SEED_AXIS`` unbound), two
  through a vmap named ``SEED_AXIS``; either way the state and metrics come back seed-stacked,
  and a leaf without a seed axis (MuJoCo Warp's shared buffers) keeps its shape."""
  def bound() -> bool:
    try:
      jax.lax.psum(1, tasks.env.SEED_AXIS)
      return True
    except NameError:
      return False

  def init(key):
    return {"obs": jnp.zeros((4, 3)), "contacts": jnp.zeros((0, 4), jnp.int32)}

  def train_iteration(state):
    assert state["obs"].shape == (4, 3)
    return ({**state, "obs": state["obs"] + 1},
            {"obs_sum": jnp.sum(state["obs"]), "vmapped": jnp.float32(bound())})

  layout = devices.Layout(types.SimpleNamespace(init=init, train_iteration=train_iteration))
  step = layout.step_program()
  # One seed's contacts without a seed axis pass through as they are; the two seeds' path is
  # jax.vmap's own, so all its leaves carry the axis here.
  for seeds, contacts, vmapped in ((1, (0, 4), 0.0), (2, (2, 0, 4), 1.0)):
    obs = np.arange(seeds * 12.0, dtype=np.float32).reshape(seeds, 4, 3)
    state, metrics = step({"obs": jnp.asarray(obs), "contacts": jnp.zeros(contacts, jnp.int32)})
    np.testing.assert_array_equal(state["obs"], obs + 1)
    assert state["contacts"].shape == contacts
    np.testing.assert_array_equal(metrics["obs_sum"], obs.sum(axis=(1, 2)))
    np.testing.assert_array_equal(metrics["vmapped"], [vmapped] * seeds)


def test_per_seed_calls_one_seed_itself_and_vmaps_two():
  """``per_seed`` (the evaluation's program): one seed's arguments go to ``fn`` itself
  (``SEED_AXIS`` unbound), two seeds' through a vmap named ``SEED_AXIS``; the outputs come
  back stacked by seed either way."""
  def fn(params, key):
    try:
      vmapped = jax.lax.psum(1, tasks.env.SEED_AXIS) > 0
    except NameError:
      vmapped = False
    return {"sum": jnp.sum(params["w"]) + key[0], "vmapped": jnp.float32(vmapped)}

  program = jax.jit(devices.per_seed(fn))
  for seeds, vmapped in ((1, 0.0), (2, 1.0)):
    w = np.arange(seeds * 6.0, dtype=np.float32).reshape(seeds, 2, 3)
    keys = np.stack([np.array([10 * s, 0], np.uint32) for s in range(seeds)])
    out = program({"w": jnp.asarray(w)}, jnp.asarray(keys))
    np.testing.assert_array_equal(out["sum"], w.sum(axis=(1, 2)) + keys[:, 0])
    np.testing.assert_array_equal(out["vmapped"], [vmapped] * seeds)


def test_resume_from_corrupt_checkpoint(d4pg_runs, tmp_path):
  """Resuming a run whose checkpoint is damaged fails with a CheckpointError before training,
  leaving its metrics and status as they were."""
  b = d4pg_runs[1]
  d = tmp_path / b.name
  shutil.copytree(b, d)
  (d / checkpoint.FILE).write_bytes(b"\x93garbage")
  metrics, meta = (d / logs.METRICS).read_bytes(), (d / logs.META).read_bytes()
  with pytest.raises(checkpoint.CheckpointError) as e:
    train_lib.train(_d4pg(tmp_path, N + M + EVAL_EVERY), resume=True)
  assert "corrupt checkpoint" in str(e.value) and "\n" not in str(e.value)
  assert (d / logs.METRICS).read_bytes() == metrics and (d / logs.META).read_bytes() == meta


# ---------------------------------------------------------------- evaluation


def test_evaluate_is_deterministic(fast_compile):
  """Evaluating a deterministic policy twice with the same key gives identical returns, one
  full episode per env; another key (another start) gives other returns."""
  env = tasks.make_env(tasks.get_task("pendulum_swingup"), "mjx")
  policy = lambda params, obs: jnp.tanh(obs @ params)
  params, key = jnp.full((3, 1), 0.7), jax.random.PRNGKey(3)
  run = fast_compile(lambda p, k: evaluate(env, policy, p, k, 3), params, key)
  first, second = jax.device_get(run(params, key)), jax.device_get(run(params, key))
  np.testing.assert_array_equal(first.returns, second.returns)
  assert first.returns.shape == (3,)
  np.testing.assert_array_equal(first.lengths, [1000] * 3)
  assert np.all((first.returns >= 0) & (first.returns <= 1000))
  other = jax.device_get(run(params, jax.random.PRNGKey(4)))
  assert not np.array_equal(other.returns, first.returns)


@flax.struct.dataclass
class _Countdown:
  """A toy env: reward 1 per step, done after ``horizon`` steps (per env, drawn at reset)."""
  obs: jax.Array
  reward: jax.Array
  done: jax.Array
  t: jax.Array
  horizon: jax.Array


def _countdown_env(episode_length: int) -> BatchedEnv:
  def reset(key):
    return _Countdown(obs=jnp.zeros(3), reward=jnp.float32(0), done=jnp.float32(0),
                      t=jnp.int32(0), horizon=jax.random.randint(key, (), 2, 2 * episode_length))

  def step(s, action):
    t = s.t + 1
    return s.replace(obs=jnp.full(3, t, jnp.float32), reward=1.0 + 0.0 * action.sum(),
                     done=(t >= s.horizon).astype(jnp.float32), t=t)

  spec = dataclasses.replace(tasks.get_task("pendulum_swingup"), episode_length=episode_length)
  return BatchedEnv(spec=spec, backend="mjx", _reset_one=reset, _step_one=step)


def test_evaluate_counts_one_episode_per_env():
  """Each eval env contributes exactly its first episode: the one that ends by termination
  (and auto-resets into more episodes) or by the time limit; later episodes are not counted."""
  env, key, n = _countdown_env(episode_length=20), jax.random.PRNGKey(0), 16
  result = jax.device_get(jax.jit(
      lambda k: evaluate(env, lambda p, obs: jnp.zeros((obs.shape[0], 1)), None, k, n))(key))
  horizon = np.asarray(env.reset(key, n).physics.horizon)  # evaluate resets with this key
  expected = np.minimum(horizon, 20)
  assert (horizon < 10).any() and (horizon > 20).any()  # some envs end twice, some truncate
  np.testing.assert_array_equal(result.lengths, expected)
  np.testing.assert_array_equal(result.returns, expected)


def test_updates_per_s_is_per_seed_like_env_steps_per_s():
  """Vmapped seeds each count their own updates: 2 seeds at 130 updates, 10 at the last log,
  4 s apart, ran (130 - 10) / 4 = 30 updates/s each, not 60 (the card's total)."""
  state = types.SimpleNamespace(learner_steps=np.array([130, 130]))
  assert train_lib._learner_steps(state) == 130
  assert train_lib._learner_rate(state, 10, 4.0) == 30.0


def test_version_1_updates_per_s_is_read_per_seed(tmp_path):
  """Schema 1 summed updates_per_s over vmapped seeds: a seed at 0 then 100 updates over 2 s
  logged 100 with two seeds; read back it is 50. Anchor lines (no learner steps) and
  version-2 lines keep what they logged."""
  path = tmp_path / logs.METRICS
  lines = [{"schema_version": 1, "actor_steps": 0, "learner_steps": 0, "wall_clock_s": 0.0,
            "updates_per_s": None},
           {"schema_version": 1, "actor_steps": 640, "learner_steps": 100, "wall_clock_s": 2.0,
            "updates_per_s": 100.0},
           {"schema_version": 1, "actor_steps": 1280, "learner_steps": None,
            "wall_clock_s": 3.0, "updates_per_s": 7.0},
           {"schema_version": 2, "actor_steps": 1920, "learner_steps": 300, "wall_clock_s": 4.0,
            "updates_per_s": 99.0}]
  path.write_text("".join(json.dumps(line) + "\n" for line in lines))
  assert [r["updates_per_s"] for r in logs.read_metrics(path)] == [None, 50.0, 7.0, 99.0]


def test_gpu_uuids_of_nvidia_smi(tmp_path, monkeypatch):
  """``gpu_uuids`` reads nvidia-smi's UUIDs, of the visible GPUs only (they tell one machine
  of a card from another in the reports); without nvidia-smi (a CPU host) it records none."""
  fake, args = tmp_path / "nvidia-smi", tmp_path / "args"
  fake.write_text(f'#!/bin/sh\necho "$@" > {args}\nprintf "GPU-1111\\nGPU-2222\\n"\n')
  fake.chmod(0o755)
  monkeypatch.setenv("PATH", str(tmp_path))
  monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "0,1")
  meta_lib.gpu_uuids.cache_clear()
  try:
    assert meta_lib.gpu_uuids() == ("GPU-1111", "GPU-2222")
    assert args.read_text().split()[-2:] == ["-i", "0,1"]
    fake.unlink()
    meta_lib.gpu_uuids.cache_clear()
    assert meta_lib.gpu_uuids() is None
  finally:
    meta_lib.gpu_uuids.cache_clear()
