"""The paper's three hand manipulation tasks, on MuJoCo Playground's LEAP hand.

Barth-Maron et al. (ICLR 2018), Appendix "Manipulation details", define hand catch, hand
pick-up-and-orient and hand rotate-in-hand on a simulated Johns Hopkins Modular Prosthetic
Limb (MPL) hand, which is not openly available. They are rebuilt here on the LEAP hand that
MuJoCo Playground ships (``tasks/manipulation/leap.py``: Playground's model, offline), so the
hand differs from the paper's: 16 hinge joints, each with its own position actuator (index,
middle and ring fingers with 4 joints each, a 4-joint thumb, no little finger, no coupled
joints, no wrist), where MuJoCo's MPL model (HAPTIX) drives more joints, some coupled, and a
wrist through 13 actuators. So |A|, |S| and |X| differ from the paper's table. What each
task changes beyond that is in its class docstring.

Common to the three tasks:

* Physics: Playground's LEAP settings (Euler, 10 ms physics step, 5 solver iterations) and
  its control step, 50 ms per agent step (5 physics steps).
* Actions a in [-1, 1]^|A| are increments of the position actuators' targets,
  u' = clip(u + s a (u_hi - u_lo), u_lo, u_hi) with s = ``action_scale`` = 0.1 (a tenth of
  each actuator's range per step); the ranges are the joint ranges.
* The cylinder is a 16-sided convex prism mesh: MJX has no box-cylinder collision
  (``mujoco.mjx._src.collision_driver`` lists no (BOX, CYLINDER) function) and the hand
  collides through boxes, while box-mesh and plane-mesh collisions exist on MJX and Warp.
* Only the pairs a task needs collide (contype / conaffinity bits): object-hand, object-table
  and, where the hand moves, fingertips-table. The hand does not collide with itself (it
  does in Playground), which keeps MJX's per-step contact budget small.
* Termination: a contact sensor between the object and the table (where the task says so),
  and a diverged (NaN) state, as in Playground's LEAP tasks. The time limit is the caller's.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Union

import jax
import jax.numpy as jnp
from ml_collections import config_dict
import mujoco
from mujoco import mjx
import numpy as np
from mujoco_playground._src import mjx_env
from mujoco_playground._src.manipulation.leap_hand import base as leap_base
from mujoco_playground._src.manipulation.leap_hand import leap_hand_constants as consts

from tasks import mjx_base
from tasks.manipulation import leap
from tasks.manipulation import rewards

_HOME = np.array([0.8, 0.0, 0.8, 0.8] * 3 + [0.8, 0.8, 0.8, 0.0])
"""Playground's LEAP 'home' keyframe (scene_mjx_cube.xml): fingers half closed."""
_FINGERTIPS = ("if_tip", "mf_tip", "rf_tip", "th_tip")
PALM_SITE = "palm_centre"
_PALM_CENTRE = (0.08, 0.005, -0.008)
"""On the palm's inner surface, in the mount's frame: the middle of the palm's collision boxes
horizontally, the top of the central ones vertically. (Playground's ``grasp_site`` is 3 cm
above the palm, where its cube's centre sits.)"""

# Contact bits. Hand geoms: contype HAND, conaffinity 0 (so no self-collision); the object
# accepts HAND and touches the table; fingertips also touch the table where the hand moves.
_HAND, _OBJECT, _TIP = 1, 2, 4


def default_config(njmax: int = 160) -> config_dict.ConfigDict:
  return config_dict.create(
      ctrl_dt=0.05,
      sim_dt=0.01,
      action_scale=0.1,
      impl="warp",
      naconmax=30 * 8192,  # Playground's LEAP settings for MuJoCo Warp
      njmax=njmax,
  )


def prism_vertices(radius: float, half_height: float, sides: int = 16) -> np.ndarray:
  """[2 sides, 3] vertices of a regular prism inscribed in the cylinder (axis z)."""
  a = 2.0 * np.pi * np.arange(sides) / sides
  ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=-1)
  return np.concatenate([np.pad(ring, ((0, 0), (0, 1)), constant_values=-half_height),
                         np.pad(ring, ((0, 0), (0, 1)), constant_values=half_height)])


