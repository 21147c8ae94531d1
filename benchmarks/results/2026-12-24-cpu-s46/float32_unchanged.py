"""The networks at compute_dtype float32 compute what they did before it existed: outputs of
the critic and actor and the critic's gradients, saved to an .npz by each checkout, then
compared bitwise. Run from the repository root (session 46; PYTHONPATH, since an editable
install would import this checkout's code in the worktree too):

    git worktree add /tmp/before 27a15c3
    (cd /tmp/before && PYTHONPATH=/tmp/before python /work/main/benchmarks/results/2026-12-24-cpu-s46/float32_unchanged.py /tmp/before.npz)
    python benchmarks/results/2026-12-24-cpu-s46/float32_unchanged.py /tmp/after.npz /tmp/before.npz
"""
import sys

import jax
import numpy as np

from algorithms.common.networks import Critic, DeterministicActor

key = jax.random.PRNGKey(0)
obs, act = jax.random.normal(key, (32, 5)), jax.random.uniform(key, (32, 1))
critic, actor = Critic(51, (400, 300), True), DeterministicActor(1, (300, 200), True)
p_critic, p_actor = critic.init(key, obs, act), actor.init(key, obs)
grads = jax.grad(lambda p: critic.apply(p, obs, actor.apply(p_actor, obs)).sum())(p_critic)
arrays = [critic.apply(p_critic, obs, act), actor.apply(p_actor, obs), *jax.tree.leaves(grads)]
np.savez(sys.argv[1], *arrays)
if len(sys.argv) > 2:
  before = np.load(sys.argv[2])
  same = [np.array_equal(a, before[f"arr_{i}"]) for i, a in enumerate(arrays)]
  print(f"{sum(same)} of {len(same)} arrays bitwise equal")
