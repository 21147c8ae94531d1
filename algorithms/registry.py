"""Registry of algorithms and their named variants.

Each entry names a config class, the variant's defaults for a task (the paper's simple / hard
groups are applied here, once, before any user override) and a builder. Imports are lazy so
that listing algorithms loads no learner.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any

from tasks.registry import choose
from tasks.spec import TaskSpec


@dataclasses.dataclass(frozen=True)
class AlgorithmEntry:
  name: str
  module: str
  """Module holding ``CONFIG`` (the config class), ``defaults(name, spec)`` and ``build``."""
  summary: str

  def _module(self):
    return importlib.import_module(self.module)

  @property
  def config_cls(self) -> type:
    return self._module().CONFIG

  def defaults(self, spec: TaskSpec) -> Any:
    """The variant's config for ``spec``, before user overrides."""
    return self._module().defaults(self.name, spec)

  def build(self, env, config) -> Any:
    """The algorithm, named after this entry (d3pg and ddpg share d4pg's learner)."""
    algo = self._module().build(env, config)
    return algo if algo.name == self.name else dataclasses.replace(algo, name=self.name)


_ENTRIES = (
    AlgorithmEntry("d4pg", "algorithms.d4pg.variants",
                   "categorical critic, N=5, prioritized replay, K actors (the paper's D4PG)"),
    AlgorithmEntry("d3pg", "algorithms.d4pg.variants",
                   "scalar critic, N=5, prioritized replay, K actors"),
    AlgorithmEntry("ddpg", "algorithms.d4pg.variants",
                   "one actor, N=1, uniform replay, scalar critic (canonical DDPG)"),
    AlgorithmEntry("ppo", "algorithms.ppo.variants", "PPO, the paper's on-policy baseline"),
    AlgorithmEntry("random", "algorithms.random.variants", "uniform random actions: the floor"),
)
ALGORITHMS: dict[str, AlgorithmEntry] = {e.name: e for e in _ENTRIES}


def get_algorithm(name: str) -> AlgorithmEntry:
  return ALGORITHMS[choose("algorithm", name, ALGORITHMS)]
