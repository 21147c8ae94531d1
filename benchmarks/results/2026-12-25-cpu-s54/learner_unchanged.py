"""D4PG's learner with the penalty (lambda = 1e-2) at actor_preactivation_margin 0 computes
what it did before the margin existed: 12 training iterations of a small D4PG on
cartpole_swingup (2 seeds vmapped, learning from iteration 3), its parameters, losses and
priorities saved to an .npz by each checkout, then compared bitwise (session 47's
`learner_unchanged.py` with the penalty on). Run from the repository root (session 54;
PYTHONPATH, since an editable install would import this checkout's code in the worktree too):

    git worktree add /tmp/before b9d8b27
    (cd /tmp/before && PYTHONPATH=/tmp/before python /work/main/benchmarks/results/2026-12-25-cpu-s54/learner_unchanged.py /tmp/before.npz)
    python benchmarks/results/2026-12-25-cpu-s54/learner_unchanged.py /tmp/after.npz /tmp/before.npz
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
                             batch_size=64, actor_lr=1e-3, critic_lr=1e-3,
                             actor_preactivation_penalty=1e-2)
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
