"""Registry hooks for the random baseline."""

from algorithms.random.random_policy import RandomConfig, build  # noqa: F401

CONFIG = RandomConfig


def defaults(name: str, spec) -> RandomConfig:
  del name, spec
  return RandomConfig()