def _scene_xml(name: str, radius: float, half_height: float, table_z: float,
               table_xy: tuple[float, float], object_pos: str, extra_bodies: str = "") -> str:
  verts = " ".join(f"{v:.6g}" for v in prism_vertices(radius, half_height).ravel())
  x, y = table_xy
  return f"""
<mujoco model="{name}">
  <include file="{leap.HAND_XML}"/>
  <asset>
    <mesh name="cylinder" vertex="{verts}"/>
    <texture name="grid" type="2d" builtin="checker" rgb1=".55 .5 .45" rgb2=".5 .45 .4"
      width="64" height="64"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <geom name="table" type="plane" pos="{x} {y} {table_z}" size="0.3 0.3 0.01"
      material="table" contype="0" conaffinity="{_OBJECT}"/>
    <body name="object" pos="{object_pos}">
      <freejoint name="object"/>
      <geom name="object" type="mesh" mesh="cylinder" mass="0.1" friction="0.5 0.005 0.0001"
        contype="{_OBJECT}" conaffinity="{_HAND}" rgba=".85 .35 .2 1"/>
    </body>
    {extra_bodies}
  </worldbody>
  <sensor>
    <contact name="object_table" geom1="object" geom2="table" data="found" reduce="mindist"
      num="1"/>
  </sensor>
</mujoco>"""


def _hand_without_self_collision(spec: mujoco.MjSpec) -> None:
  """The hand's collision geoms (contype = conaffinity = 1 in Playground's XML): collide as
  ``_HAND`` with whatever accepts it, never with each other."""
  for geom in spec.geoms:
    if geom.contype == 1 and geom.conaffinity == 1:
      geom.contype, geom.conaffinity = _HAND, 0


