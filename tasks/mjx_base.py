"""The model accessors that Playground's ``MjxEnv`` leaves abstract, written once.

The tasks written here rather than taken from Playground (the DM Control ports, parkour,
manipulation) each build their model in ``__init__``, so all of them answer ``MjxEnv``'s
abstract properties alike; subclassing ``ModelEnv`` keeps those answers from drifting apart.
"""

from __future__ import annotations

import mujoco
from mujoco import mjx

from mujoco_playground._src import mjx_env


class ModelEnv(mjx_env.MjxEnv):
  """An ``MjxEnv`` whose ``__init__`` sets ``_mj_model``, ``_mjx_model`` and ``_xml_path``
  (or whose class overrides ``xml_path``)."""

  _xml_path: str
  _mj_model: mujoco.MjModel
  _mjx_model: mjx.Model

  @property
  def xml_path(self) -> str:
    return self._xml_path

  @property
  def action_size(self) -> int:
    return self._mjx_model.nu

  @property
  def mj_model(self) -> mujoco.MjModel:
    return self._mj_model

  @property
  def mjx_model(self) -> mjx.Model:
    return self._mjx_model
