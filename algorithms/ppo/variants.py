"""Registry hooks for PPO: per-task defaults and the builder.

DM Control tasks take MuJoCo Playground's tuned Brax-PPO settings
(``mujoco_playground.config.dm_control_suite_params.brax_ppo_config``, playground 0.2.0):
one shared set, with the discount and budget overridden per task below. The Brax tasks have
no Playground config; they take the settings of Brax's training notebook (its ant, halfcheetah
and humanoid PPO calls; hopper, walker2d and inverted_pendulum use the ant one, which the
notebook also gives inverted_pendulum). ``tests/test_ppo.py`` checks the DM Control table
against Playground itself.
"""

from __future__ import annotations

import dataclasses

from algorithms.common.networks import TERRAIN_LAYERS
from algorithms.ppo.ppo import PPOConfig, build
from tasks.spec import TaskSpec

__all__ = ["CONFIG", "build", "defaults"]  # the hooks the registry reads

CONFIG = PPOConfig

# Playground overrides, keyed by source_name. Playground also special-cases
# "PendulumSwingUp" (action_repeat 4, 4 updates per batch), but the class is registered as
# "PendulumSwingup", so that branch never fires there either; we match what Playground runs.
_PLAYGROUND_DISCOUNT = {"BallInCup": 0.95, "FingerSpin": 0.95}
_PLAYGROUND_100M = ("AcrobotSwingup", "AcrobotSwingupSparse", "SwimmerSwimmer6", "WalkerRun")

# Brax training notebook (brax/notebooks/training.ipynb), PPO calls. It sets no network
# sizes, so Brax's make_ppo_networks defaults (the PPOConfig defaults) apply.
_BRAX_ANT = dict(num_envs=4096, unroll_length=5, batch_size=2048, num_minibatches=32,
                 num_updates_per_batch=4, learning_rate=3e-4, discount=0.97,
                 entropy_cost=1e-2, reward_scaling=10.0, suggested_env_steps=50_000_000)
_BRAX = {
    "ant": _BRAX_ANT,
    "hopper": _BRAX_ANT,
    "walker2d": _BRAX_ANT,
    "inverted_pendulum": {**_BRAX_ANT, "num_envs": 2048, "batch_size": 1024,
                          "suggested_env_steps": 2_000_000},
    "halfcheetah": dict(num_envs=2048, unroll_length=20, batch_size=512, num_minibatches=32,
                        num_updates_per_batch=8, learning_rate=3e-4, discount=0.95,
                        entropy_cost=1e-3, reward_scaling=1.0, suggested_env_steps=50_000_000),
    "humanoid": dict(num_envs=2048, unroll_length=10, batch_size=1024, num_minibatches=32,
                     num_updates_per_batch=8, learning_rate=3e-4, discount=0.97,
                     entropy_cost=1e-3, reward_scaling=0.1, suggested_env_steps=50_000_000),
}


def defaults(name: str, spec: TaskSpec) -> PPOConfig:
  """PPO's config for ``spec``: Playground's for DM Control, Brax's notebook's for Brax."""
  del name  # one variant
  if "brax" in spec.backends:
    return dataclasses.replace(PPOConfig(), **_BRAX.get(spec.source_name, _BRAX_ANT))
  overrides = {}
  if spec.source_name in _PLAYGROUND_DISCOUNT:
    overrides["discount"] = _PLAYGROUND_DISCOUNT[spec.source_name]
  if spec.source_name in _PLAYGROUND_100M:
    overrides["suggested_env_steps"] = 100_000_000
  if spec.terrain_size:  # the paper's parkour networks: a terrain stack before the MLPs
    overrides["terrain_layers"] = TERRAIN_LAYERS
  return dataclasses.replace(PPOConfig(), **overrides)
