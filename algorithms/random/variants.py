"""Registry hooks for the random baseline."""

from algorithms.random.random_policy import RandomConfig, build

__all__ = ["CONFIG", "build", "defaults"]  # the hooks the registry reads

CONFIG = RandomConfig


def defaults(name: str, spec) -> RandomConfig:
  del name, spec
  return RandomConfig()
