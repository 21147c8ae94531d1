"""benchmarks/campaign.sh, dry: every part's commands parse, and their time limits fit a call.

A GPU call runs one part of the campaign, and a flag that its program does not take costs
that part (session 8 found a benchmark that would have died at its first row). Here each part
runs with a ``timeout`` that only records its command, and each recorded command is handed to
its program's own parser, which is stopped before the program does any work. Last, git must
keep what a call brings back to a results folder: its run logs, not their checkpoints.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import stat
import subprocess
import tarfile

import pytest
import tyro

from benchmarks import (anchor_brax, bench_eval, bench_learner, bench_ppo_rollout, bench_ppo_step,
                        bench_sim)
from harness import cli

CAMPAIGN = pathlib.Path(__file__).parent.parent / "benchmarks" / "campaign.sh"
ONE_RUN = ("train", "anchor")
"""The parts that run the one command given after OUT."""
PARTS = [p for labels in re.findall(r"^  ([\w|]+)\)", CAMPAIGN.read_text(), re.M)
         for p in labels.split("|") if p not in ONE_RUN]
DEVICE_CALL_S = 600
"""The device's limit on one command (``run``'s per_call_limit_s)."""
CALL_OVERHEAD_S = 20
"""What a call spends outside its part's commands (install.sh, packing): more than 15 s on a
fresh machine, where session 36's s34c, 580 s of limits, was cut by the call's 595 s during
its last command."""
MAINS = {"benchmarks.bench_learner": bench_learner.main, "benchmarks.bench_sim": bench_sim.main,
         "benchmarks.bench_eval": bench_eval.main,
         "benchmarks.anchor_brax": anchor_brax.main, "harness.cli": cli.main,
         "benchmarks.bench_ppo_step": bench_ppo_step.main,
         "benchmarks.bench_ppo_rollout": bench_ppo_rollout.main}


class _Parsed(BaseException):
  """Raised once a parser has accepted its arguments: a BaseException, so that no program's
  own error handling (``except Exception``) can take it for a failure."""


def _env(tmp_path: pathlib.Path) -> dict[str, str]:
  """The script's environment with its folders under ``tmp_path``: its logs and runs, and the
  compilation cache that it seeds and packs (not this host's, nor its carried archives)."""
  return {**os.environ, "CAMPAIGN_TMP": str(tmp_path), "XLA_CACHE": str(tmp_path / "xla"),
          "XLA_CARRIED": str(tmp_path / "carried")}


def _commands(part: str, tmp_path: pathlib.Path, *args: str,
              card: str = "") -> list[tuple[float, list[str]]]:
  """The commands that ``campaign.sh part OUT args...`` hands to ``timeout``, in order, each
  with its limit in seconds; with ``card``, on a machine whose nvidia-smi names that card."""
  stub, log = tmp_path / "bin", tmp_path / "commands"
  stub.mkdir()
  (stub / "timeout").write_text('#!/bin/sh\nprintf "%s\\037" "$@" >> "$CAMPAIGN_LOG"\n'
                                'printf "\\n" >> "$CAMPAIGN_LOG"\n'
                                'echo "${JAX_COMPILATION_CACHE_DIR:-}" >> "$CAMPAIGN_LOG.env"\n')
  (stub / "timeout").chmod(stat.S_IRWXU)
  if card:
    (stub / "nvidia-smi").write_text(f'#!/bin/sh\necho "{card}"\n')
    (stub / "nvidia-smi").chmod(stat.S_IRWXU)
  env = {**_env(tmp_path), "PATH": f"{stub}:{os.environ['PATH']}", "CAMPAIGN_LOG": str(log)}
  # To a file, not a pipe: the script's packer sleeps on in the background, holding any pipe.
  with open(tmp_path / "campaign.log", "w") as out:
    rc = subprocess.run(["bash", str(CAMPAIGN), part, str(tmp_path / "out"), *args], env=env,
                        cwd=CAMPAIGN.parent.parent, timeout=120, stdout=out,
                        stderr=subprocess.STDOUT).returncode
  assert rc == 0, (tmp_path / "campaign.log").read_text()
  fields = [line.split("\x1f")[:-1] for line in log.read_text().splitlines()]
  return [(float(f[0]), f[1:]) for f in fields]


@pytest.fixture(scope="module")
def commands_of(tmp_path_factory):
  """``_commands`` of a part, run once per module for the tests that read them."""
  cache: dict[str, list[tuple[float, list[str]]]] = {}

  def get(part: str) -> list[tuple[float, list[str]]]:
    if part not in cache:
      cache[part] = _commands(part, tmp_path_factory.mktemp(f"campaign-{part}"))
    return cache[part]
  return get


def test_every_part_is_found():
  assert {"1", "s3", "s11", "s12", "s23", "s24"} <= set(PARTS)
  assert len(PARTS) == len(set(PARTS))


ANCHOR_FIRST_RATE_S = {("ppo", "cheetah_run"): 300}
"""The least limit that lets a Brax anchor bring back a rate (two epochs: the first holds the
compile), where parts gave one less: Brax PPO on cheetah_run was cut at 186 s of its 200 s in
its first training epoch, on an H100 (s48c, session 49) and twice on an H200 (s45a, s42e,
session 58), after an evaluation that compiles ~50 s; s49d had three epochs by 309 s, with a
second ~50 s compile that session 58 removed (results/2026-12-25-cpu-s58)."""
RAN_UNDER_THE_FLOOR = {"s34c", "s34e", "s34f", "s42e", "s45a", "s48c"}
"""Parts written before ``ANCHOR_FIRST_RATE_S`` was known, kept as the record of what their
calls ran (s34e's Brax PPO ran its minute in 200 s on session 36's H200, an earlier tree)."""


@pytest.mark.parametrize("part", PARTS)
def test_every_command_of_the_part_parses(part, commands_of, monkeypatch):
  timed = commands_of(part)
  assert timed, f"part {part} runs nothing"
  # The call's cut, not a command's own limit, would end a part whose limits add up to more
  # than the call leaves them: its last command would lose its results with its log.
  limits = [limit for limit, _ in timed]
  assert sum(limits) <= DEVICE_CALL_S - CALL_OVERHEAD_S, (part, limits)
  # ... nor one that gives a Brax anchor less than it spends before its first rate.
  for limit, command in timed:
    if command[2] == "benchmarks.anchor_brax" and part not in RAN_UNDER_THE_FLOOR:
      args = command[3:]
      key = args[args.index("--algo") + 1], args[args.index("--task") + 1]
      assert limit >= ANCHOR_FIRST_RATE_S.get(key, 0), (part, key, limit)
  real_argparse, real_tyro = argparse.ArgumentParser.parse_args, tyro.cli

  def stop_after(parse):
    def parsed(*args, **kwargs):
      parse(*args, **kwargs)  # a flag it does not take exits here (SystemExit 2)
      raise _Parsed
    return parsed

  monkeypatch.setattr(argparse.ArgumentParser, "parse_args", stop_after(real_argparse))
  monkeypatch.setattr(tyro, "cli", stop_after(real_tyro))
  for _, command in timed:
    assert command[:2] == ["python", "-m"] and command[2] in MAINS, command
    with pytest.raises(_Parsed):
      MAINS[command[2]](command[3:])


@pytest.mark.parametrize("args,main", [
    (["train", "d4pg", "cartpole_swingup", "1.0", "170", "d4pg_b4096_lr1e-3_pen1e-2_m3",
      "--batch-size", "4096"], "harness.cli"),
    (["anchor", "ppo", "finger_turn_hard", "1.0", "210"], "benchmarks.anchor_brax")])
def test_one_run_given_after_out_runs_as_a_part(args, main, tmp_path):
  """``campaign.sh train OUT ALGO TASK MINUTES LIMIT_S [NAME [OVERRIDES...]]`` (``anchor``
  alike) runs that one command under its limit, and packs what it wrote as a part does."""
  ((limit, command),) = _commands(args[0], tmp_path, *args[1:])
  assert limit == float(args[4]) and command[2] == main
  flags = command[3:]
  assert flags[flags.index("--task") + 1] == args[2]
  assert flags[flags.index("--algo") + 1] == args[1]
  if main == "harness.cli":
    assert flags[flags.index("--name") + 1] == args[5] and flags[-2:] == args[6:]
  assert (tmp_path / "out" / "results.tgz").is_file()


def test_a_part_starts_from_the_carried_cache_and_packs_it_for_its_card(tmp_path):
  """A call that carries ``.device/xla/*.tgz`` seeds JAX's cache with their programs, which
  the harness and the anchors both compile into; as it ends, the part packs that cache into
  ``OUT/xla-CARD.tgz``, named for the card that the next machine must match."""
  carried, program = tmp_path / "carried", tmp_path / "program"
  carried.mkdir()
  program.write_bytes(b"an executable")
  with tarfile.open(carried / "xla-nvidia-h200.tgz", "w:gz") as tar:
    tar.add(program, arcname="jit_step-0123")
  timed = _commands("train", tmp_path, "d4pg", "cartpole_swingup", "1.0", "170",
                    card="NVIDIA H200")
  assert (tmp_path / "xla" / "jit_step-0123").read_bytes() == b"an executable"
  ((_, command),) = timed
  assert command[command.index("--compile-cache") + 1] == str(tmp_path / "xla")
  with tarfile.open(tmp_path / "out" / "xla-nvidia-h200.tgz") as tar:
    assert tar.getnames() == ["jit_step-0123"]


@pytest.mark.parametrize("backend,cached", [("mjx", True), ("warp", False)])
def test_an_anchor_compiles_into_the_cache_but_on_warp(backend, cached, tmp_path, monkeypatch):
  """Brax's programs go into the same cache through JAX's own variable; warp's kernels are
  named at run time, so their programs stay out of it (harness.train's _use_compile_cache)."""
  monkeypatch.setenv("BACKEND", backend)
  _commands("anchor", tmp_path, "ppo", "cartpole_swingup", "1.0", "140")
  env = (tmp_path / "commands.env").read_text().splitlines()
  assert env == [str(tmp_path / "xla") if cached else ""]


def test_the_scripts_cache_is_the_harness_default():
  """campaign.sh names the cache for the anchors too, so it spells out the harness's default
  path: the same folder, or the anchors' programs and the harness's would live apart (and
  JAX's key holds the path: xla_cache's docstring)."""
  from harness.config import RunConfig
  default = re.search(r"^cache=\$\{XLA_CACHE:-\$HOME/(\S+)\}", CAMPAIGN.read_text(), re.M)
  assert default and RunConfig.compile_cache == f"~/{default.group(1)}"


def test_a_part_on_a_cpu_packs_no_cache(tmp_path):
  (tmp_path / "xla").mkdir()
  (tmp_path / "xla" / "jit_step-0123").write_bytes(b"a CPU executable")
  _commands("train", tmp_path, "d4pg", "cartpole_swingup", "1.0", "170")
  assert not list((tmp_path / "out").glob("xla-*.tgz"))


@pytest.mark.parametrize("part", ONE_RUN)
def test_one_run_without_its_arguments_stops(part, tmp_path):
  """``campaign.sh train OUT`` with fewer than its five arguments is a mistake, not a run
  of nothing: it says how to call it and ends with 2."""
  done = subprocess.run(["bash", str(CAMPAIGN), part, str(tmp_path / "out"), "d4pg"],
                        env=_env(tmp_path), capture_output=True,
                        text=True, timeout=60)
  assert done.returncode == 2
  assert f"usage: campaign.sh {part} OUT ALGO TASK MINUTES LIMIT_S" in done.stderr


def test_an_unknown_part_names_every_part(tmp_path):
  """A part that the script lacks ends with 2 and lists the parts it has: its case labels."""
  done = subprocess.run(["bash", str(CAMPAIGN), "s0z", str(tmp_path / "out")],
                        env=_env(tmp_path), capture_output=True,
                        text=True, timeout=60)
  assert done.returncode == 2
  listed = re.search(r"unknown part 's0z' \(valid: (.*)\)", done.stdout).group(1).split(", ")
  assert listed == [*ONE_RUN, *PARTS]


@pytest.mark.parametrize("path,kept", [
    ("benchmarks/results/D-card-sN/callN-PART/runs/RUN-seed0/metrics.jsonl", True),
    ("benchmarks/results/D-card-sN/callN-PART/runs/RUN-seed0/meta.json", True),
    ("benchmarks/results/D-cpu-sN/runs/RUN-seed0/config.json", True),
    ("benchmarks/results/D-card-sN/callN-PART/runs/RUN-seed0/checkpoints/latest.msgpack", False),
    ("runs/RUN-seed0/metrics.jsonl", False)])
def test_git_keeps_the_run_logs_of_a_results_folder(path, kept):
  """A call's runs unpack into ``callN-PART/runs/`` of its session's results folder. Until
  session 37 .gitignore re-included ``runs/`` one level down only, so sessions 32-36's GPU
  run logs never reached the repository; only the reports made from them did."""
  root = CAMPAIGN.parent.parent
  if subprocess.run(["git", "-C", str(root), "rev-parse"], capture_output=True).returncode:
    pytest.skip("not a git checkout")
  ignored = subprocess.run(["git", "-C", str(root), "check-ignore", "-q", "--no-index", path])
  assert ignored.returncode == (1 if kept else 0), path


SUITE = "sweeps/suite.toml"


def _suite_variants() -> set[str]:
  import tomllib
  with open(CAMPAIGN.parent.parent / SUITE, "rb") as f:
    return {v["name"] for v in tomllib.load(f)["variant"]}


@pytest.mark.parametrize("part", PARTS)
def test_a_run_named_after_a_suite_variant_trains_that_variant(part, commands_of, monkeypatch):
  """thresholds.toml's GPU bounds key runs by the suite's variant names, and a campaign run
  spells its variant out as flags (``B4096``): a run under a suite variant's name must train
  that variant's config and seed protocol, or ``check`` would hold the wrong program to its
  bounds."""
  monkeypatch.chdir(CAMPAIGN.parent.parent)
  variants = _suite_variants()
  for _, command in commands_of(part):
    args = command[3:]
    if command[2] != "harness.cli" or "--name" not in args:
      continue
    name, task = args[args.index("--name") + 1], args[args.index("--task") + 1]
    if name not in variants:
      continue
    ran = cli.parse_train(args[1:])  # args[0] is the subcommand, "train"
    spec = cli.parse_train(["--variant", f"{SUITE}:{name}", "--task", task])
    assert ran.algo_config == spec.algo_config, (part, name)
    # ... and as many seeds per program: a variant of one seed per program keeps its bounds.
    assert spec.run.vmap_seeds or all(p.seeds == 1 for p in ran.run.programs()), (part, name)


def test_num_evals_reaches_the_anchor_only_where_set(commands_of):
  """``NUM_EVALS`` refines a Brax anchor's evaluation grid (s39b: two seeds of 80); an anchor
  without it keeps anchor_brax's default of 20 under ``--minutes``."""
  fine = [c for _, c in commands_of("s39b")]
  assert [(c[c.index("--seed") + 1], c[c.index("--num-evals") + 1]) for c in fine] == \
      [("0", "80"), ("1", "80")]
  default = [c for _, c in commands_of("s36a") if c[2] == "benchmarks.anchor_brax"]
  assert len(default) == 1 and "--num-evals" not in default[0]


DEVICE_TRANSFER_MIB = 64
"""The device's limit on what one call carries: the tracked tree and the carried paths."""
FIRST_CALL_WHEELS_MIB = 26
"""What a machine's first call carries besides the tree: ``.device/wheels`` once
``benchmarks/device_extra.sh`` has moved warp's wheels out, and ``.device/extra`` (25.8 MiB,
session 52)."""


def test_the_tracked_tree_leaves_a_first_call_room_for_its_wheels():
  """Session 52's first call was refused: 31 MiB of tracked files (reports embedded copies of
  their PNGs) and 31 MiB of wheels were over the device's 64 MiB. Counted in 4 KiB blocks, as
  a file system holds them, with 4 MiB to spare: a session's results must not be what stops
  the next session's GPU calls."""
  root = CAMPAIGN.parent.parent
  listed = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True)
  if listed.returncode:
    pytest.skip("not a git checkout")
  paths = [root / p for p in listed.stdout.decode().split("\0") if p]
  tree_mib = sum(-(-p.stat().st_size // 4096) * 4096 for p in paths if p.is_file()) / 2**20
  assert tree_mib + FIRST_CALL_WHEELS_MIB <= DEVICE_TRANSFER_MIB - 4, (
      f"the tracked tree is {tree_mib:.1f} MiB: with the first call's wheels it no longer fits "
      f"a device call; slim benchmarks/results (the largest: git ls-files | xargs du | sort -n)")


def test_results_reports_are_committed_without_svgs():
  """A results folder's report is made with ``d4pg-bench report ... --no-svg``: its SVGs were
  9.2 MiB of the 31.7 MiB tree in session 54, which removed them (git's history keeps them),
  and the PNGs show the same figures."""
  root = CAMPAIGN.parent.parent
  listed = subprocess.run(["git", "-C", str(root), "ls-files", "benchmarks/results/*.svg"],
                          capture_output=True, text=True)
  if listed.returncode:
    pytest.skip("not a git checkout")
  assert not listed.stdout.split(), (
      "SVGs under benchmarks/results (remake the report with --no-svg): " + listed.stdout[:300])
