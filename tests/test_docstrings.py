"""Every docstring example in the project's packages runs and holds: an example that drifted
from its function would teach the wrong use (``harness.meta.cpu_info``'s did, unrun, until
session 40)."""

from __future__ import annotations

import doctest
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).parent.parent
PACKAGES = ("algorithms", "harness", "reports", "tasks")


def _modules_with_examples() -> list[str]:
  found = []
  for package in PACKAGES:
    for path in sorted((ROOT / package).rglob("*.py")):
      if ">>>" in path.read_text():
        found.append(".".join(path.relative_to(ROOT).with_suffix("").parts))
  return found


MODULES = _modules_with_examples()


def test_examples_are_found():
  assert {"reports.runs", "harness.meta"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_hold(name):
  result = doctest.testmod(importlib.import_module(name))
  assert result.attempted and not result.failed, name
