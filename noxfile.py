"""nox sessions: tests, the quickstart, and one session per benchmark.

  nox -s tests                    # what CI runs
  nox -s quickstart               # D4PG and PPO on cartpole_swingup (CPU), then a report
  nox -s bench-sim -- ARGS        # raw simulator throughput (GPU)
  nox -s bench-learner -- ARGS    # D4PG learner updates/s and the loop's time split (GPU)
  nox -s report -- RUNS -o OUT    # figures and tables from run directories
  nox -s check -- RUNS            # regression thresholds
"""

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True

# CPU-sized D4PG settings for the quickstart: the paper's algorithm, fewer actors and a
# smaller table so that it learns in minutes on two cores.
_QUICK_D4PG = ["--num-envs", "32", "--unroll-length", "4", "--replay-size", "100000",
               "--min-replay-size", "1000", "--replay-ratio", "8", "--batch-size", "128",
               "--actor-lr", "3e-4", "--critic-lr", "3e-4"]
_QUICK_PPO = ["--num-envs", "128", "--unroll-length", "20", "--batch-size", "64",
              "--num-minibatches", "8", "--num-updates-per-batch", "4"]


@nox.session
def tests(session):
  session.install("-e", ".[test]")
  session.run("pytest", "-q", "--timeout=900", *session.posargs)


@nox.session
def quickstart(session):
  session.install("-e", ".")
  out = session.posargs[0] if session.posargs else "runs/quickstart"
  session.run("d4pg-bench", "tasks")
  common = ["--task", "cartpole_swingup", "--backend", "mjx", "--out", out,
            "--benchmark", "quick", "--eval-every", "20000"]
  session.run("d4pg-bench", "train", "--algo", "d4pg", "--env-steps", "160000", *common,
              *_QUICK_D4PG)
  session.run("d4pg-bench", "train", "--algo", "ppo", "--env-steps", "600000", *common,
              *_QUICK_PPO)
  session.run("d4pg-bench", "report", out, "-o", f"{out}/report")
  session.log(f"open {out}/report/index.html")


@nox.session(name="bench-sim")
def bench_sim(session):
  session.install("-e", ".")
  session.run("python", "-m", "benchmarks.bench_sim", *session.posargs)


@nox.session(name="bench-learner")
def bench_learner(session):
  session.install("-e", ".")
  session.run("python", "-m", "benchmarks.bench_learner", *session.posargs)


@nox.session
def report(session):
  session.install("-e", ".")
  session.run("d4pg-bench", "report", *session.posargs)


@nox.session
def check(session):
  session.install("-e", ".")
  session.run("d4pg-bench", "check", *(session.posargs or ["runs"]),
              "--thresholds", "thresholds.toml")
