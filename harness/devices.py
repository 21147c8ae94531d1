"""Where a run's programs execute: one device, or D devices of one host or of several.

``Layout.choose(requested, algo)`` picks D, checks it, and gives the programs the loop runs:

* D = 1: ``jit(vmap(fn))`` over the leading seed axis (``jit(fn)`` on a state of one seed):
  the single-device programs, unchanged.
* D > 1: a one-dimensional mesh of D devices (axis ``sharding.AXIS``) and
  ``jit(shard_map(vmap(fn)))``, ``fn`` the algorithm's per-device program
  (``algorithms.common.sharding``). A leaf of the state is [S, ...] for S seeds; the
  algorithm's ``state_specs`` say which axis of a one-seed leaf is split (the envs, the
  replay columns), and the seed axis in front is never split: every device holds its share
  of every seed and vmaps the seeds inside its block. So the collectives (gradient means,
  the replay's max priority) are written once, for one seed, and batched by vmap. Why
  shard_map rather than GSPMD on sharded arrays alone: each device must draw its part of the
  batch from its own replay columns, which a program written over the whole [T, K] table
  would have the partitioner gather for the cumulative sum.
* ``init`` is one global program laid out by ``out_shardings``: the initial state on D
  devices is the one-device initial state cut into shards. Checkpoints hold the global
  arrays, so a run may resume on another device count.

Several hosts: ``initialize_distributed`` joins the processes before JAX touches a device;
the mesh spans every device of every process; process 0 (``is_main``) evaluates, logs and
writes; host-side decisions (a signal, the wall-clock budget) are process 0's, broadcast by
``agreed`` so that every process runs the same iterations.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import sys
from typing import Any, Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import multihost_utils
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

from algorithms.common import sharding
from tasks.env import SEED_AXIS


def initialize_distributed() -> None:
  """``jax.distributed.initialize()``, once, before any device is touched.

  Under SLURM (``srun``, one task per GPU) JAX finds the coordinator, the number of
  processes and this one's id by itself, and gives each task the GPU of its local rank.
  Elsewhere JAX reads ``JAX_COORDINATOR_ADDRESS`` (host:port of process 0) and we pass
  ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``.
  """
  if jax.distributed.is_initialized():
    return
  count, index = os.environ.get("JAX_NUM_PROCESSES"), os.environ.get("JAX_PROCESS_ID")
  try:
    jax.distributed.initialize(num_processes=int(count) if count else None,
                               process_id=int(index) if index else None)
  except ValueError as e:
    raise RuntimeError(f"--distributed: {e} Outside SLURM set JAX_COORDINATOR_ADDRESS, "
                       "JAX_NUM_PROCESSES and JAX_PROCESS_ID (README, 'Several GPUs')") from None


def choose_count(requested: int, sizes: Mapping[str, int], available: int,
                 processes: int = 1) -> int:
  """The number of devices to split ``sizes`` over; a one-line ValueError if none fits.

  ``requested`` 0 means all ``available`` devices or, on one host, the most that divide every
  size (DDPG's single actor runs on one). With several processes every device is in the mesh,
  so only all of them will do.
  """
  valid = [d for d in range(1, available + 1) if all(n % d == 0 for n in sizes.values())]
  if processes > 1:
    valid = [d for d in valid if d == available]
  names = " and ".join(f"{k} ({v})" for k, v in sizes.items()) or "anything"
  choices = f"valid: {', '.join(map(str, ([0] if available in valid else []) + valid))}"
  if requested == 0:
    if not valid:
      raise ValueError(f"the {available} devices of {processes} processes cannot split "
                       f"{names}; make them multiples of {available}")
    if valid[-1] < available:
      print(f"d4pg-bench: using {valid[-1]} of {available} devices: {available} does not "
            f"divide {names}", file=sys.stderr)
    return valid[-1]
  if requested > available:
    raise ValueError(f"--devices {requested} exceeds the {available} available devices; "
                     f"{choices}")
  if requested not in valid:
    reason = ("every process's devices must take part" if processes > 1
              else f"it does not divide {names}")
    raise ValueError(f"--devices {requested}: {reason}; {choices}")
  return requested


def per_seed(fn):
  """``fn`` of one seed's arguments over arguments whose every leaf is stacked by seed: a vmap
  named ``SEED_AXIS`` or, at one seed, ``fn`` itself on that seed, its outputs given the seed
  axis back, as ``Layout.over_seeds`` runs the iteration (which also keeps the leaves that
  have no seed axis). Evaluation goes through it: on a CPU one seed's evaluation ran 1.15-1.20x
  as long under a vmap of one on cartpole_swingup and finger_turn_hard, 0.96-1.00x on
  cheetah_run and walker_walk, and compiled 1.3-1.6x as long on all four
  (``benchmarks.bench_eval``, benchmarks/results/2026-12-24-cpu-s50/; on an H200 it ran
  0.99-1.01x as long, compiled 0.89-0.98x, 2026-12-24-h200-s51/).
  """
  return over_leading(fn, SEED_AXIS)


def over_leading(fn, axis_name: str | None = None):
  """``fn`` mapped over the leading axis of every leaf of its arguments: a vmap (named
  ``axis_name``), or where that axis has size 1 ``fn`` itself on the one slice, its outputs
  given the axis back. The choice is made when traced, from the arguments' shapes.

  >>> over_leading(jnp.sum)(jnp.ones((1, 3)))  # no vmap of one
  Array([3.], dtype=float32)
  """
  vmapped = jax.vmap(fn, axis_name=axis_name)

  def over(*args):
    if {np.shape(x)[0] for x in jax.tree.leaves(args)} != {1}:
      return vmapped(*args)
    return jax.tree.map(lambda x: x[None], fn(*jax.tree.map(lambda x: x[0], args)))
  return over


@dataclasses.dataclass(frozen=True)
class Layout:
  """An algorithm's programs on ``mesh``; no mesh is the single-device program."""
  algo: Any
  """The algorithm, built for the layout: its per-device program when ``mesh`` is set."""
  mesh: Mesh | None = None

  @classmethod
  def choose(cls, requested: int, algo: Any) -> "Layout":
    """``requested`` devices (0: all) for ``algo``; an algorithm that does not shard (no
    ``shard_sizes``, e.g. the random baseline) runs on one device."""
    sizes = getattr(algo, "shard_sizes", None)
    available = jax.device_count() if sizes is not None else 1
    if sizes is None and requested > 1:
      raise ValueError(f"--devices {requested}: {algo.name} runs on one device; valid: 0, 1")
    count = choose_count(requested, sizes or {}, available, jax.process_count())
    if count == 1:
      return cls(algo)
    mesh = Mesh(np.asarray(jax.devices()[:count]), (sharding.AXIS,))
    return cls(dataclasses.replace(algo, num_devices=count), mesh)

  @property
  def count(self) -> int:
    return 1 if self.mesh is None else self.mesh.size

  @functools.cached_property
  def one_seed(self) -> Any:
    """The shapes of one seed's state."""
    return jax.eval_shape(self.algo.init, jax.random.PRNGKey(0))

  @functools.cached_property
  def specs(self) -> Any:
    """The ``PartitionSpec`` of each leaf of the seeded state: the algorithm's, after the
    seed axis."""
    return jax.tree.map(lambda s: P(None, *s), self.algo.state_specs(self.one_seed))

  def _seeded(self, leaf: Any, one_seed_leaf: Any) -> bool:
    """Whether ``leaf`` of a seed-stacked state has the seed axis. vmap gives it to most
    leaves, in front of one seed's shape, but not to MuJoCo Warp's buffers that all worlds
    share (its contacts, of one shape for every batch): those keep one seed's shape."""
    return np.ndim(leaf) == len(one_seed_leaf.shape) + 1

  def seed_part(self, stacked: Any, i: int) -> Any:
    """Seed ``i``'s part of a seed-stacked state (a host one, or one being traced: ``over_seeds``);
    a leaf without the seed axis is every seed's, whole."""
    return jax.tree.map(lambda x, o: x[i] if self._seeded(x, o) else x, stacked, self.one_seed)

  def stack_seeds(self, states: Sequence[Any], template: Any) -> Any:
    """The seeds' host states stacked as ``template`` (a seed-stacked state) is: the inverse
    of ``seed_part``; a leaf without the seed axis is the first seed's."""
    return jax.tree.map(lambda t, o, *x: np.stack(x) if self._seeded(t, o) else x[0],
                        template, self.one_seed, *states)

  @property
  def shardings(self) -> Any:
    return jax.tree.map(lambda s: NamedSharding(self.mesh, s), self.specs)

  def init_program(self):
    """keys [S] -> the state of S seeds, laid out on the devices."""
    init = jax.vmap(self.algo.init)
    if self.mesh is None:
      return jax.jit(init)
    return jax.jit(init, out_shardings=self.shardings)

  def over_seeds(self, fn):
    """``fn`` (one seed's state -> (state, metrics)) over a seed-stacked state, in one
    program: ``jax.vmap`` named ``SEED_AXIS``, so that the env's auto-reset stays a ``cond``;
    a state of one seed goes through ``fn`` itself, on that seed's part, and comes back with
    its seed axis.

    Why not a vmap of one: XLA compiles the batch axis of 1 into a slower program. D4PG's
    learner took 1.6x (prioritized) and 1.9x (uniform) as long under it on a CPU
    (benchmarks/results/2026-12-24-cpu-s48/); on an H100 the training loop of one seed had
    run at 0.81x of bench_learner's unvmapped loop (2026-12-24-h100-s47). The maths is the
    same: without the axis ``SEED_AXIS`` is unbound, and the reset decides over the one seed.
    """
    vmapped = jax.vmap(fn, axis_name=SEED_AXIS)

    def over(state):
      seeded = jax.tree.map(self._seeded, state, self.one_seed)
      sizes = {x.shape[0] for x, s in zip(jax.tree.leaves(state), jax.tree.leaves(seeded)) if s}
      if sizes != {1}:
        return vmapped(state)
      new, metrics = fn(self.seed_part(state, 0))
      return (jax.tree.map(lambda x, s: x[None] if s else x, new, seeded),
              jax.tree.map(lambda x: x[None], metrics))
    return over

  def step_program(self):
    """state -> (state, metrics) of one iteration of every seed (``over_seeds``); the state is
    donated."""
    step = self.over_seeds(self.algo.train_iteration)
    if self.mesh is None:
      return jax.jit(step, donate_argnums=0)
    # Metrics are reduced over the devices inside, so each device returns all of them.
    # No replication typing (check_vma): an env's constant fields (a ``done`` that is
    # always 0) are device-invariant in one branch of its reset ``cond`` and per-device in
    # the other. That replicated outputs are equal on every device is tested instead.
    step = jax.shard_map(step, mesh=self.mesh, in_specs=(self.specs,),
                         out_specs=(self.specs, P()), check_vma=False)
    # The shardings are asked for again: out_specs alone give a leaf of size 0 (MJX's ``act``
    # without activations) a replicated sharding, which the compiled step then refuses as
    # its next input.
    return jax.jit(step, donate_argnums=0,
                   out_shardings=(self.shardings, NamedSharding(self.mesh, P())))

  def dispatch(self, compiled):
    """The compiled step as the loop calls it: itself, except on several CPU devices.

    XLA:CPU runs every device of a program on one shared thread pool; with several runs in
    flight, the threads of some devices can all wait in a collective of one run while
    another device's part waits for a thread (a deadlock, seen with 4 devices on 2 cores).
    CPU devices are for tests, so there each iteration is waited for.
    """
    if self.mesh is None or self.mesh.devices.flat[0].platform != "cpu":
      return compiled
    return lambda state: jax.block_until_ready(compiled(state))

  def place(self, host: Any) -> Any:
    """A state of host arrays (a loaded checkpoint) on the devices, cut into its shards."""
    if self.mesh is None:
      return jax.tree.map(jnp.asarray, host)
    return jax.tree.map(
        lambda x, s: jax.make_array_from_callback(x.shape, s, lambda index: x[index]),
        host, self.shardings)

  def to_host(self, tree: Any) -> Any:
    """The whole of ``tree`` as numpy arrays, on every process (a collective across hosts)."""
    if jax.process_count() == 1:
      return jax.device_get(tree)
    return multihost_utils.process_allgather(tree, tiled=True)

  def local(self, tree: Any) -> Any:
    """Replicated arrays as single-device arrays on this process's first device, so that
    evaluation and checks run on one device of one process, with no collective."""
    if self.mesh is None:
      return tree
    return jax.tree.map(lambda x: x.addressable_data(0), tree)


def is_main() -> bool:
  """Whether this process evaluates, logs and writes (process 0)."""
  return jax.process_index() == 0


def agreed(flag: bool) -> bool:
  """Process 0's ``flag`` on every process (the identity with one process)."""
  if jax.process_count() == 1:
    return flag
  return bool(multihost_utils.broadcast_one_to_all(np.asarray(flag)))


def barrier(name: str) -> None:
  """Waits until every process gets here (nothing to wait for with one process)."""
  if jax.process_count() > 1:
    multihost_utils.sync_global_devices(name)
