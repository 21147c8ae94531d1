"""D4PG's learner at actor_preactivation_penalty 0 computes what it did before the penalty and
the saturation statistic existed: 12 training iterations of a small D4PG on cartpole_swingup
(2 seeds vmapped, learning from iteration 3), its parameters, losses and priorities saved
to an .npz by each checkout, then compared bitwise. Run from the repository root (session 47;
PYTHONPATH, since an editable install would import this checkout's code in the worktree too):

    git worktree add /tmp/before 7f25735
    (cd /tmp/before && PYTHONPATH=/tmp/before python /work/main/benchmarks/results/2026-12-24-cpu-s47/learner_unchanged.py /tmp/before.npz)
    python benchmarks/results/2026-12-24-cpu-s47/learner_unchanged.py /tmp/after.npz /tmp/before.npz
"""
import dataclasses
import sys

import jax
import numpy as np

from algorithms.d4pg.variants import build, defaults
from tasks.env import make_env
from tasks.registry import get_task

spec = get_task("cartpole_swingup")
config = dataclasses.replace(defaults("d4pg", spec), num_envs=16, unroll_length=4,
                             replay_size=4096, min_replay_size=128, replay_ratio=4,
                             batch_size=64)
algo = build(make_env(spec, "mjx"), config, "d4pg")
step = jax.jit(jax.vmap(algo.train_iteration))
state = jax.jit(jax.vmap(algo.init))(jax.random.split(jax.random.PRNGKey(0), 2))
losses = []
for _ in range(12):
  state, metrics = step(state)
  losses += [metrics["critic_loss"], metrics["actor_loss"], metrics["priority_mean"]]
arrays = [*jax.tree.leaves(state.params), *jax.tree.leaves(state.replay), *losses]
np.savez(sys.argv[1], *arrays)
if len(sys.argv) > 2:
  before = np.load(sys.argv[2])
  same = [np.array_equal(a, before[f"arr_{i}"], equal_nan=a.dtype.kind == "f")
          for i, a in enumerate(arrays)]  # NaN: the statistics before learning starts
  print(f"{sum(same)} of {len(same)} arrays bitwise equal")
