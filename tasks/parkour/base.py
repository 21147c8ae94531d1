"""What the parkour tasks share: the course in the model, reset, step, reward and termination.

A body (``walker.py``, ``humanoid.py``) supplies its MJCF, its feasibility ``Limits``, its
pools of course pieces and its observation; this class adds the course to the model and runs
it. The model is the body's DM Control model (Playground's copy) with the floor plane replaced
by a pit plane at z = -pit_depth and one mocap body per pool slot, each holding one box.

Per agent step (``ctrl_dt``), before the physics substeps, every pool box is moved onto the
course tile it stands for in the window [x - reach, x + reach] around the torso
(``course.pool_positions``); boxes never collide with each other or the pit (all are fixed
to the world), only with the body.

Reward (forward progress, Heess et al. 2017; the velocity is the torso subtree's centre of
mass velocity along the course, as in DM Control's walker and humanoid):

  r_t = clip(v_x / speed_scale, -1, 1) - ctrl_cost * mean_i(a_i^2)  in [-1 - ctrl_cost, 1].

Termination (``done``) is a fall only: the torso below ``fall_height`` (fallen over, or into a
gap) or a non-finite state. The time limit is not the env's business: tasks/env.py truncates.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from ml_collections import config_dict
import mujoco
from mujoco import mjx

from mujoco_playground._src import mjx_env
from tasks import mjx_base
from tasks.parkour import course as course_lib

IMPLS = ("jax", "warp")


def base_config(**body) -> config_dict.ConfigDict:
  """Playground's env config fields plus the parkour ones; ``body`` sets the body's values."""
  return config_dict.create(**{
      "ctrl_dt": 0.025, "sim_dt": 0.0025, "action_repeat": 1, "vision": False, "impl": "jax",
      "naconmax": 100_000, "njmax": 200, "max_contact_points": 16,
      "speed_scale": 10.0, "ctrl_cost": 0.1, "fall_height": 0.7, "reach": 2.0, **body})


class ParkourEnv(mjx_base.ModelEnv):
  """A body on a procedurally generated course; see the module docstring."""

  LIMITS: course_lib.Limits
  PROPRIOCEPTION_SIZE: int
  TERRAIN_SIZE: int

  def __init__(self, course: course_lib.CourseConfig, config: config_dict.ConfigDict,
               config_overrides: dict[str, Any] | None = None):
    super().__init__(config, config_overrides)
    if self._config.impl not in IMPLS:
      raise ValueError(f"unknown impl '{self._config.impl}'. Valid: {', '.join(IMPLS)}")
    if self._config.vision:
      raise NotImplementedError(f"Vision not implemented for {type(self).__name__}.")
    course.check_feasible(self.LIMITS)
    self._course = course
    self._pools = self.pools(course)
    spec = self.body_spec()
    self._add_course(spec)
    self._mj_model = spec.compile()
    self._mj_model.opt.timestep = self.sim_dt
    self._mjx_model = mjx.put_model(self._mj_model, impl=self._config.impl)
    m = self._mj_model
    self._torso_id = m.body("torso").id
    self._mocap_ids = jnp.array([m.body_mocapid[m.body(f"{p.name}_{s}").id]
                                 for p in self._pools for s in range(p.slots)])
    self._post_init()

  # -- what a body provides -------------------------------------------------------------
  def body_spec(self) -> mujoco.MjSpec:
    """The body's MJCF as an MjSpec, with a geom named 'floor' (replaced here)."""
    raise NotImplementedError

  def pools(self, course: course_lib.CourseConfig) -> list[course_lib.Pool]:
    raise NotImplementedError

  def _post_init(self) -> None:
    """Ids and constants the body's observation needs, once the model is compiled."""

  def initial_qpos(self, rng: jax.Array) -> jax.Array:
    raise NotImplementedError

  def proprioception(self, data: mjx.Data) -> jax.Array:
    raise NotImplementedError

  def terrain(self, data: mjx.Data, course: course_lib.Course) -> jax.Array:
    raise NotImplementedError

  # -- the model ------------------------------------------------------------------------
  def _add_course(self, spec: mujoco.MjSpec) -> None:
    c = self._course
    floor = spec.geom("floor")
    material = floor.material
    spec.delete(floor)
    spec.worldbody.add_geom(name="pit", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1],
                            pos=[0, 0, -c.pit_depth], rgba=[0.1, 0.1, 0.12, 1], conaffinity=1)
    colors = {"floor": None, "platform": [0.45, 0.55, 0.65, 1], "barrier": [0.8, 0.3, 0.2, 1],
              "wall_left": [0.6, 0.6, 0.55, 1], "wall_right": [0.6, 0.6, 0.55, 1]}
    for pool in self._pools:
      for s in range(pool.slots):
        body = spec.worldbody.add_body(name=f"{pool.name}_{s}", mocap=True,
                                       pos=[0, 0, course_lib.PARK_Z])
        geom = body.add_geom(name=f"{pool.name}_{s}", type=mujoco.mjtGeom.mjGEOM_BOX,
                             size=list(pool.half_size), contype=0, conaffinity=1)
        if colors.get(pool.name) is None:
          geom.material = material
        else:
          geom.rgba = colors[pool.name]
    # No broad-phase cull of the pool pairs (MJX's max_geom_pairs ranks pairs by bounding
    # spheres, which long tiles swamp); the solver keeps the deepest max_contact_points.
    pairs = sum(p.slots for p in self._pools) * len(spec.geoms)
    spec.numeric("max_geom_pairs").data = [pairs]
    spec.numeric("max_contact_points").data = [self._config.max_contact_points]

  def mocap_positions(self, course: course_lib.Course, torso_x: jax.Array) -> jax.Array:
    """[nmocap, 3]: every pool's boxes on the tiles in reach of a torso at ``torso_x``."""
    lo = torso_x - self._config.reach
    pos = jnp.concatenate([course_lib.pool_positions(p, course, self._course, lo)
                           for p in self._pools])
    return jnp.zeros((self._mj_model.nmocap, 3)).at[self._mocap_ids].set(pos)

  # -- the MDP --------------------------------------------------------------------------
  def reset(self, rng: jax.Array) -> mjx_env.State:
    rng, course_key, pose_key = jax.random.split(rng, 3)
    course = course_lib.sample_course(course_key, self._course)
    data = mjx_env.make_data(
        self._mj_model, qpos=self.initial_qpos(pose_key),
        mocap_pos=self.mocap_positions(course, jnp.zeros(())), impl=self._mjx_model.impl.value,
        naconmax=self._config.naconmax, njmax=self._config.njmax)
    # Kinematics is all the first observation reads (velocities are zero, so is every velocity
    # sensor); mjx.step runs the full forward pass from qpos, qvel before integrating.
    data = mjx.com_pos(self._mjx_model, mjx.kinematics(self._mjx_model, data))
    metrics = {"velocity": jnp.zeros(()), "control_cost": jnp.zeros(()),
               "distance": jnp.zeros(())}
    info = {"rng": rng, "course": course}
    zero = jnp.zeros(())
    return mjx_env.State(data, self._obs(data, course), zero, zero, metrics, info)

  def step(self, state: mjx_env.State, action: jax.Array) -> mjx_env.State:
    course = state.info["course"]
    data = state.data.replace(
        mocap_pos=self.mocap_positions(course, state.data.xpos[self._torso_id, 0]))
    data = mjx_env.step(self._mjx_model, data, action, self.n_substeps)
    velocity = self.forward_velocity(data)
    control_cost = self._config.ctrl_cost * jnp.mean(jnp.square(action))
    reward = jnp.clip(velocity / self._config.speed_scale, -1.0, 1.0) - control_cost
    done = self.fallen(data) | ~jnp.all(jnp.isfinite(data.qpos)) | ~jnp.all(
        jnp.isfinite(data.qvel))
    metrics = {**state.metrics, "velocity": velocity, "control_cost": control_cost,
               "distance": data.xpos[self._torso_id, 0]}
    return mjx_env.State(data, self._obs(data, course), reward, done.astype(jnp.float32),
                         metrics, state.info)

  def forward_velocity(self, data: mjx.Data) -> jax.Array:
    """v_x: the torso subtree's centre-of-mass velocity along the course."""
    return mjx_env.get_sensor_data(self._mj_model, data, "torso_subtreelinvel")[0]

  def fallen(self, data: mjx.Data) -> jax.Array:
    """The torso is below ``fall_height`` (it fell over, or into a gap)."""
    return data.xpos[self._torso_id, 2] < self._config.fall_height

  def _obs(self, data: mjx.Data, course: course_lib.Course) -> jax.Array:
    return jnp.concatenate([self.proprioception(data), self.terrain(data, course)])

  # -- the course -----------------------------------------------------------------------
  @property
  def course_config(self) -> course_lib.CourseConfig:
    return self._course

  @property
  def course_pools(self) -> list[course_lib.Pool]:
    return self._pools
