"""What a run is: the harness's own settings, beside the algorithm's config."""

from __future__ import annotations

import dataclasses
from typing import Any, Literal, Mapping


def lists_to_tuples(fields: Mapping[str, Any]) -> dict[str, Any]:
  """Config fields read from JSON or TOML: lists become the tuples the config classes hold."""
  return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


@dataclasses.dataclass(frozen=True)
class RunConfig:
  """One experiment: an algorithm on a task and backend, for one or more seeds."""

  algo: str = "d4pg"
  """Algorithm or named variant: d4pg, d3pg, ddpg, ppo, random."""
  task: str = "cartpole_swingup"
  """Task name (``d4pg-bench tasks`` lists them)."""
  backend: str = "mjx"
  """Physics backend: mjx (MJX, impl=jax), warp (MuJoCo Warp) or brax."""
  restart: Literal["cond", "ahead", "first"] = "cond"
  """How done envs restart (``tasks/env.py``): cond computes fresh starts in a lax.cond on
  the steps where some env is done (on a GPU, a wait for the device at every step); ahead
  takes starts drawn ahead with a where, and draws them again once per unroll; first
  restarts each env from its own first start with a where and draws none (Brax's and
  Playground's training auto-reset)."""
  seed: int = 0
  """First seed; seeds ``seed .. seed + seeds - 1`` are run."""
  seeds: int = 1
  """Number of seeds."""
  vmap_seeds: bool = True
  """Run all seeds in one compiled program (vmap); off runs them one after another."""
  devices: int = 0
  """Devices to split the K actors, the replay table and each minibatch over (data parallel,
  one program; README "Several GPUs"). N must divide num_envs and batch_size; 0: every device
  (with --distributed, of every host), or on one host the most that divide both."""
  distributed: bool = False
  """Join the other processes of a multi-host run (jax.distributed.initialize) before
  starting: found by itself under SLURM, else from JAX_COORDINATOR_ADDRESS,
  JAX_NUM_PROCESSES and JAX_PROCESS_ID. Process 0 evaluates, logs and checkpoints."""
  env_steps: int = 100_000
  """Budget in actor steps (env steps summed over parallel envs), per seed."""
  minutes: float = 0.0
  """Wall-clock budget in minutes of training time (0: none); the run stops at whichever comes first."""
  eval_every: int = 20_000
  """Actor steps between evaluations of the deterministic policy (also at the end)."""
  eval_envs: int = 10
  """Parallel evaluation episodes (full episodes, no exploration noise)."""
  eval_batch: int = 1
  """Policy snapshots evaluated together, in one program: each evaluation's policy is kept
  when its turn comes and its lines are written once that many wait (and at the run's end or
  an interruption; a checkpoint waits with them). On a GPU an evaluation is latency-bound
  (1 000 sequential steps: ~2.7 s on finger_turn_hard, ~6.5 s on walker_walk on an H200), so
  N snapshots take about the time of one (five on an H100: 0.27x one at a time per evaluation
  in one process, benchmarks/results/2026-12-24-h100-s53/; on a CPU, work-bound, 0.68-1.03x N
  one at a time: benchmarks/results/2026-12-24-cpu-s51/). Every line and
  its clock are the same, its return up to float rounding (the batch is a vmap over the policies;
  README, "The run-directory format"). Only the lines come later: a crash writes those that wait if
  the device can still evaluate them, without their checkpoint."""
  log_every: int = 0
  """Actor steps between training-metric lines (0: at each evaluation only)."""
  checkpoint_every: int = 0
  """Actor steps between checkpoints (0: at each evaluation)."""
  checkpoint_replay: bool = True
  """Include the replay table in checkpoints; without it a resumed run refills its table."""
  out: str = "runs"
  """Directory that holds the run directories."""
  name: str = ""
  """Variant name for logs and figures (default: the algorithm name)."""
  benchmark: str = ""
  """Benchmark this run belongs to (threshold checks match on it)."""
  progress: Literal["auto", "bar", "plain", "none"] = "auto"
  """Progress display: a bar on a terminal, plain lines otherwise."""
  compile_cache: str = "~/.cache/d4pg-bench/xla"
  """JAX's persistent compilation cache ("" turns it off): a rerun or a resumed run loads
  its programs instead of compiling them. Not used for the warp backend; an already set
  JAX_COMPILATION_CACHE_DIR takes precedence."""
  tensorboard: bool = False
  """Also write the metrics as TensorBoard scalars under RUN_DIR/tensorboard (needs the
  ``tensorboard`` extra)."""

  def __post_init__(self):
    if self.seeds < 1:
      raise ValueError(f"seeds must be >= 1, got {self.seeds}")
    if self.devices < 0:
      raise ValueError(f"devices must be >= 0 (0: all), got {self.devices}")
    if self.env_steps <= 0:
      raise ValueError(f"env_steps must be > 0, got {self.env_steps}")
    if self.minutes < 0:
      raise ValueError(f"minutes must be >= 0, got {self.minutes}")
    if self.eval_every <= 0 or self.eval_envs < 1 or self.eval_batch < 1:
      raise ValueError("eval_every must be > 0, eval_envs and eval_batch >= 1, got "
                       f"{self.eval_every}, {self.eval_envs} and {self.eval_batch}")
    if self.log_every < 0 or self.checkpoint_every < 0:
      raise ValueError("log_every and checkpoint_every must be >= 0")
    if self.distributed and self.backend == "warp":
      # Session 33, on 2 CPU processes: the compiled step's executable wanted 2 inputs more
      # than its constants and the state (cause not known), so every process died at once.
      raise ValueError("--distributed runs on backends mjx and brax, not yet on warp "
                       "(README, 'Several GPUs')")

  @property
  def variant(self) -> str:
    return self.name or self.algo

  @property
  def seed_range(self) -> range:
    """The seeds the run trains: ``seeds`` of them from ``seed`` on."""
    return range(self.seed, self.seed + self.seeds)

  def run_name(self, seed: int) -> str:
    return f"{self.task}-{self.backend}-{self.variant}-seed{seed}"

  def programs(self) -> list[RunConfig]:
    """The compiled programs the seeds run as: one for all of them (vmapped), or with
    ``vmap_seeds`` off one per seed, each a run of its own seed alone (``seeds = 1``)."""
    if self.vmap_seeds or self.seeds == 1:
      return [self]
    return [dataclasses.replace(self, seed=s, seeds=1) for s in self.seed_range]
