"""The paper's named variants of the one learner, and their per-task defaults.

* ``d4pg``: categorical critic, N = 5, prioritized replay, K actors.
* ``d3pg``: the same with a scalar critic.
* ``ddpg``: the paper's canonical baseline: one actor, N = 1, uniform replay, scalar critic,
  one learner update per env step (replay ratio = batch size), as in Lillicrap et al.

Ablations (N = 1, uniform replay, mixture critic, ...) are overrides of these fields.
"""

from __future__ import annotations

import dataclasses

from algorithms.common.networks import TERRAIN_LAYERS
from algorithms.d4pg.config import D4PGConfig
from algorithms.d4pg.learner import D4PG
from tasks.env import BatchedEnv
from tasks.spec import TaskSpec

__all__ = ["CONFIG", "build", "defaults"]  # the hooks the registry reads

CONFIG = D4PGConfig
VARIANTS = ("d4pg", "d3pg", "ddpg")


def defaults(name: str, spec: TaskSpec) -> D4PGConfig:
  """The variant's config on ``spec``: the paper's simple / hard group, the task support and,
  on tasks with terrain, the paper's parkour networks (a terrain stack)."""
  hard = spec.group == "hard"
  v_min, v_max = spec.support
  task = dict(num_atoms=spec.num_atoms, v_min=v_min, v_max=v_max, discount=spec.discount,
              actor_lr=5e-5 if hard else 1e-4, critic_lr=5e-5 if hard else 1e-4,
              batch_size=512 if hard else 256,
              terrain_layers=TERRAIN_LAYERS if spec.terrain_size else ())
  base = D4PGConfig(**task)
  if name == "d4pg":
    return base
  if name == "d3pg":
    return dataclasses.replace(base, critic="scalar")
  if name == "ddpg":
    return dataclasses.replace(base, critic="scalar", n_step=1, prioritized=False, num_envs=1,
                               unroll_length=64, replay_ratio=float(base.batch_size),
                               min_replay_size=1000)
  raise ValueError(f"unknown variant '{name}'. Valid: {', '.join(VARIANTS)}")


def build(env: BatchedEnv, config: D4PGConfig, name: str = "d4pg") -> D4PG:
  return D4PG(env, config, name)
