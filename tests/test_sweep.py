"""Tests of ``d4pg-bench sweep``: spec validation, dry run, and a tiny resumable sweep."""

from __future__ import annotations

import pathlib

import pytest

from harness import logs
from harness.cli import main, parse_train

_SPEC = """
[sweep]
name = "tiny"
out = "{out}"
tasks = ["pendulum_swingup"]
backends = ["mjx"]
seeds = 2
env_steps = 2000
eval_every = 1000
{extra_sweep}
[sweep.run]
eval_envs = 2
progress = "none"

[[variant]]
name = "rand"
algo = "{algo}"
{extra_variant}
[variant.config]
num_envs = 8
unroll_length = {unroll}
"""


def _write(tmp_path: pathlib.Path, algo="random", unroll="4", extra_sweep="",
           extra_variant="") -> tuple[pathlib.Path, pathlib.Path]:
  out = tmp_path / "runs"
  spec = tmp_path / "spec.toml"
  spec.write_text(_SPEC.format(out=out, algo=algo, unroll=unroll, extra_sweep=extra_sweep,
                               extra_variant=extra_variant))
  return spec, out


@pytest.mark.parametrize("kwargs, needle", [
    ({"extra_sweep": "colour = 1"}, "unknown key 'colour'"),
    ({"extra_variant": "colour = 1"}, "unknown key 'colour'"),
    ({"extra_variant": "run = { colour = 1 }"}, "[[variant]] 'rand'.run: unknown key 'colour'"),
    ({"extra_variant": "run = { seeds = 1 }"}, "[[variant]] 'rand'.run: unknown key 'seeds'"),
    ({"algo": "d5pg"}, "unknown algorithm 'd5pg'"),
    ({"unroll": "0"}, "unroll_length"),
    ({"extra_sweep": 'task_backends = {humanoid_run = ["warp"]}'},
     "[sweep.task_backends]: unknown key 'humanoid_run' (allowed: pendulum_swingup)"),
    ({"extra_sweep": 'task_backends = {pendulum_swingup = "warp"}'},
     "pendulum_swingup must be a non-empty list of backend names, got 'warp'"),
    ({"extra_sweep": 'task_backends = {pendulum_swingup = []}'}, "must be a non-empty list"),
    ({"extra_sweep": 'task_backends = {pendulum_swingup = ["wrap"]}'}, "Did you mean 'warp'?"),
])
def test_invalid_spec_is_one_line_exit_2(tmp_path, capsys, kwargs, needle):
  if kwargs.get("unroll") == "0":  # the random config has no check; use D4PG's
    kwargs = {"algo": "d4pg", "unroll": "0"}
  spec, out = _write(tmp_path, **kwargs)
  assert main(["sweep", str(spec)]) == 2
  err = capsys.readouterr().err.strip()
  assert len(err.splitlines()) == 1
  assert str(spec) in err and needle in err
  assert not out.exists()


def test_unknown_config_key_names_the_variant(tmp_path, capsys):
  spec, out = _write(tmp_path, extra_variant="")
  spec.write_text(spec.read_text() + "n_stepz = 3\n")
  assert main(["sweep", str(spec)]) == 2
  err = capsys.readouterr().err
  assert "'rand'" in err and "n_stepz" in err and not out.exists()


def test_dry_run_lists_the_grid(tmp_path, capsys):
  spec, out = _write(tmp_path)
  spec.write_text(spec.read_text().replace('tasks = ["pendulum_swingup"]',
                                           'tasks = ["pendulum_swingup", "cartpole_swingup"]'))
  assert main(["sweep", str(spec), "--dry-run"]) == 0
  lines = capsys.readouterr().out.splitlines()
  assert lines[0].startswith("[1/2] pendulum_swingup mjx rand: start")
  assert lines[1].startswith("[2/2] cartpole_swingup mjx rand: start")
  assert not out.exists()