class HandTask(mjx_base.ModelEnv):
  """Shared machinery: model, actuation by target increments, observations, table contact."""

  NJMAX = 160
  """Constraint rows per world for MuJoCo Warp (Playground's LEAP value)."""

  def __init__(self, config: Optional[config_dict.ConfigDict] = None,
               config_overrides: Optional[Dict[str, Union[str, int, list[Any]]]] = None):
    super().__init__(config or default_config(self.NJMAX), config_overrides)
    spec = mujoco.MjSpec.from_string(self._scene())
    leap.strip_missing_meshes(spec)
    _hand_without_self_collision(spec)
    spec.body("leap_mount").add_site(name=PALM_SITE, pos=list(_PALM_CENTRE), group=4)
    self._edit(spec)
    self._mj_model = spec.compile()
    self._mj_model.opt.timestep = self._config.sim_dt
    self._mj_model.opt.ccd_iterations = 10  # as Playground's LEAP tasks
    self._mjx_model = mjx.put_model(self._mj_model, impl=self._config.impl)
    m = self._mj_model
    self._finger_qids = mjx_env.get_qpos_ids(m, consts.JOINT_NAMES)
    self._finger_dqids = mjx_env.get_qvel_ids(m, consts.JOINT_NAMES)
    # In actuator order: Playground's 16, then the arm's (added last).
    self._hand_qids = np.concatenate([self._finger_qids,
                                      mjx_env.get_qpos_ids(m, self.arm_joints)]).astype(int)
    self._hand_dqids = np.concatenate([self._finger_dqids,
                                       mjx_env.get_qvel_ids(m, self.arm_joints)]).astype(int)
    self._object_qid = m.jnt_qposadr[m.joint("object").id]
    self._object_dqid = m.jnt_dofadr[m.joint("object").id]
    self._palm_site = m.site(PALM_SITE).id
    self._table_sensor = m.sensor_adr[m.sensor("object_table").id]
    self._lo, self._hi = (jnp.asarray(b) for b in m.actuator_ctrlrange.T)
    rest = mujoco.MjData(m)
    mujoco.mj_forward(m, rest)
    # The site is on the mount, so this is the palm centre whatever the fingers do.
    self._palm_rest = jnp.asarray(rest.site_xpos[self._palm_site])

  arm_joints: tuple[str, ...] = ()
  """Joints added to move the whole hand (none: the hand is fixed)."""

  def _scene(self) -> str:
    raise NotImplementedError

  def _edit(self, spec: mujoco.MjSpec) -> None:
    """Task-specific changes to the compiled-to-be spec."""

  # Pieces of reset and step.

  def _finger_pose(self, key: jax.Array) -> jax.Array:
    """Playground's LEAP reset: the home pose plus N(0, 0.1^2) per joint, within range."""
    q = jnp.asarray(_HOME) + 0.1 * jax.random.normal(key, (consts.NQ,))
    return jnp.clip(q, self._lo[:consts.NU], self._hi[:consts.NU])

  def _make_data(self, qpos: jax.Array, ctrl: jax.Array, **kw) -> mjx.Data:
    # No mjx.forward: observations read qpos, qvel, ctrl and mocap only, and leaving it out
    # keeps a second copy of the pipeline out of programs that reset inside a step.
    return mjx_env.make_data(self._mj_model, qpos=qpos, qvel=jnp.zeros(self._mj_model.nv),
                             ctrl=ctrl, impl=self._mjx_model.impl.value,
                             naconmax=self._config.naconmax, njmax=self._config.njmax, **kw)

  def _actuate(self, data: mjx.Data, action: jax.Array) -> mjx.Data:
    ctrl = data.ctrl + self._config.action_scale * action * (self._hi - self._lo)
    return mjx_env.step(self._mjx_model, data, jnp.clip(ctrl, self._lo, self._hi),
                        self.n_substeps)

  def object_pose(self, data: mjx.Data) -> tuple[jax.Array, jax.Array]:
    q = data.qpos[self._object_qid:self._object_qid + 7]
    return q[:3], q[3:]

  def palm_position(self, data: mjx.Data) -> jax.Array:
    return data.site_xpos[self._palm_site]

  def table_contact(self, data: mjx.Data) -> jax.Array:
    """Whether the object touches the table (the contact sensor's 'found' count > 0)."""
    return data.sensordata[self._table_sensor] > 0

  def _diverged(self, data: mjx.Data) -> jax.Array:
    return jnp.any(jnp.isnan(data.qpos)) | jnp.any(jnp.isnan(data.qvel))

  def _base_obs(self, data: mjx.Data) -> jax.Array:
    """Joint positions and velocities, actuator targets, object position, quaternion, linear
    and angular velocity (the free joint's qvel: world-frame linear, body-frame angular)."""
    pos, quat = self.object_pose(data)
    return jnp.concatenate([
        data.qpos[self._hand_qids], data.qvel[self._hand_dqids], data.ctrl, pos, quat,
        data.qvel[self._object_dqid:self._object_dqid + 6]])

  # MjxEnv interface.

  @property
  def xml_path(self) -> str:
    return leap.HAND_XML.as_posix()


# ---------------------------------------------------------------- hand catch


