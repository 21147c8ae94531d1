"""Several processes: ``d4pg-bench train --distributed`` in 2 processes of 2 CPU devices each.

The processes find each other through ``JAX_COORDINATOR_ADDRESS`` (a free port here) and run
their collectives over Gloo, XLA:CPU's cross-process transport. A real MJX task, as the bug
this guards against lives in the physics: MJX puts its model on ``jax.devices()[0]``, process
0's device, which process 1 cannot address (until session 33 process 1 died tracing its
first program).
"""

from __future__ import annotations

import json
import socket

import pytest

from harness import logs

PROCESSES, LOCAL_DEVICES = 2, 2
# PPO on 4 devices: one env and one unroll of 5 steps each, 20 actor steps per iteration.
FLAGS = ["--algo", "ppo", "--task", "pendulum_swingup", "--num-envs", 4,
         "--unroll-length", 5, "--batch-size", 4, "--num-minibatches", 1,
         "--num-updates-per-batch", 1, "--policy-layer-sizes", 16, 16, "--value-layer-sizes",
         16, 16, "--eval-every", 20, "--eval-envs", 2, "--progress", "none"]


def _free_port() -> int:
  with socket.socket() as s:
    s.bind(("localhost", 0))
    return s.getsockname()[1]


@pytest.fixture(scope="module")
def processes(cli):
  """``processes(*args)``: ``d4pg-bench ARGS`` in every process of one distributed run; fails
  unless every process exits 0."""
  from conftest import FAST_COMPILE_FLAGS as flags

  def run(*args):
    base = {"XLA_FLAGS": f"{flags} --xla_force_host_platform_device_count={LOCAL_DEVICES}",
            "JAX_CPU_COLLECTIVES_IMPLEMENTATION": "gloo",
            "JAX_COORDINATOR_ADDRESS": f"localhost:{_free_port()}",
            "JAX_NUM_PROCESSES": str(PROCESSES)}
    procs = [cli(*args, popen=True, extra_env={**base, "JAX_PROCESS_ID": str(i)})
             for i in range(PROCESSES)]
    errors = [p.communicate(timeout=600)[1] for p in procs]
    # Every failed process's last lines: one dying makes the others time out in a collective.
    failed = [f"process {i}: {e[-2000:]}" for i, (p, e) in enumerate(zip(procs, errors))
              if p.returncode]
    assert not failed, "\n".join(failed)
  return run


def test_train_and_resume_across_processes(processes, tmp_path):
  """The run spans the 4 devices of both processes; process 0 alone writes it (its metrics
  at every evaluation, a checkpoint gathered from both); both resume it, from the directory
  they share, to a larger budget."""
  processes("train", *FLAGS, "--backend", "mjx", "--env-steps", 40, "--distributed", "--out",
            tmp_path)
  (d,) = tmp_path.iterdir()
  meta = logs.read_json(d / logs.META)
  assert meta["status"] == "finished" and meta["devices"] == PROCESSES * LOCAL_DEVICES
  assert json.loads((d / logs.CONFIG).read_text())["run"]["distributed"] is True

  processes("train", "--resume", d, "--env-steps", 60)
  lines = [json.loads(line) for line in (d / logs.METRICS).read_text().splitlines()]
  assert [line["actor_steps"] for line in lines] == [0, 20, 40, 60]
  assert all(line["eval_return_count"] == 2 for line in lines)
  assert logs.read_json(d / logs.META)["resumed"] == 1


def test_warp_is_refused(cli, tmp_path):
  """warp with --distributed: one line naming the backends that work, before any process
  joins the others, and nothing written."""
  proc = cli("train", *FLAGS, "--backend", "warp", "--env-steps", 20, "--distributed",
             "--out", tmp_path / "runs")
  assert proc.returncode == 2
  assert proc.stderr.strip().splitlines() == [
      "d4pg-bench: error: --distributed runs on backends mjx and brax, not yet on warp "
      "(README, 'Several GPUs')"]
  assert not (tmp_path / "runs").exists()
