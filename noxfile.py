"""nox sessions: tests, the quickstart, and one session per benchmark.

  nox -s tests                    # the unit tests
  nox -s tests bench-quick        # what CI runs: the tests, then the CPU benchmark and its check
  nox -s quickstart               # D4PG and PPO on cartpole_swingup (CPU), then a report
  nox -s bench-suite              # GPU: D4PG/D3PG/DDPG/PPO + Brax PPO/SAC anchors, report, check
  nox -s bench-ablation           # GPU: the paper's control-suite ablation grid
  nox -s bench-parkour            # GPU: the parkour grid with PPO
  nox -s bench-manipulation       # GPU: the manipulation grid
  nox -s bench-sim -- ARGS        # raw simulator throughput
  nox -s bench-learner -- ARGS    # D4PG learner updates/s and the loop's time split
  nox -s bench-eval -- ARGS       # one evaluation's run and compile time per task
  nox -s bench-ppo-step -- ARGS   # PPO's minibatch step, ours beside Brax PPO's
  nox -s bench-ppo-rollout -- ARGS  # PPO's rollout, ours with each restart beside Brax PPO's
  nox -s anchor-brax -- ARGS      # one Brax PPO / SAC run with Playground's config
  nox -s report -- RUNS -o OUT    # figures and tables from run directories
  nox -s check -- RUNS            # regression thresholds

A benchmark session takes an optional output directory as its argument (default
runs/bench-<name>); rerunning it skips finished runs and resumes interrupted ones.
"""

import pathlib

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True


@nox.session
def tests(session):
  session.install("-e", ".[test]")
  # XLA compiles on one core at a time, and compiling is most of these tests: one worker per
  # core (tests/conftest.py says which tests stay together). Posargs replace these options
  # (e.g. `nox -s tests -- -n 0 -k replay`). The slowest tests are listed, so that a CI run
  # that nears its budget shows where the time went.
  args = session.posargs or ["-n", "2", "--dist", "loadgroup", "--durations=15"]
  session.run("pytest", "-q", "--timeout=900", *args)


@nox.session
def quickstart(session):
  session.install("-e", ".")
  out = session.posargs[0] if session.posargs else "runs/quickstart"
  session.run("d4pg-bench", "tasks")
  # bench-quick's variants (sweeps/quick.toml: CPU-sized D4PG and PPO), one seed each and a
  # shorter PPO budget, so that the quickstart ends in minutes.
  common = ["--out", out, "--seeds", "1"]
  session.run("d4pg-bench", "train", "--variant", "sweeps/quick.toml:d4pg", *common)
  session.run("d4pg-bench", "train", "--variant", "sweeps/quick.toml:ppo", "--env-steps",
              "600000", *common)
  session.run("d4pg-bench", "report", out, "-o", f"{out}/report")
  session.log(f"open {out}/report/index.html")


def _bench(session, name: str, spec: str, anchors: bool = False, section: str = "gpu"):
  """A sweep spec, then (optionally) its Brax anchors, a report, and its thresholds."""
  session.install("-e", ".")
  out = session.posargs[0] if session.posargs else f"runs/bench-{name}"
  session.run("d4pg-bench", "sweep", spec, "--out", out)
  if anchors:
    session.run("python", "-m", "benchmarks.anchor_brax", "sweep", spec, "--out", out)
  session.run("d4pg-bench", "report", out, "-o", f"{out}/report")
  benchmark = _benchmark_name(spec)
  session.run("d4pg-bench", "check", out, "--thresholds", "thresholds.toml",
              "--section", section, "--benchmark", benchmark)


def _benchmark_name(spec: str) -> str:
  import tomllib
  return tomllib.loads(pathlib.Path(spec).read_text())["sweep"]["name"]


@nox.session(name="bench-quick")
def bench_quick(session):
  _bench(session, "quick", "sweeps/quick.toml", section="cpu")


@nox.session(name="bench-suite")
def bench_suite(session):
  _bench(session, "suite", "sweeps/suite.toml", anchors=True)


@nox.session(name="bench-ablation")
def bench_ablation(session):
  _bench(session, "ablation", "sweeps/control_ablation.toml")


@nox.session(name="bench-parkour")
def bench_parkour(session):
  _bench(session, "parkour", "sweeps/parkour.toml")


@nox.session(name="bench-manipulation")
def bench_manipulation(session):
  _bench(session, "manipulation", "sweeps/manipulation.toml")


def _module(session, module: str):
  """A benchmark tool run as ``python -m module``, the session's arguments passed on."""
  session.install("-e", ".")
  session.run("python", "-m", module, *session.posargs)


@nox.session(name="bench-sim")
def bench_sim(session):
  _module(session, "benchmarks.bench_sim")


@nox.session(name="bench-learner")
def bench_learner(session):
  _module(session, "benchmarks.bench_learner")


@nox.session(name="bench-eval")
def bench_eval(session):
  _module(session, "benchmarks.bench_eval")


@nox.session(name="bench-ppo-step")
def bench_ppo_step(session):
  _module(session, "benchmarks.bench_ppo_step")


@nox.session(name="bench-ppo-rollout")
def bench_ppo_rollout(session):
  _module(session, "benchmarks.bench_ppo_rollout")


@nox.session(name="anchor-brax")
def anchor_brax(session):
  _module(session, "benchmarks.anchor_brax")


@nox.session
def report(session):
  session.install("-e", ".")
  session.run("d4pg-bench", "report", *session.posargs)


@nox.session
def check(session):
  session.install("-e", ".")
  session.run("d4pg-bench", "check", *(session.posargs or ["runs"]),
              "--thresholds", "thresholds.toml")