class HandCatch(HandTask):
  """Hand catch: catch a cylinder dropped above the palm; 500 steps.

  A cylinder (radius 2.5 cm, length 10 cm, 0.1 kg) starts at rest 10-25 cm above the palm,
  within +-3 cm of its centre horizontally, in a uniformly random orientation. Reward
  ``rewards.catch_reward``: psi(palm height - object height; 0 cm, 5 cm), the palm height
  being that of the ``palm_centre`` site on the palm's surface, the object's its centre.
  Touching the table (15 cm below the hand's mount) terminates the episode, with reward 0 on
  that step.

  Differences forced by the hand: 16 joints and 16 position actuators (the LEAP hand's), no
  wrist; the hand is fixed palm up, as in Playground's LEAP tasks.
  |A| 16, |S| 45 (16 + 7 qpos, 16 + 6 qvel), |X| 61.
  """

  TABLE_Z = -0.15

  def _scene(self) -> str:
    return _scene_xml("hand_catch", 0.025, 0.05, self.TABLE_Z, (0.11, 0.0), "0.11 0 0.2")

  def reset(self, rng: jax.Array) -> mjx_env.State:
    rng, k_hand, k_xy, k_z, k_quat = jax.random.split(rng, 5)
    q_hand = self._finger_pose(k_hand)
    pos = self._palm_rest + jnp.concatenate([
        jax.random.uniform(k_xy, (2,), minval=-0.03, maxval=0.03),
        jax.random.uniform(k_z, (1,), minval=0.10, maxval=0.25)])
    qpos = jnp.concatenate([q_hand, pos, leap_base.uniform_quat(k_quat)])
    data = self._make_data(qpos, q_hand)
    return mjx_env.State(data, self._base_obs(data), jnp.zeros(()), jnp.zeros(()), {},
                         {"rng": rng})

  def step(self, state: mjx_env.State, action: jax.Array) -> mjx_env.State:
    data = self._actuate(state.data, action)
    touched = self.table_contact(data)
    reward = rewards.catch_reward(self.palm_position(data)[2], self.object_pose(data)[0][2])
    reward = jnp.where(touched, 0.0, reward)
    done = (touched | self._diverged(data)).astype(jnp.float32)
    return state.replace(data=data, obs=self._base_obs(data), reward=reward, done=done)


# ---------------------------------------------------------------- pick up and orient


