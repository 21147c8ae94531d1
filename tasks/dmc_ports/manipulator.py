"""Manipulator bring_ball, DM Control's task as a MuJoCo Playground environment.

A planar arm with a two-finger hand must bring a ball to a target ball (DM Control Suite,
``dm_control/suite/manipulator.py``: ``bring_ball``, class ``Bring`` with ``use_peg=False,
insert=False``). The model is Playground's copy of DM Control's ``manipulator.xml`` with the
props the task does not use removed, as DM Control's ``make_model`` does, and the target made a
mocap body so that each episode can place it without editing the model (DM Control writes
``model.body_pos``). Every geom that collides is a capsule, sphere or plane, which MJX and
MuJoCo Warp both support; the one cylinder (``arm_root``) never collides.

Reward, with ``d`` the distance between the ball's and the target's sites and ``tol`` DM
Control's ``rewards.tolerance`` (Gaussian sigmoid, 0.1 at the margin)::

  r = tol(d, bounds=(0, 0.01), margin=0.02)        in [0, 1]

Observation (44 entries, DM Control's order): sin/cos of the 8 arm joints interleaved (16),
their velocities (8), log(1 + touch) of the 5 touch sensors (5), the 2-D pose (x, z, qw, qy)
of the hand (4) and of the ball (4), the ball's joint velocities in (x, z, y) order (3) and the
target's 2-D pose (4).

Initial state, as DM Control's ``Bring.initialize_episode``: repeat until nothing penetrates
(MuJoCo finds no contact): arm angles uniform in their limits ([-pi, pi] for the unlimited
root), finger angle copied from the thumb; target x ~ U(-.4, .4), z ~ U(.1, .4), angle ~
U(-pi, pi); the ball starts in the hand (p = .1), at the target (p = .1) or uniformly in
x ~ U(-.5, .5), z ~ U(0, .7), angle ~ U(0, 2 pi) with x velocity ~ U(-5, 5) (p = .8). As in
DM Control, a velocity drawn by a rejected attempt is kept by the next attempt. The check for
contacts runs MuJoCo's collision detection in MJX's JAX implementation on every geom pair,
whichever ``impl`` simulates.

Physics: DM Control's timestep (1 ms, 10 per agent step) and 10 solver iterations, where
Playground's copy of the model has 5 ms and 4 (see ``default_config``). After the physics steps
the body poses are recomputed for the new state, as DM Control's step does, so observation and
reward describe the state the agent is in, not the one of the last physics step's start.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Union

import jax
import jax.numpy as jp
from lxml import etree
from ml_collections import config_dict
import mujoco
from mujoco import mjx
import numpy as np

from mujoco_playground._src import mjx_env
from mujoco_playground._src import reward
from mujoco_playground._src.dm_control_suite import common

from tasks import mjx_base
from tasks.dmc_ports.impls import config_overrides

_XML_PATH = mjx_env.ROOT_PATH / "dm_control_suite" / "xmls" / "manipulator.xml"

_CLOSE = 0.01  # metres: distance below which the ball is at the target (DM Control's _CLOSE)
_P_IN_HAND = 0.1
_P_IN_TARGET = 0.1
_ARM_JOINTS = ("arm_root", "arm_shoulder", "arm_elbow", "arm_wrist",
               "finger", "fingertip", "thumb", "thumbtip")
_BALL_JOINTS = ("ball_x", "ball_z", "ball_y")  # DM Control's '_'.join([object, dim]) for 'xzy'
_TOUCH_SENSORS = ("palm_touch", "finger_touch", "thumb_touch", "fingertip_touch",
                  "thumbtip_touch")
_UNUSED_PROPS = ("peg", "target_peg", "cup", "slot")
# Rejection sampling of the initial state: DM Control needs about 3 attempts on average (13
# at most over 300 resets); the cap only keeps a jitted reset from looping forever.
_MAX_RESET_ATTEMPTS = 100


def default_config() -> config_dict.ConfigDict:
  return config_dict.create(
      ctrl_dt=0.01,  # DM Control's _CONTROL_TIMESTEP
      # DM Control's timestep. Playground's copy of the model says 0.005: its contacts and
      # joint limits (solref 0.005 s) then soften to MuJoCo's 2-timestep floor, and one agent
      # step from DM Control's states misses its arm velocities by 2 rad/s (99th percentile;
      # 0.02 at 0.001). On an H200 (4096 envs, MJX, 4 solver iterations) 0.001 runs 154k env
      # steps/s, 0.005 750k; at DM Control's 100 iterations 0.001 runs 39k. The 10 below
      # were not timed there.
      sim_dt=0.001,
      # Solver iterations (Playground's copy of the model says 4 and 10). Holding the ball
      # needs more: at 4, one agent step from DM Control's in-hand states misses its arm
      # velocities by up to 2.3 rad/s and its touch readings by up to 3.4; at 10 the solver
      # has converged (the same differences as at DM Control's 100: 0.002 and 0.005).
      iterations=10,
      ls_iterations=10,
      episode_length=1000,  # DM Control's 10 s time limit / 0.01 s
      action_repeat=1,
      vision=False,
      impl="warp",
      # MuJoCo Warp's contact buffer, shared by all worlds: 12 contacts a world at 8192
      # worlds (DM Control's episodes under random actions reach 6).
      naconmax=100_000,
      njmax=100,
  )


def make_xml() -> str:
  """The bring_ball model: unused props removed, the target made a mocap body."""
  mjcf = etree.fromstring(_XML_PATH.read_bytes())
  for name in _UNUSED_PROPS:
    body = mjcf.find(f".//body[@name='{name}']")
    body.getparent().remove(body)
  mjcf.find(".//body[@name='target_ball']").set("mocap", "true")
  return etree.tostring(mjcf, pretty_print=True).decode()


class BringBall(mjx_base.ModelEnv):
  """Manipulator bring_ball: bring the ball to the target (see the module docstring)."""

  def __init__(
      self,
      config: config_dict.ConfigDict = default_config(),
      config_overrides: Optional[Dict[str, Union[str, int, list[Any]]]] = None,
  ):
    super().__init__(config, config_overrides)
    if self._config.vision:
      raise NotImplementedError(f"Vision not implemented for {self.__class__.__name__}.")
    self._xml_path = _XML_PATH.as_posix()
    self._model_assets = common.get_assets()
    self._mj_model = mujoco.MjModel.from_xml_string(make_xml(), self._model_assets)
    self._mj_model.opt.timestep = self.sim_dt
    self._mj_model.opt.iterations = self._config.iterations
    self._mj_model.opt.ls_iterations = self._config.ls_iterations
    self._mjx_model = mjx.put_model(self._mj_model, impl=self._config.impl)
    self._post_init()

  def _post_init(self) -> None:
    m = self._mj_model
    arm = [m.joint(j).id for j in _ARM_JOINTS]
    self._arm_qpos = np.array(m.jnt_qposadr[arm])
    self._arm_qvel = np.array(m.jnt_dofadr[arm])
    limited = m.jnt_limited[arm].astype(bool)
    self._arm_lower = np.where(limited, m.jnt_range[arm, 0], -np.pi)
    self._arm_upper = np.where(limited, m.jnt_range[arm, 1], np.pi)
    self._finger_qpos = m.jnt_qposadr[m.joint("finger").id]
    self._thumb_qpos = m.jnt_qposadr[m.joint("thumb").id]
    ball = [m.joint(j).id for j in _BALL_JOINTS]
    self._ball_qpos = np.array(m.jnt_qposadr[ball])
    self._ball_qvel = np.array(m.jnt_dofadr[ball])
    self._touch_adr = np.array([m.sensor_adr[m.sensor(s).id] for s in _TOUCH_SENSORS])
    self._hand_body = m.body("hand").id
    self._ball_body = m.body("ball").id
    self._target_body = m.body("target_ball").id
    self._target_mocap = m.body("target_ball").mocapid[0]
    self._target_y = float(m.body_pos[self._target_body, 1])
    self._grasp_site = m.site("grasp").id
    self._ball_site = m.site("ball").id
    self._target_site = m.site("target_ball").id
    # The initial-state check runs MuJoCo's collision detection in MJX (JAX) whatever the
    # simulation's impl, on every candidate geom pair: Playground's max_geom_pairs and
    # max_contact_points culling is for the simulation, not for deciding "no contact".
    check = mujoco.MjModel.from_xml_string(make_xml(), self._model_assets)
    check.numeric_data[:] = -1
    self._check_model = mjx.put_model(check, impl="jax")

  # ------------------------------------------------------------------ initial state

  def _penetrating(self, qpos: jax.Array) -> jax.Array:
    """Whether MuJoCo's collision detection finds any contact at ``qpos`` (DM's ncon > 0)."""
    data = mjx.make_data(self._check_model, impl="jax").replace(qpos=qpos)
    data = mjx.collision(self._check_model, mjx.kinematics(self._check_model, data))
    return jp.any(data._impl.contact.dist < 0)  # pylint: disable=protected-access

  def _grasp_pose(self, qpos: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The grasp site's (x, z) and the ball angle that puts the ball in the hand there."""
    data = mjx.make_data(self._check_model, impl="jax").replace(qpos=qpos)
    data = mjx.kinematics(self._check_model, data)
    xmat = data.site_xmat[self._grasp_site]
    x, z = data.site_xpos[self._grasp_site, 0], data.site_xpos[self._grasp_site, 2]
    return x, z, jp.pi - jp.arctan2(xmat[2, 0], xmat[0, 0])

  def _attempt(self, rng: jax.Array, qvel: jax.Array):
    """One draw of DM Control's initial-state loop: (qpos, qvel, target pose)."""
    k_arm, k_tx, k_tz, k_ta, k_type, k_x, k_z, k_a, k_v = jax.random.split(rng, 9)
    qpos = jp.array(self._mj_model.qpos0)
    angles = jax.random.uniform(k_arm, (len(_ARM_JOINTS),), minval=self._arm_lower,
                                maxval=self._arm_upper)
    qpos = qpos.at[self._arm_qpos].set(angles)
    qpos = qpos.at[self._finger_qpos].set(qpos[self._thumb_qpos])  # symmetric hand

    target = jp.stack([jax.random.uniform(k_tx, minval=-0.4, maxval=0.4),
                       jax.random.uniform(k_tz, minval=0.1, maxval=0.4),
                       jax.random.uniform(k_ta, minval=-jp.pi, maxval=jp.pi)])

    init_type = jax.random.choice(k_type, 3, p=jp.array(
        [_P_IN_HAND, _P_IN_TARGET, 1.0 - _P_IN_HAND - _P_IN_TARGET]))
    in_hand = jp.stack(self._grasp_pose(qpos))
    uniform = jp.stack([jax.random.uniform(k_x, minval=-0.5, maxval=0.5),
                        jax.random.uniform(k_z, minval=0.0, maxval=0.7),
                        jax.random.uniform(k_a, minval=0.0, maxval=2 * jp.pi)])
    ball = jp.select([init_type == 0, init_type == 1], [in_hand, target], uniform)
    qpos = qpos.at[self._ball_qpos].set(ball)
    qvel = jp.where(init_type == 2,
                    qvel.at[self._ball_qvel[0]].set(
                        jax.random.uniform(k_v, minval=-5.0, maxval=5.0)),
                    qvel)
    return qpos, qvel, target

  def initial_state(self, rng: jax.Array):
    """(qpos, qvel, target (x, z, angle)) drawn as DM Control draws them."""
    def penetrating(carry):
      attempt, *_, penetrating = carry
      return penetrating & (attempt < _MAX_RESET_ATTEMPTS)

    def body(carry):
      attempt, rng, _, qvel, _, _ = carry
      rng, key = jax.random.split(rng)
      qpos, qvel, target = self._attempt(key, qvel)
      return attempt + 1, rng, qpos, qvel, target, self._penetrating(qpos)

    carry = (0, rng, jp.array(self._mj_model.qpos0), jp.zeros(self._mj_model.nv),
             jp.zeros(3), jp.array(True))
    _, _, qpos, qvel, target, _ = jax.lax.while_loop(penetrating, body, carry)
    return qpos, qvel, target

  def reset(self, rng: jax.Array) -> mjx_env.State:
    rng, key = jax.random.split(rng)
    qpos, qvel, (x, z, angle) = self.initial_state(key)
    data = mjx_env.make_data(
        self.mj_model, qpos=qpos, qvel=qvel, impl=self.mjx_model.impl.value,
        naconmax=self._config.naconmax, njmax=self._config.njmax)
    data = data.replace(
        mocap_pos=data.mocap_pos.at[self._target_mocap].set(
            jp.stack([x, self._target_y, z])),
        mocap_quat=data.mocap_quat.at[self._target_mocap].set(
            jp.stack([jp.cos(angle / 2), 0.0, jp.sin(angle / 2), 0.0])))
    # Poses are all the observation needs: touch is zero, as nothing touches in a drawn
    # initial state, and the first step computes the dynamics.
    data = mjx.kinematics(self.mjx_model, data)
    info = {"rng": rng}
    reward_, done = jp.zeros(2)
    return mjx_env.State(data, self._get_obs(data, info), reward_, done, {}, info)

  # ------------------------------------------------------------------ step

  def step(self, state: mjx_env.State, action: jax.Array) -> mjx_env.State:
    data = mjx_env.step(self.mjx_model, state.data, action, self.n_substeps)
    # Body and site poses of the new state, as DM Control's step leaves them (its mj_step1);
    # mjx.step leaves those of the state before the last physics step. Touch stays that of
    # the last physics step in both.
    data = mjx.kinematics(self.mjx_model, data)
    done = (jp.isnan(data.qpos).any() | jp.isnan(data.qvel).any()).astype(float)
    reward_ = self._get_reward(data, action, state.info, state.metrics)
    return mjx_env.State(data, self._get_obs(data, state.info), reward_, done, state.metrics,
                         state.info)

  def _body_2d_pose(self, data: mjx.Data, body: int) -> jax.Array:
    """(x, z, qw, qy) of a body: its pose in the arm's plane (DM's body_2d_pose)."""
    return jp.concatenate([data.xpos[body, jp.array([0, 2])],
                           data.xquat[body, jp.array([0, 2])]])

  def _get_obs(self, data: mjx.Data, info: dict[str, Any]) -> jax.Array:
    del info  # Unused.
    arm = data.qpos[self._arm_qpos]
    return jp.concatenate([
        jp.stack([jp.sin(arm), jp.cos(arm)], axis=-1).ravel(),
        data.qvel[self._arm_qvel],
        jp.log1p(data.sensordata[self._touch_adr]),
        self._body_2d_pose(data, self._hand_body),
        self._body_2d_pose(data, self._ball_body),
        data.qvel[self._ball_qvel],
        self._body_2d_pose(data, self._target_body),
    ])

  def _get_reward(self, data: mjx.Data, action: jax.Array, info: dict[str, Any],
                  metrics: dict[str, Any]) -> jax.Array:
    del action, info, metrics  # Unused.
    distance = jp.linalg.norm(data.site_xpos[self._ball_site]
                              - data.site_xpos[self._target_site])
    return reward.tolerance(distance, bounds=(0.0, _CLOSE), margin=2 * _CLOSE)


def bring_ball(impl: str) -> BringBall:
  """The task on Playground's ``impl`` ('jax' for MJX or 'warp')."""
  return BringBall(config_overrides=config_overrides(impl))