def test_task_backends_replace_the_backends_for_their_task(tmp_path, capsys):
  """A task listed in ``[sweep.task_backends]`` runs on those backends alone, in their order;
  the others on ``backends``. ``train --variant`` takes the task's first as its default."""
  spec, out = _write(tmp_path, extra_sweep='task_backends = {cartpole_swingup = ["warp", "mjx"]}')
  spec.write_text(spec.read_text().replace('tasks = ["pendulum_swingup"]',
                                           'tasks = ["pendulum_swingup", "cartpole_swingup"]'))
  assert main(["sweep", str(spec), "--dry-run"]) == 0
  cells = [line.split(":")[0] for line in capsys.readouterr().out.splitlines()]
  assert cells == ["[1/3] pendulum_swingup mjx rand", "[2/3] cartpole_swingup warp rand",
                   "[3/3] cartpole_swingup mjx rand"]
  assert parse_train(["--variant", str(spec), "--task", "cartpole_swingup"]).run.backend == "warp"
  assert parse_train(["--variant", str(spec)]).run.backend == "mjx"
  assert not out.exists()


@pytest.mark.parametrize("name, cells", [("quick", 2), ("control_ablation", 54), ("suite", 66)])
def test_shipped_specs_validate(capsys, name, cells):
  assert main(["sweep", f"sweeps/{name}.toml", "--dry-run"]) == 0
  assert len(capsys.readouterr().out.splitlines()) == cells


def test_run_that_used_its_minutes_is_finished(tmp_path):
  """A finished run stopped by its wall-clock budget is skipped, short of its step budget."""
  from harness import checkpoint
  from harness.config import RunConfig
  from harness.sweep import cell_action
  run = RunConfig(algo="random", out=str(tmp_path), env_steps=10**9, minutes=1.0)
  d = tmp_path / run.run_name(0)
  d.mkdir()
  logs.write_json_atomic(d / logs.CONFIG, {})
  logs.write_json_atomic(d / logs.META, {"status": "finished"})
  (d / checkpoint.FILE).parent.mkdir(parents=True)
  (d / checkpoint.FILE).write_bytes(b"")
  line = {"schema_version": logs.SCHEMA_VERSION, "actor_steps": 5000, "learner_steps": 0}
  logs.append_jsonl(d / logs.METRICS, {**line, "wall_clock_s": 59.0})
  assert cell_action(run) == "resume"
  logs.append_jsonl(d / logs.METRICS, {**line, "wall_clock_s": 60.5})
  assert cell_action(run) == "skip"


def test_interrupted_cell_stops_the_sweep(tmp_path, capsys, monkeypatch):
  from harness import sweep

  def interrupt(cell, action):
    raise KeyboardInterrupt

  monkeypatch.setattr(sweep, "run_cell", interrupt)
  spec, _ = _write(tmp_path)
  assert main(["sweep", str(spec)]) == 130
  assert "rerun the same command to resume" in capsys.readouterr().err


def test_sweep_runs_then_skips(tmp_path, capsys):
  spec, out = _write(tmp_path)
  assert main(["sweep", str(spec)]) == 0
  assert "[1/1] pendulum_swingup mjx rand: start" in capsys.readouterr().out
  dirs = sorted(out.iterdir())
  assert [d.name for d in dirs] == [f"pendulum_swingup-mjx-rand-seed{s}" for s in (0, 1)]
  before = {d: (d / logs.METRICS).read_text() for d in dirs}
  for d in dirs:
    assert logs.read_json(d / logs.META)["status"] == "finished"
    assert logs.read_metrics(d / logs.METRICS)[-1]["actor_steps"] >= 2000
    assert logs.read_json(d / logs.CONFIG)["benchmark"] == "tiny"

  assert main(["sweep", str(spec)]) == 0
  assert "[1/1] pendulum_swingup mjx rand: skip (finished)" in capsys.readouterr().out
  assert {d: (d / logs.METRICS).read_text() for d in dirs} == before

  # A larger budget resumes the finished runs from their checkpoints.
  spec.write_text(spec.read_text().replace("env_steps = 2000", "env_steps = 2500"))
  assert main(["sweep", str(spec), "--dry-run"]) == 0
  assert "rand: resume" in capsys.readouterr().out


def _quick_cell(name: str):
  from harness.sweep import build_grid, load_spec
  cells = build_grid(load_spec(pathlib.Path("sweeps/quick.toml")), "sweeps/quick.toml")
  return next(c.exp for c in cells if c.exp.run.variant == name)


@pytest.mark.parametrize("name", ["d4pg", "ppo"])
def test_train_variant_is_its_sweep_cell(name):
  assert parse_train(["--variant", f"sweeps/quick.toml:{name}"]) == _quick_cell(name)
  assert parse_train([f"--variant=sweeps/quick.toml:{name}"]) == _quick_cell(name)