class HandPickUpAndOrient(HandTask):
  """Hand pick-up-and-orient: lift a cylinder off the table to a target pose; 500 steps.

  The cylinder (radius 2.5 cm, length 10 cm, 0.1 kg) stands on the table at a random
  position (+-5 cm around the point below the palm) and yaw. The target position is +-5 cm
  around that point horizontally and 10-20 cm above the table; the target orientation is
  uniformly random (shown by a translucent green cylinder, a mocap body). Reward
  ``rewards.pick_up_reward``: 0.5 psi(|p - p*|; 1 cm, 5 cm) (1 + psi(angle(z, z*); 5, 10 deg)).
  No termination other than divergence.

  Differences forced by the hand: a fixed LEAP hand cannot reach the table, so it hangs palm
  down from a 3-DoF Cartesian base: slide joints x, y (+-10 cm) and z (+-10 cm around 20 cm
  above the table), each with a position actuator (kp 2000 N/m, damping 50 N s/m; they
  carry the hand's weight, so the hand sags ~4 mm under its targets). The fingertips also
  touch the table. |A| = 19 (16 fingers + 3 base), |S| 51 (19 + 7 qpos, 19 + 6 qvel),
  |X| 77 (the 70 shared entries, target position 3 and quaternion 4).
  """

  arm_joints = ("arm_x", "arm_y", "arm_z")
  BASE_Z = 0.2
  ARM_RANGE = 0.1
  NJMAX = 200  # room for the base's joint limits and the fingertip-table contacts
  _QUAT_PALM_DOWN = (0.0, 1.0, 0.0, 0.0)  # 180 deg about x: body y = -world y, z = -world z

  def _scene(self) -> str:
    target = ('<body name="target" mocap="true" pos="0.11 0 0.15"><geom type="mesh" '
              'mesh="cylinder" density="0" contype="0" conaffinity="0" group="2" '
              'rgba=".2 .8 .3 .35"/></body>')
    return _scene_xml("hand_pick_up_and_orient", 0.025, 0.05, 0.0, (0.11, 0.0),
                      "0.11 0 0.05", target)

  def _edit(self, spec: mujoco.MjSpec) -> None:
    mount = spec.body("leap_mount")
    mount.pos, mount.quat = [0.0, 0.0, self.BASE_Z], list(self._QUAT_PALM_DOWN)
    # Joint axes are in the mount's (flipped) frame; these are world x, y and z.
    for name, axis in zip(self.arm_joints, ([1, 0, 0], [0, -1, 0], [0, 0, -1])):
      # Explicit values throughout: the mount's childclass would give finger settings.
      mount.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis,
                      range=[-self.ARM_RANGE, self.ARM_RANGE], damping=50.0, armature=0.0,
                      frictionloss=0.0, actfrclimited=mujoco.mjtLimited.mjLIMITED_FALSE)
      act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              ctrlrange=[-self.ARM_RANGE, self.ARM_RANGE])
      act.set_to_position(kp=2000.0)
    for name in _FINGERTIPS:
      spec.geom(name).contype = _HAND | _TIP
    spec.geom("table").conaffinity = _OBJECT | _TIP
    # One pair per fingertip: four more (BOX, PLANE) contacts.
    spec.numeric("max_contact_points").data = [34.0]

  def _under_palm(self) -> jax.Array:
    """Where the palm centre projects onto the table, the base at rest."""
    return self._palm_rest[:2]

  def reset(self, rng: jax.Array) -> mjx_env.State:
    rng, k_hand, k_obj, k_yaw, k_tpos, k_tz, k_tquat = jax.random.split(rng, 7)
    q_hand = self._finger_pose(k_hand)
    xy = self._under_palm() + jax.random.uniform(k_obj, (2,), minval=-0.05, maxval=0.05)
    yaw = jax.random.uniform(k_yaw, minval=-jnp.pi, maxval=jnp.pi)
    quat = jnp.array([jnp.cos(yaw / 2), 0.0, 0.0, jnp.sin(yaw / 2)])
    qpos = jnp.concatenate([jnp.zeros(3), q_hand, xy, jnp.array([0.05]), quat])
    target = jnp.concatenate([
        self._under_palm() + jax.random.uniform(k_tpos, (2,), minval=-0.05, maxval=0.05),
        jax.random.uniform(k_tz, (1,), minval=0.10, maxval=0.20)])
    data = self._make_data(qpos, jnp.concatenate([q_hand, jnp.zeros(3)]),
                           mocap_pos=target, mocap_quat=leap_base.uniform_quat(k_tquat))
    return mjx_env.State(data, self._obs(data), jnp.zeros(()), jnp.zeros(()), {},
                         {"rng": rng})

  def _obs(self, data: mjx.Data) -> jax.Array:
    return jnp.concatenate([self._base_obs(data), data.mocap_pos[0], data.mocap_quat[0]])

  def _reward(self, data: mjx.Data) -> jax.Array:
    pos, quat = self.object_pose(data)
    return rewards.pick_up_reward(pos, data.mocap_pos[0], rewards.quat_z_axis(quat),
                                  rewards.quat_z_axis(data.mocap_quat[0]))

  def step(self, state: mjx_env.State, action: jax.Array) -> mjx_env.State:
    data = self._actuate(state.data, action)
    done = self._diverged(data).astype(jnp.float32)
    return state.replace(data=data, obs=self._obs(data), reward=self._reward(data), done=done)


# ---------------------------------------------------------------- rotate in hand


class HandRotateInHand(HandTask):
  """Hand rotate-in-hand: turn a broad cylinder in the palm about its axis, following a
  moving target angle; 1000 steps.

  A broad cylinder (radius 4 cm, height 3 cm, 0.1 kg) lies flat in the palm, axis up, at a
  uniformly random axial angle. The target angle starts uniform in [-pi, pi) and moves by an
  Ornstein-Uhlenbeck increment each step (``rewards.ou_target_step``: sigma 0.025 deg,
  theta 0.01, starting at rest). The axial angle is the twist of the object's orientation
  about its own axis (``rewards.twist_angle``); the tilt is the angle between that axis and
  the vertical. Reward ``rewards.rotate_reward``: psi(|axial error|; 5, 40 deg)
  psi(tilt; 45, 45 deg). Touching the table (15 cm below the mount) terminates, reward 0.
  A flat marker above the palm shows the target angle (a mocap body, no collision).

  Differences forced by the hand: 16 joints and 16 position actuators (the LEAP hand's), no
  wrist; the hand is fixed palm up.
  |A| 16, |S| 45, |X| 63 (the 61 shared entries and sin, cos of the target angle).
  """

  TABLE_Z = -0.15
  _START = (0.1, 0.0, 0.06)
  _MARKER_POS = (0.1, 0.0, 0.11)

  def _scene(self) -> str:
    marker = (f'<body name="target" mocap="true" pos="{" ".join(map(str, self._MARKER_POS))}">'
              '<geom type="box" size=".05 .006 .003" pos=".05 0 0" density="0" contype="0" '
              'conaffinity="0" group="2" rgba=".2 .8 .3 .6"/></body>')
    return _scene_xml("hand_rotate_in_hand", 0.04, 0.015, self.TABLE_Z, (0.11, 0.0),
                      " ".join(map(str, self._START)), marker)

  @staticmethod
  def _yaw_quat(angle: jax.Array) -> jax.Array:
    return jnp.array([jnp.cos(angle / 2), 0.0, 0.0, jnp.sin(angle / 2)])

  def reset(self, rng: jax.Array) -> mjx_env.State:
    rng, k_hand, k_yaw, k_target = jax.random.split(rng, 4)
    q_hand = self._finger_pose(k_hand)
    yaw = jax.random.uniform(k_yaw, minval=-jnp.pi, maxval=jnp.pi)
    target = jax.random.uniform(k_target, minval=-jnp.pi, maxval=jnp.pi)
    qpos = jnp.concatenate([q_hand, jnp.asarray(self._START), self._yaw_quat(yaw)])
    data = self._make_data(qpos, q_hand, mocap_quat=self._yaw_quat(target))
    info = {"rng": rng, "target_angle": target, "target_velocity": jnp.zeros(())}
    return mjx_env.State(data, self._obs(data, target), jnp.zeros(()), jnp.zeros(()), {}, info)

  def _obs(self, data: mjx.Data, target: jax.Array) -> jax.Array:
    return jnp.concatenate([self._base_obs(data), jnp.stack([jnp.sin(target),
                                                             jnp.cos(target)])])

  def score(self, quat: jax.Array, target: jax.Array) -> jax.Array:
    """``rewards.rotate_reward`` for object orientation ``quat`` and target angle."""
    tilt = rewards.angle_between(rewards.quat_z_axis(quat), jnp.array([0.0, 0.0, 1.0]))
    return rewards.rotate_reward(rewards.twist_angle(quat) - target, tilt)

  def step(self, state: mjx_env.State, action: jax.Array) -> mjx_env.State:
    data = self._actuate(state.data, action)
    rng, key = jax.random.split(state.info["rng"])
    # The reward scores the new target: what the next observation shows.
    target, velocity = rewards.ou_target_step(state.info["target_angle"],
                                              state.info["target_velocity"],
                                              jax.random.normal(key))
    data = data.replace(mocap_quat=self._yaw_quat(target)[None])
    touched = self.table_contact(data)
    reward = jnp.where(touched, 0.0, self.score(self.object_pose(data)[1], target))
    done = (touched | self._diverged(data)).astype(jnp.float32)
    info = {**state.info, "rng": rng, "target_angle": target, "target_velocity": velocity}
    return state.replace(data=data, obs=self._obs(data, target), reward=reward, done=done,
                         info=info)


# ---------------------------------------------------------------- factories (TaskSpec.factory)


def _check_impl(impl: str) -> str:
  if impl not in ("jax", "warp"):
    raise ValueError(f"unknown impl '{impl}'. Valid: jax, warp")
  return impl


def hand_catch(impl: str) -> HandCatch:
  return HandCatch(config_overrides={"impl": _check_impl(impl)})


def hand_pick_up_and_orient(impl: str) -> HandPickUpAndOrient:
  return HandPickUpAndOrient(config_overrides={"impl": _check_impl(impl)})


def hand_rotate_in_hand(impl: str) -> HandRotateInHand:
  return HandRotateInHand(config_overrides={"impl": _check_impl(impl)})