def test_train_flags_override_the_variant():
  exp = parse_train(["--variant", "sweeps/quick.toml:d4pg", "--task", "humanoid_run",
                     "--seeds", "1", "--batch-size", "64", "--out", "elsewhere"])
  cell = _quick_cell("d4pg")
  assert (exp.run.task, exp.run.seeds, exp.run.out) == ("humanoid_run", 1, "elsewhere")
  assert (exp.run.env_steps, exp.run.benchmark, exp.run.name) == (160_000, "quick", "d4pg")
  assert exp.algo_config.batch_size == 64
  # The spec's config stays; what it leaves out is humanoid_run's default, not cartpole's.
  assert (exp.algo_config.num_envs, exp.algo_config.actor_lr) == (32, 3e-4)
  plain = parse_train(["--algo", "d4pg", "--task", "humanoid_run"]).algo_config
  assert exp.algo_config.num_atoms == plain.num_atoms == 101 != cell.algo_config.num_atoms


def test_a_one_variant_spec_needs_no_name(tmp_path):
  spec, out = _write(tmp_path)
  exp = parse_train(["--variant", str(spec)])
  assert (exp.run.algo, exp.run.name, exp.run.out, exp.run.seeds) == ("random", "rand", str(out), 2)
  assert exp.algo_config.num_envs == 8


@pytest.mark.parametrize("ref, extra, needle", [
    ("sweeps/quick.toml:d5pg", [],
     "unknown variant of sweeps/quick.toml 'd5pg'. Did you mean 'd4pg'?"),
    ("sweeps/quick.toml", [],
     "has 2 variants; name one as sweeps/quick.toml:NAME (valid: d4pg, ppo)"),
    ("missing.toml:d4pg", [], "missing.toml: cannot read"),
    ("sweeps/quick.toml:d4pg", ["--algo", "ppo"], "--algo ppo contradicts"),
    ("sweeps/quick.toml:d4pg", ["--task", "cartpol"], "Did you mean 'cartpole_swingup'?"),
])
def test_train_bad_variant_is_one_line_exit_2(tmp_path, capsys, ref, extra, needle):
  out = tmp_path / "runs"
  assert main(["train", "--variant", ref, *extra, "--out", str(out)]) == 2
  err = capsys.readouterr().err.strip()
  assert len(err.splitlines()) == 1 and needle in err
  assert not out.exists()


_SHARED_SPEC = """
[sweep]
name = "shared"
tasks = ["cartpole_swingup"]
backends = ["mjx"]
[sweep.config]
batch_size = 64
n_step = 3

[[variant]]
name = "a"
algo = "d4pg"

[[variant]]
name = "b"
algo = "d3pg"
config = {{ n_step = 1 }}
{extra}
"""


def test_sweep_config_is_shared_and_the_variant_wins(tmp_path):
  from harness.sweep import build_grid, load_spec
  spec = tmp_path / "spec.toml"
  spec.write_text(_SHARED_SPEC.format(extra=""))
  configs = {c.exp.run.variant: c.exp.algo_config for c in build_grid(load_spec(spec), "s")}
  assert (configs["a"].batch_size, configs["a"].n_step) == (64, 3)
  assert (configs["b"].batch_size, configs["b"].n_step, configs["b"].critic) == (64, 1, "scalar")


def test_a_variant_starts_from_its_base(tmp_path):
  """``base`` takes an earlier variant's algo, config and run, under the variant's own keys:
  "c" is "b" (D3PG, n_step 1, alone on the card) at batch 32; "d" keeps "c"'s run and adds
  to it."""
  from harness.sweep import build_grid, load_spec
  spec = tmp_path / "spec.toml"
  spec.write_text(_SHARED_SPEC.format(extra="""run = { vmap_seeds = false }

[[variant]]
name = "c"
base = "b"
config = { batch_size = 32 }

[[variant]]
name = "d"
base = "c"
run = { eval_envs = 3 }
"""))
  cells = {c.exp.run.variant: c.exp for c in build_grid(load_spec(spec), "s")}
  c, d = cells["c"], cells["d"]
  assert (c.run.algo, c.algo_config.n_step, c.algo_config.batch_size) == ("d3pg", 1, 32)
  assert c.algo_config == d.algo_config and (c.run.vmap_seeds, d.run.vmap_seeds) == (False, False)
  assert (cells["b"].algo_config.batch_size, d.run.eval_envs) == (64, 3)
  assert parse_train(["--variant", f"{spec}:d"]) == d


@pytest.mark.parametrize("extra, needle", [
    ('[[variant]]\nname = "c"\nbase = "z"', "[[variant]] 'c': base 'z' must name an earlier "
                                           "variant (earlier: a, b)"),
    ('[[variant]]\nname = "c"\nbase = "c"', "base 'c' must name an earlier variant"),
    ('[[variant]]\nbase = "a"', "a [[variant]] with base 'a' needs its own name"),
])
def test_a_base_that_is_not_an_earlier_variant_is_one_line_exit_2(tmp_path, capsys, extra,
                                                                    needle):
  spec = tmp_path / "spec.toml"
  spec.write_text(_SHARED_SPEC.format(extra=extra))
  assert main(["sweep", str(spec), "--dry-run"]) == 2
  err = capsys.readouterr().err.strip()
  assert len(err.splitlines()) == 1 and needle in err


def test_sweep_config_key_a_variant_lacks_is_one_line_exit_2(tmp_path, capsys):
  spec = tmp_path / "spec.toml"
  spec.write_text(_SHARED_SPEC.format(extra='[[variant]]\nname = "p"\nalgo = "ppo"'))
  assert main(["sweep", str(spec), "--dry-run"]) == 2
  err = capsys.readouterr().err.strip()
  assert len(err.splitlines()) == 1
  assert "[[variant]] 'p': [sweep.config]: unknown key 'n_step'" in err


def test_variant_run_wins_over_sweep_run(tmp_path, capsys):
  """``[variant.run]`` sets that variant's run fields over ``[sweep.run]``; the other variants
  keep the sweep's. With ``vmap_seeds = false`` each seed is its own program."""
  from harness.sweep import build_grid, load_spec
  spec, _ = _write(tmp_path)
  spec.write_text(spec.read_text() + '\n[[variant]]\nname = "alone"\nalgo = "random"\n'
                  'run = { vmap_seeds = false, eval_envs = 4 }\n')
  runs = {c.exp.run.variant: c.exp.run for c in build_grid(load_spec(spec), str(spec))}
  assert (runs["rand"].vmap_seeds, runs["rand"].eval_envs) == (True, 2)
  assert (runs["alone"].vmap_seeds, runs["alone"].eval_envs, runs["alone"].progress) == (
      False, 4, "none")
  assert parse_train(["--variant", f"{spec}:alone"]).run == runs["alone"]
  assert main(["sweep", str(spec), "--dry-run"]) == 0
  lines = capsys.readouterr().out.splitlines()
  assert "(2 seeds, 2000 steps" in lines[0] and "(2 seeds, one per program, 2000" in lines[1]


def test_one_seed_per_program_keeps_a_finished_seed_when_another_starts(tmp_path, capsys):
  """With ``vmap_seeds`` off each seed's program is skipped, resumed or started on its own: a
  sweep cut after seed 0 finished reruns seed 1 alone and leaves seed 0's log as it was."""
  import shutil
  spec, out = _write(tmp_path, extra_variant="run = { vmap_seeds = false }")
  assert main(["sweep", str(spec)]) == 0
  printed = capsys.readouterr().out
  assert "[1/1] pendulum_swingup mjx rand seed 0: start" in printed
  assert "[1/1] pendulum_swingup mjx rand seed 1: start" in printed
  seed0, seed1 = (out / f"pendulum_swingup-mjx-rand-seed{s}" for s in (0, 1))
  assert logs.read_json(seed0 / logs.META)["program_seeds"] == 1
  before = (seed0 / logs.METRICS).read_text()
  shutil.rmtree(seed1)  # the sweep stopped before seed 1's program began

  assert main(["sweep", str(spec), "--dry-run"]) == 0
  assert "rand: seed 0 skip, seed 1 start  (2 seeds, one per program" in capsys.readouterr().out
  assert main(["sweep", str(spec)]) == 0
  printed = capsys.readouterr().out
  assert "seed 0: skip (finished)" in printed and "seed 1: start" in printed
  assert (seed0 / logs.METRICS).read_text() == before
  assert logs.read_json(seed1 / logs.META)["status"] == "finished"
